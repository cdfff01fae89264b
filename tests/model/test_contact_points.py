"""Contact points of a URDF model: from collision spheres, explicit specs and the overlay, and
the one-line errors for bad ones."""
from __future__ import annotations

import warnings
from pathlib import Path

import pytest

import fmugen
from fmugen.errors import ModelError

DATA = Path(__file__).parents[1] / "data"


def load(name: str, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fmugen.load_model(DATA / name, floating_base=True, **options)


def test_collision_spheres_become_contact_points_at_their_centres_with_their_radii():
    model = load("anymal_b.urdf", contacts="collision-spheres")
    assert [c.name for c in model.contacts] == ["LF_FOOT_contact", "RF_FOOT_contact", "LH_FOOT_contact",
                                                "RH_FOOT_contact"]
    assert {c.radius for c in model.contacts} == {0.031}
    forces = {f.name: f for f in model.forces}
    assert float(forces["LF_FOOT_contact"].point[2]) == pytest.approx(-0.32125 + 0.02325)  # KFE origin + sphere
    names = {p.name for p in model.parameters}
    assert {"contact.stiffness", "contact.dissipation", "ground.height"} <= names


@pytest.mark.slow
def test_explicit_points_and_the_overlays(tmp_path):
    overlay = tmp_path / "feet.toml"
    overlay.write_text('[contacts.toe]\nlink = "FL_foot"\npoint = [0.01, 0, 0]\nradius = 0.005\n')
    model = load("go1.urdf", contact=["FL_foot:0,0,-0.02:0.01", "FL_foot:0,0,0"], actuators=overlay)
    assert [(c.name, c.radius) for c in model.contacts] == [("FL_foot_contact", 0.01), ("FL_foot_contact2", 0.0),
                                                            ("toe", 0.005)]


@pytest.mark.parametrize("options, field, reason", [
    (dict(contact=["nosuch:0,0,0"]), "contact[nosuch:0,0,0]", "the URDF has no link 'nosuch'"),
    (dict(contact=["FL_foot:0,0"]), "contact[FL_foot:0,0]", "three coordinates"),
    (dict(contact=["FL_foot:0,0,x"]), "contact[FL_foot:0,0,x]", "expected a number, got 'x'"),
    (dict(contact=["FL_foot:0,0,0:-1"]), "contact[FL_foot:0,0,0:-1]", "must not be negative"),
    (dict(contacts="spheres"), "contacts", "unknown source 'spheres'"),
])
def test_bad_contact_specs_are_one_line_errors(options, field, reason):
    with pytest.raises(ModelError) as err:
        load("go1.urdf", **options)
    message = str(err.value)
    assert "\n" not in message and f": {field}: " in message and reason in message


def test_a_urdf_without_spheres_is_refused():
    with pytest.raises(ModelError, match=r"panda.urdf: contacts: the URDF has no <collision> sphere"):
        fmugen.load_model(DATA / "panda.urdf", contacts="collision-spheres")
