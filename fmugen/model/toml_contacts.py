"""The ground contact points of a TOML model: ``[contacts.<name>]`` on the DH chain's links.

Input: the file's ``[contacts]`` table, the links' names, the force points and parameters read so
far. Output: the force points with the contacts' own, the contacts, and the parameters with the
contact law's (:mod:`fmugen.model.urdf.contacts`), or a one-line
:class:`~fmugen.errors.ModelError`. The tables are the actuator overlay's (link, point, radius).
"""
from __future__ import annotations

from pathlib import Path

import sympy as sp

from ..errors import ModelError
from .data import Contact, ExternalForce, Parameter


def toml_contacts(path: Path, table: object, link_names: list[str], forces: tuple[ExternalForce, ...],
                  parameters: tuple[Parameter, ...]) -> tuple[tuple[ExternalForce, ...], tuple[Contact, ...],
                                                              tuple[Parameter, ...]]:
    """``(forces, contacts, parameters)`` with the contact points of ``table`` added (none: as given)."""
    from .urdf.contacts import contact_parameters, contact_tables
    from .urdf.numbers import exact_number

    specs = contact_tables(path, table)
    if not specs:
        return forces, (), parameters
    taken = {f.name for f in forces}
    law = {p.name for p in contact_parameters()}
    for p in parameters:
        if p.name in law:
            raise ModelError(path, f"parameters.{p.name}", "the name of a contact law parameter (contacts declared)")
    points = []
    for spec in specs:
        if spec.name in taken:
            raise ModelError(path, f"contacts.{spec.name}", f"a force point is called {spec.name!r} already")
        if spec.link not in link_names:
            raise ModelError(path, f"contacts.{spec.name}.link",
                             f"no link named {spec.link!r} (links: {', '.join(link_names)})")
        points.append(ExternalForce(spec.name, link_names.index(spec.link), sp.Matrix([exact_number(x) for x in spec.point]), False, spec.link))
    return (forces + tuple(points), tuple(Contact(s.name, s.radius) for s in specs),
            parameters + tuple(contact_parameters()))
