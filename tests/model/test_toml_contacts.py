"""``[contacts.<name>]`` in TOML model files: a DH chain of a vertical and a horizontal slider
whose contact point's forward dynamics is written out by hand here, and the one-line errors."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import fmugen
from model_helpers import contact_law

M1, M2, G, RADIUS = 1.5, 0.5, 9.81, 0.02
#: q1 slides along the world's z, q2 (alpha = pi/2 before it) along -y; the point is 0.1 m below
#: link 2's origin: at (0, -q2, q1 - 0.1) in the world.
SLIDERS = f"""
[model]
name = "sliders"
dh_convention = "standard"
gravity = [0, 0, -{G}]

[[links]]
name = "lift"
joint = "prismatic"
alpha = "pi/2"
mass = {M1}
inertia = {{ xx = 0.01, yy = 0.01, zz = 0.01 }}

[[links]]
name = "shift"
joint = "prismatic"
mass = {M2}
inertia = {{ xx = 0.01, yy = 0.01, zz = 0.01 }}

[contacts.foot]
link = "shift"
point = [0, -0.1, 0]
radius = {RADIUS}
"""
LAW = {"contact.stiffness": 1e4, "contact.dissipation": 0.5, "contact.static_friction": 0.9,
       "contact.dynamic_friction": 0.6, "contact.stiction_velocity": 0.05, "ground.height": 0.01}


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    folder = tmp_path_factory.mktemp("toml_contacts")
    (folder / "sliders.toml").write_text(SLIDERS)
    model = fmugen.load_model(folder / "sliders.toml")
    assert [c.name for c in model.contacts] == ["foot"]
    return fmugen.compile_library(fmugen.derive(model), folder / "c")


@pytest.mark.slow  # compiles the library
@pytest.mark.parametrize("q1, qd1, qd2", [(0.125, -0.3, 0.0), (0.12, 0.2, 0.02), (0.115, -0.1, -0.4), (0.3, 0, 1)])
def test_the_contact_point_pushes_as_written_out_by_hand(library, q1, qd1, qd2):
    q, qd = np.array([q1, 0.7]), np.array([qd1, qd2])
    depth = RADIUS - (q1 - 0.1 - LAW["ground.height"])
    f = contact_law(LAW, depth, [0.0, -qd2, qd1])
    assert library.contact_forces(q, qd, LAW)[0] == pytest.approx(f, rel=1e-12, abs=1e-12)
    assert library.contact_penetration(q, LAW)[0] == pytest.approx(depth, rel=1e-12)
    expected = [(-(M1 + M2) * G + f[2]) / (M1 + M2), -f[1] / M2]  # J^T f on each slider
    assert library.forward_dynamics(q, qd, np.zeros(2), LAW) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    if q1 < 0.13:
        assert f[2] > 0  # the states in contact are in contact


@pytest.mark.parametrize("table, field, reason", [
    ('[contacts.foot]\nlink = "nowhere"', "contacts.foot.link", "no link named 'nowhere'"),
    ('[contacts.foot]\nlink = "shift"\nradius = -1', "contacts.foot.radius", "must be non-negative"),
    ('[contacts.foot]\nlink = "shift"\nradius = "big"', "contacts.foot.radius", "expected a finite number"),
    ('[contacts.foot]\nlink = "shift"\npoint = [0, 0]', "contacts.foot.point", "expected a list of 3 numbers"),
    ('[contacts.foot]\nlinks = "shift"', "contacts.foot.links", "unknown key"),
    ('[forces.foot]\nlink = "lift"\n[contacts.foot]\nlink = "shift"', "contacts.foot", "a force point is called"),
])
def test_bad_contact_tables_are_one_line_errors(tmp_path, table, field, reason):
    head = SLIDERS.split("[contacts.foot]")[0]
    path = tmp_path / "bad.toml"
    path.write_text(head + table + "\n")
    with pytest.raises(fmugen.ModelError) as error:
        fmugen.load_model(path)
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"{path}: {field}") and reason in message, message


@pytest.mark.slow  # a fresh interpreter
def test_the_cli_reports_a_bad_contact_in_one_line_and_writes_nothing(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(SLIDERS.replace('link = "shift"\npoint', 'link = "nowhere"\npoint'))
    run = subprocess.run([sys.executable, "-m", "fmugen", "c", str(path), "-o", str(tmp_path / "out")],
                         capture_output=True, text=True)
    assert run.returncode != 0
    assert run.stderr.strip().splitlines() == [f"fmugen: error: {path}: contacts.foot.link: no link named 'nowhere' "
                                               "(links: lift, shift)"]
    assert not (tmp_path / "out").exists()


def test_a_lagrangian_model_refuses_contacts(tmp_path):
    path = tmp_path / "lag.toml"
    path.write_text('[model]\nname = "p"\n[parameters]\nm = { value = 1, unit = "kg", description = "mass" }\n'
                    'k = { value = 1, unit = "N/m", description = "spring" }\n[lagrangian]\n'
                    'coordinates = [{ name = "x", type = "prismatic" }]\n'
                    'kinetic = "m*x_dot**2/2"\npotential = "k*x**2/2"\n[contacts.foot]\nlink = "x"\n')
    with pytest.raises(fmugen.ModelError, match="contacts: ground contact needs"):
        fmugen.load_model(path)
