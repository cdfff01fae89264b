"""Energy over a long run: the symplectic integrator against dopri5 on the passive Panda.

Usage: ``python bench/symplectic.py [--stop 1000] [--step 1e-3] [--runs 3]``.

Input: the Panda (tests/data/panda.urdf, fingers locked at 0) as an FMI 2 FMU, built twice: as
shipped (``solver.integrator = symplectic`` is 2-stage Gauss-Legendre, order 4) and with
``-DFMUGEN_GL_STAGES=3`` (3 stages, order 6, for comparison). Passive: the viscous and Coulomb
friction parameters set to 0, no inputs; from q = (0, -0.3, 0, -2.2, 0, 2.0, 0.8) at rest.
FMPy ``simulate_fmu`` (co-simulation, output interval 0.1 s) over ``--stop`` seconds, outputs T
and E.

Output: a table and the section ``symplectic`` of bench/RESULTS.md:

* per integrator, max |E - E0| over max T, the same over the first and the last 100 s and their
  ratio (the issue's goal: at most 1e-6 and 2), the maxima per 100 s window;
* dopri5 (``solver.integrator = 1``, max step 0.1 s so that the tolerance alone sets the step,
  and once with the FMU's defaults) at several tolerances: max |E - E0| / max T up to 10, 100 and
  1,000 s (how its error grows), and the tolerance whose final error is nearest the 3-stage
  method's, chosen for the timing;
* wall times, median of ``--runs`` interleaved runs (3-stage, 2-stage, 3-stage at twice the step,
  the chosen dopri5), and the Newton iterations per step from the logSolver statistics of a 10 s
  run.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import models  # noqa: E402
import results  # noqa: E402

START = {"q[2]": -0.3, "q[4]": -2.2, "q[6]": 2.0, "q[7]": 0.8}
PASSIVE = {f"{kind}_panda_joint{i}": 0.0 for kind in ("damping", "friction") for i in range(1, 8)}
INTERVAL = 0.1
#: dopri5 settings scanned: (label, rtol, atol, max_step); the first is the FMU's default.
DOPRI5 = [("default", 1e-10, 1e-12, 1e-3), ("1e-8", 1e-8, 1e-10, 0.1), ("1e-10", 1e-10, 1e-12, 0.1),
          ("1e-12", 1e-12, 1e-14, 0.1), ("1e-13", 1e-13, 1e-15, 0.1), ("1e-14", 1e-14, 1e-16, 0.1)]
_STATS = re.compile(r"(\d+) accepted, (\d+) rejected steps, (\d+) rhs evaluations")


def simulate(path: Path, stop: float, settings: dict[str, float]) -> tuple[float, dict]:
    """Wall time and the energy figures of one run."""
    import numpy as np
    from fmpy import simulate_fmu

    t0 = time.perf_counter()
    r = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=stop, output_interval=INTERVAL,
                     start_values={**START, **PASSIVE, **settings}, output=["T", "E"], validate=False)
    wall = time.perf_counter() - t0
    t, dE = r["time"], np.abs(r["E"] - r["E"][0])
    scale = float(np.max(r["T"]))
    window = min(100.0, stop / 10)
    first, last = float(dE[t <= window].max()) / scale, float(dE[t >= stop - window].max()) / scale
    upto = {mark: float(dE[t <= mark + 1e-9].max()) / scale for mark in (10.0, 100.0, 1000.0) if mark <= stop}
    windows = [float(dE[(t >= a) & (t <= a + window + 1e-9)].max()) / scale
               for a in np.arange(0.0, stop - 1e-9, window)]
    mean_first = float(dE[t <= window].mean()) / scale
    mean_last = float(dE[t >= stop - window].mean()) / scale
    return wall, {"max": float(dE.max()) / scale, "first": first, "last": last, "ratio": last / first,
                  "mean_ratio": mean_last / mean_first,
                  "upto": upto, "windows": windows, "max_T": scale, "window": window}


def newton_stats(path: Path, stages: int, step: float) -> float:
    """Newton iterations per step over 10 s, from the logSolver statistics: each iteration
    evaluates the stages once, and each doStep one forward dynamics for its first guess."""
    from fmpy import simulate_fmu

    totals = [0, 0, 0]

    def logger(env, instance, status, category, message) -> None:
        m = _STATS.search(message.decode() if isinstance(message, bytes) else message)
        if m:
            for i in range(3):
                totals[i] += int(m.group(i + 1))

    stop = 10.0
    simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=stop, output_interval=INTERVAL,
                 start_values={**START, **PASSIVE, "solver.integrator": 3, "solver.max_step": step},
                 output=["E"], validate=False, debug_logging=True, logger=logger)
    do_steps = round(stop / INTERVAL)
    return (totals[2] - do_steps) / stages / max(1, totals[0])


def build(model, folder: Path, stages: int) -> Path:
    """The FMU, with ``-DFMUGEN_GL_STAGES=<stages>`` added to the compiler command if not 2 (the
    default)."""
    import fmugen
    from fmugen.fmu.build import find_compiler

    old = os.environ.get("CC")
    try:
        if stages != 2:
            os.environ["CC"] = " ".join([*find_compiler(), f"-DFMUGEN_GL_STAGES={stages}"])
        return fmugen.build_fmu(model, folder / f"panda_gl{stages}.fmu")
    finally:
        if old is None:
            os.environ.pop("CC", None)
        else:
            os.environ["CC"] = old


def compiler_line() -> str:
    """The compiler and the flags the FMUs were built with."""
    from fmugen.fmu.build import C_FLAGS, find_compiler

    cc = find_compiler()
    version = subprocess.run([*cc, "--version"], capture_output=True, text=True).stdout.splitlines()
    return f"`{' '.join(cc)}` ({version[0] if version else '?'}), `{' '.join(C_FLAGS)} -fPIC`"


def fmt(x: float) -> str:
    return f"{x:.1e}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=1000.0)
    parser.add_argument("--step", type=float, default=1e-3)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args(argv)
    model = models.load("panda")
    sym = {"solver.integrator": 3, "solver.max_step": args.step}
    with tempfile.TemporaryDirectory() as tmp:
        paths = {s: build(model, Path(tmp), s) for s in (3, 2)}
        iterations = {(s, h): newton_stats(paths[s], s, h) for s, h in ((3, args.step), (2, args.step),
                                                                        (3, 2 * args.step))}
        # dopri5 at each tolerance, once (its energy error over time)
        scan = {}
        for label, rtol, atol, max_step in DOPRI5:
            settings = {"solver.integrator": 1, "solver.rtol": rtol, "solver.atol": atol, "solver.max_step": max_step}
            scan[label] = simulate(paths[3], args.stop, settings)
            print("dopri5", label, f"{scan[label][0]:.1f} s", scan[label][1]["upto"], flush=True)
        # timing: the two symplectic builds and the chosen dopri5, interleaved
        walls: dict[str, list[float]] = {"gl3": [], "gl2": [], "gl3x2": [], "dopri5": []}
        figures: dict[str, dict] = {}
        chosen = None
        for run in range(args.runs):
            for key in walls:
                if key == "dopri5":
                    if chosen is None:
                        target = math.log(figures["gl3"]["last"])
                        chosen = min((lbl for lbl, *_ in DOPRI5[1:]),
                                     key=lambda lbl: abs(math.log(scan[lbl][1]["last"]) - target))
                    _, rtol, atol, max_step = next(d for d in DOPRI5 if d[0] == chosen)
                    settings = {"solver.integrator": 1, "solver.rtol": rtol, "solver.atol": atol,
                                "solver.max_step": max_step}
                    wall, fig = simulate(paths[3], args.stop, settings)
                elif key == "gl3x2":  # at twice the step: about the cost of 2 stages at the step
                    wall, fig = simulate(paths[3], args.stop, {**sym, "solver.max_step": 2 * args.step})
                else:
                    wall, fig = simulate(paths[int(key[-1])], args.stop, sym)
                walls[key].append(wall)
                figures.setdefault(key, fig)
                print(key, run, f"{wall:.1f} s", f"max {fig['max']:.2e}", f"ratio {fig['ratio']:.2f}", flush=True)
    median = {k: statistics.median(v) for k, v in walls.items()}
    w = figures["gl3"]["window"]
    goal = lambda f: "met" if f["max"] <= 1e-6 and f["ratio"] <= 2.0 else "**missed**"  # noqa: E731
    rows = [[f"symplectic, {s} stages (order {2 * s}){', the default' if s == 2 else ''}", f"{h * 1e3:g} ms", fmt(f["max"]), fmt(f["first"]),
             fmt(f["last"]), f"{f['ratio']:.2f} ({goal(f)})", f"{f['mean_ratio']:.2f}",
             f"{iterations[s, h]:.2f}", f"{median[k]:.1f}"]
            for s, k, h in ((3, "gl3", args.step), (2, "gl2", args.step), (3, "gl3x2", 2 * args.step))
            for f in [figures[k]]]
    d = figures["dopri5"]
    rows.append([f"dopri5, rtol {chosen} (chosen)", "adaptive", fmt(d["max"]), fmt(d["first"]), fmt(d["last"]),
                 f"{d['ratio']:.2f}", f"{d['mean_ratio']:.2f}", "", f"{median['dopri5']:.1f}"])
    marks = [m for m in (10.0, 100.0, 1000.0) if m <= args.stop]
    scan_rows = [[label, f"{rtol:g} / {atol:g}", f"{max_step:g}", *(fmt(scan[label][1]["upto"][m]) for m in marks),
                  f"{scan[label][0]:.1f}"] for label, rtol, atol, max_step in DOPRI5]
    window_rows = [[k, *(fmt(x) for x in figures[k]["windows"])] for k in walls]
    body = "\n\n".join([
        "## Energy over a long run: symplectic against dopri5 (bench/symplectic.py)",
        f"Machine: {results.machine()}; load average {os.getloadavg()[0]:.1f} at the end (the 2 cores are "
        f"shared). Compiler: {compiler_line()}. The passive Panda (panda.urdf, friction parameters 0, no "
        f"inputs) from {START} at rest, {args.stop:g} s, FMPy `simulate_fmu` co-simulation with output "
        f"interval {INTERVAL:g} s; errors are |E - E0| / max T (max T = {figures['gl3']['max_T']:.1f} J). "
        f"The issue's goal: at most 1e-6 over the run, and the last {w:g} s at most twice the first {w:g} s. "
        f"Wall time: median of {args.runs} interleaved runs, seconds.",
        results.table(["integrator", "step", "max error", f"first {w:g} s", f"last {w:g} s", "last / first",
                       "last / first, means", "Newton iterations per step", "wall"], rows),
        "`last / first, means`: the same ratio of the mean errors over the two windows, which the "
        "short fast phases of the motion (the spikes in the window table below) move less than the "
        "maxima. The 3-stage method at twice the step costs about what the 2-stage one costs at the step.",
        "dopri5's energy error over time (max up to t), each tolerance once; max step 0.1 s (the "
        "communication step, so the tolerance alone sets the step) except for `default`, the FMU's "
        "defaults (max step 1 ms):",
        results.table(["dopri5", "rtol / atol", "max step", *(f"up to {m:g} s" for m in marks), "wall"], scan_rows),
        f"Maxima per {w:g} s window (the chaotic motion makes them vary with its fast phases):",
        results.table(["run", *(f"{i * w:g}-{(i + 1) * w:g}" for i in range(len(window_rows[0]) - 1))],
                      window_rows),
    ])
    print(body)
    results.write_section("symplectic", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
