"""Time and size of a model's report (``fmugen report``) and of a Panda animation, in a fresh
process per run.

Usage: ``python bench/report.py [model ...] [--runs 3]`` (default: double_pendulum, ur5, panda,
g1; names as in models.py or bundled models). Measures the wall and CPU time (the child
process's user + system) of ``fmugen report MODEL -o X.html`` from process start (imports
included) and the size of the file, against issue 27's targets (Panda ≤ 5 s and ≤ 2 MB, G1
≤ 30 s), and the size and time of ``fmugen simulate panda.fmu --stop-time 10 --animate X.html``
(target ≤ 3 MB; the FMU is built once, before). Prints a table and writes the ``report`` block
of bench/RESULTS.md.
"""
from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import results  # noqa: E402

FILES = {"ur5": ROOT / "tests" / "data" / "ur5_robot.urdf", "panda": ROOT / "tests" / "data" / "panda.urdf"}
TARGETS = {"panda": "≤ 5 s, ≤ 2 MB", "g1": "≤ 30 s", "panda animation (10 s)": "≤ 3 MB"}


def _file(name: str) -> str:
    if name == "g1":
        import models

        return str(models.example_robot_data() / "g1_description" / "urdf" / "g1_29dof_with_hand_rev_1_0.urdf")
    return str(FILES.get(name, name))


def _timed(command: list[str], out: Path) -> tuple[float, float, int]:
    """Wall seconds, CPU seconds of the child and bytes of ``out`` after running ``command``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    began = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
    wall = time.perf_counter() - began
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out.stat().st_size


def once(name: str) -> tuple[float, float, int]:
    """Wall seconds, CPU seconds and bytes of one ``fmugen report`` of ``name``."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "report.html"
        return _timed([sys.executable, "-m", "fmugen", "report", _file(name), "-o", str(out)], out)


def animation(runs: int) -> list[tuple[float, float, int]]:
    """Wall seconds, CPU seconds and bytes of ``runs`` 10 s Panda animations (one FMU, built first)."""
    with tempfile.TemporaryDirectory() as tmp:
        fmu = Path(tmp) / "panda.fmu"
        subprocess.run([sys.executable, "-m", "fmugen", "build", _file("panda"), "-o", str(fmu)], check=True,
                       stdout=subprocess.DEVNULL, cwd=ROOT)
        out = Path(tmp) / "animation.html"
        return [_timed([sys.executable, "-m", "fmugen", "simulate", str(fmu), "--stop-time", "10", "--animate",
                        str(out)], out) for _ in range(runs)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=["double_pendulum", "ur5", "panda", "g1"])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    rows = []
    measured = [(name, [once(name) for _ in range(args.runs)]) for name in args.models]
    measured.append(("panda animation (10 s)", animation(args.runs)))
    for name, runs in measured:
        wall, cpu = statistics.median(t for t, _, _ in runs), statistics.median(c for _, c, _ in runs)
        size = runs[0][2]
        rows.append([name, f"{wall:.2f}", f"{cpu:.2f}", f"{size / 1e6:.3f}", TARGETS.get(name, "")])
        print(f"{name}: {wall:.2f} s wall, {cpu:.2f} s CPU, {size / 1e6:.3f} MB")
    body = ("## Reports and animations (bench/report.py)\n\n"
            f"Median of {args.runs} runs of `fmugen report MODEL -o X.html` from process start, and of `fmugen simulate "
            "panda.fmu --stop-time 10 --animate X.html` (the Panda's FMU built before); wall seconds and the child's CPU "
            f"seconds (user + system), {results.machine()}.\n\n"
            + results.table(["model", "wall s", "CPU s", "MB", "target"], rows))
    results.write_section("report", body)


if __name__ == "__main__":
    main()
