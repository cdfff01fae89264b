"""The ground contact points of a TOML model: ``[contacts.<name>]`` on the DH chain's links.

Input: the file's tables and the :class:`~fmugen.model.Model` read from the rest. Output: that
model with the contacts' force points, the contacts and the contact law's parameters
(:mod:`fmugen.model.urdf.contacts`), or a one-line :class:`~fmugen.errors.ModelError`. The tables
are the actuator overlay's (link, point, radius).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import sympy as sp

from ..errors import ModelError
from .data import Contact, ExternalForce, Model


def toml_contacts(path: Path, data: dict, model: Model) -> Model:
    """``model`` with the contact points of ``data["contacts"]`` (none: ``model`` itself)."""
    from .urdf.contacts import contact_parameters, contact_tables
    from .urdf.numbers import exact_number

    if "contacts" not in data:
        return model
    if not model.links:
        raise ModelError(path, "contacts", "ground contact needs [[links]] (the articulated-body forward dynamics)")
    specs = contact_tables(path, data["contacts"])
    names, taken = [link.name for link in model.links], {f.name for f in model.forces}
    points = []
    for spec in specs:
        if spec.name in taken:
            raise ModelError(path, f"contacts.{spec.name}", f"a force point is called {spec.name!r} already")
        if spec.link not in names:
            raise ModelError(path, f"contacts.{spec.name}.link", f"no link named {spec.link!r} (links: {', '.join(names)})")
        point = sp.Matrix([exact_number(x) for x in spec.point])
        points.append(ExternalForce(spec.name, names.index(spec.link), point, False, spec.link))
    return dataclasses.replace(model, forces=model.forces + tuple(points),
                               contacts=tuple(Contact(s.name, s.radius) for s in specs),
                               parameters=model.parameters + tuple(contact_parameters()))
