"""A floating base's exact derivatives in the tangent space against Pinocchio's free-flyer:
``computeRNEADerivatives`` and ``computeABADerivatives`` (d/dq in the tangent space: the base's
displacement in its own frame, then the joints; d/dv; d/dtau), through the generated C of
:func:`fmugen.compile_library`, on random states (random unit quaternions, velocities,
accelerations and torques), and the energy gradients against central differences along
``pinocchio.integrate``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin, quick_first, rel
from fmugen.errors import FmugenError

DATA = Path(__file__).resolve().parent.parent / "data"
TOL = 1e-9


def _built(tmp_path_factory, name: str):
    import warnings

    path = DATA / f"{name}.urdf"
    with warnings.catch_warnings():  # (anymal_b's base inertia: a warning of the loader, not ours)
        warnings.simplefilter("ignore")
        dyn = fmugen.derive(fmugen.load_model(path, floating_base=True))
    lib = fmugen.compile_library(dyn, tmp_path_factory.mktemp(f"ffd_{name}"))
    return lib, pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())


def states(pm, count: int, seed: int):
    """(q, v, a, tau): random unit quaternions (Pinocchio's x y z w), joints, velocities."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        quat = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(-np.pi, np.pi, pm.nq - 7)])
        yield q, rng.uniform(-2, 2, pm.nv), rng.uniform(-3, 3, pm.nv), rng.uniform(-5, 5, pm.nv)


@pytest.mark.slow
@pytest.mark.parametrize("name", quick_first(0, "quadruped", "anymal_b"))
def test_derivatives_agree_with_pinocchio(tmp_path_factory, name):
    lib, pm = _built(tmp_path_factory, name)
    data = pm.createData()
    for q, v, a, tau in states(pm, 5, 7):
        dq, dv = lib.inverse_dynamics_derivatives(q, v, a)
        # (Pinocchio returns views of its data: copied before the next call overwrites them)
        ref = [x.copy() for x in pin.computeRNEADerivatives(pm, data, q, v, a)]
        assert dq.shape == dv.shape == (pm.nv, pm.nv)
        assert rel(dq, ref[0]) <= TOL and rel(dv, ref[1]) <= TOL
        fq, fv, fu = lib.forward_dynamics_derivatives(q, v, tau)
        ref = [x.copy() for x in pin.computeABADerivatives(pm, data, q, v, tau)]
        assert rel(fq, ref[0]) <= TOL and rel(fv, ref[1]) <= TOL and rel(fu, ref[2]) <= TOL


@pytest.mark.slow
def test_energy_gradients_along_integrate(tmp_path_factory):
    """dT/dq and dU/dq in the tangent space are d/de of T and U at integrate(q, e); dT/dv = M v."""
    lib, pm = _built(tmp_path_factory, "quadruped")
    h = 1e-6
    for q, v, _, _ in states(pm, 2, 3):
        dT_dq, dT_dv, dU_dq = lib.energy_derivatives(q, v)
        assert dT_dq.shape == dU_dq.shape == (pm.nv,)
        diff = np.zeros((2, pm.nv))
        for k in range(pm.nv):
            e = np.eye(pm.nv)[k] * h
            plus, minus = lib.energy(pin.integrate(pm, q, e), v), lib.energy(pin.integrate(pm, q, -e), v)
            diff[:, k] = (np.array(plus) - np.array(minus)) / (2 * h)
        assert rel(dT_dq, diff[0]) <= 1e-6 and rel(dU_dq, diff[1]) <= 1e-6
        assert rel(dT_dv, lib.M(q) @ v) <= TOL
    with pytest.raises(FmugenError, match="not available for a floating base"):
        lib.lagrangian_derivatives(q, v)
