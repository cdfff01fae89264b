"""The URDF reader: joint order, merging, locks, sub-trees, mimic joints, friction, the overlay
and the error messages, checked against Pinocchio where it has an answer.

Most numeric checks evaluate M and g of the reader's model with numbers (the parameter defaults
and q substituted into fmugen's moving-frames recursion), which takes milliseconds even for the
Panda; the full symbolic pipeline (derive, lambdify, compile_library) runs on the small robots
and once on the Panda.
"""
from __future__ import annotations

import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import fmugen
from fmugen.errors import ModelError
from fmugen.derive.reference import external_forces, link_kinematics
from fmugen.model import Drive, is_reserved
from fmugen.model.expressions import check_name
from fmugen.model.geometry import skew
from fmugen.model.urdf.reader import exact_angle, exact_unit

from conftest import DATA, MODELS, PANDA_LOCK, PANDA_URDF as PANDA, pin, rel
from model_helpers import INERTIAL, joint, link, mass_and_gravity, numeric, write_urdf as write
from pin_helpers import assert_agrees, pin_M_g, pin_model, pin_names, pin_q


def error_of(path: Path, **options) -> ModelError:
    with pytest.raises(ModelError) as info:
        fmugen.load_model(path, **options)
    assert str(info.value).startswith(str(path))
    return info.value


# -- joint order, count and dynamics vs Pinocchio ------------------------------------------------
@pytest.mark.parametrize("name, lock", [
    ("double_pendulum", None), ("ur5_robot", None), ("panda", PANDA_LOCK), ("branched", None),
])
def test_joints_and_dynamics_match_pinocchio(name, lock):
    path = DATA / f"{name}.urdf"
    model = fmugen.load_model(path, lock=lock)
    assert model.joint_names == tuple(c.name for c in model.coordinates)
    assert_agrees(model, pin_model(path, lock))


def test_joint_order_is_depth_first_with_children_sorted_by_joint_name():
    """The rule Pinocchio 4.1 (urdfdom) follows, not the file order; the fixed neck_mount's
    subtree (head_yaw) sits at neck_mount's place among the torso's children."""
    model = fmugen.load_model(DATA / "branched.urdf")
    in_file = [j.get("name") for j in ET.parse(DATA / "branched.urdf").getroot().iter("joint")]
    assert in_file[:2] == ["right_shoulder", "right_elbow"]
    expected = ("left_shoulder", "left_elbow", "left_gripper", "head_yaw", "right_shoulder", "right_elbow")
    assert model.joint_names == expected == pin_names(pin_model(DATA / "branched.urdf"))
    assert [l.name for l in model.links] == list(expected)
    assert all(l.parent < i for i, l in enumerate(model.links))


@pytest.mark.slow
def test_branched_robot_through_the_compiled_library(tmp_path):
    model = fmugen.load_model(DATA / "branched.urdf", friction=False)
    lib = fmugen.compile_library(model, tmp_path)
    reference = pin_model(DATA / "branched.urdf")
    assert lib.joint_names == pin_names(reference)
    for x in np.random.default_rng(1).uniform(-2, 2, (3, lib.dof)):
        Mp, gp = pin_M_g(reference, x)
        assert rel(lib.M(x), Mp) <= 1e-9 and rel(lib.g(x), gp) <= 1e-9


@pytest.mark.slow
def test_panda_derived_M_and_g_match_pinocchio():
    """The smoke check through fmugen.derive (defaults substituted first to keep it quick)."""
    model = fmugen.load_model(PANDA, lock=PANDA_LOCK, friction=False)
    dyn = fmugen.derive(numeric(model))
    M = sp.lambdify([dyn.q], dyn.M, "numpy")
    g = sp.lambdify([dyn.q], dyn.g, "numpy")
    reference = pin_model(PANDA, PANDA_LOCK)
    for x in np.random.default_rng(2).uniform(-2, 2, (3, 7)):
        Mp, gp = pin_M_g(reference, x)
        assert rel(np.array(M(x), dtype=float), Mp) <= 1e-9
        assert rel(np.array(g(x), dtype=float).ravel(), gp) <= 1e-9


# -- exact kinematics, names, parameters ------------------------------------------------------
@pytest.mark.slow
def test_quarter_turns_and_axes_are_exact():
    assert exact_angle(1.57079632679) == sp.pi / 2  # UR5's rounded pi/2
    assert exact_angle(-3.14159265359) == -sp.pi
    assert exact_angle(0.0) == 0 and isinstance(exact_angle(0.3), sp.Float)
    assert list(exact_unit([1e-13, -1 + 1e-13, 0.0])) == [0, -1, 0]
    ur5 = fmugen.load_model(DATA / "ur5_robot.urdf")
    for l in ur5.links:
        assert all(isinstance(e, sp.Integer) for e in [*l.origin.rotation, *l.axis]), l.name
    panda = fmugen.load_model(PANDA)
    assert panda.links[1].origin.rotation == sp.Matrix([[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    assert not [f for f in fmugen.derive(ur5).g.atoms(sp.Float) if abs(f) < 1e-9]


def test_inertial_parameters_gravity_and_names():
    model = fmugen.load_model(PANDA)
    params = {p.name: p for p in model.parameters}
    assert params["g"].value == 9.81 and params["g"].unit == "m/s2"
    assert model.gravity == sp.Matrix([0, 0, -sp.Symbol("g")])
    assert params["m_panda_link1"].value == 4.970684 and params["m_panda_link1"].unit == "kg"
    assert params["cz_panda_link1"].value == -0.04762 and params["cz_panda_link1"].unit == "m"
    assert params["Iyz_panda_link1"].value == 0.019169 and params["Iyz_panda_link1"].unit == "kg.m2"
    assert "m_panda_link0" not in params  # the fixed base's inertia never moves
    assert "m_panda_link8" not in params  # mass 0 and inertia 0: massless
    assert "m_panda_hand" in params  # merged into link 7, still tunable
    for p in model.parameters:
        check_name("", "", p.name, set())
        assert not is_reserved(p.name) and p.description
    assert model.name == "panda" and model.description == "URDF robot panda (8 joints)"
    pendulum = fmugen.load_model(DATA / "double_pendulum.urdf")
    assert pendulum.name == "robot_2dof_planar"  # <robot name="2dof_planar">


def test_gravity_option():
    model = fmugen.load_model(DATA / "double_pendulum.urdf", gravity=[0, 3.0, -4.0])
    g = next(p for p in model.parameters if p.name == "g")
    assert g.value == 5.0
    assert model.gravity == sp.Matrix([0, sp.Float(0.6), sp.Float(-0.8)]) * sp.Symbol("g")
    flat = fmugen.load_model(DATA / "double_pendulum.urdf", gravity=(0, 0, 0))
    assert flat.gravity == sp.zeros(3, 1) and "g" not in {p.name for p in flat.parameters}
    reference = pin_model(DATA / "double_pendulum.urdf")
    reference.gravity = pin.Motion(np.array([0, 3.0, -4.0, 0, 0, 0]))
    assert_agrees(model, reference)


def test_names_are_sanitised_and_unique(tmp_path):
    body = "".join([link("base"), link("arm-1.link"), link("arm_1_link"), link("A"), link("a"),
                    joint("j-1", "base", "arm-1.link"), joint("j.1", "arm-1.link", "arm_1_link"),
                    joint("j2", "base", "A"), joint("j3", "A", "a")])
    model = fmugen.load_model(write(tmp_path, body, robot="my robot!"))
    names = [p.name for p in model.parameters]
    assert {"m_arm_1_link", "m_arm_1_link_2", "m_A", "m_a_2"} <= set(names)
    assert model.joint_names == ("j-1", "j.1", "j2", "j3")  # coordinates keep the joint names
    assert len({n.upper() for n in names}) == len(names)
    assert model.name == "my_robot"


def test_only_top_level_links_and_joints_count(tmp_path):
    text = (DATA / "double_pendulum.urdf").read_text()
    noise = ('<transmission name="t"><joint name="joint1"><hardwareInterface>x</hardwareInterface></joint>'
             '</transmission><gazebo><joint name="bogus" type="ball"/><link name="nowhere"/></gazebo>'
             '<xacro:property xmlns:xacro="http://www.ros.org/wiki/xacro" name="x" value="1"/>')
    path = tmp_path / "noisy.urdf"
    path.write_text(text.replace("</robot>", noise + "</robot>"))
    assert fmugen.load_model(path).joint_names == ("joint1", "joint2")


def test_reading_writes_nothing(tmp_path):
    for name in ("panda.urdf", "branched.urdf"):
        (tmp_path / name).write_bytes((DATA / name).read_bytes())
    before = sorted(tmp_path.iterdir())
    fmugen.load_model(tmp_path / "panda.urdf", lock=PANDA_LOCK, tip="panda_link7")
    fmugen.load_model(tmp_path / "branched.urdf")
    assert sorted(tmp_path.iterdir()) == before


def test_deterministic():
    a, b = fmugen.load_model(DATA / "branched.urdf"), fmugen.load_model(DATA / "branched.urdf")
    assert a.parameters == b.parameters and str(a.links) == str(b.links)


# -- fixed joints --------------------------------------------------------------------------------
def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _transform(xyz, rpy) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = _rpy_matrix(*rpy), xyz
    return T


def _numbers(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _origin(T: np.ndarray) -> str:
    R = T[:3, :3]
    rpy = (math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]), math.atan2(R[1, 0], R[0, 0]))
    return f'<origin xyz="{_numbers(T[:3, 3])}" rpy="{_numbers(rpy)}"/>'


def _inertial(mass, xyz, rpy, I) -> str:
    keys = dict(ixx=I[0, 0], ixy=I[0, 1], ixz=I[0, 2], iyy=I[1, 1], iyz=I[1, 2], izz=I[2, 2])
    attrs = " ".join(f'{k}="{float(v)!r}"' for k, v in keys.items())
    return (f'<inertial><origin xyz="{_numbers(xyz)}" rpy="{_numbers(rpy)}"/>'
            f'<mass value="{float(mass)!r}"/><inertia {attrs}/></inertial>')


@pytest.mark.slow  # (about 2 to 3 s: the quick subset stays under 2 min)
def test_fixed_joints_merge_like_a_link_merged_by_hand(tmp_path):
    """b1 -split1- mid (massless) -split2- b2 versus one link b1 holding both bodies."""
    IA = np.array([[0.02, 0.001, -0.002], [0.001, 0.03, 0.0005], [-0.002, 0.0005, 0.025]])
    IB = np.array([[0.004, 0.0, 0.0003], [0.0, 0.006, 0.0], [0.0003, 0.0, 0.005]])
    a = (1.3, np.array([0.05, 0.0, 0.1]), (0.2, 0.0, 0.0), IA)
    b = (0.9, np.array([0.02, 0.01, 0.0]), (0.0, 0.1, 0.0), IB)
    T1, T2 = _transform((0.1, 0, 0.2), (0, 0, math.pi / 2)), _transform((0, 0, 0.05), (0.3, -0.4, 0.5))
    Tj2 = _transform((0.2, 0, 0), (0.1, 0, 0))
    common = [link("base"), link("c"), joint("j1", "base", "b1", extra='<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>')]
    split = common + [
        f'<link name="b1">{_inertial(*a)}</link>', '<link name="mid"/>', f'<link name="b2">{_inertial(*b)}</link>',
        joint("split1", "b1", "mid", "fixed", '<origin xyz="0.1 0 0.2" rpy="0 0 1.5707963267948966"/>'),
        joint("split2", "mid", "b2", "fixed", '<origin xyz="0 0 0.05" rpy="0.3 -0.4 0.5"/>'),
        joint("j2", "b2", "c", extra='<origin xyz="0.2 0 0" rpy="0.1 0 0"/><axis xyz="0 0 1"/>'),
    ]
    # by hand: both bodies in b1's frame, about the common centre of mass, b1's axes
    RA, RB = _rpy_matrix(*a[2]), T1[:3, :3] @ T2[:3, :3] @ _rpy_matrix(*b[2])
    ca, cb = a[1], (T1 @ T2 @ np.append(b[1], 1))[:3]
    mass = a[0] + b[0]
    com = (a[0] * ca + b[0] * cb) / mass

    def steiner(m, r):
        return m * (r @ r * np.eye(3) - np.outer(r, r))

    I = RA @ IA @ RA.T + steiner(a[0], ca - com) + RB @ IB @ RB.T + steiner(b[0], cb - com)
    merged = common + [f'<link name="b1">{_inertial(mass, com, (0, 0, 0), I)}</link>',
                       joint("j2", "b1", "c", extra=_origin(T1 @ T2 @ Tj2) + '<axis xyz="0 0 1"/>')]
    models = [fmugen.load_model(write(tmp_path, "".join(body), f"{name}.urdf"))
              for name, body in (("split", split), ("merged", merged))]
    fns = []
    for model in models:
        assert model.joint_names == ("j1", "j2") and len(model.links) == 2
        dyn = fmugen.derive(model)
        d = model.defaults()
        fns.append((sp.lambdify([dyn.q], dyn.M.xreplace(d)), sp.lambdify([dyn.q], dyn.g.xreplace(d))))
    for x in np.random.default_rng(3).uniform(-3, 3, (5, 2)):
        (M1, g1), (M2, g2) = ((np.array(M(x), float), np.array(g(x), float)) for M, g in fns)
        assert rel(M1, M2) <= 1e-12 and rel(g1, g2) <= 1e-12
    assert_agrees(models[0], pin_model(tmp_path / "split.urdf"))


# -- lock, root, tip ---------------------------------------------------------------------------
def test_lock_matches_pinocchios_reduced_model():
    lock = {**PANDA_LOCK, "panda_joint4": -1.2, "panda_joint6": 1.0}
    model = fmugen.load_model(PANDA, lock=lock)
    assert model.joint_names == ("panda_joint1", "panda_joint2", "panda_joint3", "panda_joint5", "panda_joint7")
    assert "damping_panda_joint4" not in {p.name for p in model.parameters}
    assert_agrees(model, pin_model(PANDA, lock))


def test_locking_the_mimicked_joint_locks_the_mimic():
    model = fmugen.load_model(PANDA, lock={"panda_finger_joint1": 0.03})
    assert model.dof == 7
    assert_agrees(model, pin_model(PANDA, {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03}))


def _panda_part(links: list[str], joints: list[str]) -> str:
    """Panda's URDF text with only the given links and joints."""
    robot = ET.parse(PANDA).getroot()
    for element in list(robot):
        if element.get("name") not in (links if element.tag == "link" else joints):
            robot.remove(element)
    return ET.tostring(robot, encoding="unicode")


def test_root_and_tip_select_a_chain():
    model = fmugen.load_model(PANDA, root="panda_link2", tip="panda_link5")
    assert model.joint_names == ("panda_joint3", "panda_joint4", "panda_joint5")
    xml = _panda_part([f"panda_link{i}" for i in (2, 3, 4, 5)], ["panda_joint3", "panda_joint4", "panda_joint5"])
    assert_agrees(model, pin_model(xml=xml))
    arm = fmugen.load_model(PANDA, tip="panda_link7")  # hand and fingers are dropped
    assert arm.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert "m_panda_hand" not in {p.name for p in arm.parameters}
    xml = _panda_part([f"panda_link{i}" for i in range(8)], [f"panda_joint{i}" for i in range(1, 8)])
    assert_agrees(arm, pin_model(xml=xml))


def test_root_keeps_the_subtree():
    model = fmugen.load_model(PANDA, root="panda_link5")
    assert model.joint_names == ("panda_joint6", "panda_joint7", "panda_finger_joint1")
    links = ["panda_link5", "panda_link6", "panda_link7", "panda_link8", "panda_hand", "panda_hand_tcp",
             "panda_leftfinger", "panda_rightfinger"]
    joints = ["panda_joint6", "panda_joint7", "panda_joint8", "panda_hand_joint", "panda_hand_tcp_joint",
              "panda_finger_joint1", "panda_finger_joint2"]
    assert_agrees(model, pin_model(xml=_panda_part(links, joints), mimic=True))


@pytest.mark.parametrize("options, field, words", [
    (dict(lock={"nope": 0.0, "other": 1.0}), "lock", "nope, other"),
    (dict(lock={"panda_joint8": 0.0}), "lock[panda_joint8]", "fixed"),
    (dict(lock={"panda_joint1": "0"}), "lock[panda_joint1]", "finite number"),
    (dict(lock=[("panda_joint1", 0.0)]), "lock", "mapping"),
    (dict(root="nowhere"), "root", "nowhere"),
    (dict(tip="nowhere"), "tip", "nowhere"),
    (dict(root="panda_link3", tip="panda_link1"), "tip", "not below"),
    (dict(tip="panda_rightfinger"), "joint[panda_finger_joint2].mimic", "not in the selected tree"),
    (dict(root="panda_hand_tcp"), "", "no moving joint"),
    (dict(gravity=[0, 0]), "gravity", "3 finite numbers"),
    (dict(gravity="0 0 -9.81"), "gravity", "3 finite numbers"),
    (dict(friction="yes"), "friction", "True or False"),
    (dict(scale=2), "", "unknown option"),
])
def test_bad_options(options, field, words):
    error = error_of(PANDA, **options)
    assert error.field == field and words in error.reason


# -- mimic joints --------------------------------------------------------------------------------
def test_panda_fingers_mimic():
    model = fmugen.load_model(PANDA)
    assert model.joint_names[-1] == "panda_finger_joint1" and model.dof == 8
    finger2 = next(l for l in model.links if l.name == "panda_finger_joint2")
    assert (finger2.coordinate, finger2.multiplier, finger2.joint_offset) == (7, 1, 0)
    reference = pin_model(PANDA, mimic=True)
    assert_agrees(model, reference)
    x = np.random.default_rng(4).uniform(-1, 1, 8)
    x[7] = 0.02
    kin = link_kinematics(numeric(model), tuple(sp.Float(v) for v in x))
    data = reference.createData()
    pin.framesForwardKinematics(reference, data, pin_q(reference, x))
    for index, frame in ((7, "panda_leftfinger"), (8, "panda_rightfinger")):
        placement = data.oMf[reference.getFrameId(frame)]
        assert np.allclose(np.array(kin[index].position, float).ravel(), placement.translation, atol=1e-12)
        assert np.allclose(np.array(kin[index].rotation, float), placement.rotation, atol=1e-12)


def _mimic_chain(tmp_path, lock=None) -> fmugen.Model:
    body = "".join([link("base")] + [link(f"l{i}") for i in range(1, 5)] + [
        joint("j1", "base", "l1", extra='<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>'),
        joint("j2", "l1", "l2", extra='<origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>'
              '<mimic joint="j1" multiplier="2" offset="0.1"/>'),
        joint("j3", "l2", "l3", extra='<origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>'
              '<mimic joint="j2" multiplier="-0.5" offset="0.2"/>'),
        joint("j4", "l3", "l4", "prismatic", '<origin xyz="0.2 0 0"/><axis xyz="1 0 0"/>'),
    ])
    return fmugen.load_model(write(tmp_path, body), lock=lock)


def test_mimic_of_a_mimic_resolves_transitively(tmp_path):
    model = _mimic_chain(tmp_path)
    assert model.joint_names == ("j1", "j4")
    j2, j3 = model.links[1], model.links[2]
    assert (j2.coordinate, j2.multiplier, j2.joint_offset) == (0, 2, sp.Float(0.1))
    assert j3.coordinate == 0 and j3.multiplier == -1 and float(j3.joint_offset) == pytest.approx(0.15)
    locked = _mimic_chain(tmp_path, lock={"j1": 0.3})
    explicit = _mimic_chain(tmp_path, lock={"j1": 0.3, "j2": 0.7, "j3": -0.15})
    assert locked.joint_names == explicit.joint_names == ("j4",)
    for x in (np.array([0.4]), np.array([-1.1])):
        assert np.allclose(mass_and_gravity(locked, x)[0], mass_and_gravity(explicit, x)[0], rtol=1e-12)
        assert np.allclose(mass_and_gravity(locked, x)[1], mass_and_gravity(explicit, x)[1], rtol=1e-12)


# -- friction ----------------------------------------------------------------------------------
def test_friction_parameters_from_dynamics():
    model = fmugen.load_model(PANDA)
    params = {p.name: p for p in model.parameters}
    assert (params["damping_panda_joint1"].value, params["damping_panda_joint1"].unit) == (0.003, "N.m.s/rad")
    assert (params["friction_panda_joint1"].value, params["friction_panda_joint1"].unit) == (0.0, "N.m")
    assert params["damping_panda_finger_joint1"].unit == "N.s/m"
    assert "friction_panda_finger_joint1" not in params  # its <dynamics> has no friction attribute
    assert params["coulomb_velocity"].unit == "rad/s" and "coulomb_velocity_linear" not in params
    s = sp.Symbol
    assert model.drives[0].coulomb == s("friction_panda_joint1")
    assert model.drives[0].coulomb_velocity == s("coulomb_velocity")
    # the mimic finger's damping acts on the finger coordinate (multiplier 1)
    assert model.drives[7].viscous == s("damping_panda_finger_joint1") + s("damping_panda_finger_joint2")
    bare = fmugen.load_model(PANDA, friction=False)
    assert not [p for p in bare.parameters if p.name.startswith(("damping_", "friction_", "coulomb"))]
    assert all(d == Drive() for d in bare.drives)


def test_damping_only_gives_viscous_friction():
    model = fmugen.load_model(DATA / "double_pendulum.urdf")
    assert {"damping_joint1", "damping_joint2"} <= {p.name for p in model.parameters}
    assert not [p for p in model.parameters if p.name.startswith(("friction_", "coulomb"))]
    dyn = fmugen.derive(model)
    assert dyn.Q == sp.Matrix([-sp.Symbol("damping_joint1") * dyn.qd[0], -sp.Symbol("damping_joint2") * dyn.qd[1]])


def test_mimic_friction_scales_with_the_multiplier(tmp_path):
    dynamics = '<dynamics damping="0.1" friction="0.2"/>'
    body = "".join([link("base"), link("a"), link("b"),
                    joint("j1", "base", "a", extra=dynamics),
                    joint("j2", "base", "b", "prismatic", '<mimic joint="j1" multiplier="-2"/>' + dynamics)])
    model = fmugen.load_model(write(tmp_path, body))
    s = sp.Symbol
    assert model.drives[0].viscous == s("damping_j1") + 4 * s("damping_j2")
    assert model.drives[0].coulomb == s("friction_j1") + 2 * s("friction_j2")


# -- the actuator overlay ------------------------------------------------------------------------
PANDA_OVERLAY = """
[joints.panda_joint1]
motor_inertia = 1e-4
gear_ratio = 100

[joints.panda_joint2]
viscous = 0.5
coulomb = 0.2
motor_viscous = 1e-5

[joints.panda_finger_joint1]   # locked below: ignored
motor_inertia = 1e-6

[friction]
coulomb_velocity = 0.05

[forces.tcp]
link = "panda_hand_tcp"        # merged into link 7 by three fixed joints
point = [0.01, 0.0, 0.02]
moment = true

[forces.elbow]
link = "panda_link3"
point = [0.1, 0, 0]
"""


def test_overlay_adds_drive_parameters_and_forces(tmp_path):
    overlay = tmp_path / "act.toml"
    overlay.write_text(PANDA_OVERLAY)
    model = fmugen.load_model(PANDA, lock=PANDA_LOCK, actuators=overlay)
    params = {p.name: p for p in model.parameters}
    assert (params["Im_panda_joint1"].value, params["Im_panda_joint1"].unit) == (1e-4, "kg.m2")
    assert (params["n_panda_joint1"].value, params["n_panda_joint1"].unit) == (100.0, "1")
    assert params["damping_panda_joint2"].value == 0.5  # overrides the URDF's 0.003
    assert params["friction_panda_joint2"].value == 0.2
    assert (params["bm_panda_joint2"].value, params["bm_panda_joint2"].unit) == (1e-5, "N.m.s/rad")
    assert params["coulomb_velocity"].value == 0.05
    assert "Im_panda_finger_joint1" not in params
    s = sp.Symbol
    assert model.drives[0].motor_inertia == s("Im_panda_joint1") and model.drives[0].gear_ratio == s("n_panda_joint1")
    assert model.drives[1].motor_viscous == s("bm_panda_joint2")
    tcp, elbow = model.forces
    assert (tcp.name, tcp.link, tcp.moment) == ("tcp", 6, True) and (elbow.link, elbow.moment) == (2, False)

    # J^T F against Pinocchio's frame Jacobians, the tcp point re-expressed in link 7's frame
    reference = pin_model(PANDA, PANDA_LOCK)
    data = reference.createData()
    rng = np.random.default_rng(5)
    x = rng.uniform(-2, 2, 7)
    kin = link_kinematics(numeric(model), tuple(sp.Float(v) for v in x))
    symbols, Qe = external_forces(model, kin)
    values = rng.uniform(-5, 5, len(symbols))
    Q = np.array(Qe.xreplace(dict(zip(symbols, values))), dtype=float).ravel()
    q = pin_q(reference, x)
    pin.computeJointJacobians(reference, data, q)
    pin.framesForwardKinematics(reference, data, q)
    expected = np.zeros(7)
    F_tcp, M_tcp, F_elbow = values[:3], values[3:6], values[6:9]
    for frame, point, F, Mo in (("panda_hand_tcp", [0.01, 0, 0.02], F_tcp, M_tcp),
                                ("panda_link3", [0.1, 0, 0], F_elbow, np.zeros(3))):
        fid = reference.getFrameId(frame)
        J = pin.getFrameJacobian(reference, data, fid, pin.LOCAL_WORLD_ALIGNED)
        r = data.oMf[fid].rotation @ np.array(point)
        J_point = J[:3] - np.array(skew(sp.Matrix(r)), dtype=float) @ J[3:]
        expected += J_point.T @ F + J[3:].T @ Mo
    assert rel(Q, expected) <= 1e-12


def test_overlay_motor_enters_M_and_friction(tmp_path):
    overlay = tmp_path / "act.toml"
    overlay.write_text("[joints.joint1]\nmotor_inertia = 2e-5\ngear_ratio = 50\nmotor_viscous = 1e-4\n")
    plain = fmugen.derive(fmugen.load_model(DATA / "double_pendulum.urdf"))
    geared = fmugen.derive(fmugen.load_model(DATA / "double_pendulum.urdf", actuators=overlay))
    Im, n, bm, b = (sp.Symbol(k) for k in ("Im_joint1", "n_joint1", "bm_joint1", "damping_joint1"))
    assert sp.expand(geared.M - plain.M) == sp.Matrix([[n**2 * Im, 0], [0, 0]])
    assert sp.expand(geared.Q[0] + (b + n**2 * bm) * geared.qd[0]) == 0
    assert geared.M.xreplace(geared.defaults)[0, 0] - plain.M.xreplace(plain.defaults)[0, 0] == pytest.approx(0.05)
    overlay.write_text("[joints.joint2]\nviscous = 0.7\n")  # applies also without <dynamics>
    model = fmugen.load_model(DATA / "double_pendulum.urdf", actuators=overlay, friction=False)
    assert [(p.name, p.value) for p in model.parameters if p.name.startswith("damping")] == [("damping_joint2", 0.7)]


@pytest.mark.parametrize("text, field, words", [
    ("[joints.nope]\nmotor_inertia = 1", "joints.nope", "no joint"),
    ("[joints.joint1]\ninertia = 1", "joints.joint1.inertia", "unknown key"),
    ("[joints.joint1]\nmotor_inertia = -1", "joints.joint1.motor_inertia", "non-negative"),
    ("[joints.joint1]\ngear_ratio = 0", "joints.joint1.gear_ratio", "positive"),
    ("[joints.joint1]\nviscous = '0.1'", "joints.joint1.viscous", "finite number"),
    ("[joints.joint1]\ncoulomb = true", "joints.joint1.coulomb", "finite number"),
    ("[joints.joint1]\ncoulomb = 1" + "0" * 400, "joints.joint1.coulomb", "finite number"),  # no OverflowError
    ("[friction]\ncoulomb_velocity = inf", "friction.coulomb_velocity", "finite number"),
    ("[joints]\njoint1 = 3", "joints.joint1", "expected a table"),
    ("[motors.joint1]\ngear_ratio = 2", "motors", "unknown key"),
    ("[friction]\ncoulomb_velocity = 0", "friction.coulomb_velocity", "positive"),
    ("[friction]\nsmoothing = 1", "friction.smoothing", "unknown key"),
    ("[forces.tip]\nlink = 'nowhere'", "forces.tip.link", "no link"),
    ("[forces.tip]\nlink = 'base_link'", "forces.tip.link", "fixed to the base"),
    ("[forces.tip]\npoint = [0, 0, 0]", "forces.tip.link", "missing"),
    ("[forces.tip]\nlink = 'link2'\npoint = [0, 0]", "forces.tip.point", "3 numbers"),
    ("[forces.tip]\nlink = 'link2'\npoint = [0, 'a', 0]", "forces.tip.point[1]", "finite number"),
    ("[forces.tip]\nlink = 'link2'\nmoment = 1", "forces.tip.moment", "true or false"),
    ("[forces.tip]\nlink = 'link2'\nat = [0, 0, 0]", "forces.tip.at", "unknown key"),
    ("[forces.'a b']\nlink = 'link2'", "forces.a b", "not a valid name"),
    ("joints = = 1", "", "not valid TOML"),
])
def test_bad_overlay(tmp_path, text, field, words):
    overlay = tmp_path / "act.toml"
    overlay.write_text(text)
    with pytest.raises(ModelError) as info:
        fmugen.load_model(DATA / "double_pendulum.urdf", actuators=overlay)
    assert str(info.value).startswith(str(overlay))
    assert info.value.field == field and words in info.value.reason


@pytest.mark.parametrize("text, options, field, words", [
    ("[joints.panda_joint8]\ngear_ratio = 2", {}, "joints.panda_joint8", "fixed"),
    ("[joints.panda_finger_joint2]\ngear_ratio = 2", {}, "joints.panda_finger_joint2", "mimics"),
    ("[forces.grip]\nlink = 'panda_hand'", {"tip": "panda_link7"}, "forces.grip.link", "not in the selected tree"),
])
def test_overlay_entries_without_a_drive_or_a_link(tmp_path, text, options, field, words):
    overlay = tmp_path / "act.toml"
    overlay.write_text(text)
    with pytest.raises(ModelError) as info:
        fmugen.load_model(PANDA, actuators=overlay, **options)
    assert info.value.source == str(overlay) and info.value.field == field and words in info.value.reason


def test_missing_overlay(tmp_path):
    with pytest.raises(ModelError, match="not found") as info:
        fmugen.load_model(DATA / "double_pendulum.urdf", actuators=tmp_path / "none.toml")
    assert info.value.source == str(tmp_path / "none.toml")


# -- bad URDF files ------------------------------------------------------------------------------
GOOD = link("base") + link("arm") + joint("j", "base", "arm")
BAD_URDF = {
    "not XML": ("<robot name='x'><link name='a'></robot>", "", "not valid XML"),
    "no robot": ("<model name='x'/>", "", "not <robot>"),
    "robot name": ("<robot><link name='a'/></robot>", "robot", "missing required attribute 'name'"),
    "no links": ("<robot name='x'/>", "robot", "no <link>"),
    "link name": (GOOD + "<link/>", "link[#3]", "missing required attribute 'name'"),
    "duplicate link": (GOOD + link("arm"), "link[arm]", "duplicate link"),
    "duplicate joint": (GOOD + link("c") + joint("j", "arm", "c"), "joint[j]", "duplicate joint"),
    "joint type": (GOOD.replace('type="revolute"', ""), "joint[j]", "missing required attribute 'type'"),
    "unknown type": (GOOD.replace("revolute", "ball"), "joint[j].type", "unknown joint type 'ball'"),
    "no parent": (link("base") + link("arm") + '<joint name="j" type="fixed"><child link="arm"/></joint>',
                  "joint[j].parent", "missing required element"),
    "parent attribute": (GOOD.replace('<parent link="base"/>', "<parent/>"), "joint[j].parent", "'link'"),
    "unknown parent": (GOOD.replace('<parent link="base"/>', '<parent link="ghost"/>'),
                       "joint[j].parent", "no link named 'ghost'"),
    "unknown child": (GOOD.replace('<child link="arm"/>', '<child link="ghost"/>'),
                      "joint[j].child", "no link named 'ghost'"),
    "child twice": (GOOD + joint("j2", "base", "arm"), "joint[j2].child", "already the child of joint 'j'"),
    "two roots": (GOOD + link("other"), "robot", "2 root links (base, other)"),
    "cycle": (GOOD + link("b") + link("c") + joint("k", "b", "c") + joint("l", "c", "b"),
              "link[b]", "cycle"),
    "self loop": (GOOD + link("b") + joint("k", "b", "b"), "link[b]", "cycle"),
    "zero axis": (GOOD.replace("</joint>", '<axis xyz="0 0 0"/></joint>'), "joint[j].axis", "zero length"),
    "axis numbers": (GOOD.replace("</joint>", '<axis xyz="0 1"/></joint>'), "joint[j].axis.xyz", "3 numbers"),
    "bad number": (GOOD.replace("</joint>", '<origin xyz="0 zero 0"/></joint>'),
                   "joint[j].origin.xyz", "expected a number, got 'zero'"),
    "infinite": (GOOD.replace("</joint>", '<origin rpy="0 inf 0"/></joint>'), "joint[j].origin.rpy", "finite"),
    "overflowing number": (GOOD.replace("</joint>", '<origin xyz="1e309 0 0"/></joint>'),
                           "joint[j].origin.xyz", "finite"),
    "far centre of mass": (GOOD + link("far", INERTIAL.replace("0.1 0.02 -0.03", "1e308 0 0")) + joint("k", "arm", "far"),
                           "link[far].inertial.origin.xyz", "inertia about the link origin is inf"),
    "negative mass": (GOOD + link("neg", INERTIAL.replace('"1.5"', '"-1"')) + joint("k", "arm", "neg"),
                      "link[neg].inertial.mass", "negative"),
    "inertia attribute": (GOOD + link("c", INERTIAL.replace('ixy="0.001" ', "")) + joint("k", "arm", "c"),
                          "link[c].inertial.inertia", "'ixy'"),
    "no mass": (GOOD + link("c", '<inertial><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>')
                + joint("k", "arm", "c"), "link[c].inertial.mass", "<mass>"),
    "mass value": (GOOD + link("c", INERTIAL.replace('value="1.5"', "")) + joint("k", "arm", "c"),
                   "link[c].inertial.mass", "'value'"),
    "floating": (link("world") + link("base") + link("arm") + joint("free", "world", "base", "floating")
                 + joint("j", "base", "arm"), "joint[free].type", "root='base'"),
    "planar": (GOOD.replace("revolute", "planar"), "joint[j].type", "fixed base"),
    "mimic fixed": (GOOD + link("c") + link("d") + joint("f", "arm", "c", "fixed")
                    + joint("k", "c", "d", extra='<mimic joint="f"/>'), "joint[k].mimic", "fixed"),
    "mimic cycle": (GOOD + link("c") + link("d") + joint("k", "arm", "c", extra='<mimic joint="l"/>')
                    + joint("l", "c", "d", extra='<mimic joint="k"/>'), "joint[l].mimic", "cycle: k -> l -> k"),
    "mimic attribute": (GOOD.replace("</joint>", "<mimic/></joint>"), "joint[j].mimic", "'joint'"),
    "negative damping": (GOOD.replace("</joint>", '<dynamics damping="-0.1"/></joint>'),
                         "joint[j].dynamics.damping", "negative"),
    "only fixed": (GOOD.replace("revolute", "fixed"), "", "no moving joint"),
    "comment": (link("base") + link("a*/b") + joint("j", "base", "a*/b"), "link[#2]", "'*/'"),
}


@pytest.mark.parametrize("case", BAD_URDF)
def test_bad_urdf(tmp_path, case):
    text, field, words = BAD_URDF[case]
    path = tmp_path / "bad.urdf"
    path.write_text(text if text.startswith(("<robot", "<model")) else f'<robot name="bad">{text}</robot>')
    error = error_of(path)
    assert error.source == str(path) and error.field == field and words in error.reason, str(error)


def test_missing_urdf_file(tmp_path):
    assert error_of(tmp_path / "none.urdf").reason == "file not found"


def test_floating_base_is_fine_below_root(tmp_path):
    text = (link("world") + link("base") + link("arm") + joint("free", "world", "base", "floating")
            + joint("j", "base", "arm"))
    assert fmugen.load_model(write(tmp_path, text), root="base").joint_names == ("j",)


def test_friction_false_ignores_dynamics(tmp_path):
    path = write(tmp_path, GOOD.replace("</joint>", '<dynamics damping="-0.1"/></joint>'))
    assert fmugen.load_model(path, friction=False).joint_names == ("j",)


# -- load_model and the command line --------------------------------------------------------------
def test_toml_models_take_no_urdf_options():
    with pytest.raises(ModelError, match="unknown option"):
        fmugen.load_model(MODELS / "pendulum.toml", lock={"a": 0.0})


def test_cli_passes_urdf_options(tmp_path, capsys):
    from fmugen.cli import main

    overlay = tmp_path / "act.toml"
    overlay.write_text("[joints.joint1]\nmotor_inertia = 1e-5\n")
    argv = ["info", str(DATA / "double_pendulum.urdf"), "--lock", "joint2=0.5", "--no-friction",
            "--actuators", str(overlay), "--gravity", "0", "0", "-9.80665"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "q[1] joint1" in out and "q[2]" not in out
    assert "Im_joint1 = 1e-05 kg.m2" in out and "damping_" not in out and "g = 9.80665" in out
    assert main(["info", str(DATA / "double_pendulum.urdf"), "--lock", "joint9=0"]) == 1
    assert "unknown joint(s) joint9" in capsys.readouterr().err
    assert main(["info", str(DATA / "double_pendulum.urdf"), "--lock", "joint2"]) == 1
    assert "expected JOINT=VALUE" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_entry_point_runs_a_urdf(tmp_path):
    result = subprocess.run([sys.executable, "-m", "fmugen", "info", str(DATA / "ur5_robot.urdf"), "--tip",
                             "wrist_1_link"], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "q[4] wrist_1_joint" in result.stdout and "q[5]" not in result.stdout
