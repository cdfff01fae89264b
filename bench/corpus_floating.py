"""Every robot of example-robot-data with a floating root through fmugen as a floating base, compared with Pinocchio.

The legged robots, humanoids and aerial robots of the example-robot-data package (``FLOATING``:
the files whose root link moves freely; the arms, hands and wheeled bases are in bench/corpus.py
only) are loaded with ``floating_base=True``, derived, compiled into the C library and compared
at random states with ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())``: M (crba), g,
nle (c + g), rnea, aba, the frames' world placements and LOCAL_WORLD_ALIGNED Jacobians, the centre
of mass (``centerOfMass``), the centroidal momentum (``computeCentroidalMomentum``: linear, then
angular about the centre of mass, world axes, as ``Library.centroidal_momentum`` documents), the
forward-dynamics derivatives in the tangent space (``computeABADerivatives``: d qdd / dq, d qdd / dv,
d qdd / du), and integrate and difference (fmugen's :mod:`fmugen.derive.lie_group`). The error of a
quantity is ``max|a - b| / max(1, max|b|)``; the table gives the worst over states.

The states: the base anywhere in [-1, 1]^3 with a uniformly random unit quaternion, the joints
within their URDF limits ([-pi, pi] where there are none), v in [-2, 2] (the base's six entries
too), accelerations in [-3, 3], and generalized forces ``rnea + M w`` with w in [-1, 1].

As in bench/corpus.py: mimic joints are compared through the constant Jacobian G of the mimic map
(Pinocchio's model without mimic constraints, ``G^T M G``, ...); a robot whose M is singular
everywhere is rebuilt with the joints the error names locked, on both sides; and each robot is
compared twice, with Pinocchio's model of the file as written and of the file with the angles and
axes made exact as fmugen's reader makes them ("same numbers"), which isolates the algorithms.
aba's error is the forward error (it is the backward error, "FD", times up to cond M); so is that of
the ABA derivatives ("dABA", the worst of the three matrices), whose backward error ("dFD") is that of
M times each derivative against Pinocchio's RNEA derivatives at fmugen's qdd (``M dqdd/dq = -dtau/dq``,
``M dqdd/dv = -dtau/dv``, ``M dqdd/du = I``); a backward error is :func:`backward`'s. A robot with
mimic joints has no ABA derivatives of its own in Pinocchio: its reference is ``-M^-1 G^T dtau G``
from ``computeRNEADerivatives`` (and ``M^-1``).

Each robot runs in its own process (``--jobs`` at once); the table goes to stdout and to the
``corpus_floating`` section of bench/RESULTS.md.

    python bench/corpus_floating.py [--states 50] [--jobs 2] [--only NAME ...] [--json PATH]
        [--timeout SECONDS] [--rows PATH] [--render]

``--rows`` keeps the rows between runs (a run of some robots replaces theirs), so the block can be
filled one robot at a time on a busy machine; a file with no row is listed as not reached.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import results  # noqa: E402
from corpus import _zero_in_limits, exact_numbers_xml, locked_pinocchio, rel, sampling_box  # noqa: E402
from models import example_robot_data  # noqa: E402

#: The files of example-robot-data whose root link moves freely (legged, humanoid, aerial).
FLOATING = (
    "a1_description/urdf/a1.urdf", "alex_description/urdf/alex_nub_hands.urdf",
    "alex_description/urdf/alex_psyonic_hands.urdf", "alex_description/urdf/alex_sake_hands.urdf",
    "alexander_description/urdf/alexander_v1.lowerBodyOnly.urdf",
    "anymal_b_simple_description/robots/anymal.urdf", "anymal_b_simple_description/robots/anymal-kinova.urdf",
    "anymal_c_simple_description/urdf/anymal.urdf", "b1_description/urdf/b1.urdf", "b1_description/urdf/b1-z1.urdf",
    "bolt_description/robots/bolt.urdf", "borinot_description/urdf/borinot_flying_arm_2.urdf",
    "centauro_description/urdf/centauro.urdf", "g1_description/urdf/g1_29dof_rev_1_0.urdf",
    "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf", "go1_description/urdf/go1.urdf",
    "go2_description/urdf/go2.urdf", "hector_description/robots/quadrotor_base.urdf",
    "hextilt_description/urdf/hextilt_flying_arm_5.urdf", "human_description/robots/human.urdf",
    "hyq_description/robots/hyq_no_sensors.urdf", "icub_description/robots/icub.urdf",
    "icub_description/robots/icub_reduced.urdf", "iris_description/robots/iris.urdf",
    "iris_description/robots/iris_simple.urdf", "laikago_description/urdf/laikago.urdf",
    "quadruped_description/urdf/quadruped.urdf", "romeo_description/urdf/romeo.urdf",
    "romeo_description/urdf/romeo_laas_small.urdf", "romeo_description/urdf/romeo_small.urdf",
    "simple_humanoid_description/urdf/simple_humanoid.urdf",
    "simple_humanoid_description/urdf/simple_humanoid_classical.urdf", "solo_description/robots/solo.urdf",
    "solo_description/robots/solo12.urdf", "talos_data/robots/talos_full_v2.urdf",
    "talos_data/robots/talos_full_v2_box.urdf", "talos_data/robots/talos_reduced.urdf",
    "talos_data/robots/talos_reduced_box.urdf", "talos_data/robots/talos_reduced_corrected.urdf",
)
#: What the worst error is taken over (aba, dABA: forward errors; FD, dFD: backward errors of M qdd = u - nle
#: and M dqdd = -dtau, see backward).
QUANTITIES = ("M", "g", "nle", "rnea", "aba", "FD", "pose", "jacobian", "com", "momentum", "dABA", "dFD",
              "integrate", "difference")
#: The C functions compare calls, compiled (timed) before it: the derivatives apart (their build is the long one).
FUNCTIONS = ("mass_matrix", "gravity", "coriolis", "inverse_dynamics", "forward_dynamics", "frame_pose",
             "frame_jacobian", "center_of_mass", "centroidal_momentum")
DERIVATIVES = ("forward_dynamics_derivatives",)
TOLERANCE = 1e-9


# -- one robot, in its own process -----------------------------------------------------------
def backward(M, x, b) -> float:
    """The backward error of ``x`` in ``M x = b``: ``max|M x - b| / max(1, max|b|, max(|M| |x|))``
    (the residual against the size of the terms it is the sum of: round-off alone leaves it near
    n eps whatever cond M, where ``max|M x - b| / max(1, max|b|)`` grows with ``|M| |x|`` when M^-1
    is large, as ``M M^-1 = I`` does)."""
    import numpy as np

    M, x, b = (np.asarray(z, dtype=float) for z in (M, x, b))
    scale = max(1.0, float(np.max(np.abs(b))), float(np.max(np.abs(M) @ np.abs(x))))
    return float(np.max(np.abs(M @ x - b))) / scale


class Coordinates:
    """fmugen's floating-base coordinates in Pinocchio's model of the same file (mimic joints mapped)."""

    def __init__(self, fm, pm) -> None:
        import numpy as np

        by_name = {link.name: link for link in fm.links}
        self.pm, self.nv = pm, fm.nv
        self.G = np.zeros((pm.nv, fm.nv))  # Pinocchio's v = G fmugen's v
        self.G[:6, :6] = np.eye(6)
        self.joints = []  # (idx_q, idx_v, nq, coordinate, multiplier, offset)
        for name, joint in zip(pm.names[2:], pm.joints[2:]):
            link = by_name[name]
            c, m, o = 6 + link.coordinate, float(link.multiplier), float(link.joint_offset)
            self.G[joint.idx_v, c] = m
            self.joints.append((joint.idx_q, joint.idx_v, joint.nq, c, m, o))
        self.plain = np.array_equal(self.G, np.eye(pm.nv))

    def q(self, q):
        """Pinocchio's configuration of fmugen's ``q`` (a continuous joint: cos, sin)."""
        import numpy as np

        out = np.zeros(self.pm.nq)
        out[:7] = q[:7]
        for iq, _, nq, c, m, o in self.joints:
            x = m * q[c + 1] + o
            out[iq:iq + nq] = [x] if nq == 1 else [math.cos(x), math.sin(x)]
        return out

    def wrapped(self, v):
        """Pinocchio's velocity ``v`` with a continuous joint's entry in (-pi, pi] (its difference wraps)."""
        import numpy as np

        v = np.array(v, dtype=float)
        for _, iv, nq, *_ in self.joints:
            if nq == 2:
                v[iv] = math.remainder(v[iv], 2 * math.pi)
        return v


def compare(lib, fm, pm, states: int, seed: int = 0) -> dict[str, float]:
    """Worst relative error of each quantity over ``states`` random states, and (key ``cond``)
    the largest condition number of M among them."""
    import numpy as np
    import pinocchio as pin

    data, co = pm.createData(), Coordinates(fm, pm)
    G = co.G
    rng = np.random.default_rng(seed)
    lo, hi = sampling_box(fm)
    frames = [(name, pm.getFrameId(name, pin.BODY)) for name in lib.frame_names if pm.existFrame(name, pin.BODY)]
    worst = dict.fromkeys(QUANTITIES, 0.0)
    condition = 0.0

    def configuration():
        quat = rng.normal(size=4)
        return np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(lo, hi)])

    for _ in range(states):
        q = configuration()
        v, a = rng.uniform(-2, 2, fm.nv), rng.uniform(-3, 3, fm.nv)
        qp = co.q(q)
        Mf = pin.crba(pm, data, qp)
        M = G.T @ (np.triu(Mf) + np.triu(Mf, 1).T) @ G
        g = G.T @ pin.computeGeneralizedGravity(pm, data, qp)
        nle = G.T @ pin.nonLinearEffects(pm, data, qp, G @ v)
        tau = G.T @ pin.rnea(pm, data, qp, G @ v, G @ a)
        u = tau + M @ rng.uniform(-1, 1, fm.nv)
        fd = pin.aba(pm, data, qp, v, u).copy() if co.plain else np.linalg.solve(M, u - nle)
        fd_lib = lib.forward_dynamics(q, v, u)
        found = {"M": rel(lib.M(q), M), "g": rel(lib.g(q), g), "nle": rel(lib.c(q, v) + lib.g(q), nle),
                 "rnea": rel(lib.inverse_dynamics(q, v, a), tau), "aba": rel(fd_lib, fd),
                 "FD": backward(M, fd_lib, u - nle)}
        found["com"] = rel(lib.center_of_mass(q), pin.centerOfMass(pm, data, qp))
        hg = pin.computeCentroidalMomentum(pm, data, qp, G @ v).vector
        found["momentum"] = rel(lib.centroidal_momentum(q, v), hg)
        # the derivatives: Pinocchio's RNEA derivatives at fmugen's qdd (G maps tangents as velocities)
        dtau = [G.T @ d.copy() @ G for d in pin.computeRNEADerivatives(pm, data, qp, G @ v, G @ fd_lib)[:2]]
        if co.plain:  # (Pinocchio returns views of its data: copied before the next call)
            ref = [d.copy() for d in pin.computeABADerivatives(pm, data, qp, v, u)]
        else:
            Minv = np.linalg.inv(M)
            ref = [-Minv @ dtau[0], -Minv @ dtau[1], Minv]
        derivs = lib.forward_dynamics_derivatives(q, v, u)
        found["dABA"] = max(rel(x, r) for x, r in zip(derivs, ref))
        found["dFD"] = max(backward(M, derivs[0], -dtau[0]), backward(M, derivs[1], -dtau[1]),
                           backward(M, derivs[2], np.eye(fm.nv)))
        pin.computeJointJacobians(pm, data, qp)
        pin.updateFramePlacements(pm, data)
        pose = jac = 0.0
        for name, fid in frames:
            R, x = lib.frame_pose(q, name)
            pose = max(pose, rel(R, data.oMf[fid].rotation), rel(x, data.oMf[fid].translation))
            J = pin.getFrameJacobian(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)
            jac = max(jac, rel(lib.frame_jacobian(q, name), np.vstack([J[3:], J[:3]]) @ G))
        q1 = configuration()
        mine, theirs = co.q(lib.integrate(q, v, 0.1)), pin.integrate(pm, qp, G @ v * 0.1)
        if mine[3:7] @ theirs[3:7] < 0:  # q and -q: one rotation
            mine[3:7] = -mine[3:7]
        found.update(pose=pose, jacobian=jac, integrate=rel(mine, theirs),
                     difference=rel(co.wrapped(G @ lib.difference(q, q1)),
                                    co.wrapped(pin.difference(pm, qp, co.q(q1)))))
        for key, value in found.items():
            worst[key] = max(worst[key], value if math.isfinite(value) else math.inf)
        condition = max(condition, float(np.linalg.cond(M)))
    return {**worst, "cond": condition, "frames": len(frames)}


def run_one(path: Path, states: int) -> dict:
    """Everything about one URDF, as a JSON-able dict."""
    import fmugen
    import pinocchio as pin

    row: dict = {"robot": path.stem, "file": str(path)}
    short = str(path) + ": "
    try:
        pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        row["pin_nv"] = pm.nv
    except Exception as exc:  # noqa: BLE001 - Pinocchio raises plain exceptions
        pm, row["pin_error"] = None, str(exc).splitlines()[0]
    lock: dict[str, float] = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", fmugen.FmugenWarning)
        while True:
            try:
                fm = fmugen.load_model(path, floating_base=True, friction=False, **({"lock": lock} if lock else {}))
            except fmugen.FmugenError as exc:
                row["error"] = str(exc).replace(short, "")
                return row
            row["dof"], row["mimic"] = fm.dof, len(fm.links) - fm.dof
            start = time.perf_counter()
            dyn = fmugen.derive(fm)
            row["derive_s"] = time.perf_counter() - start
            try:
                with tempfile.TemporaryDirectory() as folder:
                    start = time.perf_counter()
                    lib = fmugen.compile_library(dyn, folder, functions=FUNCTIONS)
                    row["compile_s"] = time.perf_counter() - start
                    lib.compile(DERIVATIVES)
                    row["derivatives_s"] = time.perf_counter() - start - row["compile_s"]
                    if pm is not None:
                        reference = locked_pinocchio(pm, path, lock) if lock else pm
                        row["errors"] = compare(lib, fm, reference, states)
                        exact = pin.buildModelFromXML(exact_numbers_xml(path), pin.JointModelFreeFlyer())
                        exact = locked_pinocchio(exact, path, lock) if lock else exact
                        row["exact_errors"] = compare(lib, fm, exact, states)
            except fmugen.DerivationError as exc:
                joints = getattr(exc, "joints", ())
                if not joints or set(joints) & set(lock):
                    row["error"] = str(exc).replace(short, "")
                    break
                row["singular"] = str(exc).replace(short, "")
                lock.update(_zero_in_limits(fm, joints))
                row["locked"] = dict(lock)
                continue
            except fmugen.FmugenError as exc:
                row["error"] = str(exc).replace(short, "")
            break
    row["warnings"] = len({str(w.message) for w in caught if issubclass(w.category, fmugen.FmugenWarning)})
    return row


# -- the table -------------------------------------------------------------------------------
def _worst(errors: dict) -> str:
    key = max(QUANTITIES, key=errors.get)
    return f"{errors[key]:.1e} ({key})"


def _name(file: str) -> str:
    return f"{Path(file).parent.parent.name.removesuffix('_description')}/{Path(file).name}"


def render(rows: list[dict], states: int) -> str:
    lines = []
    for r in rows:
        name = _name(r["file"]) + (f" ({r['states']} states)" if r.get("states", states) != states else "")
        if "errors" not in r:
            reason = ("not reached: " + r["not_reached"]) if "not_reached" in r else \
                "no: " + r.get("error", r.get("pin_error", "?"))
            lines.append([name, str(r.get("dof", "-")), "-", "-", reason] + ["-"] * 4)
            continue
        joints = f"{r['dof']}" + (f" (+{r['mimic']} mimic)" if r["mimic"] else "")
        if r.get("locked"):
            joints += " (locked: " + ", ".join(f"{k}={v:g}" for k, v in r["locked"].items()) + ")"
        e = r["exact_errors"]
        groups = [max(e[k] for k in ("M", "g", "nle", "rnea", "FD", "dFD")), e["aba"], e["dABA"], e["pose"],
                  e["jacobian"], e["com"], e["momentum"], max(e["integrate"], e["difference"])]
        lines.append([name, joints, f"{r['derive_s']:.1f}", f"{r['compile_s']:.0f} + {r['derivatives_s']:.0f}",
                      _worst(r["errors"]), _worst(e), " / ".join(f"{x:.0e}" for x in groups), str(e["frames"]),
                      f"{r['errors']['cond']:.0e}"])
    loaded = [r for r in rows if "errors" in r]
    missing = [_name(r["file"]) for r in rows if "not_reached" in r]

    def agrees(errors: dict) -> bool:
        return max(errors[k] for k in QUANTITIES) <= TOLERANCE

    def conditioned(errors: dict) -> bool:  # every quantity but the two forward errors within the tolerance
        return max(errors[k] for k in QUANTITIES if k not in ("aba", "dABA")) <= TOLERANCE

    agreed = [r for r in loaded if agrees(r["errors"])]
    exact = [r for r in loaded if agrees(r["exact_errors"])]
    worst = {k: max(((r["exact_errors"][k], _name(r["file"])) for r in loaded), default=(0.0, "-"))
             for k in QUANTITIES}
    backward = [_name(r["file"]) for r in loaded if not agrees(r["exact_errors"]) and conditioned(r["exact_errors"])]
    head = "\n".join([
        "## Corpus, floating base: example-robot-data's free roots through fmugen vs Pinocchio's free-flyer "
        "(bench/corpus_floating.py)",
        "",
        f"{results.machine()}. The {len(rows)} `.urdf` files of example-robot-data 6.0.0 whose root link moves "
        "freely (legged robots, humanoids, aerial robots), loaded with `floating_base=True`, friction off, "
        "against `pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())`; "
        f"{states} random states per robot unless said (base position in [-1, 1]^3, a uniformly random unit "
        "quaternion, the joints within their URDF limits, v in [-2, 2], accelerations in [-3, 3]); derive, and "
        "build (generate + gcc -O2) of the library's functions + of its forward-dynamics derivatives, in seconds, "
        "on a machine shared with other jobs (run one robot at a time under `nice`).",
        "",
        "- *worst error*: the largest over M (crba), g, nle (c + g), rnea, aba (forward error), FD (backward "
        "error of fmugen's qdd in M qdd = u - nle: max|M qdd - b| / max(1, max|b|, max(|M| |qdd|))), the "
        "frames' world placements and LOCAL_WORLD_ALIGNED Jacobians, the centre of mass (`centerOfMass`), the "
        "centroidal momentum (`computeCentroidalMomentum`, "
        "linear then angular about the centre of mass, world axes), dABA (forward error of d qdd / dq, dv, du in "
        "the tangent space against `computeABADerivatives`), dFD (their backward error, as FD's, in "
        "M dqdd/dq = -dtau/dq, M dqdd/dv = -dtau/dv, M dqdd/du = I, dtau of `computeRNEADerivatives` at fmugen's "
        "qdd), integrate (dt = 0.1) and difference, of "
        "max|a - b| / max(1, max|b|).",
        "- *as written*: against Pinocchio's model of the file; *same numbers*: of the file with the angles within "
        "1e-9 of k pi/2 and the axis components within 1e-12 of 0 or +-1 made exact, as fmugen's reader makes "
        "them; the per-group column is of the same numbers: dynamics (M, g, nle, rnea, FD, dFD) / aba / dABA / "
        "pose / Jacobian / com / momentum / integrate+difference.",
        "- Mimic joints: Pinocchio's model without mimic constraints, projected on fmugen's coordinates "
        "(G^T M G, ...; dABA from `computeRNEADerivatives`). *locked*: M was singular everywhere, so the joints "
        "the error names were locked on both sides. *cond M*: the largest condition number of M among the "
        "states (the forward errors of aba and dABA are up to that times the backward errors).",
        "",
        f"**{len(loaded)} of {len(rows)} files load, build and were compared; {len(agreed)} agree to "
        f"{TOLERANCE:g} in every quantity as written, {len(exact)} with the same numbers"
        + (f"; {', '.join(backward)}: every quantity but the forward errors of aba and dABA (M ill-conditioned: "
           "see cond M)" if backward else "")
        + (f". Not reached: {', '.join(missing)}" if missing else "") + ".**",
        "",
        "Worst of each quantity over the robots compared (same numbers): " + "; ".join(
            f"{k} {worst[k][0]:.0e} ({worst[k][1]})" for k in QUANTITIES) + ".",
        "", ""])
    return head + results.table(["robot", "joints", "derive s", "build s", "worst error (as written)",
                                 "worst error (same numbers)", "dyn / aba / dABA / pose / J / com / hg / lie",
                                 "frames", "cond M"], lines)


def _relative(file: str) -> str:
    """A robot's file as FLOATING names it (its path under robots/)."""
    return str(Path(*Path(file).parts[-3:]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=50)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", nargs="*", default=None, help="file paths under robots/ or stems to run (default: all)")
    parser.add_argument("--timeout", type=float, default=None,
                        help="seconds a robot may take; one slower is recorded as not reached")
    parser.add_argument("--rows", type=Path, default=None,
                        help="a JSON file of rows kept between runs: this run's replace theirs, the block is "
                             "written from all of them (the files without a row: not reached)")
    parser.add_argument("--render", action="store_true", help="run nothing: write the block from --rows")
    parser.add_argument("--one", type=Path, help=argparse.SUPPRESS)  # the worker
    parser.add_argument("--no-write", action="store_true", help="print the table only")
    parser.add_argument("--json", type=Path, help="also write this run's rows to this file")
    args = parser.parse_args(argv)
    if args.one is not None:
        row = run_one(args.one, args.states)
        print(json.dumps({**row, "states": args.states}))
        return 0
    folder = example_robot_data()
    names = [f for f in FLOATING if not args.only or f in args.only or Path(f).stem in args.only]

    def worker(name: str) -> dict:
        path = folder / name
        cmd = [sys.executable, __file__, "--one", str(path), "--states", str(args.states)]
        start = time.perf_counter()
        # a session of its own, so that a timeout ends the worker and the compilers it started
        child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 start_new_session=True)
        try:
            out, err = child.communicate(timeout=args.timeout)
        except subprocess.TimeoutExpired:
            os.killpg(child.pid, signal.SIGKILL)
            child.communicate()
            reason = f"over {args.timeout:.0f} s (derive, build and compare)"
            print(f"{name}: {reason}", file=sys.stderr, flush=True)
            return {"robot": path.stem, "file": str(path), "not_reached": reason}
        if child.returncode != 0 or not out.strip():
            tail = (err.strip().splitlines() or ["no output"])[-1]
            return {"robot": path.stem, "file": str(path), "error": f"crashed: {tail}"}
        row = json.loads(out.strip().splitlines()[-1])
        row["seconds"] = time.perf_counter() - start
        print(f"{name}: {row.get('error') or row.get('exact_errors')}", file=sys.stderr, flush=True)
        return row

    rows = []
    if not args.render:
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            rows = list(pool.map(worker, names))
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    if args.rows is not None:
        kept = {_relative(r["file"]): r for r in json.loads(args.rows.read_text())} if args.rows.exists() else {}
        kept.update({_relative(r["file"]): r for r in rows})
        args.rows.write_text(json.dumps([kept[f] for f in FLOATING if f in kept], indent=1) + "\n")
        rows = [kept.get(f) or {"robot": Path(f).stem, "file": f, "not_reached": "not run"} for f in FLOATING]
    text = render(rows, args.states)
    print(text)
    if not args.no_write and (args.rows is not None or not args.only):
        results.write_section("corpus_floating", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
