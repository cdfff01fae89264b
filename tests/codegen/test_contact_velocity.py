"""The contact forces of a floating go1 at random states against the law evaluated on Pinocchio's
kinematics: the sphere centres' positions and velocities (getFrameVelocity, LOCAL_WORLD_ALIGNED,
and J v) of its free-flyer model, so the point velocity fmugen takes from the link's spatial
velocity is checked independently."""
from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin
from model_helpers import contact_law

URDF = Path(__file__).resolve().parent.parent / "data" / "go1.urdf"
#: The law's parameters for the check: a stiction velocity near the points' speeds, so the
#: friction's magnitude (not only its direction) depends on the tangential velocity.
LAW = {"contact.stiffness": 2e4, "contact.dissipation": 0.2, "contact.static_friction": 0.9,
       "contact.dynamic_friction": 0.6, "contact.stiction_velocity": 1.5}

pytestmark = pytest.mark.slow  # compiling the go1 library


def spheres() -> dict[str, tuple[np.ndarray, float]]:
    """Each link's collision sphere (centre in the link's frame, radius), read from the URDF."""
    out = {}
    for link in ET.parse(URDF).getroot().iter("link"):
        for collision in link.iter("collision"):
            sphere = collision.find("geometry/sphere")
            if sphere is not None:
                origin = collision.find("origin")
                xyz = origin.get("xyz", "0 0 0") if origin is not None else "0 0 0"
                out[link.get("name")] = (np.array([float(x) for x in xyz.split()]), float(sphere.get("radius")))
    return out


def test_contact_forces_follow_pinocchios_point_velocities(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lib = fmugen.compile_library(fmugen.derive(fmugen.load_model(URDF, floating_base=True,
                                                                     contacts="collision-spheres")), tmp_path)
    pm = pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())
    data = pm.createData()
    points = spheres()
    assert {f"{link}_contact" for link in points} == set(lib.contact_names)
    np.random.seed(4)
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(5):
        q = pin.randomConfiguration(pm, -np.pi * np.ones(pm.nq), np.pi * np.ones(pm.nq))
        v = rng.uniform(-2, 2, pm.nv)
        pin.forwardKinematics(pm, data, q, v)
        pin.computeJointJacobians(pm, data, q)
        pin.updateFramePlacements(pm, data)
        for row, name in enumerate(lib.contact_names):
            link = name[:-len("_contact")]
            centre, radius = points[link]
            fid = pm.getFrameId(link)
            placement = data.oMf[fid]
            x = placement.translation + placement.rotation @ centre
            motion = pin.getFrameVelocity(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)
            velocity = motion.linear + np.cross(motion.angular, placement.rotation @ centre)
            J = pin.getFrameJacobian(pm, data, fid, pin.LOCAL_WORLD_ALIGNED)
            assert np.allclose(J[:3] @ v + np.cross(J[3:] @ v, placement.rotation @ centre), velocity, atol=1e-12)
            for depth in (1e-3, 4e-3):  # the ground put just above the centre
                ground = x[2] - radius + depth
                f = lib.contact_forces(q, v, {**LAW, "ground.height": ground})[row]
                expected = contact_law(LAW, depth, velocity)
                assert np.max(np.abs(f - expected)) <= 1e-9 * max(1.0, np.max(np.abs(expected)))
                checked += np.hypot(*velocity[:2]) > 0.1 and expected[2] > 0
    assert checked >= 10  # sliding points with a normal force, not only resting or airborne ones
