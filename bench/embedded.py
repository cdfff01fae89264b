"""Flash, stack and instructions per call of the generated C on Cortex-M, run bare-metal in QEMU.

Usage: ``python bench/embedded.py [model ...]`` (default: puma560 panda). For each model, with
symbolic and with fixed parameters, the C is generated in float for the Cortex-M4F
(``-mfpu=fpv4-sp-d16``, QEMU ``mps2-an386``) and in double for the Cortex-M7 (``-mfpu=fpv5-d16``,
``mps2-an500``), compiled with arm-none-eabi-gcc -O2 (and -Os for the flash column) and the strict
flags of the tests, linked with the harness of tests/embedded/ and run under QEMU:

* flash: each function's ``.text`` in the object (``-ffunction-sections``; forward dynamics
  is the articulated-body algorithm, no Cholesky), and the library code the image pulls in (newlib's libm);
* stack: ``-fstack-usage`` of each function (its own frame), and for the functions main.c calls
  the stack the call used on the target, libm included (painted, then scanned);
* instructions per call, counted by QEMU (``-icount``, see tests/embedded/harness.py): **QEMU
  counts instructions, not cycles**, so these are no cycle counts (no pipeline, wait states, FPU
  latencies: a VDIV.F32 or VSQRT.F32 takes 14 cycles on an M4);
* agreement of the target's results with the host's double build at the same states.

Needs gcc-arm-none-eabi, libnewlib-arm-none-eabi and qemu-system-arm. Prints the tables and
writes them to bench/RESULTS.md.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests" / "embedded"))

import harness  # noqa: E402
import models  # noqa: E402
import results  # noqa: E402

#: (column label, C function, main.c's count label)
#: (row, the C function after the model prefix, main.c's count). main.c prepares the parameters
#: once and calls the *_prepared functions, as a controller would.
FUNCTIONS = (("prepare", "prepare", "prepare"),
             *((label, f"{fn}_prepared", count) for label, fn, count in (
                 ("M", "mass_matrix", "M"), ("S", "coriolis_matrix", None), ("c", "coriolis", None),
                 ("g", "gravity", "g"), ("f", "friction", None), ("ID", "inverse_dynamics", "ID"),
                 ("FD", "forward_dynamics", "FD"), ("T, U", "energy", None), ("pose", "frame_pose", "pose"),
                 ("J", "frame_jacobian", "jacobian"))))
#: The issue's goal for the Panda's forward dynamics in float on the M4.
GOAL_TEXT, GOAL_STACK = 16 * 1024, 1024


def relative(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


def agreement(run: harness.Run, lib, states: harness.States) -> tuple[dict[str, float], float]:
    """Worst relative error of M, g, ID, FD against the host double library, and max cond(M)."""
    worst, cond = {"M": 0.0, "g": 0.0, "ID": 0.0, "FD": 0.0}, 0.0
    for k in range(len(states.q)):
        q, qd, qdd, u = states.q[k], states.qd[k], states.qdd[k], states.u[k]
        fext = states.fext[k] if lib.n_external else None
        host = {"M": lib.M(q).ravel(), "g": lib.g(q), "ID": lib.inverse_dynamics(q, qd, qdd, fext=fext),
                "FD": lib.forward_dynamics(q, qd, u, fext=fext)}
        for key, value in host.items():
            worst[key] = max(worst[key], relative(run.values[key, k], value))
        cond = max(cond, float(np.linalg.cond(lib.M(q))))
    return worst, cond


def measure(name: str, folder: Path) -> dict:
    import fmugen

    model = models.load(name)
    out: dict = {}
    for fixed in (False, True):
        dyn = fmugen.derive(model, fixed_parameters=fixed)
        lib = fmugen.compile_library(dyn, folder / f"{name}_{fixed}_host")
        states = harness.States.random(dyn, 5, seed=1)
        for target in harness.TARGETS.values():
            built = harness.build(dyn, target, folder / f"{name}_{fixed}_{target.name}", states)
            run = harness.run(built, dyn)
            small = harness.build(dyn, target, folder / f"{name}_{fixed}_{target.name}_Os", states, optimize="-Os")
            library = {s: b for s, b in built.code.items() if not s.startswith(f"{dyn.name}_") and s not in HARNESS}
            out[fixed, target.name] = dict(built=built, run=run, small=small, library=library,
                                           agreement=agreement(run, lib, states), frame=dyn.frame_names[-1])
    return out


#: Code symbols of tests/embedded/ (main.c, startup.c), not counted as library code.
HARNESS = {"main", "report", "report_count", "append", "append_number", "nops", "twice_the_nops", "now",
           "Reset_Handler", "Fault_Handler", "semihost", "semihost_write", "semihost_exit"}


def section(name: str, data: dict) -> str:
    parts = [f"### {name}"]
    for target in harness.TARGETS.values():
        cfg = {fixed: data[fixed, target.name] for fixed in (False, True)}
        header = ["fn", "text -O2 (B)", "text -Os (B)", "stack frame (B)", "stack used (B)", "instructions"]
        rows = []
        for label, fn, count in FUNCTIONS:
            row = [label]
            for column in ("text", "text_Os", "stack", "used", "instructions"):
                cells = []
                for fixed in (False, True):
                    c = cfg[fixed]
                    if column == "text":
                        v = c["built"].text.get(fn)
                    elif column == "text_Os":
                        v = c["small"].text.get(fn)
                    elif column == "stack":
                        v = c["built"].stack.get(fn)
                    elif column == "used":
                        v = c["run"].stack.get(count) if count else None
                    else:
                        v = round(c["run"].instructions[count]) if count else None
                    cells.append("–" if v is None else f"{v:,}")
                row.append(" / ".join(cells))
            rows.append(row)
        lib = cfg[False]["library"]
        biggest = sorted(lib.items(), key=lambda kv: -kv[1])[:6]
        errors, cond = cfg[False]["agreement"]
        errors_fixed, _ = cfg[True]["agreement"]
        parts.append(f"**{target.cpu}, {target.precision}** (`{' '.join(target.flags)}`, QEMU `{target.machine}`); "
                     "each cell: symbolic / fixed parameters; pose and J: frame "
                     f"`{cfg[False]['frame']}`")
        parts.append(results.table(header, rows))
        parts.append(
            f"Library code in the image (newlib, -O2 build): {sum(lib.values()):,} B, largest "
            + ", ".join(f"`{s}` {b:,}" for s, b in biggest) + ". "
            + "Agreement with the host double build, max relative error over 5 states (symbolic / fixed): "
            + ", ".join(f"{k} {errors[k]:.1e} / {errors_fixed[k]:.1e}" for k in errors)
            + f"; cond(M) up to {cond:.0f}.")
    return "\n\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=["puma560", "panda"])
    args = parser.parse_args(argv)
    missing = harness.missing_tools()
    if missing:
        print(f"bench/embedded.py: {missing}", file=sys.stderr)
        return 1
    gcc = subprocess.run([harness.GCC, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    qemu = subprocess.run([harness.QEMU, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    parts = ["## Embedded: Cortex-M4F (float) and Cortex-M7 (double) under QEMU (bench/embedded.py)",
             f"{gcc}; newlib (nano specs); {qemu}, `-icount shift={harness.ICOUNT_SHIFT}`. Text and stack per "
             "function of the generated object; instructions per call as counted by QEMU. **QEMU counts "
             "instructions, not cycles**: it models no pipeline, no flash wait states, no FPU latencies "
             "(VDIV.F32 and VSQRT.F32 take 14 cycles on an M4) and no caches, so multiply by a core's CPI "
             "for time. Instructions are the mean of 5 calls at one state, libm calls included (their argument "
             "reduction makes them vary a little with q). Forward dynamics is the articulated-body algorithm (no Cholesky). "
             "Stack: the function's own frame (`-fstack-usage`) and what a call used on the target, libm "
             "included (the stack painted before the call and scanned after it)."]
    goal = None
    with tempfile.TemporaryDirectory(prefix="fmugen-embedded-") as tmp:
        for name in args.models:
            data = measure(name, Path(tmp))
            parts.append(section(name, data))
            if name == "panda":
                c = data[False, "m4"]
                text, stack = c["built"].text["forward_dynamics_prepared"], c["run"].stack["FD"]
                ok = text <= GOAL_TEXT and stack <= GOAL_STACK
                goal = (f"Goal (issue 11): Panda forward dynamics in float on the M4 within 16 KB of flash and "
                        f"1 KB of stack: {text:,} B of text (-O2; {c['small'].text['forward_dynamics_prepared']:,} B at -Os) "
                        f"and {stack:,} B of stack (libm included) with symbolic parameters, {'met' if ok else 'not met'}; "
                        f"plus {sum(c['library'].values()):,} B of newlib (sinf, cosf, tanhf, sqrtf and their "
                        "argument reduction) shared by all functions.")
    if goal:
        parts.insert(2, goal)
    body = "\n\n".join(parts)
    print(body)
    results.write_section("embedded", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
