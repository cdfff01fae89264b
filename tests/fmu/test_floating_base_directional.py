"""A floating base's FMU with exact derivatives (FMI 2 and 3, model exchange): its directional
(and FMI 3 adjoint) derivatives in the states q (NQ entries, the quaternion's four among them)
and qd (NV) and in the inputs, against central differences of the FMU's own derivatives and
outputs, also off the unit sphere (the stabilising term of der(quat)); der(qd)'s Jacobian in q
carried into the tangent space against Pinocchio's ``computeABADerivatives``; FMPy validates it,
and it offers no symplectic integrator.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import fmugen
from conftest import pin, rel
from fmi_helpers import ModelExchange, central_differences, derivative_flags, directional_jacobian, fmu_names

#: The module builds the quadruped's FMUs with derivatives: the full run only.
pytestmark = pytest.mark.slow

URDF = Path(__file__).resolve().parent.parent / "data" / "quadruped.urdf"


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    dyn = fmugen.derive(fmugen.load_model(URDF, floating_base=True))
    folder = tmp_path_factory.mktemp("floating_derivatives")
    return {v: fmugen.build_fmu(dyn, folder / f"quadruped_fbd{v}.fmu", fmi_version=v, derivatives=True)
            for v in (2, 3)}


def _state(pm, scale: float) -> dict[str, float]:
    """A random state; the quaternion's norm ``scale`` (1: on the unit sphere)."""
    rng = np.random.default_rng(11)
    quat = rng.normal(size=4)
    q = np.concatenate([rng.uniform(-1, 1, 3), scale * quat / np.linalg.norm(quat), rng.uniform(-1, 1, pm.nq - 7)])
    v = rng.uniform(-1, 1, pm.nv)
    return {**{f"q[{k + 1}]": float(x) for k, x in enumerate(q)}, **{f"qd[{k + 1}]": float(x) for k, x in enumerate(v)}}


@pytest.mark.parametrize("version", [2, 3])
def test_valid_with_directional_derivatives_and_no_symplectic_integrator(fmus, version):
    assert validate_fmu(str(fmus[version])) == []
    assert derivative_flags(fmus[version], "ModelExchange", version) and derivative_flags(fmus[version], "CoSimulation", version)
    md = read_model_description(str(fmus[version]))
    integrator = next(t for t in md.typeDefinitions if t.name == "Integrator")
    assert [i.name for i in integrator.items] == ["dopri5", "rk4"]


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("scale", [1.0, 1.02])
def test_jacobian_equals_central_differences_of_the_fmu(fmus, version, scale):
    pm = pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())
    path = fmus[version]
    md = read_model_description(str(path))
    me = ModelExchange(path, _state(pm, scale))
    try:
        states, inputs, unknowns = fmu_names(md)
        assert len(states) == pm.nq + pm.nv
        rng = np.random.default_rng(5)
        u0 = {k: float(v) for k, v in zip(inputs, rng.uniform(-1, 1, len(inputs)))}
        me.set(u0)
        x0 = me.get(states)
        knowns = states + inputs
        J = directional_jacobian(me, unknowns, knowns)
        ref = central_differences(me, states, inputs, unknowns, x0, u0, 1e-6)
        assert rel(J, ref) <= 1e-6
        if version == 3:
            w = rng.uniform(-1, 1, len(unknowns))
            assert np.allclose(me.adjoint(unknowns, knowns, w), J.T @ w, rtol=1e-12, atol=1e-12)
        if scale == 1.0:
            # d der(qd) / d q times dq/de (the configuration rate's Jacobian in qd, the FMU's own
            # d der(q) / d qd) is the derivative in the tangent space: Pinocchio's
            nq, nv = pm.nq, pm.nv
            rows = [unknowns.index(f"der(qd[{k + 1}])") for k in range(nv)]
            dqdd_dq = J[np.ix_(rows, range(nq))]
            dq_de = J[:nq, nq:nq + nv]
            q, v = x0[:nq], x0[nq:]
            tau = np.array([u0[f"u[{k + 1}]"] for k in range(nv)])
            data = pm.createData()  # (Pinocchio returns views of its data: copied while it lives)
            ref_aba = [x.copy() for x in pin.computeABADerivatives(pm, data, q, v, tau)]
            assert rel(dqdd_dq @ dq_de, ref_aba[0]) <= 1e-9
            assert rel(J[np.ix_(rows, range(nq, nq + nv))], ref_aba[1]) <= 1e-9
    finally:
        me.free()
