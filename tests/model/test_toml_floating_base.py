"""A TOML model on a floating base (``floating_base = true`` in [model], the base's body and start
state in [base]): its tape against a Pinocchio model built joint by joint from the same DH
numbers (a free-flyer root carrying the base's body, then one revolute joint per link), and the
refusals in one line."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import fmugen
from conftest import pin
from fmugen.derive.articulated import force_input_symbols
from fmugen.derive.base import evaluate
from fmugen.errors import ModelError

HOPPER = """
[model]
name = "hopper"
description = "a two-link leg on a floating torso"
dh_convention = "standard"
floating_base = true

[parameters]
m0 = { value = 3.0, unit = "kg", description = "torso mass" }
l1 = { value = 0.4, unit = "m", description = "thigh length" }

[base]
name = "torso"
mass = "m0"
com = [0.02, -0.01, 0.05]
inertia = { xx = 0.05, yy = 0.06, zz = 0.04, xy = 0.001 }
position = [0.1, 0, 1]
rpy = [0.2, -0.1, 0.5]
angular_velocity = [0, 0, 2]

[[links]]
name = "hip"
joint = "revolute"
a = "l1"
alpha = "pi/2"
d = 0.05
mass = 1.2
com = [-0.2, 0.01, 0]
inertia = { xx = 0.002, yy = 0.02, zz = 0.02 }

[[links]]
name = "knee"
joint = "revolute"
a = 0.35
mass = 0.8
com = [-0.15, 0, 0.01]
inertia = { xx = 0.001, yy = 0.01, zz = 0.01 }
"""
#: (a, alpha, d, mass, com, inertia about the com) of the links above, by hand for Pinocchio.
LINKS = [(0.4, np.pi / 2, 0.05, 1.2, [-0.2, 0.01, 0], np.diag([0.002, 0.02, 0.02])),
         (0.35, 0.0, 0.0, 0.8, [-0.15, 0, 0.01], np.diag([0.001, 0.01, 0.01]))]


def pinocchio_hopper():
    """Standard DH: link i's frame is the joint's frame (a rotation about the previous link's z)
    times Tz(d) Tx(a) Rx(alpha); the body and the next joint sit at that frame."""
    pm = pin.Model()
    pm.gravity.linear = np.array([0.0, 0.0, -9.81])
    parent = pm.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    I0 = np.array([[0.05, 0.001, 0], [0.001, 0.06, 0], [0, 0, 0.04]])
    pm.appendBodyToJoint(parent, pin.Inertia(3.0, np.array([0.02, -0.01, 0.05]), I0), pin.SE3.Identity())
    placement = pin.SE3.Identity()
    for k, (a, alpha, d, m, c, I) in enumerate(LINKS):
        joint = pm.addJoint(parent, pin.JointModelRZ(), placement, f"j{k}")
        frame = pin.SE3(pin.rpy.rpyToMatrix(alpha, 0, 0), np.array([a, 0.0, d]))
        pm.appendBodyToJoint(joint, pin.Inertia(m, np.array(c, dtype=float), I), frame)
        parent, placement = joint, frame
    return pm


@pytest.fixture(scope="module")
def hopper(tmp_path_factory):
    path = tmp_path_factory.mktemp("hopper") / "hopper.toml"
    path.write_text(HOPPER)
    return path


def test_start_state_from_base(hopper):
    base = fmugen.load_model(hopper).floating_base
    assert base is not None and base.name == "torso"
    x, y, z, w = base.start[3:]
    R = pin.Quaternion(w, x, y, z).matrix()
    assert np.allclose(R, pin.rpy.rpyToMatrix(0.2, -0.1, 0.5), atol=1e-15)
    assert base.start[:3] == (0.1, 0.0, 1.0) and base.start_velocity == (0, 0, 0, 0, 0, 2)


def test_tape_agrees_with_pinocchio(hopper):
    dyn = fmugen.derive(fmugen.load_model(hopper))
    pm = pinocchio_hopper()
    data = pm.createData()
    assert (dyn.nq, dyn.nv) == (pm.nq, pm.nv) == (9, 8)
    out = dyn.program.outputs
    names = ["M", "g", "qdd", "com", "momentum"]
    rng = np.random.default_rng(1)
    for _ in range(10):
        quat = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(-np.pi, np.pi, 2)])
        v, u = rng.uniform(-2, 2, pm.nv), rng.uniform(-3, 3, pm.nv)
        values = {p.symbol: p.value for p in dyn.model.parameters}
        for symbols, numbers in ((dyn.q, q), (dyn.qd, v), (force_input_symbols(pm.nv), u)):
            values.update(zip(symbols, numbers))
        flat = iter(float(x) for x in evaluate(dyn.program.tape, [e for n in names for e in out[n]], values))
        got = {n: np.array([next(flat) for _ in out[n]]) for n in names}
        M = pin.crba(pm, data, q)
        hg = pin.computeCentroidalMomentum(pm, data, q, v)
        expected = {"M": (np.triu(M) + np.triu(M, 1).T).ravel(), "g": pin.computeGeneralizedGravity(pm, data, q),
                    "qdd": pin.aba(pm, data, q, v, u), "com": pin.centerOfMass(pm, data, q), "momentum": hg.vector}
        for n in names:
            scale = max(1.0, float(np.max(np.abs(expected[n]))))
            assert np.max(np.abs(got[n] - expected[n])) <= 1e-9 * scale, n


@pytest.mark.parametrize("edit, field, reason", [
    (lambda t: t.replace('floating_base = true\n', ''), "base", "needs floating_base = true"),
    (lambda t: t[:t.index("[base]")] + t[t.index("[[links]]"):], "base", "missing: a floating base needs [base]"),
    (lambda t: t.replace('floating_base = true', 'floating_base = "yes"'), "model.floating_base", "true or false"),
    (lambda t: t.replace('mass = "m0"\n', ''), "base.mass", "missing required key"),
    (lambda t: t.replace('rpy = [0.2, -0.1, 0.5]', 'rpy = [0.2, -0.1]'), "base.rpy", "a list of 3 numbers"),
    (lambda t: t.replace('name = "torso"', 'name = "torso"\nquaternion = [0, 0, 0, 1]'), "base.quaternion",
     "rpy or quaternion, not both"),
    (lambda t: t.replace('mass = "m0"', 'mass = "l1"'), "base.mass", "a mass needs 'kg'"),
])
def test_refused_in_one_line(hopper, tmp_path, edit, field, reason):
    path = tmp_path / "bad.toml"
    path.write_text(edit(HOPPER))
    with pytest.raises(ModelError, match=f"{field}: .*{reason}".replace("[", r"\[").replace("]", r"\]")):
        fmugen.load_model(path)


def test_lagrangian_refused(tmp_path):
    path = tmp_path / "free.toml"
    path.write_text('[model]\nname = "x"\nfloating_base = true\n[base]\nmass = 1\ninertia = {xx=1, yy=1, zz=1}\n'
                    '[lagrangian]\ncoordinates = [{name = "s", type = "prismatic"}]\nkinetic = "s_dot**2/2"\n'
                    'potential = "0"\n')
    with pytest.raises(ModelError, match="model.floating_base: a \\[lagrangian\\] model .* no base to free"):
        fmugen.load_model(path)


def test_floating_base_option_on_toml_refused(hopper):
    with pytest.raises(ModelError, match="floating_base: a TOML model says it in the file"):
        fmugen.load_model(hopper, floating_base=True)


@pytest.mark.slow
def test_cli_floating_base_flag_on_toml_refused(hopper):
    r = subprocess.run([sys.executable, "-m", "fmugen", "info", str(hopper), "--floating-base"],
                       capture_output=True, text=True)
    assert r.returncode != 0 and r.stderr.count("\n") == 1
    assert "--floating-base" in r.stderr and "floating_base = true in [model]" in r.stderr
