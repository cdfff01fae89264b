"""The energy balance of a run with ground contact points says it is approximate (their damping
times the sliding friction is even in q̇, which the balance's friction probe cannot separate),
and a run without contacts does not."""
from __future__ import annotations

import warnings

import pytest

import fmugen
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
