"""Two published quadrupeds as floating bases (example-robot-data's Solo-12 and Go1, copied into
tests/data), compiled into the Library and compared with Pinocchio's free-flyer model of the same
URDF at random states: M, g, nle, rnea, aba, every frame's world placement and LOCAL_WORLD_ALIGNED
Jacobian, integrate and difference (bench/corpus_floating.py does the same for every floating robot
of example-robot-data)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin, rel

DATA = Path(__file__).resolve().parent.parent / "data"
TOL = 1e-9

#: A compile of each robot's library: the full run only.
pytestmark = pytest.mark.slow


def states(pm, n: int, seed: int):
    """``n`` states: the base in [-1, 1]^3, a uniformly random unit quaternion, the joints within
    their URDF limits; v in [-2, 2], accelerations in [-3, 3], generalized forces in [-5, 5]."""
    rng = np.random.default_rng(seed)
    lo, hi = pm.lowerPositionLimit[7:], pm.upperPositionLimit[7:]
    for _ in range(n):
        quat = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(lo, hi)])
        yield q, rng.uniform(-2, 2, pm.nv), rng.uniform(-3, 3, pm.nv), rng.uniform(-5, 5, pm.nv)


@pytest.mark.parametrize("robot", ["solo12", "go1"])
def test_legged_robot_agrees_with_pinocchio(robot, tmp_path):
    path = DATA / f"{robot}.urdf"
    model = fmugen.load_model(path, floating_base=True, friction=False)
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    assert (model.nq, model.nv) == (pm.nq, pm.nv) and model.joint_names == tuple(pm.names[2:])
    assert all(j.nq == 1 for j in pm.joints[2:])  # every joint bounded: q maps one to one
    lib = fmugen.compile_library(fmugen.derive(model), tmp_path)
    frames = [name for name in lib.frame_names if pm.existFrame(name, pin.BODY)]
    assert len(frames) >= 13  # the base, the legs' links and the feet
    data, worst = pm.createData(), {}
    rng = np.random.default_rng(1)
    for q, v, a, u in states(pm, 10, 0):
        M = pin.crba(pm, data, q)
        found = {"M": rel(lib.M(q), np.triu(M) + np.triu(M, 1).T),
                 "g": rel(lib.g(q), pin.computeGeneralizedGravity(pm, data, q)),
                 "nle": rel(lib.c(q, v) + lib.g(q), pin.nonLinearEffects(pm, data, q, v)),
                 "rnea": rel(lib.inverse_dynamics(q, v, a), pin.rnea(pm, data, q, v, a)),
                 "aba": rel(lib.forward_dynamics(q, v, u), pin.aba(pm, data, q, v, u))}
        pin.computeJointJacobians(pm, data, q)
        pin.updateFramePlacements(pm, data)
        for name in frames:
            fid = pm.getFrameId(name, pin.BODY)
            R, x = lib.frame_pose(q, name)
            J = pin.getFrameJacobian(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)
            found[f"pose {name}"] = max(rel(R, data.oMf[fid].rotation), rel(x, data.oMf[fid].translation))
            found[f"Jacobian {name}"] = rel(lib.frame_jacobian(q, name), np.vstack([J[3:], J[:3]]))
        q1, w = next(states(pm, 1, int(rng.integers(1 << 30))))[0], rng.uniform(-2, 2, pm.nv)
        mine, theirs = lib.integrate(q, w, 0.1), pin.integrate(pm, q, w * 0.1)
        sign = 1.0 if mine[3:7] @ theirs[3:7] >= 0 else -1.0  # q and -q: one rotation
        found["integrate"] = rel(np.concatenate([mine[:3], sign * mine[3:7], mine[7:]]), theirs)
        found["difference"] = rel(lib.difference(q, q1), pin.difference(pm, q, q1))
        for key, value in found.items():
            worst[key] = max(worst.get(key, 0.0), value)
    bad = {k: v for k, v in worst.items() if not v <= TOL}
    assert not bad, bad
