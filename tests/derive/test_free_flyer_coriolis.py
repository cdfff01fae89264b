"""S of a floating base (fmugen/derive/free_flyer.py) against Pinocchio's free-flyer model.

The tape is evaluated with numpy at Pinocchio's random configurations (unit quaternions) and
random velocities, and compared with ``pin.computeCoriolisMatrix`` and with
``pin.nonLinearEffects - pin.computeGeneralizedGravity`` (S v = c), to 1e-9 relative. The
skew-symmetry of ``Mdot - 2 S`` is checked against a ``Mdot`` of Pinocchio's alone: the
fourth-order central difference of ``pin.crba`` along ``pin.integrate(q, v s)`` (the motion
with the constant velocity v, whose configuration rate is ``configuration_rate(q, v)``), step
1e-3 s; its truncation error is about ``h^4`` times M's fifth derivative and its round-off
about ``1e-16 |M| / h``, so ``Mdot - S - S^T`` is held to 1e-8 of ``max(1, |Mdot|)``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin, rel
from fmugen.derive.base import evaluate

DATA = Path(__file__).resolve().parent.parent / "data"
TOL = 1e-9
#: Mdot by finite differences (see the module docstring).
MDOT_TOL, STEP = 1e-8, 1e-3


def worst_disagreement(path: Path, n: int, seed: int = 0) -> dict[str, float]:
    """The largest disagreement over ``n`` random states of S with Pinocchio's C, of S v with
    Pinocchio's c, and of S + S^T with Pinocchio's Mdot (relative, :func:`conftest.rel`)."""
    model = fmugen.load_model(path, floating_base=True)
    dyn = fmugen.derive(model)
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    data, nv = pm.createData(), pm.nv
    S = list(dyn.program.outputs["S"])
    assert len(S) == nv * nv
    defaults = {p.symbol: p.value for p in model.parameters}

    def crba(q):
        M = pin.crba(pm, data, q)
        return np.triu(M) + np.triu(M, 1).T

    rng = np.random.default_rng(seed)
    np.random.seed(seed)  # randomConfiguration draws from numpy's global generator
    worst = dict.fromkeys(("C", "S v", "Mdot"), 0.0)
    for _ in range(n):
        q = pin.randomConfiguration(pm, -np.pi * np.ones(pm.nq), np.pi * np.ones(pm.nq))
        v = rng.uniform(-2, 2, nv)
        values = {**defaults, **dict(zip(dyn.q, q)), **dict(zip(dyn.qd, v))}
        Sn = np.array([float(x) for x in evaluate(dyn.program.tape, S, values)]).reshape(nv, nv)
        C = pin.computeCoriolisMatrix(pm, data, q, v).copy()
        c = pin.nonLinearEffects(pm, data, q, v) - pin.computeGeneralizedGravity(pm, data, q)
        M = [crba(pin.integrate(pm, q, v * k * STEP)) for k in (-2, -1, 1, 2)]
        Mdot = (M[0] - 8 * M[1] + 8 * M[2] - M[3]) / (12 * STEP)
        for key, value in (("C", rel(Sn, C)), ("S v", rel(Sn @ v, c)), ("Mdot", rel(Sn + Sn.T, Mdot))):
            worst[key] = max(worst[key], value)
    return worst


def check(worst: dict[str, float]) -> None:
    assert worst["C"] <= TOL and worst["S v"] <= TOL and worst["Mdot"] <= MDOT_TOL, worst


@pytest.mark.slow  # (about 2 to 3 s: the quick subset stays under 2 min)
def test_small_tree_agrees_with_pinocchio():
    """tests/data/hopper.urdf: a revolute, a prismatic joint below it and a revolute branch."""
    check(worst_disagreement(DATA / "hopper.urdf", 8))


def test_one_free_body(tmp_path):
    """No joint: S is the 6 x 6 block of the base alone."""
    path = tmp_path / "brick.urdf"
    path.write_text((DATA / "hopper.urdf").read_text().split('<link name="thigh">')[0] + "</robot>")
    check(worst_disagreement(path, 6))


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["quadruped", "anymal_b"])
def test_legged_robots_agree_with_pinocchio(robot):
    check(worst_disagreement(DATA / f"{robot}.urdf", 10, seed=3))
