"""The URDF file itself: its top-level <link> and <joint> elements, checked, as plain numbers.

Input: a path to a ``.urdf`` file. Output: a :class:`UrdfRobot` (links and joints in file order,
floats as written, and the warnings about tags it ignored), or a
:class:`~fmugen.errors.ModelError` naming the file, the element and the reason, e.g.
``robot.urdf: joint[elbow].axis: the axis has zero length``.
"""
from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import ModelError
from ..bounds import finite_number
from ..data import Limits

#: URDF joint types; ``continuous`` is read as ``revolute`` (fmugen has no position limits).
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: The attributes of <inertia>, all required by the URDF specification.
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")

Vector = tuple[float, float, float]


@dataclass(frozen=True)
class UrdfInertial:
    """A link's <inertial>: mass, the inertial frame (xyz, rpy in the link frame) and the
    inertia about the centre of mass in the inertial frame's axes (``INERTIA_KEYS`` order)."""

    mass: float
    xyz: Vector
    rpy: Vector
    inertia: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class UrdfLink:
    """A <link>; ``inertial`` is ``None`` for a massless link (no <inertial>, or all zeros).

    The inertia tensor is only read here; whether it is physical is the reader's question
    (:func:`~fmugen.model.inertia.semidefinite_problem`), asked of the links that move.
    ``spheres`` are its <collision> spheres, ``(centre in the link frame, radius)`` each (what
    ``contacts="collision-spheres"`` makes contact points of).
    """

    name: str
    inertial: UrdfInertial | None
    spheres: tuple[tuple[Vector, float], ...] = ()


@dataclass(frozen=True)
class UrdfMimic:
    """A joint's <mimic>: ``x = multiplier * x[joint] + offset``."""

    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class UrdfJoint:
    """A <joint>.

    ``kind`` is the URDF type with ``continuous`` read as ``revolute``; ``axis`` is the unit
    axis (moving joints only, ``(1, 0, 0)`` by default); ``damping`` and ``friction`` are the
    attributes of <dynamics>, ``None`` where not written (or when <dynamics> is not read);
    ``limits`` is the <limit> of a moving joint (a continuous joint's has no position limits).
    """

    name: str
    kind: str
    parent: str
    child: str
    xyz: Vector
    rpy: Vector
    axis: Vector
    mimic: UrdfMimic | None
    damping: float | None
    friction: float | None
    limits: Limits | None = None

    @property
    def moving(self) -> bool:
        """Whether the joint has one degree of freedom (revolute or prismatic)."""
        return self.kind in ("revolute", "prismatic")


@dataclass(frozen=True)
class UrdfRobot:
    """The robot: its name and its links and joints by name, in file order, and one line
    (``<file>: <field>: <reason>``) per tag that was ignored."""

    name: str
    links: dict[str, UrdfLink]
    joints: dict[str, UrdfJoint]
    warnings: tuple[str, ...] = ()


class _Parser:
    """Reads the elements of one file; holds its path for the error messages."""

    def __init__(self, path: Path, dynamics: bool) -> None:
        self.path = path
        self.dynamics = dynamics
        self.warnings: list[str] = []

    def fail(self, field: str, reason: str) -> ModelError:
        return ModelError(self.path, field, reason)

    def warn(self, field: str, reason: str) -> None:
        self.warnings.append(str(ModelError(self.path, field, reason)))

    def attribute(self, element: ET.Element, name: str, field: str) -> str:
        value = element.get(name)
        if value is None:
            raise self.fail(field, f"missing required attribute {name!r} of <{element.tag}>")
        return value

    def number(self, text: str, field: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise self.fail(field, f"expected a number, got {text!r}") from None
        if not math.isfinite(value):
            raise self.fail(field, f"expected a finite number, got {text!r}")
        return value

    def vector(self, element: ET.Element | None, name: str, field: str, default: Vector) -> Vector:
        if element is None or element.get(name) is None:
            return default
        text = element.get(name, "")
        parts = text.split()
        if len(parts) != 3:
            raise self.fail(f"{field}.{name}", f"expected 3 numbers, got {text!r}")
        x, y, z = (self.number(p, f"{field}.{name}") for p in parts)
        return (x, y, z)

    def name_of(self, element: ET.Element, field: str) -> str:
        name = self.attribute(element, "name", field)
        if not name.strip():
            raise self.fail(field, "the name is empty")
        if "*/" in name:
            raise self.fail(field, f"the name {name!r} may not contain '*/' (it goes into C comments)")
        return name

    # -- elements ---------------------------------------------------------------------------
    def link(self, element: ET.Element, index: int) -> UrdfLink:
        name = self.name_of(element, f"link[#{index + 1}]")
        return UrdfLink(name, self.inertial(element, name), self.spheres(element, name))

    def spheres(self, element: ET.Element, name: str) -> tuple[tuple[Vector, float], ...]:
        """The centres (link frame) and radii of a link's <collision> spheres."""
        found = []
        for k, collision in enumerate(element.findall("collision"), start=1):
            sphere = collision.find("geometry/sphere")
            if sphere is None:
                continue
            field = f"link[{name}].collision[#{k}]"
            radius = self.number(self.attribute(sphere, "radius", f"{field}.sphere"), f"{field}.sphere.radius")
            if radius < 0:
                raise self.fail(f"{field}.sphere.radius", f"must not be negative, got {radius:g}")
            origin = collision.find("origin")
            xyz = self.vector(origin, "xyz", f"{field}.origin", (0.0, 0.0, 0.0))  # (rpy turns a sphere into itself)
            found.append((xyz, radius))
        return tuple(found)

    def inertial(self, element: ET.Element, name: str) -> UrdfInertial | None:
        """A link's <inertial>, ``None`` for none (or all zeros)."""
        field = f"link[{name}].inertial"
        inertial = element.find("inertial")
        if inertial is None:
            return None
        origin = inertial.find("origin")
        xyz = self.vector(origin, "xyz", f"{field}.origin", (0.0, 0.0, 0.0))
        rpy = self.vector(origin, "rpy", f"{field}.origin", (0.0, 0.0, 0.0))
        mass_element = inertial.find("mass")
        if mass_element is None:
            raise self.fail(f"{field}.mass", "missing required element <mass> of <inertial>")
        mass = self.number(self.attribute(mass_element, "value", f"{field}.mass"), f"{field}.mass")
        tensor_element = inertial.find("inertia")
        if tensor_element is None:
            raise self.fail(f"{field}.inertia", "missing required element <inertia> of <inertial>")
        values = tuple(
            self.number(self.attribute(tensor_element, k, f"{field}.inertia"), f"{field}.inertia.{k}")
            for k in INERTIA_KEYS
        )
        if mass < 0:
            raise self.fail(f"{field}.mass", f"the mass must not be negative, got {mass:g}")
        if mass == 0 and not any(values):
            return None  # how xacro writes "no inertial"
        # the generated code computes m c and I_c + m (c'c E - c c'): a far centre overflows them
        finite_number(self.path, f"{field}.origin.xyz", mass * max(1.0, sum(c * c for c in xyz)),
                      "with this centre of mass, the inertia about the link origin")
        # a point mass (zero tensor) and a zero mass with a tensor are kept as written
        return UrdfInertial(mass, xyz, rpy, values)  # type: ignore[arg-type]

    def joint(self, element: ET.Element, index: int) -> UrdfJoint:
        name = self.name_of(element, f"joint[#{index + 1}]")
        field = f"joint[{name}]"
        urdf_type = self.attribute(element, "type", field)
        if urdf_type not in JOINT_TYPES:
            raise self.fail(
                f"{field}.type",
                f"unknown joint type {urdf_type!r} (expected {', '.join(JOINT_TYPES[:-1])} or {JOINT_TYPES[-1]})",
            )
        kind = "revolute" if urdf_type == "continuous" else urdf_type
        links = []
        for role in ("parent", "child"):
            tag = element.find(role)
            if tag is None:
                raise self.fail(f"{field}.{role}", f"missing required element <{role} link=...>")
            links.append(self.attribute(tag, "link", f"{field}.{role}"))
        origin = element.find("origin")
        xyz = self.vector(origin, "xyz", f"{field}.origin", (0.0, 0.0, 0.0))
        rpy = self.vector(origin, "rpy", f"{field}.origin", (0.0, 0.0, 0.0))
        axis: Vector = (1.0, 0.0, 0.0)
        mimic = limits = None
        damping = friction = None
        if kind in ("revolute", "prismatic"):
            axis = self.vector(element.find("axis"), "xyz", f"{field}.axis", axis)
            norm = math.sqrt(sum(a * a for a in axis))
            if norm <= 1e-12:
                raise self.fail(f"{field}.axis", f"the axis {axis} has zero length")
            axis = (axis[0] / norm, axis[1] / norm, axis[2] / norm)
            mimic = self.mimic(element.find("mimic"), f"{field}.mimic")
            dyn = element.find("dynamics") if self.dynamics else None
            if dyn is not None:
                damping, friction = (self.optional_nonnegative(dyn, k, f"{field}.dynamics.{k}")
                                     for k in ("damping", "friction"))
            limits = self.limits(element.find("limit"), f"{field}.limit", urdf_type != "continuous")
        elif element.find("mimic") is not None:
            self.warn(f"{field}.mimic", f"a {kind} joint does not move: its <mimic> is ignored")
        return UrdfJoint(name, kind, links[0], links[1], xyz, rpy, axis, mimic, damping, friction, limits)

    def limits(self, element: ET.Element | None, field: str, positions: bool) -> Limits | None:
        """A <limit>: effort and velocity, and lower and upper where ``positions``."""
        if element is None:
            return None
        lower = upper = None
        if positions:
            lower, upper = (self.optional_number(element, k, f"{field}.{k}") for k in ("lower", "upper"))
        effort, velocity = (self.optional_nonnegative(element, k, f"{field}.{k}") for k in ("effort", "velocity"))
        return Limits(lower, upper, effort, velocity)

    def mimic(self, element: ET.Element | None, field: str) -> UrdfMimic | None:
        if element is None:
            return None
        target = self.attribute(element, "joint", field)
        multiplier = self.number(element.get("multiplier", "1"), f"{field}.multiplier")
        offset = self.number(element.get("offset", "0"), f"{field}.offset")
        return UrdfMimic(target, multiplier, offset)

    def optional_number(self, element: ET.Element, name: str, field: str) -> float | None:
        text = element.get(name)
        return None if text is None else self.number(text, field)

    def optional_nonnegative(self, element: ET.Element, name: str, field: str) -> float | None:
        value = self.optional_number(element, name, field)
        if value is None:
            return None
        if value < 0:
            raise self.fail(field, f"must not be negative, got {value:g}")
        return value


def inertia_matrix(values: tuple[float, ...]) -> np.ndarray:
    """The symmetric 3x3 tensor of ``(ixx, ixy, ixz, iyy, iyz, izz)``."""
    xx, xy, xz, yy, yz, zz = values
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=float)


def parse_urdf(path: Path, *, dynamics: bool = True) -> UrdfRobot:
    """Read and check the top-level <link> and <joint> elements of a URDF file.

    Other elements (<transmission>, <gazebo>, <material>, xacro leftovers) and anything nested
    elsewhere are ignored. Nothing is written.

    Parameters
    ----------
    path
        The ``.urdf`` file.
    dynamics
        Read the <dynamics> elements of the joints (``False``: ignore them entirely).

    Returns
    -------
    UrdfRobot
        The links and joints in file order; the tree itself is checked by the caller.
    """
    parser = _Parser(path, dynamics)
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise ModelError(path, "", "file not found") from None
    except OSError as exc:
        raise ModelError(path, "", f"cannot read the file ({exc})") from None
    try:
        top = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(path, "", f"not valid XML ({exc})") from None
    if top.tag != "robot":
        raise ModelError(path, "", f"the top element is <{top.tag}>, not <robot>: not a URDF file")
    name = parser.attribute(top, "name", "robot")
    links: dict[str, UrdfLink] = {}
    joints: dict[str, UrdfJoint] = {}
    for element in top:
        if element.tag == "link":
            link = parser.link(element, len(links))
            if link.name in links:
                raise parser.fail(f"link[{link.name}]", "duplicate link name")
            links[link.name] = link
        elif element.tag == "joint":
            joint = parser.joint(element, len(joints))
            if joint.name in joints:
                raise parser.fail(f"joint[{joint.name}]", "duplicate joint name")
            joints[joint.name] = joint
    for joint in list(joints.values()):
        if joint.mimic is not None and joint.mimic.joint not in joints:
            parser.warn(f"joint[{joint.name}].mimic", f"mimics joint {joint.mimic.joint!r}, which does not "
                        "exist: the <mimic> is ignored and the joint has a coordinate of its own")
            joints[joint.name] = dataclasses.replace(joint, mimic=None)
    return UrdfRobot(name, links, joints, tuple(parser.warnings))
