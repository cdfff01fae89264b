"""CPU seconds of a fresh process that loads a robot, derives it and uses the Python library or
builds its FMU.

Usage: ``python bench/library.py [model] [--runs 3]`` (default: panda, its fingers locked).
Each case runs in a process of its own (nothing cached: a new folder each time), interleaved
over ``--runs`` rounds; a case's figure is the median of the CPU seconds (user + system) of the
process and of the compiler processes it waited for (``getrusage(RUSAGE_CHILDREN)``), from
interpreter start to exit:

* ``compile_library``, then one call of M and of forward dynamics: each function generated and
  compiled on its first call (issue 26's everyday case; target ≤ 5 s);
* the same with every function generated and compiled into one shared object before the calls,
  as ``compile_library`` did before it compiled lazily (the anchor);
* ``compile_library``, then one call of each derivative function (their first call compiles them);
* ``build_fmu`` with the exact derivatives (target ≤ 10 s).

Writes the ``library`` block of bench/RESULTS.md.
"""
from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import results  # noqa: E402

#: What each case's process does after loading and deriving ``dyn`` (``lib``'s calls at the
#: neutral state: q = 0, qd = 0, u = 0), and the target of its CPU seconds, or None.
CASES = (
    ("compile_library, M and FD", "lazy", 5.0),
    ("every function compiled first (the old compile_library), M and FD", "eager", None),
    ("compile_library, ID, FD and energy derivatives", "derivatives", None),
    ("build_fmu with exact derivatives", "fmu", 10.0),
)

CHILD = """
import sys, tempfile
from pathlib import Path
sys.path.insert(0, {bench!r})
import numpy as np
import fmugen, models
case, folder = {case!r}, Path(tempfile.mkdtemp(prefix="fmugen-bench-"))
dyn = fmugen.derive(models.load({model!r}))
if case == "fmu":
    fmugen.build_fmu(dyn, folder / "model.fmu", derivatives=True)
    sys.exit(0)
if case == "eager":
    from fmugen.codegen import CConfig, c_files
    from fmugen.codegen.c import sources
    from fmugen.files import write_files
    from fmugen.fmu.build import compile_shared
    from fmugen.library import Library
    code, files = c_files(dyn, CConfig(lagrangian_derivatives=True))
    write_files(files, folder)
    out = compile_shared([folder / f for f in sources(code)], folder / "lib.so", [folder])
    lib = Library(out, dyn, code.operations)
else:
    lib = fmugen.compile_library(dyn, folder)
q, v = np.zeros(lib.nq), np.zeros(lib.nv)
if case == "derivatives":
    lib.inverse_dynamics_derivatives(q, v, v)
    lib.forward_dynamics_derivatives(q, v, v)
    lib.energy_derivatives(q, v)
else:
    lib.M(q)
    lib.forward_dynamics(q, v, v)
"""


def cpu_seconds(case: str, model: str) -> float:
    """CPU seconds of one fresh process running ``case`` on ``model``, its compilers included."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    code = CHILD.format(bench=str(HERE), case=case, model=model)
    subprocess.run([sys.executable, "-c", code], check=True, cwd=HERE.parent)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", nargs="?", default="panda")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)
    times: dict[str, list[float]] = {case: [] for _, case, _ in CASES}
    for run in range(args.runs):  # interleaved: each round runs every case once
        for _, case, _ in CASES:
            times[case].append(cpu_seconds(case, args.model))
            print(run, case, f"{times[case][-1]:.2f}", flush=True)
    anchor = statistics.median(times["eager"])
    rows = []
    for label, case, target in CASES:
        median = statistics.median(times[case])
        verdict = "" if target is None else f" ({'met' if median <= target else '**missed**'})"
        rows.append([label, f"{median:.2f}{verdict}", "-" if target is None else f"≤ {target:g}",
                     f"{median / anchor:.2f}", " / ".join(f"{t:.2f}" for t in times[case])])
    body = "\n\n".join([
        "## A fresh process: the Python library and the FMU (bench/library.py)",
        f"Machine: {results.machine()}. {args.model}, each case a new Python process (interpreter start "
        f"to exit: imports, load, derive, generate, compile, the calls), {args.runs} rounds interleaved; "
        "CPU seconds (user + system) of the process and its compiler processes, median.",
        results.table(["case", "CPU s", "target", "÷ every function first", "runs"], rows),
        "`compile_library` generates and compiles each function on its first call, into a shared object "
        "of its own (fmugen/library_build.py); the anchor generates and compiles every function, derivatives and "
        "regressors included, before the first call. The machine is shared, so CPU seconds run high when "
        "it is loaded (caches, frequency): compare the cases of one run.",
    ])
    print(body)
    results.write_section("library", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
