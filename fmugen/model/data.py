"""The robot model's data classes: what the readers produce and every later stage reads.

Input: values from a reader (TOML, URDF). Output: a :class:`Model` of declared parameters,
generalized coordinates and either a kinematic tree of rigid links or a free Lagrangian.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import sympy as sp

from .geometry import skew
from .inertia import steiner

JointType = Literal["revolute", "prismatic"]

def coordinate_symbols(n: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """The SymPy symbols of the generalized coordinates and velocities, ``q1..qn``, ``qd1..qdn``."""
    q = tuple(sp.Symbol(f"q{i + 1}") for i in range(n))
    qd = tuple(sp.Symbol(f"qd{i + 1}") for i in range(n))
    return q, qd


def acceleration_symbols(n: int) -> tuple[sp.Symbol, ...]:
    """The SymPy symbols of the generalized accelerations, ``qdd1..qddn``."""
    return tuple(sp.Symbol(f"qdd{i + 1}") for i in range(n))


@dataclass(frozen=True)
class Parameter:
    """A declared model parameter: a tunable FMU parameter and a field of the C ``p[]`` array.

    Parameters
    ----------
    name
        Identifier used in expressions, in C and in the FMU.
    value
        Default value.
    unit
        Unit string (Modelica notation, e.g. ``"kg.m2"``).
    description
        One line for the FMU and the generated header.
    """

    name: str
    value: float
    unit: str
    description: str

    @property
    def symbol(self) -> sp.Symbol:
        """The SymPy symbol of this parameter."""
        return sp.Symbol(self.name)


@dataclass(frozen=True)
class Limits:
    """A joint's limits as its URDF <limit> gives them; ``None`` where not given.

    Descriptive unless the model's stops make them act (``joint_stops``, :mod:`fmugen.model.stops`):
    the effort becomes the ``min``/``max`` of the joint's FMU input (and its clip, ``clip_effort``). ``lower``, ``upper`` in rad or m, ``effort`` in N.m or N,
    ``velocity`` in rad/s or m/s.
    """

    lower: float | None = None
    upper: float | None = None
    effort: float | None = None
    velocity: float | None = None

    @property
    def bounded(self) -> bool:
        """Whether the position limits give an interval (``lower < upper``)."""
        return self.lower is not None and self.upper is not None and self.lower < self.upper


@dataclass(frozen=True)
class Coordinate:
    """A generalized coordinate: a joint variable or a free coordinate of a Lagrangian model.

    ``start`` and ``start_velocity`` are the initial state (rad or m, rad/s or m/s): the start
    values of the FMU's ``q[k]`` and ``qd[k]``.
    ``limits`` are the joint's URDF limits, if it has any (see :class:`Limits`).
    ``stop``: the joint's stop at its position limits, ``"impact"`` or ``"penalty"``
    (:mod:`fmugen.model.stops`; a reader stores a joint's own request there, also ``"none"``,
    and :func:`~fmugen.model.stops.with_stops` resolves it); ``None``: the limits do not act.
    ``clip_effort``: the generalized force is limited to ``limits.effort``.
    """

    name: str
    kind: JointType
    description: str = ""
    start: float = 0.0
    start_velocity: float = 0.0
    limits: Limits | None = None
    stop: str | None = None
    clip_effort: bool = False

    @property
    def unit(self) -> str:
        """Unit of the coordinate: ``rad`` or ``m``."""
        return "rad" if self.kind == "revolute" else "m"

    @property
    def rate_unit(self) -> str:
        """Unit of the velocity."""
        return self.unit + "/s"

    @property
    def force_unit(self) -> str:
        """Unit of the generalized force that does work on this coordinate."""
        return "N.m" if self.kind == "revolute" else "N"


@dataclass(frozen=True)
class Frame:
    """A fixed rigid transform: ``x_parent = rotation @ x_child + translation``."""

    rotation: sp.Matrix
    translation: sp.Matrix

    @staticmethod
    def identity() -> "Frame":
        """The identity transform."""
        return Frame(sp.eye(3), sp.zeros(3, 1))

    def then(self, other: "Frame") -> "Frame":
        """The transform of ``self`` followed by ``other`` (``self @ other``)."""
        return Frame(
            self.rotation * other.rotation, self.rotation * other.translation + self.translation
        )


@dataclass(frozen=True)
class Body:
    """Inertial data of a rigid body, about the origin of its own frame.

    Kept as mass, first moment ``h = m c`` and rotational inertia about the frame origin
    ``I_o = I_c + m [c]x^T [c]x``: the kinetic energy is linear in these, rigid bodies merge by
    adding them (no division by a mass, so massless links are fine), and the generated
    expressions stay short.

    ``parts`` remembers how the body was made, when it was made with :meth:`from_com`,
    :meth:`moved`, ``+`` and :meth:`empty`: the body is the sum over ``parts`` of
    ``from_com(mass, com, inertia_com).moved(frame)``. The derivation uses it to compute a merged
    body (a hand and its fingers on a flange, say) in few operations when the parameters stay
    symbolic; ``None`` means unknown (the body was given as ``(mass, first_moment, inertia)``).
    """

    mass: sp.Expr
    first_moment: sp.Matrix
    inertia: sp.Matrix
    parts: tuple[tuple[sp.Expr, sp.Matrix, sp.Matrix, "Frame"], ...] | None = field(
        default=None, compare=False, repr=False)

    @staticmethod
    def from_com(mass: sp.Expr, com: sp.Matrix, inertia_com: sp.Matrix) -> "Body":
        """A body from its mass, centre of mass and inertia about the centre of mass."""
        com = sp.Matrix(com)
        mass = sp.sympify(mass)
        return Body(mass, mass * com, sp.Matrix(inertia_com) + steiner(mass, com),
                    ((mass, com, sp.Matrix(inertia_com), Frame.identity()),))

    def moved(self, frame: "Frame") -> "Body":
        """The same body described in a parent frame, given ``frame`` (child in parent)."""
        R, p = frame.rotation, frame.translation
        h = R * self.first_moment
        sp_ = skew(p)
        inertia = R * self.inertia * R.T - self.mass * sp_ * sp_ - sp_ * skew(h) - skew(h) * sp_
        parts = None if self.parts is None else tuple((m, c, I, frame.then(f)) for m, c, I, f in self.parts)
        return Body(self.mass, self.mass * p + h, inertia, parts)

    def __add__(self, other: "Body") -> "Body":
        parts = None if self.parts is None or other.parts is None else self.parts + other.parts
        return Body(self.mass + other.mass, self.first_moment + other.first_moment,
                    self.inertia + other.inertia, parts)

    @staticmethod
    def empty() -> "Body":
        """No mass at all."""
        return Body(sp.Integer(0), sp.zeros(3, 1), sp.zeros(3, 3), ())


@dataclass(frozen=True)
class Drive:
    """The actuator and friction of one generalized coordinate.

    The rotor of inertia ``motor_inertia`` behind a gear of ratio ``n`` adds ``n^2 I_m`` to the
    coordinate's diagonal inertia. Friction is ``f = (b_l + n^2 b_m) qd + F_c tanh(qd / v_c)``:
    viscous on link and motor side and Coulomb friction smoothed over the velocity scale
    ``coulomb_velocity`` so that the ODE stays Lipschitz.
    """

    motor_inertia: sp.Expr = sp.Integer(0)
    gear_ratio: sp.Expr = sp.Integer(1)
    viscous: sp.Expr = sp.Integer(0)
    motor_viscous: sp.Expr = sp.Integer(0)
    coulomb: sp.Expr = sp.Integer(0)
    coulomb_velocity: sp.Expr = sp.Rational(1, 100)


@dataclass(frozen=True)
class Link:
    """A rigid link and the joint that moves it relative to its parent.

    The link's frame is ``parent frame . origin . motion(x) . offset``, where ``motion`` is a
    rotation about (revolute) or a translation along (prismatic) ``axis`` by the joint
    variable ``x = multiplier * q[coordinate] + joint_offset`` (a mimic joint has a multiplier
    other than 1), given in the frame reached after ``origin``. Standard DH puts the motion
    first (``origin`` is the identity), modified DH and URDF put it last (``offset`` is the
    identity).

    Parameters
    ----------
    name
        Joint name.
    joint
        ``"revolute"`` or ``"prismatic"``.
    parent
        Index of the parent link, -1 for the fixed base. Parents come before children.
    origin, axis, offset
        The kinematics, see above. ``axis`` is a unit 3-vector.
    body
        Inertial data in the link frame (rigidly attached bodies already merged in).
    coordinate
        Index of the generalized coordinate that drives the joint.
    multiplier, joint_offset
        See above.
    """

    name: str
    joint: JointType
    parent: int
    origin: Frame
    axis: sp.Matrix
    offset: Frame
    body: Body
    coordinate: int
    multiplier: sp.Expr = sp.Integer(1)
    joint_offset: sp.Expr = sp.Integer(0)


@dataclass(frozen=True)
class ExternalForce:
    """A point of a link where an external force (and optionally a moment) acts.

    The force ``F_<name>`` (and moment ``M_<name>``) are inputs, expressed in the root frame;
    they enter the equations as ``J_p^T F + J_w^T M``.
    """

    name: str
    link: int
    point: sp.Matrix
    moment: bool = False
    link_name: str = ""  # the link as the model file names it (a URDF link may be merged away)


@dataclass(frozen=True)
class Contact:
    """A contact point: a sphere on a link that the ground plane z = ``ground.height`` pushes.

    Its force acts at the force point of the same name (:attr:`Model.forces`: the sphere's
    centre, no moment); ``radius`` is the sphere's, m. The law is :mod:`fmugen.derive.contact`'s.
    """

    name: str
    radius: float


@dataclass(frozen=True)
class NamedFrame:
    """A frame rigidly attached to a link, by name: what ``<name>_frame_pose`` reports.

    ``pose`` is the frame in the link's frame (``link`` indexes :attr:`Model.links`; -1 is the
    fixed base, for a frame that never moves).
    """

    name: str
    link: int
    pose: Frame


@dataclass(frozen=True)
class FloatingBase:
    """The root link moving freely in the world: Pinocchio's free-flyer joint at the root.

    The configuration starts with the base's position in the world and its orientation as a
    unit quaternion stored ``(x, y, z, w)`` (Pinocchio's order; MuJoCo stores ``w`` first); the
    velocity starts with the base's linear, then angular velocity, both in the base frame.
    ``body`` is the root link's inertial data (and that of the links fixed to it) in its frame.
    ``start`` is the initial configuration of the base (position, quaternion x y z w) and
    ``start_velocity`` its initial velocity (linear, angular, base frame): the start values of
    the FMU's ``q[1..7]`` and ``qd[1..6]``.
    """

    name: str
    body: Body
    start: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    start_velocity: tuple[float, ...] = (0.0,) * 6


@dataclass(frozen=True)
class Lagrangian:
    """A model written directly as kinetic and potential energy in the coordinates.

    ``kinetic`` and ``potential`` use the symbols of :func:`coordinate_symbols`; ``forces``
    are the non-conservative generalized forces (besides the inputs ``u``) in q and qd.
    """

    kinetic: sp.Expr
    potential: sp.Expr
    forces: sp.Matrix


@dataclass(frozen=True)
class Experiment:
    """The experiment a model file proposes: the FMU's DefaultExperiment and the defaults of
    ``fmugen simulate`` (seconds; ``tolerance`` is relative, ``None`` when not given)."""

    start_time: float = 0.0
    stop_time: float = 10.0
    step: float = 1e-3
    tolerance: float | None = None


@dataclass(frozen=True)
class Model:
    """A robot model, ready for :func:`fmugen.derive`.

    Exactly one of ``links`` (a kinematic tree) and ``lagrangian`` describes the mechanics.
    ``drives`` has one entry per coordinate for a kinematic tree (empty for a Lagrangian).
    ``frames`` names the link frames where they are not the links' own (a URDF names its links,
    merged ones too, apart from its joints); empty means one frame per link, named as the link.
    ``warnings`` are what the reader accepted but found odd, one line each
    (``<file>: <field>: <reason>``, e.g. an inertia tensor that is not positive semi-definite).
    ``floating_base``: the root link moves freely (a link's ``parent`` -1 is then that body, and
    so is a frame's or a force's ``link`` -1); ``None``: the root is fixed to the world.
    ``contacts``: points touching the ground, each also a force point of :attr:`forces`.
    """

    name: str
    description: str
    source: str
    parameters: tuple[Parameter, ...]
    coordinates: tuple[Coordinate, ...]
    gravity: sp.Matrix
    links: tuple[Link, ...] = ()
    lagrangian: Lagrangian | None = None
    drives: tuple[Drive, ...] = ()
    forces: tuple[ExternalForce, ...] = ()
    metadata: dict[str, str] = field(default_factory=dict)
    frames: tuple[NamedFrame, ...] = ()
    experiment: Experiment = field(default_factory=Experiment)
    warnings: tuple[str, ...] = ()
    floating_base: FloatingBase | None = None
    contacts: tuple[Contact, ...] = ()

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the generalized coordinates, in order."""
        return tuple(c.name for c in self.coordinates)

    @property
    def dof(self) -> int:
        """Number of generalized coordinates (the joints; a floating base adds :attr:`nv` - n)."""
        return len(self.coordinates)

    @property
    def nq(self) -> int:
        """Length of the configuration: the joints, and 7 more for a floating base."""
        return self.dof + (7 if self.floating_base is not None else 0)

    @property
    def nv(self) -> int:
        """Length of the velocity and of the generalized forces: the joints, 6 more for a floating base."""
        return self.dof + (6 if self.floating_base is not None else 0)

    def defaults(self) -> dict[sp.Symbol, float]:
        """Parameter symbols mapped to their default values."""
        return {p.symbol: p.value for p in self.parameters}

    def kinematic_frames(self) -> tuple[NamedFrame, ...]:
        """The frames of the kinematics functions: every link's frame, then every force point.

        A force point's frame is the point with the axes of the link it was declared on (for a
        link merged into another, that link's axes, not its host's).
        """
        links = self.frames or tuple(NamedFrame(link.name, i, Frame.identity()) for i, link in enumerate(self.links))
        by_name = {f.name: f for f in links}
        points = []
        for force in self.forces:
            declared = by_name.get(force.link_name)
            rotation = declared.pose.rotation if declared is not None and declared.link == force.link else sp.eye(3)
            points.append(NamedFrame(force.name, force.link, Frame(rotation, sp.Matrix(force.point))))
        return links + tuple(points)
