"""FMUs with contact points have exact derivatives (FMI 2 and 3, model exchange): their
directional derivatives, contact forces' terms included, against central differences of the
FMU's own derivatives and outputs, pressing into the ground and sliding (a fixed-base arm's tip,
and a free ball on a floating base); FMPy validates them, and they offer no symplectic integrator
(its phi has no contact forces)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import fmugen
from conftest import rel
from fmi_helpers import ModelExchange, central_differences, derivative_flags, directional_jacobian, fmu_names
from model_helpers import CONTACT_ARM, CONTACT_LAW, write_urdf

#: Builds four FMUs with derivatives: the full run only.
pytestmark = pytest.mark.slow

BALL = """<link name="body"><inertial><origin xyz="0.01 0 0"/><mass value="2"/>
  <inertia ixx="0.012" iyy="0.01" izz="0.009" ixy="0.001" ixz="0" iyz="0"/></inertial>
  <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.1"/></geometry></collision></link>"""

#: name -> (URDF body, reader options, a state pressing 2 mm into the ground and sliding)
CASES = {
    "arm": (CONTACT_ARM, dict(contact=["l3:0,0,-0.4:0.03"]),
            {"q[1]": 0.3, "q[2]": 0.4, "q[3]": -0.7, "qd[1]": 0.4, "qd[2]": 0.32, "qd[3]": -0.2}),
    "ball": (BALL, dict(floating_base=True, contacts="collision-spheres"),
             {"q[1]": 0.2, "q[2]": -0.1, "q[3]": 0.098, "q[4]": 0.1, "q[5]": -0.05, "q[6]": 0.02,
              "q[7]": float(np.sqrt(1 - 0.1**2 - 0.05**2 - 0.02**2)),
              "qd[1]": 0.05, "qd[2]": -0.03, "qd[3]": -0.2, "qd[4]": 0.3, "qd[5]": 0.1, "qd[6]": -0.2}),
}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("contact_directional")
    out = {}
    for name, (body, options, _) in CASES.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dyn = fmugen.derive(fmugen.load_model(write_urdf(folder, body, f"{name}.urdf", name), **options))
        for v in (2, 3):
            out[name, v] = fmugen.build_fmu(dyn, folder / f"{name}{v}.fmu", fmi_version=v)
    return out


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", list(CASES))
def test_contact_fmu_has_derivatives_equal_to_central_differences(fmus, name, version):
    path = fmus[name, version]
    assert validate_fmu(str(path)) == []
    assert derivative_flags(path, "ModelExchange", version)
    md = read_model_description(str(path))
    integrator = next(t for t in md.typeDefinitions if t.name == "Integrator")
    assert [i.name for i in integrator.items] == ["dopri5", "rk4"]
    start = CASES[name][2]
    law = {**CONTACT_LAW, "ground.height": 0.0} if name == "arm" else {"contact.stiction_velocity": 0.1}
    depth_names = [v.name for v in md.modelVariables if v.name.endswith(".penetration")]
    if name == "arm":  # the tip 2 mm into the ground: the ground raised to where it is
        probe = ModelExchange(path, {**start, **law})
        law["ground.height"] = 2e-3 - probe.get(depth_names)[0]
        probe.free()
    me = ModelExchange(path, {**start, **law})
    try:
        assert me.get(depth_names)[0] == pytest.approx(2e-3, rel=1e-6)
        force = me.get([n.replace(".penetration", ".force[1]") for n in depth_names]
                       + [n.replace(".penetration", ".force[3]") for n in depth_names])
        assert force[1] > 0 and abs(force[0]) > 1e-3 * force[1]  # pressing and sliding
        states, inputs, unknowns = fmu_names(md)
        rng = np.random.default_rng(3)
        u0 = {k: float(v) for k, v in zip(inputs, rng.uniform(-1, 1, len(inputs)))}
        me.set(u0)
        x0 = me.get(states)
        J = directional_jacobian(me, unknowns, states + inputs)
        ref = central_differences(me, states, inputs, unknowns, x0, u0, 1e-7)
        assert rel(J, ref) <= 1e-6
    finally:
        me.free()
