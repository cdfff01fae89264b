"""Directional and adjoint derivatives of the FMU (FMI 2.0 and 3.0, model exchange and
co-simulation): exact partial derivatives of der(q), der(qd), q, qd, T, U, E in the states and
inputs, checked against central differences of fmi2GetDerivatives / fmi3GetContinuousState-
Derivatives and of the outputs, the adjoint against the transposed directional derivatives,
and bad value references refused with a message."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from conftest import quick_first
from fmi_helpers import (Instance, ModelExchange, central_differences, derivative_flags, directional_jacobian,
                         fmu_names)

H = 1e-6


def _start(n: int) -> dict[str, float]:
    rng = np.random.default_rng(3)
    return {**{f"q[{k}]": float(v) for k, v in enumerate(rng.uniform(-1, 1, n), 1)},
            **{f"qd[{k}]": float(v) for k, v in enumerate(rng.uniform(-1, 1, n), 1)}}


@pytest.mark.parametrize("name", quick_first(2, "pendulum", "pr_robot", "double_pendulum", "cartpole"))
def test_model_exchange_directional_derivatives_equal_central_differences(name, fmu, fmi_version):
    path = fmu(name, fmi_version)
    md = read_model_description(str(path))
    assert derivative_flags(path, "ModelExchange", fmi_version)
    n = sum(1 for v in md.modelVariables if v.name.startswith("q["))
    me = ModelExchange(path, _start(n))
    try:
        states, inputs, unknowns = fmu_names(md)
        rng = np.random.default_rng(5)
        u0 = {k: float(v) for k, v in zip(inputs, rng.uniform(-1, 1, len(inputs)))}
        me.set(u0)
        x0 = me.get(states)
        knowns = states + inputs
        J = directional_jacobian(me, unknowns, knowns)

        ref = central_differences(me, states, inputs, unknowns, x0, u0, H)
        assert np.max(np.abs(J - ref)) <= 1e-6 * max(1.0, float(np.max(np.abs(ref))))
        # an arbitrary seed is the Jacobian times it; the adjoint is the transpose
        seed = rng.uniform(-1, 1, len(knowns))
        assert np.allclose(me.directional(unknowns, knowns, seed), J @ seed, rtol=1e-12, atol=1e-12)
        if fmi_version == 3:
            w = rng.uniform(-1, 1, len(unknowns))
            assert np.allclose(me.adjoint(unknowns, knowns, w), J.T @ w, rtol=1e-12, atol=1e-12)
        # the identities and the structure: der(q) = qd, T, U, E independent of the inputs
        assert np.array_equal(J[:n, n:2 * n], np.eye(n)) and not J[:n, :n].any()
        assert not J[-3:, 2 * n:].any() and not J[-2, n:2 * n].any()
    finally:
        me.free()


def test_co_simulation_directional_derivatives(fmu, fmi_version):
    """In co-simulation the same numbers at the current state, and central differences in the
    inputs (settable between steps) of der(qd), read with fmi2GetReal."""
    path = fmu("pr_robot", fmi_version)
    md = read_model_description(str(path))
    assert derivative_flags(path, "CoSimulation", fmi_version)
    states, inputs, unknowns = fmu_names(md)
    inst = Instance(path)
    me = None
    try:
        inst.initialize()
        inst.do_step(0.0, 0.05)
        x = np.array(inst.get(*states))
        me = ModelExchange(path, dict(zip(states, x)))
        vr = inst.vr
        knowns = states + inputs
        for j in range(len(knowns)):
            e = np.eye(len(knowns))[j]
            got = np.array(inst.fmu.getDirectionalDerivative([vr[u] for u in unknowns], [vr[k] for k in knowns], list(e)))
            assert np.allclose(got, me.directional(unknowns, knowns, e), rtol=1e-12, atol=1e-12)
        der = [u for u in unknowns if u.startswith("der(qd")]
        for k in inputs:
            base = float(inst.get(k)[0])
            inst.set_reals({k: base + H})
            plus = inst.get(*der)
            inst.set_reals({k: base - H})
            minus = inst.get(*der)
            inst.set_reals({k: base})
            got = np.array(inst.fmu.getDirectionalDerivative([vr[u] for u in der], [vr[k]], [1.0]))
            assert np.max(np.abs(got - (plus - minus) / (2 * H))) <= 1e-6
    finally:
        if me is not None:
            me.free()
        inst.free()


def test_bad_references_are_refused_with_a_message(fmu, fmi_version):
    path = fmu("pendulum", fmi_version)
    md = read_model_description(str(path))
    states, inputs, unknowns = fmu_names(md)
    parameter = next(v.name for v in md.modelVariables if v.causality == "parameter" and v.type in ("Real", "Float64"))
    inst = Instance(path)
    try:
        inst.initialize()
        vr = inst.vr
        ok = inst.fmu.getDirectionalDerivative([vr["der(qd[1])"]], [vr["q[1]"]], [1.0])
        assert np.isfinite(ok[0])
        for unknown, known, word in [("der(qd[1])", parameter, "not a known"), (inputs[0], "q[1]", "not an unknown"),
                                     (parameter, "q[1]", "not an unknown"), ("T", "der(q[1])", "not a known")]:
            with pytest.raises(FMICallException):
                inst.fmu.getDirectionalDerivative([vr[unknown]], [vr[known]], [1.0])
            assert word in inst.errors()[-1] and (parameter in inst.errors()[-1] or known in inst.errors()[-1]
                                                   or unknown in inst.errors()[-1])
        with pytest.raises(FMICallException):
            inst.fmu.getDirectionalDerivative([10 ** 6], [vr["q[1]"]], [1.0])
        assert "value reference 1000000" in inst.errors()[-1]
        if fmi_version == 3:
            with pytest.raises(FMICallException):
                inst.fmu.getAdjointDerivative([vr["T"]], [vr[parameter]], [1.0], nSensitivity=1)
            assert "not a known" in inst.errors()[-1]
            with pytest.raises(FMICallException):  # the adjoint's sensitivity has one entry per known
                inst.fmu.getAdjointDerivative([vr["T"], vr["U"]], [vr["q[1]"]], [1.0, 1.0])
            assert "nSensitivity" in inst.errors()[-1]
    finally:
        inst.free()


def test_the_jacobian_follows_the_state_the_inputs_and_the_parameters(fmu, fmi_version):
    """The runtime keeps the Jacobian blocks of the last state: after a step, a new input and a
    new parameter value the derivatives are those of a fresh instance there, not the kept ones."""
    path = fmu("double_pendulum", fmi_version)
    md = read_model_description(str(path))
    states, inputs, unknowns = fmu_names(md)
    knowns = states + inputs
    inst = Instance(path)

    def jacobian(values: dict[str, float]) -> np.ndarray:
        vr = inst.vr
        got = np.column_stack([inst.fmu.getDirectionalDerivative([vr[u] for u in unknowns], [vr[k] for k in knowns],
                                                                 list(np.eye(len(knowns))[j]))
                               for j in range(len(knowns))])
        me = ModelExchange(path, values)
        try:
            assert np.allclose(got, directional_jacobian(me, unknowns, knowns), rtol=1e-12, atol=1e-12)
        finally:
            me.free()
        return got

    try:
        inst.initialize(q_1=0.4, q_2=-0.3)
        first = jacobian({"q[1]": 0.4, "q[2]": -0.3})
        inst.do_step(0.0, 0.05)
        x = dict(zip(states, inst.get(*states)))
        stepped = jacobian(x)
        assert not np.allclose(stepped, first)
        inst.set_reals({inputs[0]: 2.5})
        pushed = jacobian({**x, inputs[0]: 2.5})
        inst.set(m2=3.0)
        heavier = jacobian({**x, inputs[0]: 2.5, "m2": 3.0})
        assert not np.allclose(heavier, pushed)
    finally:
        inst.free()
    # model exchange: a new q alone (qd kept), then a new qd alone
    me = ModelExchange(path, {"q[1]": 0.4, "q[2]": -0.3, "qd[1]": 0.2})
    try:
        directional_jacobian(me, unknowns, knowns)
        for x in ([0.9, -0.3, 0.2, 0.0], [0.9, -0.3, -1.1, 0.5]):
            me.set_x(np.array(x))
            fresh = ModelExchange(path, dict(zip(states, x)))
            try:
                assert np.allclose(directional_jacobian(me, unknowns, knowns), directional_jacobian(fresh, unknowns, knowns),
                                   rtol=1e-12, atol=1e-12)
            finally:
                fresh.free()
    finally:
        me.free()
