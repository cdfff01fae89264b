"""The URDF model reader: a fixed-base kinematic tree with tunable inertial parameters.

Input: a path to a ``.urdf`` file and the reader options (locked joints, root and tip links,
friction, gravity, an actuator overlay). Output: a validated :class:`~fmugen.model.Model`, or a
:class:`~fmugen.errors.ModelError` naming the file, the element and the reason.

What becomes what:

- Each revolute, continuous or prismatic joint that is neither locked nor a mimic joint is one
  generalized coordinate, named after the joint, in Pinocchio's order (see
  :mod:`fmugen.model_urdf_tree`). A mimic joint moves with the coordinate of the joint it
  mimics (transitively); a locked joint, and a mimic of one, is frozen and merged like a
  fixed joint. Floating and planar joints are rejected; the root link is fixed to the world,
  or with ``floating_base`` moves freely (Pinocchio's free-flyer).
- Fixed joints merge the child's body into the parent's; the children move along with composed
  origins. Whatever is rigidly attached to the root link (the fixed base) does not move and
  is dropped (on a floating base it is the base's body).
- Per link with mass: parameters ``m_<link>`` (kg), ``cx_<link>, cy_<link>, cz_<link>`` (m,
  the <inertial> origin in the link frame) and ``Ixx_<link>, Iyy_, Izz_, Ixy_, Ixz_, Iyz_``
  (kg.m2, about the centre of mass in the inertial frame's axes; the frame's rpy rotation is
  applied as ``R I R^T``). Gravity is ``g`` (m/s2) along -z of the root frame, or along the
  direction of the ``gravity`` option with ``g`` its magnitude.
- <dynamics> ``damping`` and ``friction`` become ``damping_<joint>`` (N.m.s/rad or N.s/m) and
  ``friction_<joint>`` (N.m or N); the Coulomb friction is smoothed as ``tanh(qd / v)`` with
  ``coulomb_velocity`` (rad/s, 0.01) for revolute and ``coulomb_velocity_linear`` (m/s, 0.001)
  for prismatic coordinates. A mimic joint's friction acts on the mimicked coordinate
  (``multiplier^2`` times its damping, ``|multiplier|`` times its Coulomb friction).
- The overlay (:mod:`fmugen.model_urdf_overlay`) adds rotors, gears, friction and force points.
- Inertia as published: only a moving link's tensor is checked, and one that is not positive
  semi-definite or violates the triangle inequality beyond round-off is kept with a warning
  (an error with ``strict_inertia``). <limit> goes to :attr:`Coordinate.limits`.

Angles within 1e-9 of a multiple of pi/2 and axis components within 1e-12 of 0 or +-1 are made
exact, so that such rotations have exact 0 and 1 entries; other numbers stay SymPy Floats.
"""
from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import sympy as sp

from ...errors import ModelError
from ..data import Body, Contact, Coordinate, Drive, ExternalForce, FloatingBase, Frame, Link, Model, NamedFrame, Parameter
from ..inertia import semidefinite_problem
from ..names import c_stem, identifier
from .contacts import contact_forces, contact_parameters, contact_specs
from .numbers import exact_angle, exact_number, exact_unit, motion_frame, origin_frame, rpy_rotation
from .overlay import Overlay, read_overlay
from .tree import JointRole, check_lock, joint_role, select
from .xml import INERTIA_KEYS, UrdfJoint, UrdfLink, UrdfRobot, inertia_matrix, parse_urdf

#: The keyword options of :func:`read_urdf_model` (``load_model`` passes them on).
URDF_OPTIONS = ("lock", "root", "tip", "friction", "gravity", "actuators", "strict_inertia", "floating_base",
                "contacts", "contact")
#: Smoothing velocity of Coulomb friction: (parameter name, default, unit) per coordinate kind.
_COULOMB_VELOCITY = {
    "revolute": ("coulomb_velocity", 0.01, "rad/s"),
    "prismatic": ("coulomb_velocity_linear", 0.001, "m/s"),
}


# -- names ------------------------------------------------------------------------------------
class _Names:
    """Identifiers made from URDF names, unique per namespace up to case and underscores
    (the generated C upper-cases parameter names), remembered per original name."""

    def __init__(self) -> None:
        self.made: dict[tuple[str, str], str] = {}
        self.taken: dict[str, set[str]] = {}

    def __call__(self, space: str, name: str) -> str:
        if (space, name) not in self.made:
            stem = identifier(name, space)
            taken = self.taken.setdefault(space, set())
            candidate, k = stem, 1
            while candidate.upper() in taken:
                k += 1
                candidate = f"{stem}_{k}"
            taken.add(candidate.upper())
            self.made[space, name] = candidate
        return self.made[space, name]


# -- options ----------------------------------------------------------------------------------
def _real(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _gravity(path: Path, gravity: Sequence[float] | None, frame: str = "root frame") -> tuple[list[Parameter], sp.Matrix]:
    g = sp.Symbol("g")
    if gravity is None:
        return [Parameter("g", 9.81, "m/s2", f"gravitational acceleration, along -z of the {frame}")], \
            sp.Matrix([0, 0, -g])
    if isinstance(gravity, (str, bytes)) or not isinstance(gravity, Sequence) or len(gravity) != 3 \
            or not all(_real(v) for v in gravity):
        raise ModelError(path, "gravity", f"expected 3 finite numbers (m/s2), got {gravity!r}")
    size = math.sqrt(sum(float(v) ** 2 for v in gravity))
    if size == 0:
        return [], sp.zeros(3, 1)
    direction = exact_unit([float(v) / size for v in gravity])
    text = ", ".join(f"{float(v) / size:g}" for v in gravity)
    return [Parameter("g", size, "m/s2", f"gravitational acceleration, along ({text}) of the {frame}")], \
        direction * g


# -- bodies and drives ------------------------------------------------------------------------
def _inertial_body(link: UrdfLink, ident: str) -> tuple[Body, list[Parameter]]:
    """The link's body in its frame, its inertial data as parameters."""
    data = link.inertial
    assert data is not None
    where = f"of link {link.name}"
    params = [Parameter(f"m_{ident}", data.mass, "kg", f"mass {where}")]
    params += [Parameter(f"c{a}_{ident}", data.xyz[i], "m", f"centre of mass {a} {where}, in its frame")
               for i, a in enumerate("xyz")]
    params += [Parameter(f"I{k[1:]}_{ident}", v, "kg.m2",
                         f"inertia {k[1:]} {where} about its centre of mass, inertial frame axes")
               for k, v in zip(INERTIA_KEYS, data.inertia)]
    m, cx, cy, cz, xx, xy, xz, yy, yz, zz = (p.symbol for p in params)
    R = rpy_rotation(data.rpy)
    tensor = sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    if R != sp.eye(3):
        tensor = R * tensor * R.T
    return Body.from_com(m, sp.Matrix([cx, cy, cz]), tensor), params


def _friction_parameters(joint: UrdfJoint, ident: str, overlay: dict[str, float]) -> dict[str, Parameter]:
    """``damping`` and ``friction`` of a joint (URDF <dynamics>, overridden by the overlay)."""
    revolute = joint.kind == "revolute"
    out = {}
    damping = overlay.get("viscous", joint.damping)
    if damping is not None:
        out["damping"] = Parameter(f"damping_{ident}", damping, "N.m.s/rad" if revolute else "N.s/m",
                                   f"viscous friction of joint {joint.name} (link side)")
    coulomb = overlay.get("coulomb", joint.friction)
    if coulomb is not None:
        out["friction"] = Parameter(f"friction_{ident}", coulomb, "N.m" if revolute else "N",
                                    f"Coulomb friction of joint {joint.name}")
    return out


def _motor_parameters(joint: UrdfJoint, ident: str, overlay: dict[str, float]) -> dict[str, Parameter]:
    """The rotor of a joint (overlay only); the motor side is rotary also for a prismatic joint."""
    specs = {
        "motor_inertia": (f"Im_{ident}", "kg.m2", "rotor inertia of the motor of joint"),
        "gear_ratio": (f"n_{ident}", "1" if joint.kind == "revolute" else "rad/m", "gear ratio of joint"),
        "motor_viscous": (f"bm_{ident}", "N.m.s/rad", "motor-side viscous friction of joint"),
    }
    return {key: Parameter(name, overlay[key], unit, f"{text} {joint.name}")
            for key, (name, unit, text) in specs.items() if key in overlay}


# -- the reader -------------------------------------------------------------------------------
@dataclass
class _Tree:
    """The selected tree being turned into links: the joints in order and how they move, and
    for each URDF link the output link carrying it (``host``, -1 for the base) and its
    ``pose`` in that link's frame."""

    base: str
    joints: list[UrdfJoint]
    roles: dict[str, JointRole]
    free: list[UrdfJoint]
    host: dict[str, int] = field(default_factory=dict)
    pose: dict[str, Frame] = field(default_factory=dict)

    def coordinate(self, joint: UrdfJoint) -> int:
        """Index of the coordinate that moves ``joint`` (a non-rigid one)."""
        target = self.roles[joint.name].target
        return next(k for k, j in enumerate(self.free) if j.name == target)


def _links(tree: _Tree) -> list[dict]:
    """The fields of the output links (bodies still empty); fills ``tree.host`` and ``tree.pose``.

    A moving joint starts a link whose origin is composed of the fixed transforms since the
    last moving joint; a fixed or locked joint carries its child on the parent's link.
    """
    tree.host[tree.base], tree.pose[tree.base] = -1, Frame.identity()
    links: list[dict] = []
    for joint in tree.joints:
        role = tree.roles[joint.name]
        origin = tree.pose[joint.parent].then(origin_frame(joint.xyz, joint.rpy))
        if role.rigid:
            tree.host[joint.child] = tree.host[joint.parent]
            tree.pose[joint.child] = origin.then(motion_frame(joint, role.value)) if joint.moving else origin
            continue
        tree.host[joint.child], tree.pose[joint.child] = len(links), Frame.identity()
        links.append(dict(
            name=joint.name, joint=joint.kind, parent=tree.host[joint.parent], origin=origin,
            axis=exact_unit(joint.axis), offset=Frame.identity(), body=Body.empty(),
            coordinate=tree.coordinate(joint), multiplier=exact_number(role.multiplier),
            joint_offset=exact_number(role.offset),
        ))
    return links


def _check_inertia(path: Path, link: UrdfLink, strict: bool) -> list[str]:
    """A warning (or with ``strict`` an error) if a link's tensor is not positive semi-definite
    or violates the triangle inequality beyond round-off; Pinocchio keeps such a tensor too."""
    assert link.inertial is not None
    problem = semidefinite_problem(inertia_matrix(link.inertial.inertia), link.inertial.mass)
    if problem is None:
        return []
    field_ = f"link[{link.name}].inertial.inertia"
    if strict:
        raise ModelError(path, field_, problem)
    return [str(ModelError(path, field_, problem + "; kept as written (--strict-inertia refuses it)"))]


def _add_bodies(path: Path, robot: UrdfRobot, tree: _Tree, links: list[dict], names: _Names,
                strict: bool, floating: bool = False) -> tuple[list[Parameter], list[str], Body]:
    """Merge each link's body into the output link carrying it; return the inertial parameters,
    the warnings about the tensors of the links that move and, with ``floating``, the body of the
    floating base (the root link and the links fixed to it; else empty: they do not move)."""
    parameters, warnings, base = [], [], Body.empty()
    for name in [tree.base] + [j.child for j in tree.joints]:
        link, host = robot.links[name], tree.host[name]
        if (host < 0 and not floating) or link.inertial is None:
            continue  # rigidly attached to the fixed base, or massless
        warnings += _check_inertia(path, link, strict)
        body, params = _inertial_body(link, names("link", name))
        parameters += params
        pose = tree.pose[name]
        moved = body if pose == Frame.identity() else body.moved(pose)
        if host < 0:
            base = base + moved
        else:
            links[host]["body"] = links[host]["body"] + moved
    return parameters, warnings, base


def _drives(tree: _Tree, overlay: Overlay, names: _Names) -> tuple[list[Drive], list[Parameter]]:
    """One drive per coordinate from <dynamics> and the overlay; a mimic joint's friction acts
    on the mimicked coordinate (its velocity is ``multiplier`` times the coordinate's)."""
    fields: list[dict[str, sp.Expr]] = [{} for _ in tree.free]
    parameters: list[Parameter] = []
    for joint in tree.joints:
        role = tree.roles[joint.name]
        if role.rigid:
            continue
        drive, m = fields[tree.coordinate(joint)], exact_number(role.multiplier)
        ident, extra = names("joint", joint.name), overlay.joints.get(joint.name, {})
        found = {**_friction_parameters(joint, ident, extra), **_motor_parameters(joint, ident, extra)}
        parameters += found.values()
        sym = {key: p.symbol for key, p in found.items()}
        if "damping" in sym:
            drive["viscous"] = drive.get("viscous", sp.Integer(0)) + m**2 * sym["damping"]
        if "friction" in sym:
            drive["coulomb"] = drive.get("coulomb", sp.Integer(0)) + abs(m) * sym["friction"]
        drive.update({key: sym[key] for key in ("motor_inertia", "gear_ratio", "motor_viscous") if key in sym})
    for kind, (name, default, unit) in _COULOMB_VELOCITY.items():
        users = [d for d, j in zip(fields, tree.free) if j.kind == kind and "coulomb" in d]
        if users:
            parameters.append(Parameter(name, overlay.friction.get(name, default), unit,
                                        f"velocity scale of the Coulomb friction of {kind} joints, "
                                        f"tanh(qd / {name})"))
            for d in users:
                d["coulomb_velocity"] = sp.Symbol(name)
    return [Drive(**d) for d in fields], parameters


def _forces(overlay: Overlay, tree: _Tree, floating: bool = False) -> list[ExternalForce]:
    """The overlay's force points on the output links, re-expressed where links were merged
    (on a floating base also on the base, link -1)."""
    forces = []
    for force in overlay.forces:
        where = f"forces.{force.name}.link"
        if force.link not in tree.host:
            raise overlay.fail(where, f"link {force.link!r} is not in the selected tree")
        if tree.host[force.link] < 0 and not floating:
            raise overlay.fail(where, f"link {force.link!r} is fixed to the base: a force there does no work")
        frame = tree.pose[force.link]
        point = frame.rotation * sp.Matrix([exact_number(x) for x in force.point]) + frame.translation
        forces.append(ExternalForce(force.name, tree.host[force.link], point, force.moment, force.link))
    return forces


def read_urdf_model(
    path: str | Path,
    *,
    lock: Mapping[str, float] | None = None,
    root: str | None = None,
    tip: str | None = None,
    friction: bool = True,
    gravity: Sequence[float] | None = None,
    actuators: str | Path | None = None,
    strict_inertia: bool = False,
    floating_base: bool = False,
    contacts: str | None = None,
    contact: Sequence[str] | None = None,
) -> Model:
    """Read a URDF file as a fixed-base robot model.

    Parameters
    ----------
    path
        The ``.urdf`` file. Only its top-level <link> and <joint> elements are read.
    lock
        Joint names mapped to values (rad or m): these joints are frozen and merged.
    root
        A link that becomes the fixed base; only its sub-tree is kept.
    tip
        A link below the root: keep only the chain from the root to it.
    friction
        Read the joints' <dynamics> damping and friction (``False``: ignore <dynamics>; the
        overlay's friction still applies).
    gravity
        The gravity vector in the root frame (m/s2); default ``(0, 0, -9.81)``.
    actuators
        An actuator overlay (TOML, see :mod:`fmugen.model_urdf_overlay`).
    strict_inertia
        Refuse a moving link whose inertia tensor is not positive semi-definite or violates
        the triangle inequality (beyond round-off). By default such a tensor is kept as written,
        as Pinocchio does, with a line in :attr:`Model.warnings`; point masses, slender rods
        and a zero mass with a non-zero tensor are always accepted.
    floating_base
        The root link moves freely, as Pinocchio's ``JointModelFreeFlyer`` at the root: its body
        (and those of the links fixed to it) is kept, the configuration starts with the base's
        position and unit quaternion ``(x, y, z, w)`` and the velocity with its linear and
        angular velocity in the base frame (:class:`~fmugen.model.FloatingBase`). A robot
        without a moving joint is then one free rigid body.
    contacts, contact
        Ground contact points (:mod:`fmugen.model.urdf.contacts`): ``"collision-spheres"`` makes
        one of every <collision> sphere, ``contact`` lists more as ``"LINK:x,y,z[:radius]"``; the
        overlay's ``[contacts.<name>]`` add to them. Each is a force point with the ground's force
        (:class:`~fmugen.model.Contact`) and the model gets the contact law's parameters.

    Returns
    -------
    Model
        The model; its coordinates are named after the joints, in Pinocchio's order, with
        their URDF <limit> (descriptive: the model has no end stops).

    Raises
    ------
    ModelError
        If the file, the overlay or an option is invalid; the message names the file, the
        element (e.g. ``joint[elbow].axis``) and the reason. Nothing is ever written.
    """
    path = Path(path)
    for option, value in (("friction", friction), ("strict_inertia", strict_inertia),
                          ("floating_base", floating_base)):
        if not isinstance(value, bool):
            raise ModelError(path, option, f"expected True or False, got {value!r}")
    robot = parse_urdf(path, dynamics=friction)
    overlay = read_overlay(Path(actuators)) if actuators is not None else Overlay()
    overlay.check(robot)
    points = contact_specs(path, robot, contacts, contact, overlay.contacts)
    base_start = overlay.base_start(floating_base)
    locks = check_lock(path, robot, lock)
    gravity_parameters, gravity_vector = _gravity(path, gravity, "world frame" if floating_base else "root frame")
    base, joints = select(path, robot, root, tip)
    kept = {j.name for j in joints}
    roles = {j.name: joint_role(path, robot, j, locks, kept) for j in joints}
    free = [j for j in joints if not roles[j.name].rigid and roles[j.name].target == j.name]
    if not free and not floating_base:
        raise ModelError(path, "", f"no moving joint below link {base!r} (all are fixed, locked or cut off)")
    tree = _Tree(base, joints, roles, free)
    names = _Names()
    links = _links(tree)
    body_parameters, inertia_warnings, base_body = _add_bodies(path, robot, tree, links, names, strict_inertia,
                                                               floating_base)
    parameters = gravity_parameters + body_parameters
    drives, drive_parameters = _drives(tree, overlay, names)
    parameters += drive_parameters
    forces = _forces(overlay, tree, floating_base)
    forces += contact_forces(path, points, tree.host, tree.pose, floating_base)
    if points:
        parameters += contact_parameters()
    _check_unique(path, parameters, forces)

    name = identifier(robot.name, "robot")
    metadata = {"urdf_root": base}
    if tip is not None:
        metadata["urdf_tip"] = tip
    if locks:
        metadata["urdf_locked"] = ", ".join(f"{k}={v:g}" for k, v in locks.items())
    return Model(
        name if name[0].isalpha() else f"robot_{name}",
        f"URDF robot {robot.name} ({len(free)} joint{'s' if len(free) != 1 else ''}"
        f"{', floating base' if floating_base else ''})",
        str(path),
        tuple(parameters),
        tuple(Coordinate(j.name, j.kind, f"URDF joint {j.name}", limits=j.limits,
                         **overlay.starts.get(j.name, {})) for j in free),
        gravity_vector,
        links=tuple(Link(**spec) for spec in links),
        drives=tuple(drives),
        forces=tuple(forces),
        metadata=metadata,
        frames=tuple(NamedFrame(name, tree.host[name], tree.pose[name]) for name in tree.host),
        experiment=overlay.experiment,
        warnings=robot.warnings + tuple(inertia_warnings),
        floating_base=FloatingBase(base, base_body, *base_start) if floating_base else None,
        contacts=tuple(Contact(c.name, c.radius) for c in points),
    )


def _check_unique(path: Path, parameters: list[Parameter], forces: list[ExternalForce]) -> None:
    """No two parameters (or force inputs) with one C name; the naming should make this hold."""
    seen: dict[str, str] = {}
    inputs = [f"{kind}_{f.name}_{i}" for f in forces for kind in ("F", "M") for i in (1, 2, 3)]
    for name in [p.name for p in parameters] + inputs:
        key = c_stem(name).upper()
        if key in seen:
            raise ModelError(path, "", f"parameter or input {name!r} clashes with {seen[key]!r}")
        seen[key] = name
