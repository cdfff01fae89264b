"""The variable table: the one list from which the C enum, start values and XML are made.

Input: :class:`~fmugen.derive.Dynamics`. Output: a tuple of :class:`Variable`, in value
reference order: ``q``, ``qd``, ``u``, the parameters, ``T``, ``U``, ``E`` (a floating base's
outputs after them), the derivatives, then the solver.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

from ..derive import Dynamics
from ..model import Coordinate, FloatingBase, Limits
from ..model.experiment import TOLERANCE_RANGE
from ..model.names import c_stem

Causality = Literal["parameter", "calculatedParameter", "input", "output", "local", "independent"]
Variability = Literal["constant", "fixed", "tunable", "discrete", "continuous"]
Initial = Literal["exact", "approx", "calculated"]
Role = Literal["STATE", "INPUT", "TUNABLE", "FIXED", "OUTPUT", "DERIVATIVE"]
Quantity = Literal["position", "velocity", "acceleration", "force"]


class Integrator(NamedTuple):
    """An item of the Enumeration ``Integrator`` (``solver.integrator``).

    Attributes
    ----------
    name, value, description
        The item's name, value and description in modelDescription.xml.
    derivatives
        Whether it needs the generated derivative functions: an FMU built without exact
        derivatives leaves it out (:func:`integrators`).
    """

    name: str
    value: int
    description: str
    derivatives: bool = False


#: Integrators of fmi2DoStep / fmi3DoStep: the items of the Enumeration ``Integrator``.
INTEGRATORS = (
    Integrator("dopri5", 1, "adaptive Dormand-Prince 5(4) with solver.rtol and solver.atol"),
    Integrator("rk4", 2, "classic Runge-Kutta 4 with internal steps of at most solver.max_step"),
    Integrator("symplectic", 3, "2-stage Gauss-Legendre collocation on (q, p = M qd), order 4 (symplectic, bounded "
               "energy error) with fixed steps of at most solver.max_step, Newton's method with the exact Jacobian",
               derivatives=True),
)


def integrators(derivatives: bool = True, symplectic: bool = True) -> tuple[Integrator, ...]:
    """The items of :data:`INTEGRATORS` an FMU with (``derivatives``) or without exact
    derivatives offers: without them, those that need them are left out; a model that cannot
    have the symplectic integrator (``symplectic`` False: :func:`~fmugen.fmu.capabilities.symplectic_possible`) leaves
    them out either way."""
    return tuple(i for i in INTEGRATORS if (derivatives and symplectic) or not i.derivatives)


#: Log categories of fmi2SetDebugLogging and <LogCategories> (name, kind, description). The
#: kind names the runtime's message class (FMUGEN_LOG_<kind> in the generated config); ALL
#: switches every other category.
LOG_CATEGORIES = (
    ("logStatusWarning", "WARNING", "warnings"),
    ("logStatusDiscard", "DISCARD", "discarded calls (unavailable status kinds)"),
    ("logStatusError", "ERROR", "errors: invalid calls, arguments and values"),
    ("logSolver", "SOLVER", "integrator statistics of each step"),
    ("logCalls", "CALLS", "every FMI function call with its arguments"),
    ("logAll", "ALL", "all of the above"),
)
#: Solver defaults: tight enough that a conservative model's energy error stays far below its
#: kinetic energy over long runs (bench/RESULTS.md, symplectic: dopri5 "default").
SOLVER_DEFAULTS = {"rtol": 1e-10, "atol": 1e-12, "max_step": 1e-3}
#: What the solver items accept (min and max in the XML; the runtime refuses values outside, in
#: fmi2SetReal / fmi3SetFloat64 and in a restored state): rtol from near round-off to 1, atol
#: likewise in the states' units, max_step from 1 ns to 1 s.
SOLVER_RANGES = {"rtol": TOLERANCE_RANGE, "atol": (1e-16, 1.0), "max_step": (1e-9, 1.0)}


@dataclass(frozen=True)
class Variable:
    """One FMU variable.

    Attributes
    ----------
    name
        FMI name (structured convention, e.g. ``q[1]``).
    vr
        Value reference. For Reals it is also the slot in the instance's real array.
    type
        ``"Real"`` or ``"Enumeration"``.
    causality, variability, initial
        FMI 2.0 attributes (``initial`` is ``None`` where the default applies).
    start
        Start value, or ``None`` for calculated variables.
    unit
        Unit string, or ``None``.
    description
        One line for the FMU.
    role
        How the runtime treats it: when it may be set (see ``c_runtime/fmugen_runtime.h``).
    c_name
        Identifier of its value reference in the generated C enum.
    declared_type
        A ``SimpleType`` name for Enumerations.
    minimum, maximum
        The ``min`` and ``max`` attributes, or ``None`` (an input's bounds: a URDF effort limit).
    joint
        The coordinate (1-based) this variable is a quantity of, and which quantity, or ``None``:
        what the FMI 3 terminals group (:mod:`fmugen.fmu.terminals`).
    """

    name: str
    vr: int
    type: Literal["Real", "Enumeration"]
    causality: Causality
    variability: Variability
    initial: Initial | None
    start: float | int | None
    unit: str | None
    description: str
    role: Role
    c_name: str
    declared_type: str | None = None
    display_unit: str | None = None
    derivative: int | None = None  # 1-based index (in the table) of the state this is der() of
    minimum: float | None = None
    maximum: float | None = None
    joint: tuple[int, Quantity] | None = None


def _c_name(name: str) -> str:
    return "FMUGEN_VR_" + c_stem(name)


def _limit_notes(c: Coordinate) -> tuple[str, str, str]:
    """What the descriptions of q, qd and u say about a coordinate's URDF limits."""
    limits = c.limits or Limits()
    position = velocity = effort = ""
    if limits.lower is not None and limits.upper is not None:
        acts = f"a stop ({c.stop})" if c.stop else "not enforced (no end stops)"
        position = f"; URDF limits [{limits.lower:g}, {limits.upper:g}] {c.unit}, {acts}"
    if limits.velocity:
        velocity = f"; URDF velocity limit {limits.velocity:g} {c.rate_unit}, not enforced"
    if limits.effort:
        effort = f"; URDF effort limit {limits.effort:g} {c.force_unit} (min -{limits.effort:g}, max {limits.effort:g})"
        effort += ", clipped (u_applied)" if c.clip_effort else ""
    return position, velocity, effort


#: The quaternion's place in a floating base's q (0-based; x y z w from there, Pinocchio's order).
QUATERNION = 3
#: The base's entries of a floating base's q: (axis, unit, description); the start values are
#: the model's (:attr:`~fmugen.model.FloatingBase.start`).
_BASE_Q = (
    *((a, "m", f"position of the base's origin in the world, {a}") for a in "xyz"),
    *((a, None,
       f"orientation of the base: the unit quaternion's {a} (stored x y z w, Pinocchio's order; MuJoCo stores w "
       "first); kept unit: renormalised after every co-simulation step, stabilised in model exchange")
      for a in "xyzw"),
)
#: The base's entries of v and of the generalized force, in the base frame: (unit of v, of the
#: force, linear or angular, axis).
_BASE_V = tuple((rate, force, kind, a) for rate, force, kind in (("m/s", "N", "linear"), ("rad/s", "N.m", "angular"))
                for a in "xyz")


#: A floating base's outputs, after E in this order: (name, slot key, unit, display unit, components,
#: description of component ``{c}``). The C runtime fills each group from the slot of its first
#: entry (``FMUGEN_SLOT_<key>``, c_runtime/fmugen_model.c), all of them with q's quaternion divided
#: by its norm; the roll-pitch-yaw is Pinocchio's ``rpy.matrixToRpy`` of the base's rotation.
BASE_OUTPUTS = (
    ("base.position", "BASE_POSITION", "m", None, "xyz", "position of the base's origin in the world, {c} (= q[{k}])"),
    ("base.quaternion", "BASE_QUATERNION", None, None, "xyzw",
     "orientation of the base: the unit quaternion's {c} (stored x y z w, Pinocchio's order), q[4..7] divided by "
     "its norm"),
    ("base.rpy", "BASE_RPY", "rad", "deg", ("roll", "pitch", "yaw"),
     "orientation of the base: its {c} angle, R = Rz(yaw) Ry(pitch) Rx(roll) about the world's axes (URDF's rpy, "
     "Pinocchio's rpy.matrixToRpy: roll and yaw in [-pi, pi], pitch in [-pi/2, pi/2])"),
    ("base.velocity", "BASE_VELOCITY", "m/s", None, "xyz",
     "velocity of the base's origin in the world frame, {c} (R(quat) qd[1..3])"),
    ("base.angular_velocity", "BASE_ANGULAR_VELOCITY", "rad/s", None, "xyz",
     "angular velocity of the base in the world frame, {c} (R(quat) qd[4..6])"),
    ("com", "COM", "m", None, "xyz", "centre of mass of the whole robot in the world frame, {c}"),
    ("momentum.linear", "MOMENTUM", "kg.m/s", None, "xyz",
     "linear momentum of the whole robot (its mass times the centre of mass's velocity), world frame, {c}"),
    ("momentum.angular", "ANGULAR_MOMENTUM", "kg.m2/s", None, "xyz",
     "angular momentum of the whole robot about its centre of mass, world axes, {c} (Pinocchio's "
     "computeCentroidalMomentum)"),
)


def _base_rows(add, base: FloatingBase) -> tuple[list, list, list]:
    """Add the base's q rows; return its qd, u and der(qd) rows' arguments for ``add``."""
    for k, ((axis, unit, what), start) in enumerate(zip(_BASE_Q, base.start), start=1):
        add(f"q[{k}]", "Real", "output", "continuous", "exact", start, unit,
            f"{what}; its start value is the initial state", "STATE")
    qd, u, acc = [], [], []
    for k, ((rate, force, kind, axis), start) in enumerate(zip(_BASE_V, base.start_velocity), start=1):
        qd.append((f"qd[{k}]", start, rate, f"{kind} velocity of the base {base.name} in the base frame, "
                   f"{axis}; its start value is the initial state"))
        u.append((f"u[{k}]", force, f"{'force' if force == 'N' else 'moment (about its origin)'} on the base "
                  f"{base.name} in the base frame, {axis}"))
        acc.append((rate + "2", f"derivative of qd[{k}] ({kind} acceleration in the base frame, {axis})"))
    return qd, u, acc


#: The stops' tunable parameters: (name, default, description); units from the stopped joints.
STOP_PARAMETERS = {
    "impact": (("stops.restitution", 0.5, None, "coefficient of restitution e of the impact stops, in [0, 1]: "
                "the joint's velocity after an impact is -e times the one before"),
               ("stops.v_min", 1e-3, "rate", "the Zeno guard: a joint that would leave an impact stop slower "
                "than this rests in it instead (Reference-FMUs' BouncingBall V_MIN)")),
    "penalty": (("stops.stiffness", 1e5, "stiffness", "stiffness k of the penalty stops: the force beyond a limit is "
                 "d (k + c d') for the depth d, never pulling"),
                ("stops.damping", 1e3, "damping", "damping c of the penalty stops (Hunt-Crossley: it grows with the "
                 "depth, so the force is continuous at contact)")),
}


def _stop_parameters(coords: tuple[Coordinate, ...]) -> list[tuple[str, float, str | None, str]]:
    """The rows of :data:`STOP_PARAMETERS` for the modes the model's stops use, with the units of
    its first stopped joint of that mode (rad or m)."""
    rows = []
    for mode, parameters in STOP_PARAMETERS.items():
        joint = next((c for c in coords if c.stop == mode), None)
        if joint is None:
            continue
        units = {None: None, "rate": joint.rate_unit, "stiffness": f"{joint.force_unit}/{joint.unit}",
                 "damping": f"{joint.force_unit}.s/{joint.unit}2"}
        rows += [(name, start, units[unit], description) for name, start, unit, description in parameters]
    return rows


def variable_table(dyn: Dynamics) -> tuple[Variable, ...]:
    """Build the variable table of a model's FMU.

    A floating base's q has its NQ entries (the base's position and quaternion, then the joints),
    qd, u and der(qd) their NV (the base's linear and angular entries in the base frame, then the
    joints'); a fixed base's all have one per coordinate.
    """
    coords = dyn.model.coordinates
    rows: list[Variable] = []

    def add(name, type_, causality, variability, initial, start, unit, description, role, **kw):
        rows.append(Variable(name, len(rows), type_, causality, variability, initial, start, unit,
                             description, role, _c_name(name), **kw))

    notes = [_limit_notes(c) for c in coords]
    base = dyn.model.floating_base
    qd_base, u_base, acc_base = _base_rows(add, base) if base is not None else ([], [], [])
    kq, kv = len(rows), len(qd_base)  # the joints' offsets into q and into qd, u
    for k, c in enumerate(coords, start=1):
        add(f"q[{kq + k}]", "Real", "output", "continuous", "exact", c.start, c.unit,
            f"position of joint {c.name} ({c.kind}); its start value is the initial state{notes[k - 1][0]}",
            "STATE", display_unit="deg" if c.unit == "rad" else None, joint=(k, "position"))
    for name, start, unit, description in qd_base:
        add(name, "Real", "output", "continuous", "exact", start, unit, description, "STATE")
    for k, c in enumerate(coords, start=1):
        add(f"qd[{kv + k}]", "Real", "output", "continuous", "exact", c.start_velocity, c.rate_unit,
            f"velocity of joint {c.name}; its start value is the initial state{notes[k - 1][1]}", "STATE",
            joint=(k, "velocity"))
    for name, unit, description in u_base:
        add(name, "Real", "input", "continuous", None, 0.0, unit, description, "INPUT")
    for k, c in enumerate(coords, start=1):
        effort = c.limits.effort if c.limits is not None and c.limits.effort else None
        add(f"u[{kv + k}]", "Real", "input", "continuous", None, 0.0, c.force_unit,
            f"generalized force on joint {c.name}{notes[k - 1][2]}", "INPUT",
            minimum=-effort if effort else None, maximum=effort, joint=(k, "force"))
    for force in dyn.model.forces:
        link = force.link_name or dyn.model.links[force.link].name
        for k in (1, 2, 3):
            add(f"F_{force.name}[{k}]", "Real", "input", "continuous", None, 0.0, "N",
                f"external force {force.name} on link {link}, component {k} in the root frame", "INPUT")
        if force.moment:
            for k in (1, 2, 3):
                add(f"M_{force.name}[{k}]", "Real", "input", "continuous", None, 0.0, "N.m",
                    f"external moment {force.name} on link {link}, component {k} in the root frame",
                    "INPUT")
    for prm in dyn.parameters:
        add(prm.name, "Real", "parameter", "tunable", "exact", prm.value, prm.unit,
            prm.description, "TUNABLE")
    for name, start, unit, description in _stop_parameters(coords):
        add(name, "Real", "parameter", "tunable", "exact", start, unit, description, "TUNABLE")
    add("T", "Real", "output", "continuous", None, None, "J", "kinetic energy (links and rotors)", "OUTPUT")
    add("U", "Real", "output", "continuous", None, None, "J", "potential energy", "OUTPUT")
    add("E", "Real", "output", "continuous", None, None, "J", "total energy T + U", "OUTPUT")
    if base is not None:
        for name, _, unit, display, components, what in BASE_OUTPUTS:
            for k, c in enumerate(components, start=1):
                add(f"{name}[{k}]", "Real", "output", "continuous", None, None, unit, what.format(c=c, k=k),
                    "OUTPUT", display_unit=display)
    _contact_rows(add, dyn)
    for k, c in enumerate(coords, start=1):
        i = f"[{kq + k}]"
        if c.stop:
            add(f"stop_torque{i}", "Real", "output", "continuous", None, None, c.force_unit,
                f"generalized force of joint {c.name}'s stop (impact: the constraint force while it rests in "
                "the stop; penalty: the spring-damper force), positive when it pushes towards larger q",
                "OUTPUT")
        if c.stop == "impact":
            add(f"stop_mode{i}", "Real", "output", "discrete", None, None, None,
                f"joint {c.name} at its stop: 0 free, -1 resting at the lower limit, 1 at the upper", "OUTPUT")
            for side, what in (("lower", f"q{i} - lower"), ("upper", f"upper - q{i}")):
                add(f"stop_{side}{i}", "Real", "local", "continuous", None, None, None,
                    f"event indicator of joint {c.name}'s {side} stop: {what} while free (rad or m), the stop's "
                    "pushing force while it rests there (N.m or N); zero at contact and at release", "OUTPUT")
        if c.clip_effort:
            add(f"u_applied[{kv + k}]", "Real", "output", "continuous", None, None, c.force_unit,
                f"generalized force applied on joint {c.name}: u[{kv + k}] clipped to its effort limit "
                f"{c.limits.effort:g}", "OUTPUT")
    position = {v.name: i for i, v in enumerate(rows, start=1)}  # 1-based, as in the XML
    if base is not None:
        for k, (_, unit, _) in enumerate(_BASE_Q, start=1):
            rate = "m/s" if unit == "m" else "1/s"
            how = "R(quat) qd[1..3]" if unit == "m" else "1/2 quat (x) (qd[4..6], 0), stabilised"
            add(f"der(q[{k}])", "Real", "local", "continuous", "calculated", None, rate,
                f"derivative of q[{k}] (= {how})", "DERIVATIVE", derivative=position[f"q[{k}]"])
    for k, c in enumerate(coords, start=1):
        add(f"der(q[{kq + k}])", "Real", "local", "continuous", "calculated", None, c.rate_unit,
            f"derivative of q[{kq + k}] (= qd[{kv + k}])", "DERIVATIVE", derivative=position[f"q[{kq + k}]"])
    for k, (unit, description) in enumerate(acc_base, start=1):
        add(f"der(qd[{k}])", "Real", "local", "continuous", "calculated", None, unit, description, "DERIVATIVE",
            derivative=position[f"qd[{k}]"])
    for k, c in enumerate(coords, start=1):
        add(f"der(qd[{kv + k}])", "Real", "local", "continuous", "calculated", None, c.unit + "/s2",
            f"acceleration of joint {c.name}", "DERIVATIVE", derivative=position[f"qd[{kv + k}]"],
            joint=(k, "acceleration"))
    # the model's experiment tolerance, where given, is also what dopri5 uses without fmi2SetupExperiment's
    def solver(key, start, unit, description):
        lo, hi = SOLVER_RANGES[key]
        add(f"solver.{key}", "Real", "parameter", "fixed", "exact", start, unit, description, "FIXED",
            minimum=lo, maximum=hi)

    solver("rtol", dyn.model.experiment.tolerance or SOLVER_DEFAULTS["rtol"], None,
           "relative tolerance of the dopri5 integrator")
    solver("atol", SOLVER_DEFAULTS["atol"], None, "absolute tolerance of the dopri5 integrator")
    solver("max_step", SOLVER_DEFAULTS["max_step"], "s",
           "largest internal step of the integrators (rk4 and symplectic step at most this long, dopri5 never longer)")
    add("solver.integrator", "Enumeration", "parameter", "fixed", "exact", INTEGRATORS[0].value, None,
        "integrator of each co-simulation step (DoStep)", "FIXED", declared_type="Integrator")
    return tuple(rows)


def _contact_rows(add, dyn: Dynamics) -> None:
    """Per contact point: the ground's force on it (world frame) and its penetration, 4 slots each."""
    for contact in dyn.model.contacts:
        for k, axis in enumerate("xyz", start=1):
            add(f"contact.{contact.name}.force[{k}]", "Real", "output", "continuous", None, None, "N",
                f"the ground's force on contact point {contact.name}, {axis} (world frame)", "OUTPUT")
        add(f"contact.{contact.name}.penetration", "Real", "output", "continuous", None, None, "m",
            f"depth of contact point {contact.name}'s sphere in the ground (negative: above it)", "OUTPUT")


def dependencies(table: tuple[Variable, ...]) -> dict[str, list[int]]:
    """1-based indices of the knowns each calculated variable depends on (ModelStructure).

    T and E depend on q, qd and the parameters, U on q and the parameters; der(q[k]) is
    qd[k] (a floating base's: its joint's qd; the base's position's, the quaternion and the
    linear velocity; the quaternion's, itself and the angular velocity); der(qd[k]) depends on
    the whole state, the inputs and the parameters.
    """
    index = {v.name: i for i, v in enumerate(table, start=1)}
    q = [index[v.name] for v in table if v.name.startswith("q[")]
    qd = [index[v.name] for v in table if v.name.startswith("qd[")]
    inputs = [index[v.name] for v in table if v.causality == "input"]
    params = [index[v.name] for v in table if v.role == "TUNABLE"]
    deps = {"T": q + qd + params, "U": q + params, "E": q + qd + params}
    for v in table:
        if v.name.startswith("contact."):  # a contact point's force and penetration
            deps[v.name] = q + params if v.name.endswith(".penetration") else q + qd + params
    base = len(q) - len(qd)  # 1 for a floating base (7 entries of q, 6 of qd), else 0
    quaternion = q[QUATERNION:QUATERNION + 4]
    if base:
        of = {"base.position": q[0:3], "base.quaternion": quaternion, "base.rpy": quaternion,
              "base.velocity": quaternion + qd[0:3], "base.angular_velocity": quaternion + qd[3:6],
              "com": q + params, "momentum.linear": q + qd + params, "momentum.angular": q + qd + params}
        for name, *_, components, _ in BASE_OUTPUTS:
            deps.update({f"{name}[{k}]": of[name] for k in range(1, len(components) + 1)})
    for v in table:
        k = int(v.name[6:-2]) if v.name.startswith("der(q[") else 0
        if base and 1 <= k <= 3:  # R(quat) v_b
            deps[v.name] = quaternion + qd[0:3]
        elif base and 4 <= k <= 7:  # the quaternion's kinematics and its stabilising term
            deps[v.name] = quaternion + qd[3:6]
        elif k:
            deps[v.name] = [qd[k - 1 - base]]
        elif v.name.startswith("der(qd["):
            deps[v.name] = q + qd + inputs + params
    return {k: sorted(v) for k, v in deps.items()}


def slots(table: tuple[Variable, ...]) -> dict[str, int]:
    """Slot offsets of the runtime's real array (see ``fmugen_model_config.h``)."""
    index = {v.name: v.vr for v in table}
    first_parameter = min((v.vr for v in table if v.role == "TUNABLE"), default=index["T"])
    return {
        "Q": index["q[1]"],
        "QD": index["qd[1]"],
        "INPUT": index["u[1]"],
        "P": first_parameter,
        "KINETIC": index["T"],
        "POTENTIAL": index["U"],
        "ENERGY": index["E"],
        **({"CONTACT": min(contact)} if (contact := [v.vr for v in table if v.name.startswith("contact.")
                                                      and v.causality == "output"]) else {}),
        "DER": index["der(q[1])"],
        "RTOL": index["solver.rtol"],
        "ATOL": index["solver.atol"],
        "MAX_STEP": index["solver.max_step"],
        "NREAL": sum(1 for v in table if v.type == "Real"),
        "VR_INTEGRATOR": index["solver.integrator"],
        "VR_TIME": len(table),  # FMI 3's independent variable, after the table (not in FMI 2)
        **({key: index[f"{name}[1]"] for name, key, *_ in BASE_OUTPUTS} if "base.position[1]" in index else {}),
        **({"N_BASE_OUTPUTS": sum(len(c) for *_, c, _ in BASE_OUTPUTS)} if "base.position[1]" in index else {}),
    }
