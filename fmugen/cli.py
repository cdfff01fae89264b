"""The command line: one parser holds every command and every flag, each command calls one
function of :mod:`fmugen.commands`, and every problem ends in one line.

Input: command-line arguments. Output: the command's work and an exit code: 0; 1 with one line
``fmugen: error: <file>: <field>: <reason>`` on stderr (option keywords and reader options
worded as their flags, ``step`` as ``--step``); 2 for a usage error, also one line; 128 + the
signal's number after SIGINT, SIGTERM or SIGHUP, once the command has removed what it had
begun; 141 when stdout is closed (silently). Each warning is one line ``fmugen: warning:
<file>: <field>: <reason>``, each note (a default chosen for the user) ``fmugen: note: ...``.
"""
from __future__ import annotations

import argparse
import re
import signal
import sys
import threading
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from . import commands

#: A negative number given as a value (-1e-3, -.5, -inf): the pattern of Python 3.11's
#: argparse knows only -1 and -1.5 and takes ``--step -1e-3`` for two options.
_NEGATIVE_NUMBER = re.compile(r"^-((\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE)
#: The signals that end a command as Ctrl-C does: every ``finally`` runs, nothing is left behind.
_TERMINATING = ("SIGTERM", "SIGHUP")


class _Parser(argparse.ArgumentParser):
    """argparse where a negative number is always a value and a usage error is one line;
    the top parser's ``commands`` are the sub-parsers by name."""

    commands: dict[str, _Parser]

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER  # the attribute argparse's __init__ sets

    def error(self, message: str):
        print(f"fmugen: error: {message} (see `{self.prog} --help`)", file=sys.stderr)
        raise SystemExit(2)

    def flags(self) -> dict[str, str]:
        """Each option's keyword (its ``dest``) -> its flag as messages write it (the first
        spelling: ``-o``, ``--no-friction``)."""
        return {a.dest: a.option_strings[0] for a in self._actions if a.option_strings}


def _model_arguments(parser: argparse.ArgumentParser) -> None:
    """The model file and the reader's options, whose keywords are :func:`fmugen.load_model`'s;
    ``reader_options`` (a default of the command) maps each to its default."""
    parser.add_argument("model", type=Path, help="model file (.toml or .urdf) or a bundled model's name")
    options = [parser.add_argument(
        "--parameters", type=Path, metavar="TOML",
        help="new parameter values: a [parameters] table of name = number (fmugen identify -o)"),
        parser.add_argument(
            "--joint-stops", dest="joint_stops", action="store_const", const="impact",
            help="the joints' position limits act as impact stops (velocity jumps, events); a joint's own stop "
                 "key overrides it"),
        parser.add_argument(
            "--penalty-stops", dest="joint_stops", action="store_const", const="penalty",
            help="the joints' position limits act as penalty stops (a spring-damper beyond the limit, no events)"),
        parser.add_argument("--clip-effort", action="store_true",
                            help="limit each generalized force to its joint's effort limit (output u_applied[k])")]
    urdf = parser.add_argument_group("URDF options")
    options += [
        urdf.add_argument("--actuators", type=Path, metavar="TOML",
                          help="actuator overlay: motors, gears, friction, force points per URDF joint"),
        urdf.add_argument("--lock", action="append", default=[], metavar="JOINT=VALUE",
                          help="freeze a joint at VALUE (rad or m; a number or a constant expression such as "
                               "pi/4), e.g. --lock panda_finger_joint1=0 (repeatable)"),
        urdf.add_argument("--root", metavar="LINK", help="use the sub-tree below LINK (the fixed base)"),
        urdf.add_argument("--tip", metavar="LINK", help="keep only the chain from the root to LINK"),
        urdf.add_argument("--no-friction", dest="friction", action="store_false",
                          help="ignore the joints' <dynamics>"),
        urdf.add_argument("--gravity", type=float, nargs=3, metavar=("GX", "GY", "GZ"),
                          help="gravity in the root frame, m/s2 (default 0 0 -9.81)"),
        urdf.add_argument("--floating-base", action="store_true",
                          help="the root link moves freely (Pinocchio's free-flyer: q = position, quaternion "
                               "x y z w, joints; v = base-frame linear and angular velocity, joints)"),
        urdf.add_argument("--contacts", metavar="SOURCE",
                          help="ground contact points: 'collision-spheres' puts one at every <collision> sphere's "
                               "centre, with its radius"),
        urdf.add_argument("--contact", action="append", metavar="LINK:X,Y,Z[:RADIUS]",
                          help="a ground contact point on LINK at (X, Y, Z) m in its frame, a sphere of RADIUS m "
                               "(default 0; repeatable)"),
        urdf.add_argument("--strict-inertia", action="store_true",
                          help="refuse link inertias that are not positive semi-definite or violate the "
                               "triangle inequality (default: keep them, with a warning)"),
    ]
    parser.set_defaults(reader_options={a.dest: a.default for a in options})


def _experiment_arguments(parser: argparse.ArgumentParser) -> None:
    """The FMU and the experiment of ``simulate`` and ``sweep``; the keywords are theirs."""
    from .run.fmi import FMI_TYPES

    parser.add_argument("fmu", type=Path, help="the .fmu file (FMI 2 or 3); simulate also takes an .ssp package")
    parser.add_argument("--start-time", type=float, metavar="S", help="start time in s (default: the FMU's)")
    parser.add_argument("--stop-time", type=float, metavar="S", help="stop time in s (default: the FMU's)")
    parser.add_argument("--step", type=float, metavar="H",
                        help="communication step in s (model exchange: the sampling interval; default: the FMU's)")
    parser.add_argument("--start", dest="start_values", action="append", default=[], metavar="NAME=VALUE",
                        help="start value of a parameter or state, a number or a constant expression, "
                             "e.g. --start 'q[1]=pi/2' (repeatable)")
    parser.add_argument("--output-variables", dest="outputs", action="append", metavar="NAME[,NAME...]",
                        help="variables to record (default: the FMU's outputs; repeatable)")
    parser.add_argument("--interface", choices=tuple(FMI_TYPES), default="cs",
                        help="co-simulation (the FMU's integrator, default) or model exchange (FMPy's CVode)")


def _parser() -> _Parser:
    """The command line: each command's arguments and the function that runs it."""
    from ._version import __version__
    from .codegen.config import FORWARD_DYNAMICS, PRECISIONS
    from .fmu.build import PLATFORMS
    from .fmu.capabilities import FMI_VERSIONS

    parser = _Parser(prog="fmugen", description="Robot dynamics as C code and FMI 2.0 and 3.0 FMUs.")
    parser.add_argument("--version", action="version", version=f"fmugen {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    build = sub.add_parser("build", help="build an FMI 2.0 or 3.0 FMU (co-simulation and model exchange)")
    build.set_defaults(func=commands.build)
    _model_arguments(build)
    build.add_argument("-o", "--output", type=Path, help="FMU path (default: <name>.fmu here)")
    build.add_argument("--fixed-parameters", action="store_true",
                       help="build the parameter values in as numbers (no tunable parameters)")
    names = ", ".join(f"{p.name} ({p.fmi2_name})" if p.fmi2_name else f"{p.name} (FMI 3 only)" for p in PLATFORMS)
    build.add_argument("--platforms", default=PLATFORMS[0].name,
                       help=f"comma-separated platforms: {names}; default %(default)s")
    build.add_argument("--fmi-version", type=int, choices=FMI_VERSIONS, default=FMI_VERSIONS[0],
                       help="FMI 2.0 or 3.0, both with model exchange and co-simulation (default %(default)s)")
    build.add_argument("--reference", action="store_true",
                       help="store reference results in the FMU (FMI-LS-REF): its outputs over the first second "
                            "of its default experiment, which fmugen check compares with")
    build.add_argument("--derivatives", action=argparse.BooleanOptionalAction, default=None,
                       help="include exact derivatives (directional and adjoint derivatives, the symplectic "
                            "integrator); default: included")
    build.add_argument("--arrays", action="store_true",
                       help="FMI 3 only: also offer q, qd and u as Float64 arrays next to their scalars (the same "
                            "values)")

    c = sub.add_parser("c", help="write the standalone C library of a model")
    c.set_defaults(func=commands.c)
    _model_arguments(c)
    c.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    c.add_argument("--fixed-parameters", action="store_true",
                   help="build the parameter values in as numbers (the functions ignore p)")
    c.add_argument("--precision", choices=PRECISIONS, default=PRECISIONS[0],
                   help="C type of every array and intermediate (default %(default)s; float for "
                        "single-precision FPUs)")
    c.add_argument("--forward-dynamics", choices=FORWARD_DYNAMICS, default=FORWARD_DYNAMICS[0],
                   help="how forward dynamics solves for qdd: the articulated-body algorithm (auto: "
                        "wherever the model has it, i.e. no mimic joints) or M and a Cholesky solve")

    rep = sub.add_parser("report", help="write a model's equations, tables and checks as one offline HTML file")
    rep.set_defaults(func=commands.report)
    _model_arguments(rep)
    rep.add_argument("-o", "--output", type=Path, required=True, metavar="HTML", help="the report (.html)")
    rep.add_argument("--latex", type=Path, metavar="TEX", help="also write the report as a LaTeX document")
    rep.add_argument("--base-parameters", action=argparse.BooleanOptionalAction, default=None,
                     help="include the base parameters and their regrouping (default: for models of at most "
                          "6 coordinates)")

    sim = sub.add_parser("simulate", help="simulate an FMU with FMPy: results, plot, energy balance")
    sim.set_defaults(func=commands.simulate)
    _experiment_arguments(sim)
    sim.add_argument("--output-interval", type=float, metavar="S",
                     help="interval of the rows written, a multiple of --step (default: every step)")
    sim.add_argument("--input-file", type=Path, metavar="CSV",
                     help="input signals in FMPy's format: \"time\",\"u[1]\",... (linear between rows)")
    sim.add_argument("--output-file", type=Path, metavar="FILE", help="write the recorded variables (.csv or .parquet)")
    sim.add_argument("--plot", dest="plot_file", type=Path, metavar="PNG", help="plot q, qd and the energy into a PNG")
    sim.add_argument("--animate", dest="animate_file", type=Path, metavar="FILE",
                     help="animate the robot: .html (three views, play, pause, a time slider; offline), .gif "
                          "or .mp4 (needs ffmpeg)")
    sim.add_argument("--no-energy", dest="energy", action="store_false",
                     help="skip the energy balance (it costs several times the run of a small model)")
    sim.add_argument("--parameter-set", metavar="NAME",
                     help="of an .ssp package: the parameter set to run (default: model, the one it binds)")
    sim.set_defaults(option_defaults={a.dest: a.default for a in sim._actions if a.option_strings and a.dest != "help"})

    pack = sub.add_parser("ssp", help="write an SSP package: the FMU (FMI 2.0), its parameter sets (.ssv) and "
                          "experiment")
    pack.set_defaults(func=commands.ssp)
    _model_arguments(pack)
    pack.add_argument("-o", "--output", type=Path, required=True, metavar="SSP", help="the package (.ssp)")

    chk = sub.add_parser("check", help="simulate an FMU again and compare with its reference results (FMI-LS-REF)")
    chk.set_defaults(func=commands.check)
    chk.add_argument("fmu", type=Path, help="an .fmu built with --reference")

    swp = sub.add_parser("sweep", help="simulate every combination of varied values on a Dask cluster")
    swp.set_defaults(func=commands.sweep)
    _experiment_arguments(swp)
    swp.add_argument("--vary", dest="grid", action="append", required=True, metavar="NAME=START:STOP:COUNT",
                     help="a varied parameter or start value: COUNT values from START to STOP, or "
                          "NAME=V1,V2,... (repeatable: every combination)")
    swp.add_argument("-o", "--output", type=Path, required=True, metavar="FILE",
                     help="results, one row per case (.parquet or .csv)")
    where = swp.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://head:8786")
    where.add_argument("--workers", type=int, metavar="N", help="worker processes of a local cluster (default: cores)")
    swp.add_argument("--energy", action="store_true", help="add the energy balance of each case (energy.* columns)")

    models = sub.add_parser("models", help="list the bundled models (build them by name: fmugen build double_pendulum)")
    models.set_defaults(func=commands.models)

    ident = sub.add_parser("identify", help="fit the inertial parameters to measured data (CSV: q[k], qd[k], "
                           "qdd[k], tau[k] columns) and write a --parameters overlay")
    ident.set_defaults(func=commands.identify)
    _model_arguments(ident)
    ident.add_argument("data", type=Path, help="CSV with a header row: q[1]..q[n], qd[1].., qdd[1].., tau[1]..")
    ident.add_argument("-o", "--output", type=Path, required=True, help="parameter overlay to write (.toml)")

    info = sub.add_parser("info", help="print a model's coordinates, parameters and op counts")
    info.set_defaults(func=commands.info)
    _model_arguments(info)
    info.add_argument("--fixed-parameters", action="store_true", help="op counts with the values built in")
    parser.commands = sub.choices
    return parser


def message(exc: Exception, args: argparse.Namespace, flags: dict[str, str]) -> str:
    """The error's message in the words of the command line, ``flags`` being the command's.

    An option's keyword becomes its flag (``step`` -> ``--step``, ``lock[j1]`` -> ``--lock
    j1``), as do keywords in its reason (``start_time`` -> ``--start-time``); so does a reader
    option given on the command line that a model error names as its field, and ``root='link'``
    in a reason becomes ``--root link``.
    """
    from .errors import ModelError, OptionError

    if isinstance(exc, OptionError):
        reason = re.sub(r"\b[a-z]+(?:_[a-z]+)+\b", lambda m: flags.get(m.group(), m.group()), exc.reason)
        return f"{_worded(exc.option, flags)}: {reason}"
    if not isinstance(exc, ModelError):
        return str(exc)
    defaults = getattr(args, "reader_options", {})
    given = {k for k, default in defaults.items() if getattr(args, k) != default}
    field = _worded(exc.field, {k: flags[k] for k in given})

    def flag(m: re.Match) -> str:
        key, value = m.group(1), m.group(2)
        if key not in defaults:
            return m.group()
        return flags[key] if value in ("False", "True") else f"{flags[key]} {value[1:-1]}"

    reason = re.sub(r"\b(\w+)=('[^']*'|\"[^\"]*\"|False|True)", flag, exc.reason)
    where = f"{exc.source}: {field}" if field else exc.source
    return f"{where}: {reason}"


def _worded(field: str, flags: dict[str, str]) -> str:
    """``key`` or ``key[item]`` as ``flag`` or ``flag item`` where ``key`` has a flag."""
    head, bracket, rest = field.partition("[")
    if head not in flags:
        return field
    return f"{flags[head]} {rest[:-1]}" if bracket and rest.endswith("]") else flags[head]


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """fmugen's warnings as ``fmugen: warning: ...`` lines on stderr, its notes as ``fmugen: note:
    ...``, others as Python shows them."""
    from .errors import FmugenNote, FmugenWarning

    if issubclass(category, FmugenWarning):
        print(f"fmugen: warning: {message}", file=sys.stderr)
    elif issubclass(category, FmugenNote):
        print(f"fmugen: note: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    from .errors import FmugenNote, FmugenWarning

    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a usage error (2, its line printed), --help or --version (0)
        return exc.code if isinstance(exc.code, int) else 0
    flags = parser.commands[args.command].flags()
    with warnings.catch_warnings():
        warnings.simplefilter("always", FmugenWarning)
        warnings.simplefilter("always", FmugenNote)
        warnings.showwarning = _show_warning
        return _run(args, flags)


def _run(args: argparse.Namespace, flags: dict[str, str]) -> int:
    """``args.func(args)``, every problem one line on stderr and an exit code."""
    from .errors import FmugenError, Interrupted

    try:
        with _signals_interrupt():
            return args.func(args)
    except FmugenError as exc:
        print(f"fmugen: error: {message(exc, args, flags)}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader closed stdout (fmugen info ... | head): stop quietly
        _detach_stdout()
        return 141
    except OSError as exc:  # what no command words itself: name the file the system names
        where = f"{exc.filename}: {exc.strerror or exc}" if exc.filename else str(exc)
        print(f"fmugen: error: {where}", file=sys.stderr)
        return 1
    except Interrupted as exc:
        print(f"fmugen: terminated by {signal.Signals(exc.signum).name}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print("fmugen: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT


@contextmanager
def _signals_interrupt() -> Iterator[None]:
    """While the block runs, SIGTERM and SIGHUP raise :class:`~fmugen.errors.Interrupted` in the
    main thread as SIGINT raises ``KeyboardInterrupt``, each time one comes (ignoring a second
    one would protect the cleanup, but a first one lost where ctypes swallows exceptions, in an
    FMU's logger callback, would leave a process that only SIGKILL ends). A signal ignored when
    fmugen started (nohup's SIGHUP) stays ignored; outside the main thread (``main`` called
    from a thread) the handlers stay as they are."""
    from .errors import Interrupted

    def handler(signum: int, frame) -> None:
        raise Interrupted(signum)

    previous: dict[int, object] = {}
    try:
        if threading.current_thread() is threading.main_thread():
            for name in _TERMINATING:
                number = getattr(signal, name, None)
                if number is not None and signal.getsignal(number) is not signal.SIG_IGN:
                    previous[number] = signal.signal(number, handler)
        yield
    finally:
        for number, handling in previous.items():
            signal.signal(number, handling)


def _detach_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file descriptor (captured output)
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
