"""Identification of a floating base (fmugen.identify, fmugen identify --floating-base) from
synthetic data of Pinocchio's: ``pin.rnea`` of the free-flyer model of tests/data/hopper.urdf
with every body's mass and inertia scaled by its own factor (the centres of mass kept), at
Pinocchio's random configurations, velocities and accelerations.

Scaling a body's ``(m, m c, I)`` scales its ten standard parameters in any frame, so the true
base parameters are ``K (s * pi)`` with fmugen's own ``K`` and ``pi`` at the file's values: the
fit is checked against that, and the written overlay against Pinocchio's torques again.
"""
from __future__ import annotations

import re
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import fmugen
from conftest import pin
from fmugen.derive.base import base_of
from fmugen.derive.regressor import regressor
from fmugen.identification import _pseudo, identify

DATA = Path(__file__).resolve().parent.parent / "data"
HOPPER = DATA / "hopper.urdf"
#: Each body's factor, in the order of the bodies (the base, hip, knee, shoulder links).
SCALES = (1.3, 0.8, 1.15, 0.9)

pytestmark = pytest.mark.slow  # the regressor's and the base parameters' derivation (~10 s)


@pytest.fixture(scope="module")
def record():
    """The derivation, the true base parameters and Pinocchio's samples (q, v, a, tau)."""
    dyn = fmugen.derive(fmugen.load_model(HOPPER, floating_base=True))
    pm = pin.buildModelFromUrdf(str(HOPPER), pin.JointModelFreeFlyer())
    assert pm.njoints - 1 == len(SCALES)
    for i, s in enumerate(SCALES, start=1):
        body = pm.inertias[i]
        pm.inertias[i] = pin.Inertia(body.mass * s, body.lever, body.inertia * s)
    data = pm.createData()
    reg, base = regressor(dyn), base_of(dyn)
    defaults = {p.symbol: p.value for p in dyn.model.parameters}
    pi = np.array([float(sp.sympify(e).xreplace(defaults)) for e in reg.standard])
    truth = base.matrix_at(defaults) @ (np.repeat(SCALES, 10) * pi)
    rng = np.random.default_rng(4)
    np.random.seed(4)  # randomConfiguration draws from numpy's global generator
    q = np.array([pin.randomConfiguration(pm, -np.pi * np.ones(pm.nq), np.pi * np.ones(pm.nq)) for _ in range(60)])
    v, a = rng.uniform(-2, 2, (60, pm.nv)), rng.uniform(-3, 3, (60, pm.nv))
    tau = np.array([pin.rnea(pm, data, *x) for x in zip(q, v, a)])
    return dyn, truth, (q, v, a, tau), pm


def test_identify_recovers_the_base_parameters(record):
    dyn, truth, samples, _ = record
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no condition warning
        result = identify(dyn, *samples)
    assert result.base.shape == truth.shape
    assert np.linalg.norm(result.base - truth) <= 1e-8 * np.linalg.norm(truth)
    assert np.abs(result.residual).max() <= 1e-8 * np.abs(samples[3]).max()
    for b in range(len(SCALES)):  # the standard estimate is physically consistent
        J = _pseudo(result.standard[10 * b:10 * b + 10])
        assert np.linalg.eigvalsh(J).min() >= -1e-12 * max(1.0, np.abs(J).max()), b


def test_cli_identify_round_trip(record, tmp_path):
    """``fmugen identify --floating-base`` on a CSV of q[1..NQ], qd/qdd/tau[1..NV]: the overlay it
    writes gives Pinocchio's torques of the scaled robot."""
    from fmugen.cli import main

    dyn, _, (q, v, a, tau), pm = record
    header = ([f"q[{i}]" for i in range(1, pm.nq + 1)]
              + [f"{k}[{i}]" for k in ("qd", "qdd", "tau") for i in range(1, pm.nv + 1)])
    csv = tmp_path / "data.csv"
    csv.write_text(",".join(header) + "\n"
                   + "\n".join(",".join(repr(float(x)) for x in row) for row in np.hstack([q, v, a, tau])) + "\n")
    out = tmp_path / "params.toml"
    assert main(["identify", str(HOPPER), "--floating-base", str(csv), "-o", str(out)]) == 0
    fitted = tomllib.loads(out.read_text())["parameters"]
    refit = pin.buildModelFromXML(with_values(HOPPER.read_text(), fitted), pin.JointModelFreeFlyer())
    data = refit.createData()
    again = np.array([pin.rnea(refit, data, *x) for x in zip(q, v, a)])
    assert np.linalg.norm(again - tau) <= 1e-6 * np.linalg.norm(tau)


def with_values(urdf: str, values: dict[str, float]) -> str:
    """The URDF text with each link's <inertial> numbers replaced by the overlay's (the URDF
    reader's parameter names: ``m_<link>``, ``cx_<link>``.., ``Ixx_<link>``..), so that
    Pinocchio's own parser reads them."""
    def inertial(match: re.Match) -> str:
        link, block = match.group(1), match.group(2)
        get = lambda key, old: repr(values.get(f"{key}_{link}", float(old)))  # noqa: E731
        block = re.sub(r'<mass value="([^"]+)"', lambda m: f'<mass value="{get("m", m.group(1))}"', block)
        block = re.sub(r'<origin xyz="([^"]+)"', lambda m: '<origin xyz="' + " ".join(
            get(f"c{x}", old) for x, old in zip("xyz", m.group(1).split())) + '"', block)
        for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
            block = re.sub(rf'{key}="([^"]+)"', lambda m: f'{key}="{get("I" + key[1:], m.group(1))}"', block)
        return f'<link name="{link}">{block}</link>'
    return re.sub(r'<link name="([^"]+)">(.*?)</link>', inertial, urdf, flags=re.S)
