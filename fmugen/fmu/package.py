"""FMU packaging: the archive's members, its instantiation token, the zip written atomically.

Input: :class:`~fmugen.derive.Dynamics`, the FMI version, the platforms and whether to include
exact derivatives. Output: an FMI 2.0 or 3.0 FMU for model exchange and co-simulation
(``modelDescription.xml``, ``binaries/<platform>/``, ``sources/``, for FMI 3
``sources/buildDescription.xml``, and ``documentation/``: the model's report and kinematics).
"""
from __future__ import annotations

import hashlib
import tempfile
import uuid
import zipfile
from pathlib import Path

from ..codegen import CConfig, c_files
from ..derive import Dynamics
from ..errors import BuildError, OptionError
from ..files import write_atomic
from ..resources import runtime_dir
from .build import compile_shared, compiler_for, platform
from .description import CONFIG_HEADER, FMI_VERSIONS, build_description, config_header, model_description
from .terminals import ICON_FILE, TERMINALS_FILE, terminals_and_icons
from .arrays import array_table
from .variables import variable_table

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
#: The generated functions the FMU runtime calls (c_runtime/fmugen_model.c: forward dynamics and
#: energy; with exact derivatives also fmugen_jacobian.c's and the symplectic integrator's).
FMU_FUNCTIONS = ("forward_dynamics", "energy")
FMU_DERIVATIVE_FUNCTIONS = ("mass_matrix", "forward_dynamics_derivatives", "energy_derivatives",
                            "lagrangian_derivatives")
#: What a floating base's FMU calls besides: der(q) from the velocity (the quaternion kinematics),
#: and the centre of mass and the momentum of its outputs; with exact derivatives der(q)'s
#: Jacobians. It has no symplectic integrator (whose Newton step is in q and dq/dt = qd), hence
#: neither M nor the second derivatives.
FMU_FLOATING_FUNCTIONS = ("configuration_rate", "center_of_mass", "centroidal_momentum")
FMU_FLOATING_DERIVATIVE_FUNCTIONS = ("forward_dynamics_derivatives", "energy_derivatives",
                                     "configuration_rate_derivatives")
#: What an FMU with contact points calls besides: the outputs contact.<point>.force and .penetration.
#: With exact derivatives it has no symplectic integrator (its phi has no contact forces), hence
#: neither M nor the second derivatives.
FMU_CONTACT_FUNCTIONS = ("contact_forces", "contact_penetration")
FMU_CONTACT_DERIVATIVE_FUNCTIONS = ("forward_dynamics_derivatives", "energy_derivatives")


def fmu_code(derivatives: bool = True, floating_base: bool = False, contacts: bool = False) -> CConfig:
    """The generated C an FMU carries: the forward dynamics and the energy and, with
    ``derivatives``, their derivatives (directional derivatives, the symplectic integrator's
    Newton step with M and the second derivatives), with a ``floating_base`` the configuration's
    rate (and its Jacobians; the derivatives are in the NQ entries of q, the FMU's states), with
    ``contacts`` the contact forces and depths; nothing the runtime does not call (M, S, g, ID,
    kinematics and the regressors are the C library's, ``fmugen c``)."""
    contact = FMU_CONTACT_FUNCTIONS if contacts else ()
    if floating_base:
        return CConfig(regressor=False, derivatives=derivatives, configuration_derivatives=True,
                       functions=FMU_FUNCTIONS + FMU_FLOATING_FUNCTIONS
                       + (FMU_FLOATING_DERIVATIVE_FUNCTIONS if derivatives else ()) + contact)
    if contacts:
        return CConfig(regressor=False, derivatives=derivatives,
                       functions=FMU_FUNCTIONS + (FMU_CONTACT_DERIVATIVE_FUNCTIONS if derivatives else ()) + contact)
    return CConfig(regressor=False, derivatives=derivatives, lagrangian_derivatives=derivatives,
                   functions=FMU_FUNCTIONS + (FMU_DERIVATIVE_FUNCTIONS if derivatives else ()))


#: The generated C of an FMU with exact derivatives.
FMU_CODE = fmu_code(True)


def fmu_derivatives(dyn: Dynamics, derivatives: bool | None = None) -> bool:
    """Whether an FMU of ``dyn`` includes exact derivatives: ``derivatives`` if given, else yes,
    whatever the size (their code grows as n^2: the symplectic integrator's second derivatives
    from the velocity recursion, derive/recursions.py; the solves of forward dynamics' by loops
    above ``CConfig.unrolled_max`` coordinates, codegen/solve.py; build times: bench/RESULTS.md,
    "Derivatives at scale"). With contact points they include the contact forces' terms; such an
    FMU, like a floating base's, has no symplectic integrator (:func:`~fmugen.fmu.capabilities.symplectic_possible`)."""
    return True if derivatives is None else bool(derivatives)


#: The runtime file of joint stops and effort clips: only an FMU that has them carries it (it compiles to
#: nothing without them), so that every other FMU lists the same source files as before.
STOPS_FILE = "fmugen_stops.c"


def runtime_files(fmi_version: int, stops: bool = False) -> dict[str, str]:
    """The C runtime of an FMI ``fmi_version`` (2 or 3) FMU, file name -> text: the
    version-neutral core (``fmugen_*``; :data:`STOPS_FILE` only with ``stops``) and that
    version's glue and standard headers (``fmi<version>*``), never the other version's; every
    ``.c`` among them is compiled."""
    if fmi_version not in FMI_VERSIONS:
        raise BuildError(f"no C runtime for FMI version {fmi_version!r} (known: 2, 3)")
    return {
        p.name: p.read_text(encoding="utf-8")
        for p in sorted(runtime_dir().iterdir())
        if p.suffix in (".c", ".h") and (not p.name.startswith("fmi") or p.name.startswith(f"fmi{fmi_version}"))
        and (stops or p.name != STOPS_FILE)
    }


def check_arrays(fmi_version: int, arrays: bool) -> None:
    """Refuse ``arrays`` for an FMI version without array variables (FMI 2) with an
    :class:`~fmugen.errors.OptionError` (``--arrays`` on the command line)."""
    if arrays and fmi_version != 3:
        raise OptionError("arrays", f"array variables are FMI 3 only (got FMI {fmi_version}): "
                                    "build with --fmi-version 3")


def fmu_contents(dyn: Dynamics, platforms: tuple[str, ...] = ("x86_64-linux",),
                 fmi_version: int = 2, dyn_files: dict[str, str] | None = None,
                 derivatives: bool = True, arrays: bool = False) -> dict[str, bytes]:
    """Every member of the FMU archive, with a binary for each of ``platforms``.

    The instantiation token is a UUID made from a SHA-256 of all generated text, so the same
    model always gives the same token and any change of the model gives another. ``dyn_files``
    is the model's generated C if it has been made already (``c_files(dyn,
    fmu_code(derivatives, dyn.floating_base, bool(dyn.model.contacts)))[1]``), so that a caller who times or inspects it does
    not generate it twice. ``derivatives``: whether the FMU has exact derivatives, ``arrays``: whether it
    has the arrays q, qd and u besides their scalars (see :func:`build_fmu`).
    """
    if fmi_version not in FMI_VERSIONS:
        raise BuildError(f"unknown FMI version {fmi_version!r} (expected 2 or 3)")
    targets = list(dict.fromkeys(platform(p) for p in platforms))
    if not targets:
        raise BuildError("no platform to build for")
    folders = [t.folder(fmi_version) for t in targets]  # an FMI 2 name must exist
    compilers = [compiler_for(t) for t in targets]  # fail before any work if one is missing
    check_arrays(fmi_version, arrays)
    table = variable_table(dyn)
    array_vars = array_table(table) if arrays else ()
    if dyn_files is None:
        _, dyn_files = c_files(dyn, fmu_code(derivatives, dyn.floating_base, bool(dyn.model.contacts)))
    limits = any(c.stop or c.clip_effort for c in dyn.model.coordinates)
    sources = {**runtime_files(fmi_version, limits), **dyn_files}
    source_list = sorted(k for k in {**sources, CONFIG_HEADER: ""} if k.endswith(".c"))
    draft = (model_description(dyn, table, "", source_list, fmi_version, derivatives, array_vars)
             + config_header(dyn, table, "", derivatives, array_vars))
    digest = hashlib.sha256(
        (draft + "".join(sources[k] for k in sorted(sources))).encode("utf-8")
    ).digest()
    guid = "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"
    sources[CONFIG_HEADER] = config_header(dyn, table, guid, derivatives, array_vars)
    xml = model_description(dyn, table, guid, source_list, fmi_version, derivatives, array_vars)
    if fmi_version == 3:
        sources["buildDescription.xml"] = build_description(dyn, source_list)

    with tempfile.TemporaryDirectory(prefix="fmugen-") as tmp:
        build = Path(tmp)
        for fname, text in sources.items():
            (build / fname).write_text(text, encoding="utf-8")
        contents = {"modelDescription.xml": xml.encode("utf-8")}
        for target, folder, compiler in zip(targets, folders, compilers):
            binary = build / f"{dyn.name}{target.suffix}"
            compile_shared([build / f for f in source_list], binary, [build],
                           extra_flags=target.flags, compiler=compiler, cwd=build)
            contents[f"binaries/{folder}/{binary.name}"] = binary.read_bytes()
    for fname, text in sources.items():
        contents[f"sources/{fname}"] = text.encode("utf-8")
    if fmi_version == 3:
        from ..document.icon import icon_png
        from ..document.kinematics import kinematics

        icon = icon_png(kinematics(dyn))
        if icon is not None:
            contents[ICON_FILE] = icon
        contents[TERMINALS_FILE] = terminals_and_icons(dyn, table, icon is not None).encode("utf-8")
    contents.update(documentation(dyn))
    return contents


#: The FMU's copy of the report has the equations, operation counts and verification for models
#: of at most this many coordinates; above, its tables and tree only (the equations of a humanoid
#: are megabytes of intermediates, and making them would cost more than the rest of the build).
DOCUMENTED_MAX_COORDINATES = 12


def documentation(dyn: Dynamics) -> dict[str, bytes]:
    """The FMU's ``documentation/`` folder: ``index.html``, the model's report (without the
    comparison with Pinocchio and the base parameters, so that the archive depends only on the
    model and is quick to make; ``fmugen report`` has both; above
    :data:`DOCUMENTED_MAX_COORDINATES` coordinates its tables and tree only), and
    ``kinematics.json``, the frame kinematics animations of its simulations are drawn from
    (:mod:`fmugen.document.kinematics`).

    The report is made from a derivation of its own: what it reads from the tape (S, the
    inverse dynamics) is then never recorded on the tape the C code was printed from.
    """
    import json

    from ..derive import derive
    from ..document import report_texts
    from ..document.equations import equations
    from ..document.html import report_html
    from ..document.kinematics import kinematics

    if dyn.dof <= DOCUMENTED_MAX_COORDINATES:
        own = derive(dyn.model, fixed_parameters=dyn.fixed_parameters)
        html, _ = report_texts(own, base_parameters=False, pinocchio=False)
    else:
        note = (f"This copy of the report, in the FMU of a model of more than {DOCUMENTED_MAX_COORDINATES} "
                "coordinates, leaves out the equations, the operation counts and the verification: "
                f"fmugen report MODEL -o {dyn.name}.html writes them.")
        html = report_html(equations(dyn, base_parameters=False, results=False), (), note)
    kin = json.dumps(kinematics(dyn), indent=1, sort_keys=True) + "\n"
    return {"documentation/index.html": html.encode("utf-8"), "documentation/kinematics.json": kin.encode("utf-8")}


def build_fmu(dyn: Dynamics, path: str | Path, platforms: tuple[str, ...] = ("x86_64-linux",),
              fmi_version: int = 2, derivatives: bool | None = None, arrays: bool = False) -> Path:
    """Build an FMI 2.0 or 3.0 FMU (model exchange and co-simulation) of a derived model.

    Parameters
    ----------
    dyn
        A :func:`fmugen.derive` result.
    path
        Where the ``.fmu`` goes. It is written under a temporary name and renamed into place,
        so a failed build leaves nothing behind.
    platforms
        Platforms to compile binaries for, by FMI 3 tuple or FMI 2 name: ``x86_64-linux``
        (``linux64``, the native compiler), ``x86_64-windows`` (``win64``, mingw-w64) and, for
        FMI 3 only, ``aarch64-linux`` (gcc-aarch64-linux-gnu).
    fmi_version
        2 (FMI 2.0, the default) or 3 (FMI 3.0); both carry model exchange and co-simulation.
    derivatives
        Include exact derivatives: fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative
        and fmi3GetAdjointDerivative, and the symplectic integrator (``solver.integrator = 3``).
        Without them those functions return an error and the integrator is not offered.
        ``None`` (the default): include them (:func:`fmu_derivatives`).
    arrays
        FMI 3 only: also offer q, qd and u as Float64 arrays (``<Dimension>``) next to their
        scalars, sharing their values (:func:`~fmugen.fmu.arrays.array_table`); an
        :class:`~fmugen.errors.OptionError` with FMI 2.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    if path.suffix != ".fmu":
        raise BuildError(f"{path}: an FMU file name must end in .fmu")
    if not path.parent.is_dir():
        raise BuildError(f"{path}: the folder {path.parent} does not exist")
    contents = fmu_contents(dyn, tuple(platforms), fmi_version, derivatives=fmu_derivatives(dyn, derivatives),
                            arrays=arrays)

    def write(fh) -> None:
        with zipfile.ZipFile(fh, "w") as archive:
            for name in sorted(contents):
                info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = (0o755 if name.endswith(".so") else 0o644) << 16
                archive.writestr(info, contents[name])

    write_atomic(path, write)  # under a temporary name, renamed; mode 0o666 less the umask
    return path
