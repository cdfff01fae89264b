"""Growth of derive time and operation counts with the size of a spatial N-link chain.

Usage: ``python bench/scaling.py [--ns 2,4,...,30] [--runs 1] [--code build|derivatives|dynamics]``, or
``--one N`` / ``--one g1`` (the G1 humanoid with hands, 43 joints) for one JSON line. The chain (bench/chain.py) has
revolute joints with alternating twists (non-parallel axes) and full inertias, every inertial
parameter symbolic. For each N: CPU seconds of load, derive, emit and compile as ``fmugen build``
does them, peak RSS of Python and of the compiler (median of ``--runs``, fresh process each),
and the ops of M, S, g, ID and FD; the growth exponent k of ``a N^k`` fitted by least squares in
log-log over N >= 4; a PNG plot (bench/scaling.png) if matplotlib is installed.
Prints a table and writes it to bench/RESULTS.md.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import models  # noqa: E402
import results  # noqa: E402

FUNCTIONS = (("M", "mass_matrix"), ("S", "coriolis_matrix"), ("g", "gravity"), ("ID", "inverse_dynamics"),
             ("FD", "forward_dynamics"))


#: What ``--code`` builds: the FMU as ``fmugen build`` makes it by default (with exact derivatives
#: since issue 26, whatever the size), the FMU with or without its exact derivatives whatever the size, or the
#: dynamics functions alone as a library.
CODES = ("build", "derivatives", "no-derivatives", "dynamics")


def measure(name: str, code: str = "build") -> dict:
    """One run for a model (``chain<N>`` or ``g1``) as ``fmugen build`` does it: CPU seconds of
    load, derive, emit (the FMU's C, once), package (``fmu_contents`` on that C less its compiler
    processes: the XML, the files) and compile (the compiler processes, in parallel), peak RSS of
    this process and of the largest compiler process, op counts.

    ``code="build"`` makes the FMU as ``fmugen build`` does by default (with its exact derivatives,
    :func:`fmugen.fmu.package.fmu_derivatives`), ``"derivatives"``
    always with them (every FMU from issue 10 to the derivatives option), ``"no-derivatives"``
    never (``fmugen build --no-derivatives``), ``"dynamics"`` the
    dynamics functions only (no derivative functions: the FMU before issue 10), compiled as a
    library instead of an FMU, to compare with earlier figures.
    """
    import resource
    import tempfile

    import fmugen
    from fmugen.codegen import CConfig, c_files
    from fmugen.codegen.c import sources
    from fmugen.files import write_files
    from fmugen.fmu.build import compile_shared
    from fmugen.fmu.package import fmu_code, fmu_contents, fmu_derivatives

    def children() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    t0 = time.process_time()
    model = models.load(name)
    t1 = time.process_time()
    dyn = fmugen.derive(model)
    t2 = time.process_time()
    derivatives = code == "derivatives" or (code == "build" and fmu_derivatives(dyn))
    generated, files = c_files(dyn, fmu_code(derivatives) if code != "dynamics"
                               else CConfig(derivatives=False, regressor=False))
    t3 = time.process_time()
    c0, w0 = children(), time.perf_counter()
    if code != "dynamics":
        fmu_contents(dyn, dyn_files=files, derivatives=derivatives)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            write_files(files, tmp)
            compile_shared([Path(tmp) / f for f in sources(generated)], Path(tmp) / "lib.so", [Path(tmp)])
    t4, c1, w1 = time.process_time(), children(), time.perf_counter()
    # the FMU's C has only what its runtime calls: the ops of M, S, g, ID, FD from the C library's
    # generation, outside the timing
    counted = generated if all(fn in generated.operations for _, fn in FUNCTIONS) else \
        c_files(dyn, CConfig(derivatives=False, regressor=False))[0]
    ops = {k: counted.operations[fn]["adds"] + counted.operations[fn]["muls"] for k, fn in FUNCTIONS}
    total_ops = sum(o["adds"] + o["muls"] for o in generated.operations.values())
    largest = max(generated.operations, key=lambda f: generated.operations[f]["adds"] + generated.operations[f]["muls"])
    return {"load": t1 - t0, "derive": t2 - t1, "emit": t3 - t2, "package": t4 - t3, "compile": c1 - c0,
            "compile_wall": w1 - w0, "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "cc_rss": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, "ops": ops,
            "total_ops": total_ops, "largest": [largest, generated.operations[largest]["adds"]
                                                + generated.operations[largest]["muls"]],
            "c_files": sum(1 for f in files if f.endswith(".c")), "dof": dyn.dof, "derivatives": derivatives}


def exponent(ns, ys) -> float:
    """The k of the least-squares fit ``log y = log a + k log N``."""
    return float(np.polyfit(np.log(ns), np.log(ys), 1)[0])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ns", default="2,4,6,8,10,12,15,20,25,30", help="comma-separated chain lengths")
    parser.add_argument("--runs", type=int, default=1)
    parser.add_argument("--code", choices=CODES, default="build",
                        help="the FMU as fmugen build makes it by default (default), the FMU with or without its "
                             "exact derivatives whatever the size, or the dynamics functions only as a library")
    parser.add_argument("--one", help="one model: N (the N-link chain) or g1; prints JSON")
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(measure(f"chain{args.one}" if args.one.isdigit() else args.one, args.code)))
        return 0
    ns = [int(x) for x in args.ns.split(",")]
    keys = ("load", "derive", "emit", "package", "compile", "compile_wall", "rss", "cc_rss")
    data = {}
    for n in ns:
        runs = [json.loads(subprocess.run([sys.executable, __file__, "--one", str(n), "--code", args.code], check=True,
                                          capture_output=True, text=True).stdout) for _ in range(args.runs)]
        data[n] = {k: statistics.median(r[k] for r in runs) for k in keys}
        data[n]["ops"] = runs[0]["ops"]
        data[n]["total"] = sum(data[n][k] for k in ("load", "derive", "emit", "package", "compile"))
        print(n, data[n], flush=True)
    rows = [[n, *(f"{data[n][k]:.2f}" for k in ("load", "derive", "emit", "package", "compile", "total")),
             f"{data[n]['compile_wall']:.1f}", f"{data[n]['cc_rss']:.0f}", f"{data[n]['rss']:.0f}",
             *(data[n]["ops"][k] for k, _ in FUNCTIONS)] for n in ns]
    fit = [n for n in ns if n >= 4]
    if len(fit) >= 2:
        k = {key: exponent(fit, [data[n][key] for n in fit]) for key in ("load", "derive", "emit", "package",
                                                                         "compile", "total")}
        k_ops = {key: exponent(fit, [data[n]["ops"][key] for n in fit]) for key, _ in FUNCTIONS}
        rows.append(["exponent k (N ≥ 4)", *(f"{k[key]:.2f}" for key in ("load", "derive", "emit", "package",
                                                                          "compile", "total")), "", "", "",
                     *(f"{k_ops[key]:.2f}" for key, _ in FUNCTIONS)])
    plot = _plot(ns, data)
    last = data[ns[-1]]
    verdict = (f"N = {ns[-1]}: `fmugen build` {last['total']:.1f} s of CPU (target ≤ 15 s: "
               f"{'met' if last['total'] <= 15 else '**missed**'}), largest process {max(last['rss'], last['cc_rss']):.0f} MiB "
               f"(target ≤ 1024 MiB: {'met' if max(last['rss'], last['cc_rss']) <= 1024 else '**missed**'}).")
    body = "\n\n".join([
        "## Scaling with the chain length (bench/scaling.py)",
        f"Machine: {results.machine()}. Spatial N-link chain, symbolic inertial parameters, "
        + {"build": "built as `fmugen build` does it by default (the FMU's C: the dynamics and their derivative "
                    "functions)",
           "derivatives": "built as an FMU with its exact derivatives (`fmugen build --derivatives`)",
           "no-derivatives": "built as an FMU without exact derivatives (`fmugen build --no-derivatives`)",
           "dynamics": "the dynamics functions alone (no derivative functions), compiled as a library"}[args.code]
        + f". CPU seconds (median of {args.runs} run(s), fresh process each): load (TOML reader), derive, "
        "emit (the C text, once), package (`fmu_contents` on it less the compiler: XML, files), compile "
        "(gcc -O2 processes, the C "
        "files compiled in parallel), total = load + derive + emit + package + compile; compile wall seconds on "
        "this shared, loaded machine; peak RSS in MiB of the largest compiler process and of Python; ops = "
        "additions + multiplications of the generated function. The last row: exponent k of a N^k fitted "
        "in log-log over N ≥ 4.",
        results.table(["N", "load s", "derive s", "emit s", "package s", "compile s", "total CPU s",
                       "compile wall s", "cc1 MiB", "python MiB", *(k for k, _ in FUNCTIONS)], rows),
        verdict + (f" Plot: `bench/{plot.name}`." if plot else " (matplotlib not installed: no plot.)"),
    ])
    print(body)
    results.write_section("scaling", body)
    return 0


def _plot(ns, data) -> Path | None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.loglog(ns, [data[n]["derive"] for n in ns], "o-", label="derive")
    a.loglog(ns, [data[n]["emit"] for n in ns], "s-", label="emit C")
    a.loglog(ns, [data[n]["compile"] for n in ns], "^-", label="compile (CPU)")
    ref = np.array(ns, float)
    a.loglog(ns, data[ns[-1]]["derive"] * (ref / ns[-1]) ** 3, "k:", label="N^3")
    a.set_xlabel("N links")
    a.set_ylabel("seconds")
    a.legend()
    for k, _ in FUNCTIONS:
        b.loglog(ns, [data[n]["ops"][k] for n in ns], "o-", label=k)
    b.loglog(ns, data[ns[-1]]["ops"]["S"] * (ref / ns[-1]) ** 2, "k:", label="N^2")
    for ax in (a, b):
        ax.set_xticks(ns)
        ax.set_xticklabels([str(n) for n in ns])
        ax.minorticks_off()
    b.set_xlabel("N links")
    b.set_ylabel("adds + muls")
    b.legend()
    fig.suptitle("fmugen: spatial N-link chain, symbolic parameters")
    fig.tight_layout()
    path = HERE / "scaling.png"
    fig.savefig(path, dpi=100)
    return path


if __name__ == "__main__":
    sys.exit(main())
