"""The regressor and base parameters of a floating base (fmugen/derive/regressor.py, base.py)
against Pinocchio's free-flyer model: ``pin.computeJointTorqueRegressor`` and ``pin.rnea``.

The regressor's tape is evaluated with numpy at Pinocchio's random configurations (unit
quaternions) and random velocities and accelerations. Pinocchio's columns are 10 per body,
``[m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` in its joint frame; fmugen's are
``XX XY XZ YY YZ ZZ MX MY MZ M`` in its joint frame (z along the joint axis), the base's body
first, in the base frame, which is Pinocchio's free-flyer frame: there the columns are the same
up to the order (:data:`PIN_ORDER`); for a link the two sets of ten columns span the same space,
``Y_fmugen = Y_pin A`` with one constant 10 x 10 ``A`` over all states (the change of frame).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import fmugen
from conftest import pin, rel
from fmugen.derive.base import base_of, evaluate
from fmugen.derive.regressor import regressor

DATA = Path(__file__).resolve().parent.parent / "data"
TOL = 1e-9
#: fmugen's column of each of Pinocchio's ten (m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz).
PIN_ORDER = (9, 6, 7, 8, 0, 1, 3, 2, 4, 5)


def brick(tmp_path: Path) -> Path:
    """The hopper's base alone: one free body, no joint."""
    path = tmp_path / "brick.urdf"
    path.write_text((DATA / "hopper.urdf").read_text().split('<link name="thigh">')[0] + "</robot>")
    return path


class Case:
    """A floating-base model, its regressor and Pinocchio's, at random states."""

    def __init__(self, path: Path) -> None:
        self.model = fmugen.load_model(path, floating_base=True)
        self.dyn = fmugen.derive(self.model)
        self.reg = regressor(self.dyn)
        self.pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        self.data = self.pm.createData()
        self.defaults = {p.symbol: p.value for p in self.model.parameters}
        self.pi = np.array([float(sp.sympify(e).xreplace(self.defaults)) for e in self.reg.standard])

    def states(self, n: int, seed: int):
        rng = np.random.default_rng(seed)
        np.random.seed(seed)  # randomConfiguration draws from numpy's global generator
        pm = self.pm
        for _ in range(n):
            q = pin.randomConfiguration(pm, -np.pi * np.ones(pm.nq), np.pi * np.ones(pm.nq))
            yield q, rng.uniform(-2, 2, pm.nv), rng.uniform(-3, 3, pm.nv)

    def Y(self, q, v, a) -> np.ndarray:
        dyn = self.dyn
        values = {**self.defaults, **dict(zip(dyn.q, q)), **dict(zip(dyn.qd, v)), **dict(zip(dyn.program.qdd, a))}
        return np.array([float(x) for x in evaluate(self.reg.tape, list(self.reg.Y), values)]).reshape(self.reg.Y.shape)


def check_regressor(case: Case, n: int = 6) -> None:
    pm, reg = case.pm, case.reg
    bodies = pm.njoints - 1
    # (then a column per drive parameter: a URDF's <dynamics> damping and friction, 0 here, as Pinocchio)
    assert reg.Y.shape == (pm.nv, 10 * bodies + len(reg.coordinates)) and reg.floating_base and reg.links[0] == -1
    assert reg.names[:10] == tuple(f"{k}_{case.model.floating_base.name}" for k in
                                   ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M"))
    ours, theirs = [], []
    for q, v, a in case.states(n, 1):
        Y = case.Y(q, v, a)
        Yp = pin.computeJointTorqueRegressor(pm, case.data, q, v, a).copy()
        assert not Y[:6, 10 * bodies:].any()  # the joints' friction does not push the base
        assert rel(Y @ case.pi, pin.rnea(pm, case.data, q, v, a)) <= TOL
        assert rel(Y[:, list(PIN_ORDER)], Yp[:, :10]) <= TOL  # the base's body: the same columns
        ours.append(Y)
        theirs.append(Yp)
    ours, theirs = np.vstack(ours), np.vstack(theirs)
    for b in range(1, bodies):
        mine, pins = ours[:, 10 * b:10 * b + 10], theirs[:, 10 * b:10 * b + 10]
        A, *_ = np.linalg.lstsq(pins, mine, rcond=None)
        assert rel(pins @ A, mine) <= TOL, pm.names[b + 1]
        assert np.linalg.matrix_rank(A) == np.linalg.matrix_rank(pins)


def check_base_parameters(case: Case, n: int = 8) -> None:
    """Y_b pi_b is Pinocchio's rnea, and the count is the numeric rank of Pinocchio's stacked regressors."""
    base = base_of(case.dyn)
    pb = base.matrix_at(case.defaults) @ case.pi
    stacked = []
    for q, v, a in case.states(n, 2):
        assert rel(case.Y(q, v, a)[:, list(base.independent)] @ pb, pin.rnea(case.pm, case.data, q, v, a)) <= TOL
    for q, v, a in case.states(40, 3):
        stacked.append(pin.computeJointTorqueRegressor(case.pm, case.data, q, v, a).copy())
    s = np.linalg.svd(np.vstack(stacked), compute_uv=False)
    # (the drives' columns, which Pinocchio has not, are each a base parameter of their own)
    bodies = sum(1 for j in base.independent if j < 10 * (case.pm.njoints - 1))
    assert bodies == int(np.sum(s > 1e-9 * s[0])) and base.rank == len(base.independent), (bodies, base.rank)
    assert len(base.independent) - bodies == len(case.reg.coordinates)


def test_one_free_body(tmp_path):
    """Only the base: six rows, its ten parameters all identifiable."""
    case = Case(brick(tmp_path))
    check_regressor(case)
    check_base_parameters(case)
    assert len(base_of(case.dyn).independent) == 10


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["hopper", "quadruped"])
def test_regressor_agrees_with_pinocchio(robot):
    case = Case(DATA / f"{robot}.urdf")
    check_regressor(case)
    check_base_parameters(case)


@pytest.mark.slow
def test_anymal_b_regressor_agrees_with_pinocchio():
    case = Case(DATA / "anymal_b.urdf")
    check_regressor(case, 4)
    check_base_parameters(case, 4)


@pytest.mark.slow
def test_hopper_base_set_is_the_regrouping():
    """Gautier and Khalil's count with nothing dropped at the root: the base keeps its ten, each
    revolute joint gives its link's m, MZ and YY to its parent (seven left each), the prismatic
    knee its rotational inertia (four left): 10 + 7 + 4 + 7; bolted to the world, nine."""
    floating = base_of(fmugen.derive(fmugen.load_model(DATA / "hopper.urdf", floating_base=True)))
    assert len(floating.independent) == 28
    assert floating.names[:10] == tuple(f"{k}R_base" for k in ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY",
                                                                 "MZ", "M"))
    assert {"MX_knee", "MY_knee", "MZ_knee", "M_knee"} <= set(floating.names)
    assert not any(name.startswith(("M_", "MZ_", "YY")) and name.endswith(("_hip", "_shoulder"))
                   for name in floating.names)
