"""The energy balance of a run with ground contact points says it is approximate (their damping
times the sliding friction is even in q̇, which the balance's friction probe cannot separate),
one with joint stops that it includes their impacts, and a run with neither says neither."""
from __future__ import annotations

import warnings

import pytest

import fmugen
from conftest import DATA
from model_helpers import write_urdf

BOX = """<link name="box"><inertial><origin xyz="0 0 0"/><mass value="2"/>
  <inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
  <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.1"/></geometry></collision></link>"""


@pytest.mark.slow  # (builds a floating base's FMU)
def test_a_run_with_contacts_says_its_balance_is_approximate(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(write_urdf(tmp_path, BOX, "box.urdf", "box"), floating_base=True,
                                  contacts="collision-spheres")
    fmu = fmugen.build_fmu(model, tmp_path / "box.fmu", derivatives=False)
    sliding = fmugen.simulate(fmu, 0.5, start_values={"q[3]": 0.099, "qd[1]": 1.0})
    assert "with contact points" in sliding.energy.lines()[-1], sliding.report()
    plain = fmugen.simulate(fmugen.build_fmu(fmugen.derive(fmugen.load_model("pendulum")), tmp_path / "p.fmu"), 0.5)
    assert not any("contact" in line for line in plain.energy.lines())


@pytest.mark.slow  # (builds an FMU)
def test_a_run_with_joint_stops_says_the_balance_includes_the_impacts(tmp_path):
    fmu = fmugen.build_fmu(fmugen.load_model(DATA / "stop_pendulum.toml", joint_stops=True), tmp_path / "s.fmu")
    run = fmugen.simulate(fmu, 2.0, start_values={"q[1]": 0.3})
    assert "with joint stops" in run.energy.lines()[-1], run.report()
