"""go1 with free joints held in a standing pose by a joint PD controller applied through the FMU's
inputs from FMPy (a loop over doStep at 1 ms): it stands for 5 s on its four feet; and with its
joints locked, Model Exchange under CVode stands it where co-simulation does."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin

URDF = Path(__file__).parents[1] / "data" / "go1.urdf"
POSE = {f"{leg}_{j}_joint": v for leg in ("FL", "FR", "RL", "RR") for j, v in (("hip", 0.0), ("thigh", 0.8),
                                                                                 ("calf", -1.6))}
KP, KD, STEP, SECONDS = 40.0, 1.0, 1e-3, 5.0  # N.m/rad, N.m.s/rad, s, s
FOOT_RADIUS = 0.02  # go1's collision spheres

pytestmark = pytest.mark.slow  # builds the go1 FMU and simulates 5000 steps


def standing_height() -> float:
    """The base height at which the lowest foot sphere touches the ground in POSE (Pinocchio)."""
    pm = pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())
    data = pm.createData()
    q = pin.neutral(pm)
    for name, value in POSE.items():
        q[pm.joints[pm.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(pm, data, q)
    return FOOT_RADIUS - min(data.oMf[pm.getFrameId(f"{leg}_foot")].translation[2] for leg in ("FL", "FR", "RL", "RR"))


def test_go1_held_by_a_pd_controller_through_the_inputs_stands_for_5_s(tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(URDF, floating_base=True, contacts="collision-spheres")
        fmu = fmugen.build_fmu(model, tmp_path / "go1.fmu", derivatives=False)
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = [c.name for c in model.coordinates]
    assert names[:12] == list(POSE)  # the joints follow the base's 7 entries in POSE's order
    joints = [vr[f"q[{8 + k}]"] for k in range(12)]
    rates = [vr[f"qd[{7 + k}]"] for k in range(12)]
    torques = [vr[f"u[{7 + k}]"] for k in range(12)]
    base = [vr[f"q[{k}]"] for k in range(1, 8)]
    support = [vr[f"contact.{leg}_foot_contact.force[3]"] for leg in ("FL", "FR", "RL", "RR")]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, tmp_path / "x"),
                      modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    ref = np.array(list(POSE.values()))
    z0 = standing_height() + 0.001
    slave.setReal([vr["q[3]"], *joints], [z0, *ref])
    slave.exitInitializationMode()
    heights, worst_joint, lowest_upright, t = [], 0.0, 1.0, 0.0
    for _ in range(int(round(SECONDS / STEP))):
        x = np.array(slave.getReal(joints + rates))
        slave.setReal(torques, list(KP * (ref - x[:12]) - KD * x[12:]))
        slave.doStep(t, STEP)  # (FMPy raises on a status other than OK)
        t += STEP
        p = np.array(slave.getReal(base))
        heights.append(p[2])
        qx, qy, qz, qw = p[3:] / np.linalg.norm(p[3:])
        lowest_upright = min(lowest_upright, 1 - 2 * (qx * qx + qy * qy))  # R[2, 2]: the base's z up
        worst_joint = max(worst_joint, float(np.max(np.abs(np.array(slave.getReal(joints)) - ref))))
    forces = slave.getReal(support)
    slave.terminate()
    slave.freeInstance()
    heights = np.array(heights)
    weight = sum(p.value for p in model.parameters if p.name.startswith("m_")) * 9.81
    assert heights.min() > z0 - 0.06 and heights.max() < z0 + 0.005  # it sags on its knees, never falls
    assert np.ptp(heights[-1000:]) < 1e-3  # and has come to rest in the last second
    assert lowest_upright > np.cos(np.radians(5))  # the base stays within 5 degrees of upright
    assert worst_joint < 0.3  # no joint runs away from its reference
    assert sum(forces) == pytest.approx(weight, rel=1e-2) and min(forces) > 0.1 * weight  # on four feet


def test_the_locked_go1_stands_under_cvode_as_in_co_simulation(tmp_path):
    """Both FMI versions from one derivation; CVode at rtol 1e-8 (1e-10 only costs time here):
    the base's height within 1e-9 m, its drift in x and y within 1e-7 m and the feet's forces within
    1e-4 relative of co-simulation (measured: 1e-12 m, 2e-9 m and 4e-6)."""
    from fmpy import simulate_fmu

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(URDF, floating_base=True, contacts="collision-spheres", lock=POSE)
        dyn = fmugen.derive(model)
        fmus = [fmugen.build_fmu(dyn, tmp_path / f"go1_{v}.fmu", fmi_version=v, derivatives=False) for v in (2, 3)]
    starts = {"q[3]": standing_height() + 0.05}  # the lowest foot 5 cm above the ground
    feet = [f"contact.{c.name}.force[3]" for c in model.contacts]
    output = ["q[1]", "q[2]", "q[3]", *feet]
    weight = sum(p.value for p in model.parameters if p.name.startswith("m_")) * 9.81
    for fmu in fmus:
        cs = simulate_fmu(fmu, stop_time=2.0, output_interval=1e-3, start_values=starts, output=output)
        me = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8, stop_time=2.0,
                          output_interval=1e-3, start_values=starts, output=output)
        for name, tolerance in (("q[1]", 1e-7), ("q[2]", 1e-7), ("q[3]", 1e-9)):
            assert me[name][-1] == pytest.approx(cs[name][-1], abs=tolerance)
        for name in feet:
            assert me[name][-1] == pytest.approx(cs[name][-1], rel=1e-4)
        assert sum(me[n][-1] for n in feet) == pytest.approx(weight, rel=1e-3)
