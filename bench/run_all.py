"""Rerun every benchmark: each script rewrites its own block of bench/RESULTS.md.

Usage: ``python bench/run_all.py [--dry-run] [--only NAME ...]``. Runs the scripts of
``BENCHMARKS`` one after another, each in its own process with its default arguments, and goes
on when one fails (a missing toolchain or extra); the exit code is non-zero if any failed, and
the failures are listed at the end. Text outside the generated blocks of RESULTS.md is never
touched (bench/results.py). ``--dry-run`` prints the commands instead of running them.

The whole set takes hours on a two-core machine and wants it to itself: the timings are only as
good as the machine is quiet (see bench/README.md for what each script needs).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: Each benchmark: its name (the block it writes, or ``agreement`` for bench/AGREEMENT.md) and
#: its script, in the order they run.
BENCHMARKS = (
    ("derive", "derive.py"),
    ("scaling", "scaling.py"),
    ("runtime", "runtime/run.py"),
    ("derivatives", "derivatives.py"),
    ("fmu", "fmu.py"),
    ("library", "library.py"),
    ("contact", "contact.py"),
    ("embedded", "embedded.py"),
    ("corpus", "corpus.py"),
    ("importer_jacobian", "importer_jacobian.py"),
    ("sweep", "sweep.py"),
    ("symplectic", "symplectic.py"),
    ("report", "report.py"),
    ("agreement", "pinocchio_agreement.py"),
    ("contact", "contact.py"),
)


def commands(only: list[str] | None = None) -> list[tuple[str, list[str]]]:
    """(name, command line) of each benchmark to run; an unknown name is an error."""
    names = [name for name, _ in BENCHMARKS]
    unknown = sorted(set(only or ()) - set(names))
    if unknown:
        raise SystemExit(f"run_all.py: error: --only: unknown benchmark {unknown[0]!r} (known: {', '.join(names)})")
    return [(name, [sys.executable, str(HERE / script)]) for name, script in BENCHMARKS
            if not only or name in only]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these benchmarks")
    args = parser.parse_args(argv)
    failed = []
    for name, command in commands(args.only):
        print(f"== {name}: {' '.join(command)}", flush=True)
        if args.dry_run:
            continue
        start = time.monotonic()
        code = subprocess.run(command, cwd=HERE.parent).returncode
        print(f"== {name}: exit {code} after {time.monotonic() - start:.0f} s", flush=True)
        if code:
            failed.append(name)
    if failed:
        print(f"run_all.py: failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
