"""go1 and anymal_b (example-robot-data, feet from their collision spheres), joints locked in a
standing pose, dropped from 5 cm: after 2 s the ground carries the weight and the base is still."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import fmugen

DATA = Path(__file__).parents[1] / "data"
#: A standing pose per robot: (hip, thigh or HFE, calf or KFE) per leg, rad.
POSES = {
    "go1": {f"{leg}_{j}_joint": v for leg in ("FL", "FR", "RL", "RR")
            for j, v in (("hip", 0.0), ("thigh", 0.8), ("calf", -1.6))},
    "anymal_b": {f"{leg}_{j}": v for leg, s in (("LF", 1), ("RF", 1), ("LH", -1), ("RH", -1))
                 for j, v in (("HAA", 0.0), ("HFE", 0.6 * s), ("KFE", -1.2 * s))},
}


@pytest.mark.slow
@pytest.mark.parametrize("robot", sorted(POSES))
def test_a_locked_robot_dropped_from_5_cm_comes_to_rest_on_its_feet(robot, tmp_path):
    from fmpy import simulate_fmu

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(DATA / f"{robot}.urdf", floating_base=True, contacts="collision-spheres",
                                  lock=POSES[robot])
        dyn = fmugen.derive(model)
        lib = fmugen.compile_library(dyn, tmp_path / "c")
        fmu = fmugen.build_fmu(dyn, tmp_path / f"{robot}.fmu", derivatives=False)
    q0 = np.array([0, 0, 0, 0, 0, 0, 1.0])
    depth = lib.contact_penetration(q0)  # the feet's depth with the base at the origin
    start = {"q[3]": float(depth.max()) + 0.05}  # the lowest foot 5 cm above the ground
    names = [f"contact.{c}.force[3]" for c in lib.contact_names]
    result = simulate_fmu(fmu, stop_time=2.0, output_interval=1e-3, start_values=start,
                          output=["qd[1]", "qd[2]", "qd[3]", *names])
    weight = sum(p.value for p in model.parameters if p.name.startswith("m_")) * 9.81
    support = sum(result[n][-1] for n in names)
    assert max(result[n].max() for n in names) > 0.3 * weight  # it landed
    assert support == pytest.approx(weight, rel=1e-3)
    assert all(result[n][-1] > 0.05 * weight for n in names)  # on all four feet
    speed = np.sqrt(result["qd[1]"][-1] ** 2 + result["qd[2]"][-1] ** 2 + result["qd[3]"][-1] ** 2)
    assert speed <= 1e-3
