"""The contact points of a URDF model: spheres on links that the ground pushes.

Input: the parsed URDF, the reader's ``contacts`` and ``contact`` options and the overlay's
``[contacts.<name>]`` tables. Output: :class:`ContactSpec` per point (link, centre in the link's
frame, radius) and the contact law's parameters, or a :class:`~fmugen.errors.ModelError` naming
the file, the option and the reason.

``contacts="collision-spheres"`` makes a point of every <collision> sphere (its centre and
radius: how legged URDFs describe feet); ``contact=["LINK:x,y,z[:radius]", ...]`` names points
explicitly. A point is named ``<link>_contact`` (``<link>_contact2``, ... for more on one link).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import sympy as sp

from .. import expressions
from ...errors import ModelError
from ..bounds import finite_number
from ..data import ExternalForce, Frame, Parameter
from .numbers import exact_number
from .xml import UrdfRobot

#: The values of the ``contacts`` option.
CONTACT_SOURCES = ("collision-spheres",)
#: The contact law's parameters (:mod:`fmugen.derive.contact`): name, default, unit, description.
#: The defaults suit a robot of some 10 kg on four feet with the FMU's rk4 at 1 ms (docs/contact.md).
CONTACT_PARAMETERS = (
    ("contact.stiffness", 1e5, "N/m", "ground contact stiffness k: normal force k delta (1 + d delta_dot)"),
    ("contact.dissipation", 3.0, "s/m", "ground contact Hunt-Crossley dissipation d"),
    ("contact.static_friction", 1.0, "1", "ground contact static friction coefficient mu_s (at the stiction velocity)"),
    ("contact.dynamic_friction", 0.8, "1", "ground contact dynamic friction coefficient mu_d (from 3 stiction velocities)"),
    ("contact.stiction_velocity", 0.01, "m/s", "ground contact stiction velocity v_s: friction regularised below it"),
    ("ground.height", 0.0, "m", "height of the ground plane z = ground.height (world frame; a fixed base's root frame)"),
)


@dataclass(frozen=True)
class ContactSpec:
    """A contact point as the URDF names it: the sphere's centre in ``link``'s frame and its radius."""

    name: str
    link: str
    point: tuple[float, float, float]
    radius: float


def contact_parameters() -> list[Parameter]:
    """The tunable parameters of the contact law, with their defaults."""
    return [Parameter(*row) for row in CONTACT_PARAMETERS]


def _explicit(path: Path, spec: object) -> tuple[str, tuple[float, float, float], float]:
    """``"LINK:x,y,z[:radius]"`` -> (link, point, radius)."""
    where = f"contact[{spec}]"
    if not isinstance(spec, str):
        raise ModelError(path, "contact", f"expected 'LINK:x,y,z[:radius]', got {spec!r}")
    parts = spec.split(":")
    if len(parts) not in (2, 3) or not parts[0]:
        raise ModelError(path, where, "expected LINK:x,y,z[:radius]")
    numbers = parts[1].split(",") + parts[2:]
    if len(numbers) != 3 + (len(parts) == 3):
        raise ModelError(path, where, "expected LINK:x,y,z[:radius], three coordinates (m) and a radius (m)")
    values = []
    for text in numbers:
        try:
            value = float(text)
        except ValueError:
            raise ModelError(path, where, f"expected a number, got {text!r}") from None
        if not math.isfinite(value):
            raise ModelError(path, where, f"expected a finite number, got {text!r}")
        values.append(value)
    radius = values[3] if len(values) == 4 else 0.0
    if radius < 0:
        raise ModelError(path, where, f"the radius must not be negative, got {radius:g}")
    return parts[0], (values[0], values[1], values[2]), radius


def contact_specs(path: Path, robot: UrdfRobot, contacts: str | None, contact: Sequence[str] | None,
                  overlay: Sequence[ContactSpec] = ()) -> list[ContactSpec]:
    """Every contact point: the collision spheres (``contacts``), then ``contact``'s, then the overlay's.

    Raises
    ------
    ModelError
        For an unknown source, a malformed ``LINK:x,y,z[:radius]``, a link the URDF does not
        have, or ``collision-spheres`` on a URDF without any.
    """
    found: list[tuple[str, tuple[float, float, float], float]] = []
    if contacts is not None:
        if contacts not in CONTACT_SOURCES:
            raise ModelError(path, "contacts", f"unknown source {contacts!r} (known: {', '.join(CONTACT_SOURCES)})")
        found += [(name, xyz, r) for name, link in robot.links.items() for xyz, r in link.spheres]
        if not found:
            raise ModelError(path, "contacts", "the URDF has no <collision> sphere on any link")
    if contact is not None and (isinstance(contact, str) or not isinstance(contact, Sequence)):
        raise ModelError(path, "contact", f"expected a list of 'LINK:x,y,z[:radius]', got {contact!r}")
    for spec in contact or ():
        link, xyz, r = _explicit(path, spec)
        if link not in robot.links:
            raise ModelError(path, f"contact[{spec}]", f"the URDF has no link {link!r}")
        found.append((link, xyz, r))
    count: dict[str, int] = {}
    specs = []
    for link, xyz, r in found:
        count[link] = count.get(link, 0) + 1
        specs.append(ContactSpec(f"{link}_contact{count[link] if count[link] > 1 else ''}", link, xyz, r))
    return specs + list(overlay)


def contact_tables(path: Path, table: object) -> tuple[ContactSpec, ...]:
    """The ``[contacts.<name>]`` tables: a link, the point (default the origin) and a radius
    (default 0); the overlay's and a TOML model's (:mod:`fmugen.model.toml_contacts`)."""
    def keys(field: str, value: object, allowed: tuple[str, ...] | None) -> dict:
        if not isinstance(value, dict):
            raise ModelError(path, field, f"expected a table, got {type(value).__name__}")
        unknown = sorted(set(value) - set(allowed)) if allowed is not None else []
        if unknown:
            raise ModelError(path, f"{field}.{unknown[0]}", f"unknown key (allowed: {', '.join(allowed or ())})")
        return value

    contacts = []
    for name, value in keys("contacts", table, None).items():
        where = f"contacts.{name}"
        expressions.check_name(path, where, name, set())
        spec = keys(where, value, ("link", "point", "radius"))
        if not isinstance(spec.get("link"), str):
            raise ModelError(path, f"{where}.link", "expected the name of a link")
        point = spec.get("point", [0, 0, 0])
        if not isinstance(point, list) or len(point) != 3:
            raise ModelError(path, f"{where}.point", "expected a list of 3 numbers")
        xyz = tuple(float(finite_number(path, f"{where}.point[{i}]", v)) for i, v in enumerate(point))
        radius = float(finite_number(path, f"{where}.radius", spec.get("radius", 0.0)))
        if radius < 0:
            raise ModelError(path, f"{where}.radius", f"must be non-negative, got {radius!r}")
        contacts.append(ContactSpec(name, spec["link"], xyz, radius))  # type: ignore[arg-type]
    return tuple(contacts)


def contact_forces(path: Path, points: Sequence[ContactSpec], host: dict[str, int], pose: dict[str, Frame],
                   floating: bool) -> list[ExternalForce]:
    """The force point of each contact point, at the sphere's centre on the output link that
    carries its URDF link (``host``, -1 for the base; ``pose``: the URDF link in that link's frame)."""
    forces = []
    for point in points:
        if point.link not in host:
            raise ModelError(path, f"contact[{point.name}]", f"link {point.link!r} is not in the selected tree")
        if host[point.link] < 0 and not floating:
            raise ModelError(path, f"contact[{point.name}]",
                             f"link {point.link!r} is fixed to the base: a contact there does no work")
        frame = pose[point.link]
        centre = frame.rotation * sp.Matrix([exact_number(x) for x in point.point]) + frame.translation
        forces.append(ExternalForce(point.name, host[point.link], centre, False, point.link))
    return forces
