"""Kinematics for a controller: ``<name>_frame_pose`` and ``<name>_frame_jacobian``.

Against Pinocchio (framesForwardKinematics, computeFrameJacobian in LOCAL_WORLD_ALIGNED, whose
rows are linear then angular) on the Panda with two force points and on the PUMA 560, for every
link and force point; against finite differences of the pose and a closed form (the pendulum);
and J^T F from the same recursion as the Jacobians.
"""
from __future__ import annotations

import ctypes
import math
import tomllib

import numpy as np
import pytest

import fmugen
from conftest import MODELS, PANDA_LOCK, PANDA_URDF, by_size, pin, robot_dynamics
from pin_helpers import check_joint_layout, pin_model, pin_q, puma560_pinocchio, random_states

TOLERANCE = 1e-12
OVERLAY = """
[forces.tcp]
link = "panda_hand_tcp"
point = [0.01, 0.0, 0.02]
moment = true

[forces.elbow]
link = "panda_link3"
point = [0.1, 0, 0]
"""


@pytest.fixture(scope="module")
def panda(tmp_path_factory):
    """The Panda (fingers locked) with a force point on a merged link and one on a moving link."""
    folder = tmp_path_factory.mktemp("kinematics_panda")
    (folder / "act.toml").write_text(OVERLAY)
    model = fmugen.load_model(PANDA_URDF, lock=PANDA_LOCK, actuators=folder / "act.toml")
    return fmugen.compile_library(fmugen.derive(model), folder)


def panda_pinocchio() -> "pin.Model":
    model = pin_model(PANDA_URDF, PANDA_LOCK)
    for name, tomlpoint in (("tcp", "panda_hand_tcp"), ("elbow", "panda_link3")):
        point = tomllib.loads(OVERLAY)["forces"][name]["point"]
        host = model.frames[model.getFrameId(tomlpoint)]
        placement = host.placement * pin.SE3(np.eye(3), np.array(point, dtype=float))
        model.addFrame(pin.Frame(name, host.parentJoint, placement, pin.FrameType.OP_FRAME))
    return model


def puma_pinocchio() -> "pin.Model":
    """The PUMA of pin_helpers with an operational frame at each DH link frame."""
    model = puma560_pinocchio()
    data = tomllib.loads((MODELS / "puma560.toml").read_text())
    env = {"pi": math.pi, **{k: float(v["value"]) for k, v in data["parameters"].items()}}

    def num(x):
        return float(eval(x, {"__builtins__": {}}, env)) if isinstance(x, str) else float(x)

    for joint, link in enumerate(data["links"], start=1):
        d, a, alpha = num(link["d"]), num(link["a"]), num(link["alpha"])
        to_link = pin.SE3(pin.utils.rotate("x", alpha), np.array([a, 0.0, 0.0]))
        to_link = pin.SE3(np.eye(3), np.array([0.0, 0.0, d])) * to_link
        model.addFrame(pin.Frame(link["name"], joint, to_link, pin.FrameType.OP_FRAME))
    return model


def compare_with_pinocchio(lib, model: "pin.Model", states: int = 8) -> dict[str, float]:
    check_joint_layout(lib, model)
    data = model.createData()
    worst = {"pose": 0.0, "jacobian": 0.0}
    for x, _, _ in random_states(model, states, seed=21):
        q = pin_q(model, x)
        pin.framesForwardKinematics(model, data, q)
        for name in lib.frame_names:
            assert model.existFrame(name), name
            fid = model.getFrameId(name)
            R, origin = lib.frame_pose(x, name)
            J = lib.frame_jacobian(x, name)
            ref = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
            worst["pose"] = max(worst["pose"], np.abs(R - data.oMf[fid].rotation).max(),
                                np.abs(origin - data.oMf[fid].translation).max())
            worst["jacobian"] = max(worst["jacobian"], np.abs(J - np.vstack([ref[3:], ref[:3]])).max())
    return worst


@pytest.mark.slow
def test_panda_frames_agree_with_pinocchio(panda):
    assert panda.frame_names[:2] == ("panda_link0", "panda_link1")
    assert panda.frame_names[-2:] == ("tcp", "elbow") and "panda_hand_tcp" in panda.frame_names
    worst = compare_with_pinocchio(panda, panda_pinocchio())
    print("Panda frames vs Pinocchio:", worst)
    assert max(worst.values()) <= TOLERANCE, worst


@pytest.mark.slow
def test_puma560_frames_agree_with_pinocchio(library):
    lib = library("puma560")
    assert lib.frame_names == lib.joint_names  # a DH link frame is named as its link
    worst = compare_with_pinocchio(lib, puma_pinocchio())
    print("PUMA frames vs Pinocchio:", worst)
    assert max(worst.values()) <= TOLERANCE, worst


@pytest.mark.slow
def test_external_forces_are_the_transposed_jacobians(panda):
    rng = np.random.default_rng(4)
    for _ in range(5):
        q, fext = rng.uniform(-2, 2, 7), rng.uniform(-10, 10, panda.n_external)
        J_tcp, J_elbow = panda.frame_jacobian(q, "tcp"), panda.frame_jacobian(q, "elbow")
        expected = J_tcp[3:].T @ fext[0:3] + J_tcp[:3].T @ fext[3:6] + J_elbow[3:].T @ fext[6:9]
        assert np.allclose(panda.external_forces(q, fext), expected, rtol=0, atol=1e-12)


def skew_part(A: np.ndarray) -> np.ndarray:
    return np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]]) / 2


@pytest.mark.parametrize("name", by_size("puma560", "pendulum", "pr_robot"))
def test_jacobian_is_the_derivative_of_the_pose(name, library):
    """Linear rows: d x / dq; angular rows: the axial vector of dR/dq R^T (central differences)."""
    lib = library(name)
    rng = np.random.default_rng(9)
    h = 1e-6
    for _ in range(3):
        q = rng.uniform(-2, 2, lib.dof)
        for frame in lib.frame_names:
            R, _ = lib.frame_pose(q, frame)
            J = lib.frame_jacobian(q, frame)
            assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)
            for k in range(lib.dof):
                step = np.zeros(lib.dof)
                step[k] = h
                (Rp, xp), (Rm, xm) = lib.frame_pose(q + step, frame), lib.frame_pose(q - step, frame)
                assert np.allclose(J[3:, k], (xp - xm) / (2 * h), atol=1e-8)
                assert np.allclose(J[:3, k], skew_part((Rp - Rm) / (2 * h) @ R.T), atol=1e-8)


def test_pendulum_tip_closed_form(library):
    """The pendulum's tip: at l (cos th, sin th, 0) in the base frame (standard DH, a = l)."""
    lib = library("pendulum")
    l, th = lib.parameters["l"], 0.7
    assert lib.frame_names == ("theta", "tip")
    R, x = lib.frame_pose([th], "tip")
    assert np.allclose(x, [l * math.cos(th), l * math.sin(th), 0], atol=1e-15)
    assert np.allclose(R, [[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0], [0, 0, 1]])
    J = lib.frame_jacobian([th], "tip")
    assert np.allclose(J[:, 0], [0, 0, 1, -l * math.sin(th), l * math.cos(th), 0])
    R2, x2 = lib.frame_pose([th], "tip", params={"l": 2.0})
    assert np.allclose(x2, [2 * math.cos(th), 2 * math.sin(th), 0])


@pytest.mark.slow
def test_unknown_frames_are_errors(library):
    lib = library("puma560")
    with pytest.raises(KeyError, match="no frame 'tool'"):
        lib.frame_pose(np.zeros(6), "tool")
    fn = lib._function("frame_pose")
    p, q, out = (np.zeros(k) for k in (max(len(lib.parameters), 1), 6, 12))
    ptr = ctypes.POINTER(ctypes.c_double)
    for frame in (-1, len(lib.frame_names)):
        assert fn(p.ctypes.data_as(ptr), q.ctypes.data_as(ptr), ctypes.c_int(frame), out.ctypes.data_as(ptr),
                  out[9:].ctypes.data_as(ptr)) == -3


def test_free_lagrangian_models_have_no_frames():
    dyn = robot_dynamics("cartpole")
    assert dyn.frame_names == ()
    code = fmugen.codegen.generate(dyn)
    assert "frame_pose" not in code.files["cartpole_dynamics.h"]


def test_a_force_point_named_as_a_link_is_an_error(tmp_path):
    text = (MODELS / "pendulum.toml").read_text().replace("[forces.tip]", "[forces.theta]")
    (tmp_path / "p.toml").write_text(text)
    with pytest.raises(fmugen.DerivationError, match="two kinematic frames are called 'theta'"):
        fmugen.derive(fmugen.load_model(tmp_path / "p.toml"))


@pytest.mark.slow
def test_float_frames_agree_with_double(robot_library):
    double, single = robot_library("panda"), robot_library("panda", "float")
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-2, 2, 7).astype(np.float32).astype(float)
        for name in ("panda_link4", "panda_hand_tcp"):
            (R, x), (Rf, xf) = double.frame_pose(q, name), single.frame_pose(q, name)
            assert np.abs(R - Rf).max() < 1e-5 and np.abs(x - xf).max() < 1e-5
            assert np.abs(double.frame_jacobian(q, name) - single.frame_jacobian(q, name)).max() < 1e-5
