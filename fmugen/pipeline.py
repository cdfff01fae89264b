"""The pipeline: load -> derive -> emit -> build, the one module that chains the stages.

Input: a model file, a :class:`~fmugen.model.Model` or a :class:`~fmugen.derive.Dynamics`, and
the options of the public functions. Output: what each public function makes (C, FMU, library).

Before anything is emitted, M is checked at a few configurations with the default parameters
(:func:`~fmugen.derive.check_mass_matrix`): a model whose M is singular everywhere is an error,
one that is singular somewhere gets a :class:`~fmugen.errors.FmugenWarning`.
"""
from __future__ import annotations

import warnings
from pathlib import Path

from .codegen import Precision
from .codegen import write_c as _write_c
from .derive import Dynamics, check_mass_matrix, derive
from .errors import FmugenWarning
from .fmu import build_fmu as _build_fmu
from .model import Model, load_model

ModelLike = Model | Dynamics


def as_dynamics(model_or_dynamics: ModelLike, fixed_parameters: bool | None = None) -> Dynamics:
    """Derive a model if it has not been derived yet.

    ``fixed_parameters`` selects the fixed-parameter mode (see :func:`fmugen.derive`); ``None``
    keeps a given derivation as it is (and derives a model with tunable parameters).
    """
    if isinstance(model_or_dynamics, Dynamics):
        if fixed_parameters is None or fixed_parameters == model_or_dynamics.fixed_parameters:
            return model_or_dynamics
        return derive(model_or_dynamics.model, fixed_parameters=fixed_parameters)
    return derive(model_or_dynamics, fixed_parameters=bool(fixed_parameters))


def checked(dyn: Dynamics, check: bool = True) -> Dynamics:
    """``dyn`` after :func:`~fmugen.derive.check_mass_matrix` (its warnings issued as
    :class:`~fmugen.errors.FmugenWarning`); ``check=False`` skips the check."""
    if check:
        for line in check_mass_matrix(dyn):
            warnings.warn(line, FmugenWarning, stacklevel=3)
    return dyn


def load(path: str | Path, fixed_parameters: bool = False, **options: object) -> Dynamics:
    """Read a model file and derive it (``options`` go to :func:`fmugen.load_model`)."""
    return derive(load_model(path, **options), fixed_parameters=fixed_parameters)


def write_c(model_or_dynamics: ModelLike, directory: str | Path,
            fixed_parameters: bool | None = None, precision: Precision = "double",
            check: bool = True, forward_dynamics: str = "auto") -> list[Path]:
    """Write the standalone C library: ``<name>_dynamics.h/.c`` and ``fmugen_linalg.h``.

    Parameters
    ----------
    model_or_dynamics
        A model from :func:`fmugen.load_model` or its :func:`fmugen.derive` result.
    directory
        The output folder (created if missing). Everything is generated before the first file
        is written, and each file is renamed into place.
    fixed_parameters
        Build the parameter values in (the functions then ignore ``p``, which may be NULL);
        ``None`` keeps the mode of a given derivation.
    precision
        ``"double"`` (default) or ``"float"``: the type ``<name>_real`` of every argument,
        result and intermediate. Float code has ``f`` literals and ``sinf``-family calls and
        never promotes to double (for single-precision FPUs such as the Cortex-M4F).
    check
        Check first that M is positive definite with the default parameters
        (:func:`~fmugen.derive.check_mass_matrix`; an error if it is singular everywhere).
    forward_dynamics
        ``"auto"`` (default: the articulated-body algorithm where the model has it),
        ``"articulated"`` or ``"cholesky"`` (:attr:`fmugen.codegen.CConfig.forward_dynamics`).

    Returns
    -------
    list of Path
        The files written.
    """
    return _write_c(checked(as_dynamics(model_or_dynamics, fixed_parameters), check), directory, precision,
                    forward_dynamics)


def build_fmu(model_or_dynamics: ModelLike, path: str | Path, platforms: tuple[str, ...] = ("x86_64-linux",),
              fixed_parameters: bool | None = None, fmi_version: int = 2, check: bool = True,
              derivatives: bool | None = None, arrays: bool = False) -> Path:
    """Build an FMI 2.0 or 3.0 FMU with model exchange and co-simulation.

    Parameters
    ----------
    model_or_dynamics
        A model from :func:`fmugen.load_model` or its :func:`fmugen.derive` result.
    path
        Where the ``.fmu`` goes (written under a temporary name and renamed into place, so a
        failed build leaves nothing behind).
    platforms
        Platforms to compile binaries for, by FMI 3 tuple or FMI 2 name: ``x86_64-linux``
        (``linux64``, the native compiler), ``x86_64-windows`` (``win64``, mingw-w64) and, for
        FMI 3 only, ``aarch64-linux`` (gcc-aarch64-linux-gnu).
    fixed_parameters
        Build the parameter values in as numbers: the FMU then has no parameter variables for
        them (solver settings stay). ``None`` keeps the mode of a given derivation.
    fmi_version
        2 (FMI 2.0, the default) or 3 (FMI 3.0); both carry model exchange and co-simulation.
    check
        As in :func:`write_c`.
    derivatives
        Include exact derivatives (fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative,
        fmi3GetAdjointDerivative and the symplectic integrator); without them those functions
        return an error and the integrator is not offered. ``None`` (default): include them
        (:func:`~fmugen.fmu.package.fmu_derivatives`). A floating base's FMU has none yet
        (``True`` is refused).
    arrays
        FMI 3 only: also offer q, qd and u as Float64 arrays next to their scalars, holding the
        same values (an :class:`~fmugen.errors.OptionError` with FMI 2).

    Returns
    -------
    Path
        ``path``.
    """
    from .fmu.package import check_arrays

    check_arrays(fmi_version, arrays)  # before the derivation
    dyn = as_dynamics(model_or_dynamics, fixed_parameters)
    return _build_fmu(checked(dyn, check), path,
                      tuple(platforms), fmi_version, derivatives, arrays)


def compile_library(model_or_dynamics: ModelLike, directory: str | Path,
                    fixed_parameters: bool | None = None, precision: Precision = "double",
                    check: bool = True, forward_dynamics: str = "auto", functions: tuple[str, ...] = ()):
    """The C code of a model as a :class:`~fmugen.library.Library`: each function generated,
    compiled and loaded on its first call (``functions``: these now).

    ``directory`` receives the C files and the shared objects; ``fixed_parameters`` and
    ``check`` as in :func:`build_fmu`, ``precision`` as in :func:`write_c`; ``forward_dynamics``
    (``"auto"``, ``"articulated"``, ``"cholesky"``) as :attr:`fmugen.codegen.CConfig.forward_dynamics`.
    """
    from .library_build import compile_library as _compile

    return _compile(checked(as_dynamics(model_or_dynamics, fixed_parameters), check), directory, precision,
                    forward_dynamics, functions)


def report(model_or_dynamics: ModelLike | str | Path, path: str | Path, latex: str | Path | None = None,
           base_parameters: bool | None = None, pinocchio: bool = True, check: bool = True) -> list[Path]:
    """Write a model's report: one self-contained HTML file and, with ``latex``, a LaTeX file.

    Parameters
    ----------
    model_or_dynamics
        A model file, a model from :func:`fmugen.load_model` or its :func:`fmugen.derive` result.
    path
        The HTML file (works offline: nothing in it is fetched). It holds the parameters, the
        coordinates and joints, the kinematic tree as SVG, T, U, M, the Christoffel symbols or S
        and g as MathML (in full for small results, else entry by entry in the tape's named
        intermediates), the base parameters, the operation count of every C function and a
        verification table computed now (docs/report.md).
    latex
        Where to write the same content as a LaTeX document (``None``: not written).
    base_parameters
        Include the base parameters (``None``: for models of at most
        :data:`~fmugen.document.equations.BASE_MAX_COORDINATES` coordinates).
    pinocchio
        Compare M and the inverse dynamics with Pinocchio's when it is importable and the model
        is a URDF whose joints are Pinocchio's.
    check
        As in :func:`write_c`.

    Returns
    -------
    list of Path
        The files written (each written under a temporary name and renamed into place, after
        everything has been computed).
    """
    from .document import report_texts
    from .files import write_atomic

    if isinstance(model_or_dynamics, (str, Path)):
        model_or_dynamics = load_model(model_or_dynamics)
    dyn = checked(as_dynamics(model_or_dynamics), check)
    html, tex = report_texts(dyn, latex is not None, base_parameters, pinocchio)
    written = [write_atomic(path, lambda f: f.write(html.encode("utf-8")))]
    if latex is not None:
        written.append(write_atomic(latex, lambda f: f.write(tex.encode("utf-8"))))
    return written
