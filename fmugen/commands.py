"""The commands of the command line, one function each, each calling one library function:
``build``, ``c``, ``report``, ``simulate``, ``ssp``, ``check``, ``sweep``, ``models``, ``identify`` and ``info``.

Input: the arguments :mod:`fmugen.cli` parsed (their keywords are the library's: ``step``,
``start_values``, ``lock``). Output: the command's files and lines on stdout, and an exit code;
a problem raises a one-line :class:`~fmugen.errors.FmugenError` (an
:class:`~fmugen.errors.OptionError` names the option by its keyword), which :mod:`fmugen.cli`
words in its flags.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
import time
from pathlib import Path

from .errors import FmugenError, ModelError, OptionError


def build(args: argparse.Namespace) -> int:
    """``fmugen build``: an FMU of the model (:func:`fmugen.build_fmu`)."""
    from .files import check_writable, writing
    from .pipeline import build_fmu

    from .fmu.package import check_arrays

    check_arrays(args.fmi_version, args.arrays)  # before the derivation
    if args.output is not None:
        check_writable(args.output)  # before the derivation and the compiler
    dyn = _load(args)
    out = check_writable(args.output or Path(f"{dyn.name}.fmu"))
    platforms = tuple(p.strip() for p in args.platforms.split(",") if p.strip())
    if args.reference and not {"x86_64-linux", "linux64"} & set(platforms):
        raise OptionError("reference", "the reference run needs the x86_64-linux binary (add it to --platforms)")
    with writing(out):
        built = build_fmu(dyn, out, platforms=platforms, fmi_version=args.fmi_version, derivatives=args.derivatives,
                           arrays=args.arrays)
        if args.reference:
            from .reference import add_reference

            try:
                add_reference(built)
            except BaseException:  # an FMU without the results asked for is not left behind
                built.unlink(missing_ok=True)
                raise
    print(built)
    return 0


def check(args: argparse.Namespace) -> int:
    """``fmugen check``: an FMU's new run against its reference results (:func:`fmugen.reference.check`);
    exit code 1 where a variable is outside the tolerance."""
    from .reference import TOLERANCE, check as compare

    found = compare(args.fmu)
    print(f"{args.fmu}: {found.rows} reference rows, tolerance {TOLERANCE['atol']:g} + {TOLERANCE['rtol']:g} |ref|")
    print("\n".join(found.lines()))
    if not found.passed:
        name, (ratio, t) = max(found.worst.items(), key=lambda item: item[1][0])
        raise FmugenError(f"{args.fmu}: {name}: differs from its reference result by {ratio:.3g} times the "
                          f"tolerance at t = {t:.6g} s")
    print("passed")
    return 0


def c(args: argparse.Namespace) -> int:
    """``fmugen c``: the model's standalone C library in a folder (:func:`fmugen.write_c`)."""
    from .files import writing
    from .pipeline import write_c

    if args.output.exists() and not args.output.is_dir():
        raise FmugenError(f"{args.output}: is a file; -o of fmugen c is a folder")
    dyn = _load(args)
    before = set(args.output.iterdir()) if args.output.is_dir() else set()
    with writing(args.output):
        written = write_c(dyn, args.output, precision=args.precision, forward_dynamics=args.forward_dynamics)
    for path in written:
        print(path)
    replaced = [p.name for p in written if p in before]
    if replaced:  # generated files are regenerated in place; say so
        print(f"fmugen: replaced existing {', '.join(replaced)} in {args.output}", file=sys.stderr)
    return 0


def report(args: argparse.Namespace) -> int:
    """``fmugen report``: the model's report as HTML and, with ``--latex``, LaTeX (:func:`fmugen.report`)."""
    from .files import check_writable, writing
    from .pipeline import report as write_report

    out = check_writable(args.output)  # both before the derivation
    tex = check_writable(args.latex) if args.latex is not None else None
    dyn = _load(args)
    with writing(out):
        written = write_report(dyn, out, tex, base_parameters=args.base_parameters)
    for path in written:
        print(path)
    return 0


def simulate(args: argparse.Namespace) -> int:
    """``fmugen simulate``: one run of an FMU (:func:`fmugen.simulate`) and its summary, or of an
    SSP package (:func:`simulate_package`)."""
    from .simulate import simulate as run

    if args.fmu.suffix.lower() == ".ssp":
        return simulate_package(args)
    if args.parameter_set is not None:
        raise OptionError("parameter_set", f"{args.fmu} is not an .ssp package (an FMU has no parameter sets)")

    summary = run(args.fmu, args.stop_time, args.step, assignments(args.start_values, "start_values"),
                  start_time=args.start_time, output_interval=args.output_interval, input_file=args.input_file,
                  outputs=names(args.outputs), output_file=args.output_file, plot_file=args.plot_file,
                  interface=args.interface, energy=args.energy, progress=sys.stderr.isatty(),
                  animate_file=args.animate_file)
    print(summary.report())
    return 0


#: What ``fmugen simulate`` of an SSP package runs with: FMPy's SSP simulation takes the
#: experiment and a parameter set, and no start values, inputs or interface of its own.
_PACKAGE_OPTIONS = ("fmu", "start_time", "stop_time", "step", "parameter_set", "output_file")


def simulate_package(args: argparse.Namespace) -> int:
    """``fmugen simulate NAME.ssp``: FMPy's SSP simulation (:func:`fmugen.ssp.simulate_ssp`)
    with one of the package's parameter sets; the final values and, with ``--output-file``, the
    outputs of every step."""
    from .run.output import FORMATS, check_target
    from .ssp import MODEL_SET, simulate_ssp

    for key, default in args.option_defaults.items():
        if key not in _PACKAGE_OPTIONS and getattr(args, key) != default:
            flags = ", ".join("--" + k.replace("_", "-") for k in _PACKAGE_OPTIONS[1:])
            raise OptionError(key, f"not for an .ssp package (it takes {flags})")
    target = check_target(args.output_file, "output_file", FORMATS) if args.output_file is not None else None
    result = simulate_ssp(args.fmu, args.stop_time, args.step, args.start_time, args.parameter_set or MODEL_SET)
    last = result[-1]
    print(f"simulated {args.fmu} (parameter set {args.parameter_set or MODEL_SET}) to {last['time']:.12g} s: "
          f"{len(result)} co-simulation steps")
    for name in result.dtype.names[1:]:
        print(f"  {name} = {last[name]:.9g}")
    if target is not None:
        import pandas

        from .run.output import write_table

        print(f"wrote {write_table(pandas.DataFrame(result), target)}")
    return 0


def ssp(args: argparse.Namespace) -> int:
    """``fmugen ssp``: an SSP package of the model (:func:`fmugen.ssp`), its ``--parameters``
    overlay as the second parameter set."""
    from .files import writing
    from .run.output import check_target
    from .ssp import ssp as package

    out = check_target(args.output, "output", (".ssp",))  # before the derivation and the compiler
    dyn = _load(args, overlay=False)
    with writing(out):
        written = package(dyn, out, parameters=args.parameters)
    print(written)
    return 0


def sweep(args: argparse.Namespace) -> int:
    """``fmugen sweep``: every case of the grid on a Dask cluster (:func:`fmugen.sweep`), one row
    each in the results file; exit code 1 if a case failed (its row says why)."""
    from .run.output import FORMATS, check_target, write_table
    from .sweep import parse_vary, sweep as run

    if args.workers is not None and args.workers < 1:
        raise OptionError("workers", f"expected a positive number of workers, got {args.workers}")
    target = check_target(args.output, "output", FORMATS)
    grid = dict(parse_vary(item) for item in args.grid)
    began = time.perf_counter()
    frame = run(args.fmu, grid, stop_time=args.stop_time, outputs=names(args.outputs), step=args.step,
                start_time=args.start_time, start_values=assignments(args.start_values, "start_values"),
                interface=args.interface, energy=args.energy, workers=args.workers, scheduler=args.scheduler,
                progress=sys.stderr.isatty())
    seconds = time.perf_counter() - began
    write_table(frame, target)
    print(f"wrote {target}: {len(frame)} cases in {seconds:.3g} s ({len(frame) / seconds:.3g} cases/s)")
    failed = int((frame["error"] != "").sum()) if "error" in frame else 0
    if failed:
        first = frame.loc[frame["error"] != "", "error"].iloc[0]
        print(f"fmugen: error: {failed} of {len(frame)} cases failed (column error), the first: {first}",
              file=sys.stderr)
        return 1
    return 0


def models(args: argparse.Namespace) -> int:
    """``fmugen models``: the bundled models, one a line: name and description."""
    from .model.toml import load_toml
    from .resources import bundled_models

    found = bundled_models()
    width = max((len(n) for n in found), default=0)
    for name, path in found.items():
        description = load_toml(path).get("model", {}).get("description", "")
        print(f"{name:<{width}}  {description}")
    return 0


def identify(args: argparse.Namespace) -> int:
    """``fmugen identify``: the base parameters fitted to measured data (:func:`fmugen.identify.
    identify`), printed and written as a ``--parameters`` overlay."""
    from .files import check_writable
    from .identification import identify as fit
    from .identification import read_csv

    check_writable(args.output)  # before the fit
    dyn = _load(args)
    result = fit(dyn, *read_csv(args.data, dyn.nv, dyn.nq))
    for name, value, std in zip(result.names, result.base, result.base_std):
        print(f"  {name} = {value:.6g} +- {std:.2g}")
    rms = float((result.residual ** 2).mean()) ** 0.5
    print(f"condition number {result.condition:.3g}, rms residual {rms:.3g}")
    print(result.write_toml(args.output))
    return 0


def info(args: argparse.Namespace) -> int:
    """``fmugen info``: coordinates with their limits, parameters, the M check (a singular M is
    a warning here, an error for build and c) and op counts."""
    import warnings

    from .codegen import generate
    from .errors import FmugenWarning, SingularInertiaError
    from .pipeline import checked

    dyn = _load(args)
    try:
        checked(dyn)
    except SingularInertiaError as exc:  # what build and c refuse, info reports
        warnings.warn(str(exc), FmugenWarning)
    print(f"{dyn.name}: {dyn.model.description}")
    base = dyn.model.floating_base
    if base is not None:  # numbered as the FMU and Pinocchio's free-flyer number them
        print(f"  q[1..3] position of the base {base.name} in the world (m); q[4..7] its orientation, a unit "
              f"quaternion stored x y z w; qd[1..6] its linear (m/s) and angular (rad/s) velocity in the base frame")
    joints = len(dyn.model.coordinates)
    offset, rate_offset = dyn.nq - joints, dyn.nv - joints
    for k, coordinate in enumerate(dyn.model.coordinates, start=1):
        limits = coordinate.limits
        extra = ""
        if limits is not None and limits.lower is not None and limits.upper is not None:
            extra += f", limits [{limits.lower:g}, {limits.upper:g}] {coordinate.unit}"
        if limits is not None and limits.velocity:
            extra += f", velocity {limits.velocity:g} {coordinate.rate_unit}"
        if limits is not None and limits.effort:
            extra += f", effort {limits.effort:g} {coordinate.force_unit}"
        rate = f", qd[{k + rate_offset}]" if rate_offset else ""
        print(f"  q[{k + offset}] {coordinate.name} ({coordinate.kind}, {coordinate.unit}{extra}{rate})")
    built_in = " (built in)" if dyn.fixed_parameters else ""
    for p in dyn.model.parameters:
        print(f"  {p.name} = {p.value:g} {p.unit}  {p.description}{built_in}")
    for fn, ops in generate(dyn).operations.items():
        print(f"  {fn}: {ops['adds']} adds, {ops['muls']} muls, {ops['funcs']} calls")
    return 0


def _load(args: argparse.Namespace, overlay: bool = True):
    """The derived dynamics of the command's model, with the reader options given (without the
    ``--parameters`` overlay unless ``overlay``)."""
    from .pipeline import load

    options = {k: getattr(args, k) for k, default in args.reader_options.items()
               if getattr(args, k) != default and (overlay or k != "parameters")}
    if "lock" in options:
        options["lock"] = assignments(options["lock"], "lock", "JOINT")
    return load(args.model, fixed_parameters=getattr(args, "fixed_parameters", False), **options)


def assignments(items: list[str], option: str, key: str = "NAME") -> dict[str, float]:
    """``["a=1", "b=pi/2"]`` -> ``{"a": 1.0, "b": 1.5707963267948966}``.

    A value is a number or a constant expression as model files write them (``pi/2``,
    ``sqrt(2)*0.1``; no names). An :class:`~fmugen.errors.OptionError` names ``option`` and the
    name (``lock[j1]``, which the command line words ``--lock j1``).
    """
    result = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise OptionError(option, f"{item!r}: expected {key}=VALUE")
        result[name] = _value(f"{option}[{name}]", text)
    return result


def _value(option: str, text: str) -> float:
    """A finite number: ``text`` as a float, else as a constant expression of a model file."""
    try:
        number = float(text)
    except ValueError:
        number = None
    if number is not None:
        if not math.isfinite(number):
            raise OptionError(option, f"expected a finite number, got {text.strip()}")
        return number
    from .model.expressions import parse

    try:
        return float(parse(option, "", text, {}))  # no names in scope: constants and functions only
    except ModelError as exc:
        raise OptionError(option, exc.reason) from None


def names(items: list[str] | None) -> list[str] | None:
    """Variable names given one per flag or comma-separated (``q[1],E``; a comma inside
    brackets, as in ``x[1,2]``, stays in its name); ``None`` stays ``None`` (the default)."""
    if items is None:
        return None
    found = [n.strip() for item in items for n in re.split(r",(?![^\[]*\])", item)]
    if not all(found):
        raise OptionError("outputs", f"an empty name in {', '.join(map(repr, items))}")
    return found
