"""Every URDF of example-robot-data through fmugen, compared with Pinocchio.

For each ``.urdf`` of the example-robot-data package (the bench extra installs it): load it as
a fixed-base robot (the root link is the base, also for quadrupeds and humanoids, as
``pin.buildModelFromUrdf`` without a root joint does), derive, check M, compile the C library
and compare at random states with Pinocchio: M (crba), S (computeCoriolisMatrix), g, inverse
dynamics (rnea), forward dynamics (aba), T and U. The error of a quantity is the tests' relative
error ``max|a - b| / max(1, max|b|)``; the table gives the worst over quantities and states.

Mimic joints: fmugen eliminates them (``x = multiplier q + offset``), Pinocchio's algorithms do
not accept mimic models, so Pinocchio's model is the one without mimic constraints and its
results are projected on fmugen's coordinates with the constant Jacobian G of the mimic map:
``G^T M G``, ``G^T C(x, G qd) G``, ``G^T g``, ``G^T rnea(x, G qd, G qdd)``, forward dynamics from
those (the Christoffel symbols transform as a tensor under a linear map, so the projected C is
the reduced model's Christoffel-consistent S).

A robot whose M is singular everywhere (fmugen's build-time check: joints that drive no inertia,
e.g. a hand whose fingers have none) is built again with those joints locked at 0 (moved into
their limits), as the error suggests, and compared with Pinocchio's reduced model; the table
says which joints were locked.

fmugen makes angles within 1e-9 of k pi/2 and axis components within 1e-12 of 0 or +-1 exact
(a file's 1.57079632679 is pi/2); that alone moves M by up to ~1e-11 on some files, and forward
dynamics by that times the condition number of M. So each robot is compared twice: with
Pinocchio's model of the file as written, and of the file with the same numbers made exact
("same numbers"), which isolates the algorithms.

Each robot runs in its own process (``--jobs`` at once); the table goes to stdout and to the
``corpus`` section of bench/RESULTS.md.

    python bench/corpus.py [--states 20] [--jobs 2] [--only NAME ...] [--robots DIR] [--json PATH]
"""
from __future__ import annotations

import argparse
import json
import math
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
from models import example_robot_data  # noqa: E402

#: What the worst error is taken over. FD is forward dynamics' backward error: fmugen's qdd put
#: into Pinocchio's equations, |M qdd + c + g - u|; its forward error against aba ("FD forward")
#: is listed apart, since it is the backward error times up to cond(M) (1e10 for icub's neck).
QUANTITIES = ("M", "S", "g", "ID", "FD", "T", "U")
TOLERANCE = 1e-9


# -- one robot, in its own process -----------------------------------------------------------
def pin_configuration(model, x):
    """Pinocchio's configuration of the joint values ``x`` (continuous joints: cos, sin)."""
    import numpy as np

    q = np.zeros(model.nq)
    for k, joint in enumerate(model.joints[1:]):
        if joint.nq == 1:
            q[joint.idx_q] = x[k]
        else:
            q[joint.idx_q:joint.idx_q + 2] = math.cos(x[k]), math.sin(x[k])
    return q


def mimic_map(fm, pm):
    """``(G, offset)`` with Pinocchio's joint values ``x = G q + offset`` for fmugen's ``q``."""
    import numpy as np

    by_name = {link.name: link for link in fm.links}
    G, offset = np.zeros((pm.nv, fm.dof)), np.zeros(pm.nv)
    for k, name in enumerate(pm.names[1:]):
        link = by_name[name]
        G[k, link.coordinate], offset[k] = float(link.multiplier), float(link.joint_offset)
    return G, offset


def sampling_box(fm):
    """Per coordinate the URDF position limits where they are an interval, else [-pi, pi] or [-1, 1]."""
    import numpy as np

    lo, hi = np.empty(fm.dof), np.empty(fm.dof)
    for i, c in enumerate(fm.coordinates):
        if c.limits is not None and c.limits.bounded:
            lo[i], hi[i] = c.limits.lower, c.limits.upper
        else:
            lo[i], hi[i] = (-math.pi, math.pi) if c.kind == "revolute" else (-1.0, 1.0)
    return lo, hi


def rel(a, b) -> float:
    import numpy as np

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def compare(lib, fm, pm, states: int, seed: int = 0) -> dict[str, float]:
    """Worst relative error of each quantity over ``states`` random states, and (key ``cond``)
    the largest condition number of M among them: forward dynamics loses that factor."""
    import numpy as np
    import pinocchio as pin

    data = pm.createData()
    G, offset = mimic_map(fm, pm)
    plain = np.array_equal(G, np.eye(pm.nv)) and not offset.any()
    rng = np.random.default_rng(seed)
    lo, hi = sampling_box(fm)
    worst = dict.fromkeys(QUANTITIES + ("FD forward",), 0.0)
    condition = 0.0
    for _ in range(states):
        x, qd, qdd = rng.uniform(lo, hi), rng.uniform(-2, 2, fm.dof), rng.uniform(-3, 3, fm.dof)
        q = pin_configuration(pm, G @ x + offset)
        vd, ad = G @ qd, G @ qdd
        Mf = pin.crba(pm, data, q)
        Mf = np.triu(Mf) + np.triu(Mf, 1).T
        M = G.T @ Mf @ G
        g = G.T @ pin.computeGeneralizedGravity(pm, data, q)
        S = G.T @ pin.computeCoriolisMatrix(pm, data, q, vd) @ G
        tau = G.T @ pin.rnea(pm, data, q, vd, ad)
        u = tau + M @ rng.uniform(-1, 1, fm.dof)
        bias = G.T @ pin.rnea(pm, data, q, vd, np.zeros(pm.nv))  # c + g
        fd = pin.aba(pm, data, q, qd, u).copy() if plain else np.linalg.solve(M, u - bias)
        fd_lib = lib.forward_dynamics(x, qd, u)
        T, U = lib.energy(x, qd)
        found = {
            "M": rel(lib.M(x), M), "S": rel(lib.S(x, qd), S), "g": rel(lib.g(x), g),
            "ID": rel(lib.inverse_dynamics(x, qd, qdd), tau), "FD": rel(M @ fd_lib, u - bias),
            "FD forward": rel(fd_lib, fd),
            "T": rel(T, pin.computeKineticEnergy(pm, data, q, vd)),
            "U": rel(U, pin.computePotentialEnergy(pm, data, q)),
        }
        for key, value in found.items():
            worst[key] = max(worst[key], value if math.isfinite(value) else math.inf)
        condition = max(condition, float(np.linalg.cond(M)))
    return {**worst, "cond": condition}


def exact_numbers_xml(path: Path) -> str:
    """The URDF's text with the origin angles and joint axes made exact as fmugen's reader does."""
    import xml.etree.ElementTree as ET

    import numpy as np

    def angle(x: float) -> float:
        k = round(x / (math.pi / 2))
        return k * math.pi / 2 if abs(x - k * math.pi / 2) <= 1e-9 else x

    robot = ET.parse(path).getroot()
    origins = [e.find("origin") for e in robot.findall("joint")]
    origins += [i.find("origin") for l in robot.findall("link") for i in l.findall("inertial")]
    for origin in origins:
        if origin is not None and origin.get("rpy"):
            origin.set("rpy", " ".join(repr(angle(float(v))) for v in origin.get("rpy").split()))
    for joint in robot.findall("joint"):
        axis = joint.find("axis")
        if axis is not None and axis.get("xyz"):
            v = np.array([float(c) for c in axis.get("xyz").split()])
            v = v / np.linalg.norm(v)
            v = np.where(np.abs(v) <= 1e-12, 0.0, np.where(np.abs(np.abs(v) - 1) <= 1e-12, np.sign(v), v))
            axis.set("xyz", " ".join(repr(float(c)) for c in v))
    return ET.tostring(robot, encoding="unicode")


def locked_pinocchio(pm, path: Path, lock: dict[str, float]):
    """Pinocchio's model with the joints of ``lock`` locked, and the joints that mimic them
    (transitively) at ``multiplier * value + offset``."""
    import xml.etree.ElementTree as ET

    import pinocchio as pin

    mimics = {}
    for joint in ET.parse(path).getroot().findall("joint"):
        tag = joint.find("mimic")
        if tag is not None and joint.get("type") != "fixed":
            mimics[joint.get("name")] = (tag.get("joint"), float(tag.get("multiplier", 1)), float(tag.get("offset", 0)))
    values = dict(lock)
    while True:
        more = {name: m * values[target] + o for name, (target, m, o) in mimics.items()
                if target in values and name not in values}
        if not more:
            break
        values.update(more)
    q_ref = pin.neutral(pm)
    ids = sorted(pm.getJointId(name) for name in values)
    for name, value in values.items():
        joint = pm.joints[pm.getJointId(name)]
        if joint.nq == 1:
            q_ref[joint.idx_q] = value
        else:
            q_ref[joint.idx_q:joint.idx_q + 2] = math.cos(value), math.sin(value)
    return pin.buildReducedModel(pm, ids, q_ref)


def _zero_in_limits(fm, joints: tuple[str, ...]) -> dict[str, float]:
    """0 for each joint, moved into its URDF position limits."""
    out = {}
    for c in fm.coordinates:
        if c.name in joints:
            bounded = c.limits is not None and c.limits.bounded
            out[c.name] = min(max(0.0, c.limits.lower), c.limits.upper) if bounded else 0.0
    return out


def run_one(path: Path, states: int) -> dict:
    """Everything about one URDF, as a JSON-able dict."""
    import fmugen
    import pinocchio as pin

    row: dict = {"robot": path.stem, "file": str(path)}
    short = str(path) + ": "
    try:
        pm = pin.buildModelFromUrdf(str(path))
        row["pin_nv"] = pm.nv
    except Exception as exc:  # noqa: BLE001 - Pinocchio raises plain exceptions
        pm, row["pin_error"] = None, str(exc).splitlines()[0]
    lock: dict[str, float] = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", fmugen.FmugenWarning)
        while True:
            try:
                fm = fmugen.load_model(path, friction=False, **({"lock": lock} if lock else {}))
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
                    lib = fmugen.compile_library(dyn, folder)
                    row["compile_s"] = time.perf_counter() - start
                    if pm is not None:
                        reference = locked_pinocchio(pm, path, lock) if lock else pm
                        row["errors"] = compare(lib, fm, reference, states)
                        exact = pin.buildModelFromXML(exact_numbers_xml(path))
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
    row["warnings"] = sorted({str(w.message).replace(short, "") for w in caught
                              if issubclass(w.category, fmugen.FmugenWarning)})
    return row


# -- the table -------------------------------------------------------------------------------
def _kinds(lines: list[str]) -> str:
    """A short summary of the warnings: count per kind."""
    kinds: dict[str, int] = {}
    for line in lines:
        kind = ("not PSD" if "semi-definite" in line else "triangle" if "triangle" in line
                else "mimic on fixed" if "does not move" in line else "mimic target missing"
                if "does not exist" in line else "M singular somewhere" if "M is not positive" in line
                else "other")
        kinds[kind] = kinds.get(kind, 0) + 1
    return ", ".join(f"{n} {k}" for k, n in kinds.items()) or "-"


def render(rows: list[dict], states: int) -> str:
    lines = []
    for r in rows:
        name = f"{Path(r['file']).parent.parent.name}/{Path(r['file']).name}"
        if "error" in r and "dof" not in r:
            pinocchio = (f"Pinocchio: {r['pin_nv']} joints" if "pin_nv" in r
                         else "Pinocchio refuses it too")
            lines.append([name, "-", f"no: {r['error']} ({pinocchio})", "-", "-", "-", "-", "-", "-", "-"])
            continue
        joints = f"{r['dof']}" + (f" (+{r['mimic']} mimic)" if r["mimic"] else "")
        if r.get("locked"):
            joints += " (locked: " + ", ".join(f"{k}={v:g}" for k, v in r["locked"].items()) + ")"
        worst = []
        for errors in (r.get("errors"), r.get("exact_errors")):
            if "error" in r:
                worst.append("build: " + r["error"])
            elif errors is None:
                worst.append("Pinocchio refuses: " + r.get("pin_error", "?"))
            else:
                errors = {k: v for k, v in errors.items() if k in QUANTITIES}
                key = max(errors, key=errors.get)
                worst.append(f"{errors[key]:.1e} ({key})")
        cond = r.get("errors", {}).get("cond")
        forward = r.get("exact_errors", {}).get("FD forward")
        lines.append([name, joints, "yes", _kinds(r.get("warnings", [])), f"{r['derive_s']:.2f}",
                      f"{r['compile_s']:.2f}" if "compile_s" in r else "-", *worst,
                      f"{forward:.1e}" if forward is not None else "-", f"{cond:.0e}" if cond else "-"])
    loaded = [r for r in rows if "dof" in r]
    def agrees(errors: dict | None) -> bool:
        return bool(errors) and max(errors[k] for k in QUANTITIES) <= TOLERANCE

    agreed = [r for r in loaded if agrees(r.get("errors"))]
    exact = [r for r in loaded if agrees(r.get("exact_errors"))]
    head = "\n".join([
        "## Corpus: example-robot-data through fmugen vs Pinocchio (bench/corpus.py)",
        "",
        f"{results.machine()}. Every `.urdf` of example-robot-data 6.0.0, loaded as a fixed-base "
        "robot (the root link is the base, also for quadrupeds and humanoids), friction off; "
        f"{states} random states per robot (positions within the URDF limits, qd in [-2, 2], "
        "qdd in [-3, 3]); derive and compile in seconds (compile: gcc -O2 of the C library, "
        "on a machine shared with other jobs).",
        "",
        "- *worst error*: the largest over M, S (vs computeCoriolisMatrix), g, ID (rnea), FD, T and "
        "U of max|a - b| / max(1, max|b|); FD is the backward error, fmugen's qdd put into "
        "Pinocchio's M qdd + c + g = u.",
        "- *as written*: against Pinocchio's model of the file; *same numbers*: of the file with the "
        "angles within 1e-9 of k pi/2 and the axis components within 1e-12 of 0 or +-1 made exact, "
        "as fmugen's reader makes them (a file's 1.57079632679 is pi/2).",
        "- *FD forward error*: fmugen's qdd against aba (same numbers); it is the backward error "
        "times up to *cond M*, the largest condition number of M among the states.",
        "- Mimic joints: Pinocchio's model without mimic constraints, projected on fmugen's "
        "coordinates (G^T M G, ...). *locked*: M was singular everywhere (fmugen's build-time "
        "error), so the robot was rebuilt with the joints the error names locked, on both sides.",
        "",
        f"**{len(loaded)} of {len(rows)} files load; {len(agreed)} agree to {TOLERANCE:g} as written, "
        f"{len(exact)} with the same numbers.**",
        "", ""])
    return head + results.table(["robot", "joints", "loads", "warnings", "derive s", "compile s",
                                 "worst error (as written)", "worst error (same numbers)",
                                 "FD forward error (same numbers)", "cond M"], lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", nargs="*", default=None, help="file stems to run (default: all)")
    parser.add_argument("--robots", type=Path, default=None, help="robots folder (default: the package's)")
    parser.add_argument("--one", type=Path, help=argparse.SUPPRESS)  # the worker
    parser.add_argument("--no-write", action="store_true", help="print the table only")
    parser.add_argument("--json", type=Path, help="also write every row (warnings in full) to this file")
    args = parser.parse_args(argv)
    if args.one is not None:
        print(json.dumps(run_one(args.one, args.states)))
        return 0
    folder = args.robots or example_robot_data()
    paths = sorted(folder.rglob("*.urdf"), key=lambda p: (p.parent.parent.name, p.name))
    if args.only:
        paths = [p for p in paths if p.stem in args.only]

    def worker(path: Path) -> dict:
        cmd = [sys.executable, __file__, "--one", str(path), "--states", str(args.states)]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0 or not done.stdout.strip():
            tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
            return {"robot": path.stem, "file": str(path), "error": f"crashed: {tail}"}
        row = json.loads(done.stdout.strip().splitlines()[-1])
        print(f"{path.parent.parent.name}/{path.name}: {row.get('error') or row.get('errors')}",
              file=sys.stderr, flush=True)
        return row

    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(worker, paths))
    text = render(rows, args.states)
    print(text)
    if not args.no_write and not args.only:
        results.write_section("corpus", text)
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
