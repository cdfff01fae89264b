"""Models the tests of several stages build in code: the branched tree with every kind of
joint, the one-link DH chain of a model file, URDF text written piece by piece; and M and g
of a model from fmugen's moving-frames recursion with numbers (milliseconds even for the Panda)."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import sympy as sp

import fmugen
from fmugen.model import Body, Coordinate, Drive, ExternalForce, Frame, Link, Model, Parameter


def rot(axis, angle) -> sp.Matrix:
    """The rotation by ``angle`` (a float) about ``axis`` (normalised here)."""
    from fmugen.model.geometry import rotation

    a = sp.Matrix(axis)
    return rotation(a / sp.sqrt(a.dot(a)), sp.Float(angle)).evalf()


def tree_model() -> Model:
    """Five links, four coordinates: a branch, a prismatic joint on a skew axis, a general
    revolute axis with an offset frame, a mimic joint (multiplier and offset), full inertias."""
    params = [Parameter("g", 9.81, "m/s2", "gravity")]
    bodies = []
    rng = np.random.default_rng(3)
    for i in range(1, 6):
        names = {k: sp.Symbol(f"{k}{i}") for k in ("m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")}
        d = np.sort(rng.uniform(0.02, 0.06, 3))
        values = [rng.uniform(0.5, 2.0), *rng.uniform(-0.1, 0.1, 3), d[0] + d[1], d[1] + d[2], d[0] + d[2],
                  *rng.uniform(-0.002, 0.002, 3)]
        params += [Parameter(k, float(v), "1", k) for k, v in zip((s.name for s in names.values()), values)]
        I = sp.Matrix([[names["Ixx"], names["Ixy"], names["Ixz"]], [names["Ixy"], names["Iyy"], names["Iyz"]],
                       [names["Ixz"], names["Iyz"], names["Izz"]]])
        bodies.append(Body.from_com(names["m"], sp.Matrix([names["cx"], names["cy"], names["cz"]]), I))
    a = sp.Symbol("a")
    params.append(Parameter("a", 0.25, "m", "a length"))
    half = sp.Float(np.pi / 2)
    links = (
        Link("j0", "revolute", -1, Frame(rot([1, 0, 0], 0.4), sp.Matrix([0, 0, 0.3])), sp.Matrix([0, 0, 1]),
             Frame.identity(), bodies[0], 0),
        Link("j1", "prismatic", 0, Frame(rot([0, 1, 0], half), sp.Matrix([a, 0, 0.1])), sp.Matrix([0, 1, 0]),
             Frame.identity(), bodies[1], 1),
        Link("j2", "revolute", 1, Frame(rot([1, 1, 0], 0.7), sp.Matrix([0, 0.1, a])),
             sp.Matrix([sp.Rational(1, 3), sp.Rational(2, 3), sp.Rational(2, 3)]),
             Frame(rot([0, 0, 1], 0.3), sp.Matrix([0.05, 0, 0.02])), bodies[2], 2),
        Link("j3", "revolute", 0, Frame(rot([0, 0, 1], -half), sp.Matrix([0, 0.2, 0])), sp.Matrix([-1, 0, 0]),
             Frame.identity(), bodies[3], 3),
        Link("j4", "revolute", 3, Frame(sp.eye(3), sp.Matrix([0.3, 0, 0])), sp.Matrix([0, 0, -1]),
             Frame.identity(), bodies[4], 3, multiplier=sp.Rational(-1, 2), joint_offset=sp.Float(0.2)),
    )
    coords = tuple(Coordinate(n, "prismatic" if n == "j1" else "revolute") for n in ("j0", "j1", "j2", "j3"))
    drives = (Drive(motor_inertia=sp.Float(1e-4), gear_ratio=sp.Integer(50)), Drive(), Drive(), Drive())
    forces = (ExternalForce("tip", 2, sp.Matrix([0.1, -0.05, 0.2]), moment=True),
              ExternalForce("hand", 4, sp.Matrix([0.2, 0, 0])))
    gravity = sp.Matrix([0.3, -0.2, -sp.Symbol("g")])
    return Model("tree", "branched test tree", "tree", tuple(params), coords, gravity, links=links,
                 drives=drives, forces=forces)


# -- a model file: the one-link DH chain -----------------------------------------------------
CHAIN_HEAD = """\
[model]
name = "arm"
description = "one revolute link with a geared motor"
dh_convention = "standard"
gravity = [0, 0, -9.81]

[parameters]
m1 = { value = 1.0, unit = "kg", description = "mass of link 1" }
l1 = { value = 0.5, unit = "m", description = "length of link 1" }
"""
LINK = """
[[links]]
name = "shoulder"
joint = "revolute"
a = "l1"
mass = "m1"
com = ["-l1/2", 0, 0]
inertia = { xx = 0.01, yy = 0.02, zz = 0.02 }
motor = { inertia = 1e-5, gear_ratio = 50 }
friction = { viscous = 0.1 }
"""
#: A valid one-link DH chain.
CHAIN = CHAIN_HEAD + LINK


# -- URDF text ------------------------------------------------------------------------------
INERTIAL = ('<inertial><origin xyz="0.1 0.02 -0.03"/><mass value="1.5"/>'
            '<inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial>')


def write_urdf(tmp_path: Path, body: str, name: str = "robot.urdf", robot: str = "test") -> Path:
    """A URDF file ``<robot name=robot> body </robot>`` in ``tmp_path``."""
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0"?>\n<robot name="{robot}">\n{body}\n</robot>\n', encoding="utf-8")
    return path


def link(name: str, inertial: str = INERTIAL) -> str:
    return f'<link name="{name}">{inertial}</link>'


def joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    """A <joint> (with the <limit> urdfdom wants of a revolute or prismatic joint)."""
    limit = '<limit effort="1" velocity="1" lower="-3" upper="3"/>' if kind in ("revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'{limit}{extra}</joint>')


# -- a model evaluated with numbers ----------------------------------------------------------
def numeric(model: fmugen.Model) -> fmugen.Model:
    """The model with its parameter defaults substituted (no parameters left)."""
    d = model.defaults()
    links = tuple(dataclasses.replace(
        l, body=Body(sp.sympify(l.body.mass).xreplace(d), l.body.first_moment.xreplace(d),
                     l.body.inertia.xreplace(d))) for l in model.links)
    return dataclasses.replace(model, links=links, parameters=(), gravity=model.gravity.xreplace(d),
                               drives=())


def mass_and_gravity(model: fmugen.Model, x) -> tuple[np.ndarray, np.ndarray]:
    """M(x) and g(x) from fmugen's moving-frames recursion evaluated with numbers.

    M is the Hessian of T in qd (as lagrange builds it); g = -sum J_com^T m gravity with the
    velocity of a link's first moment ``R0 (m V - [h]x W) qd``.
    """
    from fmugen.derive.reference import link_kinematics
    from fmugen.model.geometry import skew

    nm = numeric(model)
    kin = link_kinematics(nm, tuple(sp.Float(float(v)) for v in x))
    n = nm.dof
    M, g = np.zeros((n, n)), np.zeros(n)
    G = np.array(nm.gravity, dtype=float).ravel()
    for l, k in zip(nm.links, kin):
        W, V, R = (np.array(a, dtype=float) for a in (k.W, k.V, k.rotation))
        m = float(l.body.mass)
        H = np.array(skew(l.body.first_moment), dtype=float)
        I = np.array(l.body.inertia, dtype=float)
        M += m * V.T @ V - V.T @ H @ W + W.T @ H @ V + W.T @ I @ W
        g -= (R @ (m * V - H @ W)).T @ G
    return M, g


#: The contact law's parameters of :func:`contact_law` (the FMU's names).
LAW_NAMES = ("contact.stiffness", "contact.dissipation", "contact.static_friction", "contact.dynamic_friction",
             "contact.stiction_velocity")


def contact_law(law: dict[str, float], depth: float, velocity) -> np.ndarray:
    """The ground's force on a point (issue 24's law, written out independently of fmugen's):
    Hunt-Crossley ``k delta (1 + d delta_dot)``, Stribeck-shaped regularized Coulomb friction."""
    k, d, mu_s, mu_d, vs = (law[n] for n in LAW_NAMES)
    velocity = np.asarray(velocity, dtype=float)
    factor = 1 - d * velocity[2]
    fn = k * depth * factor if depth > 0 and factor > 0 else 0.0
    speed = float(np.hypot(velocity[0], velocity[1]))
    s = speed / vs
    if s < 1:
        mu = mu_s * s * (2 - s)
    elif s < 3:
        x = (s - 1) / 2
        mu = mu_s - (mu_s - mu_d) * x * x * (3 - 2 * x)
    else:
        mu = mu_d
    tangential = -mu * fn * velocity[:2] / speed if speed > 0 else np.zeros(2)
    return np.array([*tangential, fn])
