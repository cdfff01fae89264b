"""The centre of mass and the centroidal momentum of a floating base on the tape
(fmugen/derive/free_flyer.py), evaluated with numpy at random states, against Pinocchio's
``centerOfMass`` and ``computeCentroidalMomentum`` of the free-flyer model of the same URDF
(linear momentum, then the angular momentum about the centre of mass, world axes)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin
from fmugen.derive.base import evaluate

DATA = Path(__file__).resolve().parent.parent / "data"
TOL = 1e-9


def rel(a, b) -> float:
    """|a - b| / |b| (each part of a momentum on its own scale: a small robot's angular momentum
    is far below 1)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


#: Deriving the quadruped and evaluating its tape take most of this; the quick run checks the
#: centroidal terms on tests/model/test_toml_floating_base.py's hopper.
@pytest.mark.slow
@pytest.mark.parametrize("urdf", ["quadruped.urdf", "anymal_b.urdf"])
def test_center_of_mass_and_momentum_as_pinocchio(urdf):
    path = DATA / urdf
    dyn = fmugen.derive(fmugen.load_model(path, floating_base=True))
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    data = pm.createData()
    out = dyn.program.outputs
    exprs = list(out["com"]) + list(out["momentum"])
    rng = np.random.default_rng(4)
    np.random.seed(4)  # randomConfiguration draws from numpy's global generator
    for _ in range(20):
        q = pin.randomConfiguration(pm, -np.pi * np.ones(pm.nq), np.pi * np.ones(pm.nq))  # a unit quaternion
        v = rng.uniform(-2, 2, pm.nv)
        values = {p.symbol: p.value for p in dyn.model.parameters}
        values.update(zip(dyn.q, q))
        values.update(zip(dyn.qd, v))
        found = np.array([float(x) for x in evaluate(dyn.program.tape, exprs, values)])
        com = pin.centerOfMass(pm, data, q)
        hg = pin.computeCentroidalMomentum(pm, data, q, v)
        assert rel(found[:3], com) <= TOL
        # (linear, angular): Pinocchio's Force.vector order
        assert rel(found[3:6], hg.linear) <= TOL and rel(found[6:], hg.angular) <= TOL
        assert np.linalg.norm(hg.angular) > 1e-3  # not trivially zero
