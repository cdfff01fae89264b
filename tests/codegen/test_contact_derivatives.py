"""Exact derivatives of forward dynamics with a ground contact (a fixed-base arm whose tip touches
the ground) against central differences of Library.forward_dynamics, at states pressing and
sliding, in the friction's three pieces, and at rest (v_t = 0, where |v_t| is guarded)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import fmugen
from model_helpers import joint, link, write_urdf

INERTIAL = ('<inertial><origin xyz="0 0 -0.2"/><mass value="1.2"/>'
            '<inertia ixx="0.02" iyy="0.02" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>')
#: yaw, then two pitch joints, links 0.4 m long hanging down; the tip sphere at the end
ARM = "\n".join([
    '<link name="base"/>', link("l1", INERTIAL), link("l2", INERTIAL), link("l3", INERTIAL),
    joint("yaw", "base", "l1", extra='<axis xyz="0 0 1"/>'),
    joint("pitch1", "l1", "l2", extra='<origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/>'),
    joint("pitch2", "l2", "l3", extra='<origin xyz="0 0 -0.4"/><axis xyz="0 1 0"/>'),
])
LAW = {"contact.stiffness": 2e4, "contact.dissipation": 0.5, "contact.static_friction": 0.9,
       "contact.dynamic_friction": 0.6, "contact.stiction_velocity": 0.1}

pytestmark = pytest.mark.slow  # derives the tangents and compiles the library


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    folder = tmp_path_factory.mktemp("contact_derivatives")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(write_urdf(folder, ARM), contact=["l3:0,0,-0.4:0.03"])
        return fmugen.compile_library(fmugen.derive(model), folder / "c")


def central(f, x, h):
    return np.column_stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(len(x))])


@pytest.mark.parametrize("qd, piece", [
    ([0.0, 0.0, 0.0], "rest"),
    ([0.02, 0.01, -0.015], "s < 1"),
    ([0.4, 0.32, -0.2], "1 < s < 3"),
    ([2.4, -1.4, 1.8], "s > 3"),
])
def test_forward_dynamics_derivatives_with_contact_are_central_differences(arm, qd, piece):
    q, qd, u = np.array([0.3, 0.4, -0.7]), np.array(qd), np.array([0.5, -1.0, 2.0])
    depth_at_zero = arm.contact_penetration(q, {"ground.height": 0.0})[0]
    law = {**LAW, "ground.height": 2e-3 - depth_at_zero}  # the tip 2 mm into the ground
    f = arm.contact_forces(q, qd, law)[0]
    speed = float(np.hypot(*arm.frame_jacobian(q, "l3_contact")[3:5] @ qd)) / LAW["contact.stiction_velocity"]
    assert f[2] > 0 and {"rest": speed == 0, "s < 1": 0 < speed < 1, "1 < s < 3": 1 < speed < 3,
                         "s > 3": speed > 3}[piece], (piece, speed)
    dq, dqd, du = arm.forward_dynamics_derivatives(q, qd, u, law)
    assert np.all(np.isfinite(dq)) and np.all(np.isfinite(dqd))
    h = 1e-7
    fd_q = central(lambda x: arm.forward_dynamics(x, qd, u, law), q, h)
    fd_qd = central(lambda x: arm.forward_dynamics(q, x, u, law), qd, h)
    fd_u = central(lambda x: arm.forward_dynamics(q, qd, x, law), u, 1e-3)  # linear in u
    for exact, difference in ((dq, fd_q), (dqd, fd_qd), (du[:, :3], fd_u)):
        scale = max(1.0, np.max(np.abs(difference)))
        assert np.max(np.abs(exact - difference)) <= 1e-5 * scale, (piece, exact, difference)
    assert np.max(np.abs(dqd)) > 1.0  # the contact's damping and friction do show in d qdd / d qd
