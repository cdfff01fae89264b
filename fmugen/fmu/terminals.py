"""FMI 3 terminals: the variables of each joint (and of a floating base) grouped as one connector.

Input: :class:`~fmugen.derive.Dynamics` and its variable table. Output: the text of
``terminalsAndIcons/terminalsAndIcons.xml`` (schema ``fmi3TerminalsAndIcons.xsd``).
"""
from __future__ import annotations

from typing import NamedTuple
from xml.sax.saxutils import quoteattr

from ..derive import Dynamics
from ..model import JointType
from ..resources import render
from .variables import Quantity, Variable

#: Where terminals and the icon live in an FMU.
TERMINALS_FILE = "terminalsAndIcons/terminalsAndIcons.xml"
ICON_FILE = "terminalsAndIcons/icon.png"
#: The causalities the standard allows for a terminal member (``signal``, ``inflow``,
#: ``outflow``): an FMU's locals, such as ``der(qd[k])``, cannot be members.
MEMBER_CAUSALITIES = ("input", "output", "parameter", "calculatedParameter")


class Flange(NamedTuple):
    """The Modelica connector of a joint kind: its class and its member names by quantity."""

    kind: str
    members: dict[Quantity, str]


#: A joint's terminal names its members as the Modelica flange of its kind does (and the
#: Modelica.Mechanics libraries name velocity and acceleration); the nested ``flange`` terminal
#: has the flange's own members, position and the cut force (positive into the FMU: ``inflow``).
FLANGES: dict[JointType, Flange] = {
    "revolute": Flange("Modelica.Mechanics.Rotational.Interfaces.Flange_a",
                       {"position": "phi", "velocity": "w", "acceleration": "a", "force": "tau"}),
    "prismatic": Flange("Modelica.Mechanics.Translational.Interfaces.Flange_a",
                        {"position": "s", "velocity": "v", "acceleration": "a", "force": "f"}),
}
#: The quantities of a Modelica flange connector (a potential and a flow).
FLANGE_QUANTITIES: tuple[Quantity, ...] = ("position", "force")


def _member(v: Variable, flange: Flange) -> dict:
    kind = "inflow" if v.joint[1] == "force" else "signal"
    return dict(variable=quoteattr(v.name), member=quoteattr(flange.members[v.joint[1]]), kind=quoteattr(kind))


#: A floating base's terminal: its member names by variable (q, qd, u of the free-flyer). No
#: Modelica connector matches it, so it has no ``terminalKind``: MultiBody's ``Frame`` holds an
#: orientation object and forces resolved otherwise, not a quaternion and base-frame velocities.
BASE_MEMBERS = (
    *((f"q[{k}]", name, "signal") for k, name in enumerate(("x", "y", "z", "qx", "qy", "qz", "qw"), start=1)),
    *((f"qd[{k}]", name, "signal") for k, name in enumerate(("vx", "vy", "vz", "wx", "wy", "wz"), start=1)),
    *((f"u[{k}]", name, "inflow") for k, name in enumerate(("fx", "fy", "fz", "tx", "ty", "tz"), start=1)),
)


def _base_terminal(dyn: Dynamics, table: tuple[Variable, ...]) -> dict:
    """The floating base's terminal (matching rule ``bus``): its position, quaternion x y z w,
    velocities and the force and moment on it, as the variable table names them."""
    names = {v.name for v in table}
    base = dyn.model.floating_base.name
    members = [dict(variable=quoteattr(v), member=quoteattr(m), kind=quoteattr(k)) for v, m, k in BASE_MEMBERS
               if v in names]
    return dict(name=quoteattr(base), description=quoteattr(
        f"floating base {base}: position in the world, orientation (unit quaternion x y z w), velocities, "
        "force and moment, all but the position in the base frame"), members=members, flange=None)


def terminals(dyn: Dynamics, table: tuple[Variable, ...]) -> list[dict]:
    """The terminals (their attributes quoted for XML): a floating base's first
    (:func:`_base_terminal`), then one per coordinate (matching rule ``bus``) with the table's variables of it
    that may be members, and in it a terminal ``flange`` (matching rule ``plug``, the Modelica
    flange as ``terminalKind``) with its position and force."""
    found = [_base_terminal(dyn, table)] if dyn.model.floating_base is not None else []
    for k, c in enumerate(dyn.model.coordinates, start=1):
        flange = FLANGES[c.kind]
        rows = [v for v in table if v.joint is not None and v.joint[0] == k and v.causality in MEMBER_CAUSALITIES]
        found.append(dict(
            name=quoteattr(c.name), description=quoteattr(f"joint {c.name} ({c.kind})"),
            members=[_member(v, flange) for v in rows],
            flange=dict(kind=quoteattr(flange.kind), members=[_member(v, flange) for v in rows if v.joint[1] in FLANGE_QUANTITIES]),
        ))
    return found


def terminals_and_icons(dyn: Dynamics, table: tuple[Variable, ...], icon: bool = False) -> str:
    """The text of ``terminalsAndIcons/terminalsAndIcons.xml`` for an FMI 3 FMU; with ``icon``
    its graphical representation places :data:`ICON_FILE` over the default coordinate system."""
    return render("terminalsAndIcons.xml.j2", terminals=terminals(dyn, table), icon=icon)
