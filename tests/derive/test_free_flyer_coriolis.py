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

#: A base with a revolute joint (axis not z), a prismatic joint after it and a revolute branch:
#: every kind of column of S, off-diagonal inertias everywhere.
SMALL = """<robot name="hopper">
<link name="base"><inertial><origin xyz="0.05 -0.02 0.01" rpy="0.1 -0.2 0.3"/><mass value="3.0"/>
<inertia ixx="0.06" iyy="0.09" izz="0.11" ixy="0.005" ixz="-0.003" iyz="0.002"/></inertial></link>
<link name="thigh"><inertial><origin xyz="0.02 0.01 -0.12" rpy="0.2 0.1 0"/><mass value="1.2"/>
<inertia ixx="0.012" iyy="0.011" izz="0.004" ixy="0.001" ixz="0.0005" iyz="-0.0007"/></inertial></link>
<link name="shin"><inertial><origin xyz="-0.01 0.0 -0.08"/><mass value="0.6"/>
<inertia ixx="0.005" iyy="0.006" izz="0.002" ixy="0.0002" ixz="0" iyz="0.0003"/></inertial></link>
<link name="arm"><inertial><origin xyz="0.0 0.09 0.02"/><mass value="0.8"/>
<inertia ixx="0.004" iyy="0.002" izz="0.005" ixy="0" ixz="0.0004" iyz="0"/></inertial></link>
<joint name="hip" type="revolute"><parent link="base"/><child link="thigh"/>
<origin xyz="0.1 0.05 -0.04" rpy="0.3 0 0.2"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
<joint name="knee" type="prismatic"><parent link="thigh"/><child link="shin"/>
<origin xyz="0 0 -0.2" rpy="0 0.5 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
<origin xyz="-0.1 0.0 0.08" rpy="0 0.4 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"""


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


def test_small_tree_agrees_with_pinocchio(tmp_path):
    path = tmp_path / "hopper.urdf"
    path.write_text(SMALL)
    check(worst_disagreement(path, 8))


def test_one_free_body(tmp_path):
    """No joint: S is the 6 x 6 block of the base alone."""
    path = tmp_path / "hopper.urdf"
    path.write_text(SMALL.split("<link name=\"thigh\">")[0] + "</robot>")
    check(worst_disagreement(path, 6))


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["quadruped", "anymal_b"])
def test_legged_robots_agree_with_pinocchio(robot):
    check(worst_disagreement(DATA / f"{robot}.urdf", 10, seed=3))
