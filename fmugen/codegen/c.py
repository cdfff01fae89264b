"""The standalone C library of a model: ``<name>_dynamics.h/.c``, more ``.c`` files for each
large function (it and its parts, :mod:`fmugen.codegen.split`), and the linear-algebra header.

Input: :class:`~fmugen.derive.Dynamics` and a :class:`~fmugen.codegen.config.CConfig`. Output:
:class:`CCode` (the text of the files, by :func:`generate`; strings only), and :func:`write_c`,
which writes them into a folder.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..derive import Dynamics
from ..errors import FmugenError
from ..files import write_files
from ..model.names import c_stem
from ..resources import render, runtime_dir
from .config import CConfig, ForwardDynamics, Precision
from .contact import contact_functions
from .derivatives import derivative_functions
from .functions import Function, argument_slots, declarations
from .functions import functions as c_functions
from .kinematics import frame_table, kinematics_functions
from .prepared import ARG, Prepared
from .printer import CPrinter
from .regressor import regressor_functions
from .split import file_groups, split_function

#: Support header copied from c_runtime/ next to the generated files (status codes, Cholesky).
SUPPORT_HEADER = "fmugen_linalg.h"
#: The parts of a split function go into files of about this many operations each: few enough
#: compiler processes (each costs its start-up and the headers), enough to compile in parallel.
FILE_OPS = 12000
#: The functions of the derivative and regressor groups: a group is generated only when one of
#: its functions is asked for (:attr:`CConfig.functions`), so that a library that compiles one
#: function at a time (:mod:`fmugen.library`) does not pay for the others.
DERIVATIVE_FUNCTIONS = ("inverse_dynamics_derivatives", "forward_dynamics_derivatives", "energy_derivatives",
                        "lagrangian_derivatives")
REGRESSOR_FUNCTIONS = ("regressor", "base_regressor")


@dataclass(frozen=True)
class CCode:
    """The generated C of one model.

    Attributes
    ----------
    name
        Model name, the prefix of every C identifier.
    precision
        The C type of the functions' arrays (``double`` or ``float``).
    files
        File name mapped to its text: the header and the source.
    operations
        Function name mapped to the operation counts of its body (adds, muls, funcs).
    """

    name: str
    files: dict[str, str]
    precision: Precision = "double"
    operations: dict[str, dict[str, int]] = field(default_factory=dict)


def force_layout(dyn: Dynamics) -> list[str]:
    """One line per external force or moment input: its slots in ``fext``, name, unit and place."""
    lines, k = [], 0
    for force in dyn.model.forces:
        link = force.link_name or dyn.model.links[force.link].name
        point = ", ".join(str(x) for x in force.point)
        lines.append(f"fext[{k}..{k + 2}] F_{force.name}: force (N) at ({point}) of link {link}")
        k += 3
        if force.moment:
            lines.append(f"fext[{k}..{k + 2}] M_{force.name}: moment (N.m) on link {link}")
            k += 3
    return lines


def generate(dyn: Dynamics, config: CConfig = CConfig()) -> CCode:
    """Generate the C code of a derived model: the header and the source, as text."""
    name, n = dyn.name, dyn.nv
    params = dyn.parameters
    nf = len(dyn.inputs)
    prepared = Prepared([dyn.program.tape])
    def asked(group: tuple[str, ...]) -> bool:  # a group not asked for is not generated at all
        return not config.functions or bool(set(group) & set(config.functions))

    functions = (c_functions(dyn, config, prepared)
                 + (derivative_functions(dyn, config, prepared)
                    if config.derivatives and asked(DERIVATIVE_FUNCTIONS) else [])
                 + kinematics_functions(dyn, config, prepared)
                 + contact_functions(dyn, config, prepared)
                 + (regressor_functions(dyn, config, prepared)
                    if config.regressor and asked(REGRESSOR_FUNCTIONS) else []))
    if config.functions:
        unknown = sorted(set(config.functions) - {f.name for f in functions})
        if unknown:
            raise FmugenError(f"no generated function named {unknown[0]!r} (CConfig.functions)")
        functions = [f for f in functions if f.name in config.functions]
    operations = {f.name: f.ops for f in functions}
    prepare = prepare_function(dyn, prepared, config)
    operations["prepare"] = prepare.ops
    wrappers = [wrapper(f, name) for f in functions]
    functions = [prepare, *functions]
    guard = f"{name.upper()}_DYNAMICS_H"
    context = dict(
        name=name,
        NAME=name.upper(),
        real=f"{name}_real",
        c_real=config.real,
        model=dyn.model,
        n=n,
        nq=dyn.nq,
        floating=dyn.floating_base,
        n_inputs=n + nf,
        parameters=[
            dict(enum=f"{name.upper()}_P_{c_stem(p.name).upper()}", name=p.name, value=config.literal(p.value),
                 unit=p.unit, description=p.description)
            for p in params
        ],
        joints=[dict(name=c.name, kind=c.kind, units=f"{c.unit}, {c.rate_unit}, {c.unit}/s2, {c.force_unit}")
                for c in dyn.model.coordinates],
        forces=force_layout(dyn),
        frames=frame_table(dyn) if dyn.program.frames else [],
        built_in=[dict(name=p.name, value=repr(p.value), unit=p.unit, description=p.description)
                  for p in dyn.model.parameters] if dyn.fixed_parameters else [],
        functions=functions,
        wrappers=wrappers,
        members=[str(sym) for _, sym in prepared.members()],
        guard=guard,
        support_header=SUPPORT_HEADER,
        prototypes=[],
    )
    large = [f for f in functions if _large(f, config)]
    files = {
        f"{name}_dynamics.h": render("dynamics.h.j2", **context),
        f"{name}_dynamics.c": render("dynamics.c.j2", **{
            **context, "functions": [f for f in functions if f not in large], "main": True,
            "wrappers": [w for w in wrappers if w["name"] not in {f.name for f in large}]}),
    }
    for f in large:
        split = split_function(f, name, config.part_ops)
        own = [w for w in wrappers if w["name"] == f.name]  # its wrapper beside it: no file needs another
        if split is None:  # no straight-line runs to cut: the function whole, in a file of its own
            files[f"{name}_{f.name}.c"] = render("dynamics.c.j2", **{**context, "functions": [f], "main": False,
                                                                      "wrappers": own})
            continue
        files[f"{name}_{f.name}.c"] = render("dynamics.c.j2", **{
            **context, "functions": [split.function], "main": False, "wrappers": own,
            "prototypes": [part.prototype for part in split.parts]})
        for k, group in enumerate(file_groups(split.parts, FILE_OPS), start=1):
            files[f"{name}_{f.name}_{k}.c"] = render("dynamics_parts.c.j2", **{**context, "parts": group,
                                                                             "function": f.name})
    return CCode(name, files, config.precision, operations)


def prepare_function(dyn: Dynamics, prepared: Prepared, config: CConfig) -> Function:
    """``<name>_prepare(p, w)``: the parameters into ``w->p``, then every parameter-only entry
    the other functions read from ``w`` (and, as locals, the entries those need)."""
    printer = CPrinter(argument_slots(dyn), config)
    members = prepared.members()
    body = [f"{ARG}->p[{j}] = p[{j}];" for j in range(len(dyn.parameters))] or [f"{ARG}->p[0] = 0;"]
    ops = {"adds": 0, "muls": 0, "funcs": 0}
    for tape in prepared.tapes:
        mine = [sym for t, sym in members if t is tape]
        if not mine:
            continue
        for i in tape.closure(mine):
            body.append(printer.entry(tape, i))
        body += [f"{ARG}->{sym} = {sym};" for sym in mine]
        counted = tape.operations(mine)
        ops = {k: ops[k] + counted[k] for k in ops}
    ops["parameter_ops"] = ops["adds"] + ops["muls"]
    params = (f"const {dyn.name}_real *p", f"{dyn.name}_prepared *{ARG}")
    pointers = ("p", ARG) if dyn.parameters else (ARG,)
    unused = () if dyn.parameters else ("p",)
    doc = ("prepare the parameters p for the *_prepared functions: w->p = p, then the terms that depend on"
           " the parameters only; call it again whenever p changes")
    return Function("prepare", doc, params, pointers, tuple(body), ops, unused)


def wrapper(fn: Function, name: str) -> dict:
    """The function of ``p``: prepares the parameters into a local ``w``, then calls ``fn``."""
    params = [f"const {name}_real *p" if k == 0 else d for k, d in enumerate(fn.params)]
    args = [f"&{ARG}"] + [d.replace("*", " ").split()[-1] for d in fn.params[1:]]
    return dict(name=fn.name, doc=fn.doc, ops=fn.ops, params=params, call=f"{name}_{fn.c_name}({', '.join(args)})")


def _large(function, config: CConfig) -> bool:
    """Whether a generated function is split into parts and files of its own
    (:attr:`CConfig.split_ops <fmugen.codegen.config.CConfig.split_ops>`)."""
    ops = function.ops.get("adds", 0) + function.ops.get("muls", 0)
    return ops > config.split_ops


def sources(code: CCode) -> list[str]:
    """The ``.c`` files of a generated library, in compile order (``<name>_dynamics.c`` first)."""
    main = f"{code.name}_dynamics.c"
    return [main] + sorted(k for k in code.files if k.endswith(".c") and k != main)


def stop_files(dyn: Dynamics, config: CConfig) -> dict[str, str]:
    """``<name>_stops.h/.c`` (``<name>_impact``, on the generated forward dynamics) for a model
    with impact stops; none otherwise."""
    coords = dyn.model.coordinates
    if not any(c.stop == "impact" for c in coords):
        return {}
    kv = dyn.nv - len(coords)
    stops = [dict(v=kv + k, joint=c.name, lower=f"{c.limits.lower:g}", upper=f"{c.limits.upper:g}")
             for k, c in enumerate(coords) if c.stop == "impact"]
    context = dict(name=dyn.name, NAME=dyn.name.upper(), real=f"{dyn.name}_real", nv=dyn.nv, stops=stops)
    return {f"{dyn.name}_stops.h": render("stops.c.j2", header=True, **context),
            f"{dyn.name}_stops.c": render("stops.c.j2", header=False, **context)}


def c_files(dyn: Dynamics, config: CConfig = CConfig()) -> tuple[CCode, dict[str, str]]:
    """The generated C and the full set of files of the standalone library (with a model's
    impact stops also :func:`stop_files`)."""
    code = generate(dyn, config)
    files = dict(code.files)
    files[SUPPORT_HEADER] = (runtime_dir() / SUPPORT_HEADER).read_text(encoding="utf-8")
    if not config.functions:  # the whole library (an FMU's runtime has its own stops)
        files.update(stop_files(dyn, config))
    return code, files


def write_c(dyn: Dynamics, directory: str | Path, precision: Precision = "double",
            forward_dynamics: ForwardDynamics = "auto") -> list[Path]:
    """Write the standalone C library: ``<name>_dynamics.h/.c``, ``<name>_<function>.c`` and
    ``<name>_<function>_<k>.c`` for each large function (compile them all together) and
    ``fmugen_linalg.h``.

    Everything is generated before the first file is written. A fixed-parameter derivation
    gives functions that ignore ``p``, which may then be NULL. ``precision`` is the C type of
    every array and intermediate (``<name>_real``): ``double`` or ``float``; ``forward_dynamics``
    as :attr:`CConfig.forward_dynamics`.
    """
    _, files = c_files(dyn, CConfig(precision, forward_dynamics=forward_dynamics))
    return write_files(files, directory)
