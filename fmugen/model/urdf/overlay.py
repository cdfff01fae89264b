"""The actuator overlay of a URDF model: drives, friction and external-force points in TOML.

Input: a path to a small ``.toml`` file. Output: an :class:`Overlay` (numbers per URDF joint,
force points per URDF link), or a :class:`~fmugen.errors.ModelError` naming the overlay file,
the field and the reason. The format::

    [joints.panda_joint1]       # any moving, non-mimic URDF joint
    motor_inertia = 1e-4        # rotor inertia Im, kg.m2 (motor side)         -> Im_<joint>
    gear_ratio = 100            # n, 1 (rad/m for a prismatic joint)           -> n_<joint>
    viscous = 0.5               # link-side viscous friction, N.m.s/rad (N.s/m) -> damping_<joint>
    motor_viscous = 1e-4        # motor-side viscous friction, N.m.s/rad       -> bm_<joint>
    coulomb = 0.8               # Coulomb friction, N.m (N)                    -> friction_<joint>
    start = 0.5                 # initial position, rad (m): start of q[k]
    start_velocity = 0          # initial velocity, rad/s (m/s): start of qd[k]
    stop = "penalty"            # this joint's stop at its <limit> ("impact", "penalty", "none";
                                # default: that of joint_stops / --joint-stops)

    [friction]                  # smoothing of Coulomb friction, tanh(qd / v)
    coulomb_velocity = 0.01         # rad/s, revolute joints    -> coulomb_velocity
    coulomb_velocity_linear = 0.001 # m/s, prismatic joints     -> coulomb_velocity_linear

    [forces.tcp]                # an external force input F_tcp (and moment M_tcp)
    link = "panda_hand_tcp"     # a URDF link (may be merged away by a fixed joint)
    point = [0, 0, 0]           # in that link's frame, m
    moment = true               # also a moment input (default false)

    [contacts.lf_foot]          # a ground contact point (fmugen.model.urdf.contacts)
    link = "LF_FOOT"            # a URDF link
    point = [0, 0, 0]           # the sphere's centre in that link's frame, m
    radius = 0.02               # its radius, m (default 0)

    [experiment]                # the FMU's DefaultExperiment (see fmugen.model.experiment)
    stop_time = 5.0

    [base]                      # a floating base's initial state (floating_base=True only)
    position = [0, 0, 0.5]      # the base's origin in the world, m
    rpy = [0, 0, 1.57]          # its orientation as URDF's roll, pitch, yaw (rad; R = Rz Ry Rx)
    # quaternion = [0, 0, 0, 1] # or as the unit quaternion x y z w (not both)
    velocity = [0, 0, 0]        # linear velocity in the base frame, m/s
    angular_velocity = [0, 0, 0] # angular velocity in the base frame, rad/s

Every value is a number (not an expression) and becomes the default of a tunable parameter;
``viscous`` and ``coulomb`` override the joint's URDF <dynamics> (and apply with
``friction=False`` too). Only the keys given make parameters (a missing gear ratio is 1).
Entries of joints that the ``lock``, ``root`` or ``tip`` options remove are ignored; fixed and
mimic joints have no drive of their own and are rejected.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .. import expressions
from ...errors import ModelError
from ..base_pose import BASE_KEYS, read_base_table, start_state
from ..bounds import finite_number
from ..data import Experiment
from ..experiment import START_KEYS, read_experiment
from .contacts import ContactSpec, contact_tables
from .xml import UrdfRobot

#: Keys of a ``[joints.<name>]`` table.
JOINT_KEYS = ("motor_inertia", "gear_ratio", "viscous", "motor_viscous", "coulomb")
#: Keys of the ``[friction]`` table.
FRICTION_KEYS = ("coulomb_velocity", "coulomb_velocity_linear")
_TOP_KEYS = ("joints", "friction", "forces", "contacts", "experiment", "base")
_FORCE_KEYS = ("link", "point", "moment")


@dataclass(frozen=True)
class ForcePoint:
    """A ``[forces.<name>]`` table: a point of a URDF link (in its frame) where a force acts."""

    name: str
    link: str
    point: tuple[float, float, float]
    moment: bool


@dataclass(frozen=True)
class Overlay:
    """The overlay's content; ``source`` is the file (``None`` for no overlay)."""

    source: Path | None = None
    joints: dict[str, dict[str, float]] = field(default_factory=dict)
    friction: dict[str, float] = field(default_factory=dict)
    forces: tuple[ForcePoint, ...] = ()
    starts: dict[str, dict[str, float]] = field(default_factory=dict)  # joint -> start, start_velocity, stop
    experiment: Experiment = field(default_factory=Experiment)
    base: dict[str, tuple[float, ...]] = field(default_factory=dict)  # the [base] table's vectors
    contacts: tuple[ContactSpec, ...] = ()

    def base_start(self, floating: bool) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """A floating base's start configuration (7: position, quaternion x y z w) and velocity
        (6) from the ``[base]`` table; refused for a fixed base."""
        if self.base and not floating:
            raise self.fail("base", "a [base] start state needs floating_base=True (--floating-base)")
        return start_state(self.base)

    def fail(self, field_: str, reason: str) -> ModelError:
        """An error about the overlay file."""
        return ModelError(self.source or "actuator overlay", field_, reason)

    def check(self, robot: UrdfRobot) -> None:
        """Reject joints and links the URDF does not have, and joints without a drive of their own."""
        for name in self.joints:
            joint = robot.joints.get(name)
            if joint is None:
                raise self.fail(f"joints.{name}", f"the URDF has no joint {name!r}")
            if not joint.moving:
                raise self.fail(f"joints.{name}", f"joint {name!r} is {joint.kind}: it has no drive")
            if joint.mimic is not None:
                raise self.fail(
                    f"joints.{name}",
                    f"joint {name!r} mimics {joint.mimic.joint!r} and has no coordinate of its own; "
                    "give the drive to the mimicked joint",
                )
        for force in self.forces:
            if force.link not in robot.links:
                raise self.fail(f"forces.{force.name}.link", f"the URDF has no link {force.link!r}")
        for contact in self.contacts:
            if contact.link not in robot.links:
                raise self.fail(f"contacts.{contact.name}.link", f"the URDF has no link {contact.link!r}")


def _table(source: Path, field_: str, value: object, allowed: tuple[str, ...] | None = None) -> dict:
    """``value`` as a table, with only ``allowed`` keys (any keys if ``None``)."""
    if not isinstance(value, dict):
        raise ModelError(source, field_, f"expected a table, got {type(value).__name__}")
    unknown = sorted(set(value) - set(allowed)) if allowed is not None else []
    if unknown:
        where = f"{field_}.{unknown[0]}" if field_ else unknown[0]
        raise ModelError(source, where, f"unknown key (allowed: {', '.join(allowed or ())})")
    return value


def _number(source: Path, field_: str, value: object, sign: str = "non-negative") -> float:
    """A finite number that is ``"non-negative"``, ``"positive"`` or ``"any"``."""
    value = finite_number(source, field_, value)  # also an integer beyond the doubles
    if (sign == "positive" and value <= 0) or (sign == "non-negative" and value < 0):
        raise ModelError(source, field_, f"must be {sign}, got {value!r}")
    return float(value)


def read_overlay(path: Path) -> Overlay:
    """Read and check an actuator overlay file (format: see the module docstring).

    Parameters
    ----------
    path
        The ``.toml`` overlay.

    Returns
    -------
    Overlay
        Its content; names are checked against the URDF by :meth:`Overlay.check`.
    """
    from ..toml import load_toml

    data = load_toml(path, "actuator overlay file")
    _table(path, "", data, _TOP_KEYS)
    joints: dict[str, dict[str, float]] = {}
    starts: dict[str, dict[str, float]] = {}
    for name, table in _table(path, "joints", data.get("joints", {})).items():
        where = f"joints.{name}"
        values = _table(path, where, table, JOINT_KEYS + START_KEYS + ("stop",))
        joints[name] = {
            key: _number(path, f"{where}.{key}", values[key], "positive" if key == "gear_ratio" else "non-negative")
            for key in JOINT_KEYS if key in values
        }
        starts[name] = {key: _number(path, f"{where}.{key}", values[key], "any") for key in START_KEYS if key in values}
        if "stop" in values:  # the joint's own stop mode (fmugen.model.stops), beside its start state
            from ..stops import JOINT_STOP_VALUES

            if values["stop"] not in JOINT_STOP_VALUES:
                raise ModelError(path, f"{where}.stop",
                                 f"expected one of {', '.join(JOINT_STOP_VALUES)}, got {values['stop']!r}")
            starts[name]["stop"] = values["stop"]
    friction = {
        key: _number(path, f"friction.{key}", value, "positive")
        for key, value in _table(path, "friction", data.get("friction", {}), FRICTION_KEYS).items()
    }
    forces = []
    for name, table in _table(path, "forces", data.get("forces", {})).items():
        where = f"forces.{name}"
        expressions.check_name(path, where, name, set())
        spec = _table(path, where, table, _FORCE_KEYS)
        if "link" not in spec:
            raise ModelError(path, f"{where}.link", "missing required key")
        if not isinstance(spec["link"], str):
            raise ModelError(path, f"{where}.link", "expected the name of a link")
        point = spec.get("point", [0, 0, 0])
        if not isinstance(point, list) or len(point) != 3:
            raise ModelError(path, f"{where}.point", "expected a list of 3 numbers")
        xyz = tuple(_number(path, f"{where}.point[{i}]", v, "any") for i, v in enumerate(point))
        moment = spec.get("moment", False)
        if not isinstance(moment, bool):
            raise ModelError(path, f"{where}.moment", f"expected true or false, got {moment!r}")
        forces.append(ForcePoint(name, spec["link"], xyz, moment))  # type: ignore[arg-type]
    experiment = read_experiment(path, data.get("experiment", {}))
    return Overlay(path, joints, friction, tuple(forces), starts, experiment, _base(path, data.get("base", {})),
                   contact_tables(path, data.get("contacts", {})))


def _base(path: Path, table: object) -> dict[str, tuple[float, ...]]:
    """The ``[base]`` table (:func:`~fmugen.model.base_pose.read_base_table`)."""
    return read_base_table(path, "base", _table(path, "base", table, tuple(BASE_KEYS)))
