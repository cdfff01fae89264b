"""Runtime of the derivative and regressor functions against Pinocchio's C++ library.

Usage: ``python bench/derivatives.py [model ...] [--runs 3] [--rounds 501]`` (default: panda; a
floating base: ``anymal_b``, ``g1_floating`` or ``<robot>:floating``, bench/models.py). Builds the same
programs as bench/runtime/run.py (its ``build``: fmugen's C with symbolic and with fixed
parameters, gcc -O2 and gcc -O3 -march=native; Pinocchio's prebuilt libpinocchio_default either
way) and runs them on bench.cpp's ``derivatives`` task group (bench/runtime/derivatives.hpp):
every (function, implementation) timed in each of 501 rounds in a shuffled order, one pass over
100 random states per round, after checking on those states that fmugen's results agree with
Pinocchio's. A floating base is Pinocchio's ``JointModelFreeFlyer`` (model.txt's first line), its
states a random unit quaternion and random v; fmugen's derivatives in q are in the tangent space
(NV columns, the C library's default), as Pinocchio's, so the same check applies entry by entry.
Writes the ``derivatives`` section of bench/RESULTS.md.

Targets: issue 10, forward and inverse dynamics derivatives ≤ 0.5 x computeABADerivatives and
computeRNEADerivatives; issue 12, the regressor ≤ 0.3 x computeJointTorqueRegressor; issue 26, the
derivatives' ≤ 0.5 on anymal_b and the G1 as floating bases too.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "runtime"))

import run as runtime  # noqa: E402  (bench/runtime/run.py; it puts bench/ on the path)
import models  # noqa: E402
import results  # noqa: E402

#: (bench.cpp task, fmugen function, what it is, Pinocchio's task, Pinocchio's function, target)
ROWS = (
    ("IDd", "inverse_dynamics_derivatives", "ID derivatives", "IDd", "computeRNEADerivatives", 0.5),
    ("FDd", "forward_dynamics_derivatives", "FD derivatives", "FDd", "computeABADerivatives", 0.5),
    ("Y", "regressor", "regressor", "Y", "computeJointTorqueRegressor", 0.3),
    ("Yb", "base_regressor", "base regressor", "Y", "computeJointTorqueRegressor", 0.3),
)


#: Each round times one pass over STATES states (short passes: on a shared machine a pass is then
#: seldom preempted, and the median over the rounds is that of undisturbed passes).
STATES, ROUNDS = 100, 501


def table(runs: list[dict], ops: dict) -> str:
    """The table of one model at one optimisation level."""
    med = statistics.median
    rows = []
    for key, fn, what, pin_key, pin_fn, target in ROWS:
        pin_us = med(r[pin_key, "pinocchio"][0] for r in runs)
        row = [what, f"`{pin_fn}`", f"{pin_us:.3f}"]
        for variant in ("symbolic", "fixed"):
            us = med(r[key, variant][0] for r in runs)
            ratio = med(r[key, variant][0] / r[pin_key, "pinocchio"][0] for r in runs)
            o = ops[variant][fn]
            row += [f"{us:.3f}", f"{ratio:.2f} ({'yes' if ratio <= target else '**no**'})", o["adds"] + o["muls"]]
        diff = [max(r[key, v][1] for r in runs) for v in ("symbolic", "fixed")]
        row += [f"≤ {target}", " / ".join(f"{d:.0e}" for d in diff)]
        rows.append(row)
    header = ["fn", "Pinocchio", "Pinocchio µs", "fmugen µs", "ratio", "ops", "fixed µs", "fixed ratio",
              "fixed ops", "target", "max rel diff vs Pinocchio (symbolic / fixed)"]
    return results.table(header, rows)


def operations(name: str, ops: dict) -> str:
    """Op counts of the regressors against inverse dynamics (adds + muls after sharing)."""
    rows = []
    for variant in ("symbolic", "fixed"):
        count = {fn: ops[variant][fn]["adds"] + ops[variant][fn]["muls"]
                 for fn in ("inverse_dynamics", "regressor", "base_regressor", "inverse_dynamics_derivatives",
                            "forward_dynamics", "forward_dynamics_derivatives")}
        rows.append([name, variant, *count.values()])
    return results.table(["model", "parameters", "ID", "regressor", "base regressor", "ID derivatives", "FD",
                          "FD derivatives"], rows)


def load() -> str:
    """The 1, 5 and 15 minute load averages."""
    import os

    return " / ".join(f"{x:.1f}" for x in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=["panda"])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=ROUNDS, help="rounds per run (fewer for a quick look)")
    args = parser.parse_args(argv)
    sections = [
        f"Machine: {results.machine()}. Pinocchio {runtime.pin_version()}. The programs of bench/runtime "
        "(one per optimisation level of fmugen's generated C; Pinocchio's library is the prebuilt "
        "libpinocchio_default either way, compiled by its packagers) on the task group `derivatives` "
        f"(bench/runtime/derivatives.hpp): every (function, implementation) timed in each of {args.rounds} rounds in a "
        f"shuffled order, one pass over {STATES} random states per round (short passes, so that few are "
        f"preempted on a shared machine; load average {load()} when it started); {args.runs} runs of each program, "
        "alternating; µs = median over runs of the median over rounds; ratio = fmugen / Pinocchio measured in "
        "the same process (median over the runs). fmugen's split functions (here both derivative functions) "
        "carry an AVX clone of each part, picked at load time (templates/dynamics_parts.c.j2): at gcc -O2 on "
        "this machine the AVX clones run.",
        "What each side computes. Pinocchio: `computeRNEADerivatives` (dtau/dq, dtau/dv, and M as a by-product), "
        "`computeABADerivatives` (it runs aba, then ddq/dq, ddq/dv and the upper triangle of M⁻¹), "
        "`computeJointTorqueRegressor` (n × 10 per body: m, mc, I about the joint frame; no rotor or friction "
        "columns); the armature (fmugen's rotor inertia) in M, no friction. fmugen: "
        "`inverse_dynamics_derivatives` (dtau/dq, dtau/dqd at fixed qdd), `forward_dynamics_derivatives` "
        "(forward dynamics by Cholesky of M, then dqdd/dx = −M⁻¹ dtau/dx at those qdd, and dqdd/du = M⁻¹, "
        "full n × n), both *with* the model's friction; `regressor` (10 columns per body in fmugen's order, "
        "then the drives' Fv and Fc columns) and `base_regressor` (its independent columns). Agreement, "
        "checked on all the timed states before timing: max over them of max|a − b| / max(1, max|b|) per "
        "matrix; fmugen's friction Jacobians (the difference of the symbolic build's dtau/dx at the default "
        "parameters and with the friction parameters zeroed) are added to Pinocchio's dtau/dx and taken out of "
        "fmugen's dqdd/dx (+ M⁻¹ F_x, Pinocchio at τ − f); the symbolic build with zeroed friction is also "
        "compared directly; Y against Pinocchio's regressor on the body columns; Yb against Y's independent "
        "columns.",
        "A floating base (anymal_b: tests/data/anymal_b.urdf; g1_floating: example-robot-data's "
        "g1_29dof_with_hand_rev_1_0.urdf, 43 joints; both read with `floating_base=True`): Pinocchio's model starts "
        "with a `JointModelFreeFlyer` carrying the base's body; each state's q has NQ entries with its quaternion "
        "(x y z w) drawn uniformly on the unit sphere, v, a and τ random as for the joints; fmugen's derivatives "
        "in q are in the tangent space (NV columns: the base's displacement in its own frame, then the joints; "
        "the C library's default), as Pinocchio's d/dq of integrate(q, dq), so every matrix is compared entry by "
        "entry as above; the regressors' bodies begin with the base's (Pinocchio's joint 1). Above 12 "
        "coordinates fmugen's FD derivatives factor M and solve by the loops of fmugen_linalg.h on M's tree "
        "pattern (`CConfig.unrolled_max`)."]
    for name in args.models:
        exes, model_file, ops = runtime.build(name, runtime.CACHE / "runtime" / name)
        runs = runtime.run(exes, model_file, args.runs, group="derivatives", states=STATES, rounds=args.rounds)
        for opt in runtime.OPTIMISATIONS:
            sections.append(f"### {name} ({models.source(models.load(name))}), {runtime.FLAGS[opt]}\n\n"
                            + table(runs[opt], ops))
            print(sections[-1], flush=True)
        sections.append(f"Operations (adds + muls after sharing), {name}:\n\n" + operations(name, ops))
        print(sections[-1], flush=True)
        # after each model (a long run that stops keeps the models it finished)
        results.write_section("derivatives", "## Runtime: derivatives and regressors vs Pinocchio's library "
                              "(bench/derivatives.py)\n\n" + "\n\n".join(sections))
    return 0


if __name__ == "__main__":
    sys.exit(main())
