"""The generated C of a floating base (NQ, NV, the compiled Library) and Library.integrate /
Library.difference, against Pinocchio's free-flyer model of the same URDF."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin

DATA = Path(__file__).resolve().parent.parent / "data"
TOL = 1e-9


def rel(a, b) -> float:
    """max|a - b| / max(1, max|b|)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


#: Compiling the quadruped's library takes most of this module's time: the full run only.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def quadruped(tmp_path_factory):
    path = DATA / "quadruped.urdf"
    dyn = fmugen.derive(fmugen.load_model(path, floating_base=True))
    lib = fmugen.compile_library(dyn, tmp_path_factory.mktemp("ff"))
    return lib, pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer()), dyn


def configurations(pm, n: int, seed: int):
    np.random.seed(seed)  # randomConfiguration draws from numpy's global generator
    return [pin.randomConfiguration(pm, -np.pi * np.ones(pm.nq), np.pi * np.ones(pm.nq)) for _ in range(n)]


def test_header_sizes(quadruped):
    lib, pm, dyn = quadruped
    lib.M(pin.neutral(pm))
    header = (lib.paths["mass_matrix"].parent / f"{dyn.name}_dynamics.h").read_text()
    NAME = dyn.name.upper()
    assert re.search(rf"#define {NAME}_NQ {pm.nq}\b", header) and re.search(rf"#define {NAME}_NV {pm.nv}\b", header)
    assert "quaternion stored x y z w" in header
    assert (lib.nq, lib.nv, lib.floating_base) == (pm.nq, pm.nv, True)


def test_library_agrees_with_pinocchio(quadruped):
    lib, pm, _ = quadruped
    data, rng = pm.createData(), np.random.default_rng(2)
    for q in configurations(pm, 6, 3):
        v, a, u = rng.uniform(-2, 2, pm.nv), rng.uniform(-3, 3, pm.nv), rng.uniform(-5, 5, pm.nv)
        M = pin.crba(pm, data, q)
        assert rel(lib.M(q), np.triu(M) + np.triu(M, 1).T) <= TOL
        assert rel(lib.g(q), pin.computeGeneralizedGravity(pm, data, q)) <= TOL
        assert rel(lib.c(q, v) + lib.g(q), pin.nonLinearEffects(pm, data, q, v)) <= TOL
        assert rel(lib.inverse_dynamics(q, v, a), pin.rnea(pm, data, q, v, a)) <= TOL
        assert rel(lib.forward_dynamics(q, v, u), pin.aba(pm, data, q, v, u)) <= TOL
        T, U = lib.energy(q, v)
        assert rel(T, pin.computeKineticEnergy(pm, data, q, v)) <= TOL
        assert rel(U, pin.computePotentialEnergy(pm, data, q)) <= TOL
        pin.computeJointJacobians(pm, data, q)
        pin.updateFramePlacements(pm, data)
        for name in ("base_link", "FL_contact", "BR_shank"):
            fid = pm.getFrameId(name)
            R, x = lib.frame_pose(q, name)
            assert rel(R, data.oMf[fid].rotation) <= TOL and rel(x, data.oMf[fid].translation) <= TOL
            J = pin.getFrameJacobian(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)
            assert rel(lib.frame_jacobian(q, name), np.vstack([J[3:], J[:3]])) <= TOL
    with pytest.raises(ValueError, match=f"q must have {pm.nq} entries"):
        lib.M(np.zeros(pm.nv))


def test_integrate_and_difference_as_pinocchio(quadruped):
    lib, pm, _ = quadruped
    rng = np.random.default_rng(5)
    qs = configurations(pm, 40, 6)
    for k, (q0, q1) in enumerate(zip(qs, qs[1:])):
        v = rng.uniform(-1, 1, pm.nv) * (1e-7 if k % 4 == 0 else 1)  # small angles: the series
        dt = 0.3
        mine, theirs = lib.integrate(q0, v, dt), pin.integrate(pm, q0, v * dt)
        sign = 1.0 if mine[3:7] @ theirs[3:7] >= 0 else -1.0  # q and -q: one rotation
        assert rel(mine[:3], theirs[:3]) <= TOL and rel(mine[3:7], sign * theirs[3:7]) <= TOL
        assert rel(mine[7:], theirs[7:]) <= TOL
        assert abs(np.linalg.norm(mine[3:7]) - 1) <= 1e-15 * 4
        assert rel(lib.difference(q0, q1), pin.difference(pm, q0, q1)) <= TOL
        assert rel(lib.difference(q0, mine), v * dt) <= TOL  # |omega dt| < pi: the inverse
