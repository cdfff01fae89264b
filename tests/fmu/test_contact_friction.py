"""A box on four corner contact points: sliding to a stop (Coulomb's v^2 / (2 mu_d g)) and the
creep on a slope that the friction's regularization allows (mu(s) = tan(slope) below s = 1)."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import fmugen

MASS, G, K = 1.0, 9.81, 1e5
BOX = f"""<robot name="box">
  <link name="body">
    <inertial><origin xyz="0 0 0"/><mass value="{MASS}"/>
      <inertia ixx="0.0042" iyy="0.0042" izz="0.0067" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>
"""
CORNERS = [f"body:{x},{y},-0.05" for x in (0.1, -0.1) for y in (0.1, -0.1)]
REST = 0.05 - MASS * G / (4 * K)  # the centre's height at rest: each corner carries m g / 4
SLOPE = math.radians(10)


def box(folder, gravity=None):
    (folder / "box.urdf").write_text(BOX)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(folder / "box.urdf", floating_base=True, contact=CORNERS, gravity=gravity)
        return fmugen.build_fmu(model, folder / "box.fmu", derivatives=False)


def run(fmu, stop, **starts):
    from fmpy import simulate_fmu

    starts = {"q[3]": REST, "contact.static_friction": 0.5, "contact.dynamic_friction": 0.5, **starts}
    return simulate_fmu(fmu, stop_time=stop, output_interval=1e-3, start_values=starts,
                        output=["q[1]", "q[3]", "qd[1]", "qd[3]"])


@pytest.mark.slow
def test_a_sliding_box_stops_after_coulombs_distance(tmp_path):
    result = run(box(tmp_path), 0.8, **{"qd[1]": 2.0})
    expected = 2.0**2 / (2 * 0.5 * G)
    assert abs(result["qd[1]"][-1]) < 1e-4  # it stopped
    assert result["q[1]"][-1] == pytest.approx(expected, rel=0.01)


@pytest.mark.slow
def test_on_a_slope_it_creeps_at_the_regularizations_speed(tmp_path):
    """The creep is the speed at which mu(s) = mu_s s (2 - s) holds the box: tan(10 deg) = 0.176
    at s = 0.195, 1.95 mm/s with the default stiction velocity of 1 cm/s (docs/contact.md)."""
    gravity = (G * math.sin(SLOPE), 0.0, -G * math.cos(SLOPE))  # the slope as gravity tilted about y
    result = run(box(tmp_path, gravity), 1.0)
    ratio = math.tan(SLOPE) / 0.5
    creep = (1 - math.sqrt(1 - ratio)) * 0.01
    assert result["qd[1]"][-1] == pytest.approx(creep, rel=0.02)
    assert np.ptp(result["qd[1]"][-200:]) < 1e-3 * creep  # a steady creep


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_under_cvode_the_box_stops_and_rests_where_co_simulation_has_it(tmp_path, version):
    """Model Exchange under FMPy's CVode at rtol 1e-10 (measured: the distance within 2e-12
    relative of co-simulation, the height within 5e-10 m)."""
    from fmpy import simulate_fmu

    (tmp_path / "box.urdf").write_text(BOX)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(tmp_path / "box.urdf", floating_base=True, contact=CORNERS)
        fmu = fmugen.build_fmu(model, tmp_path / "box.fmu", fmi_version=version, derivatives=False)
    starts = {"q[3]": REST, "qd[1]": 2.0, "contact.static_friction": 0.5, "contact.dynamic_friction": 0.5}
    me = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10, stop_time=0.8,
                      output_interval=1e-3, start_values=starts, output=["q[1]", "q[3]", "qd[1]"])
    cs = run(fmu, 0.8, **{"qd[1]": 2.0})
    assert abs(me["qd[1]"][-1]) < 1e-6 and abs(cs["qd[1]"][-1]) < 1e-6  # both stopped
    assert me["q[1]"][-1] == pytest.approx(cs["q[1]"][-1], rel=1e-7)
    assert me["q[3]"][-1] == pytest.approx(cs["q[3]"][-1], abs=1e-8)
    assert me["q[3]"][-1] == pytest.approx(REST, abs=1e-8)  # resting on its corners
