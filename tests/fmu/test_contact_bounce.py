"""A free body bouncing on one contact point: the FMU against an independent scipy integration of
m z'' = -m g + f_n(delta, delta_dot), and the energy E (with the contact's 1/2 k delta^2)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import fmugen

MASS, RADIUS, DROP, G = 2.0, 0.1, 0.3, 9.81  # kg, m, m (the centre's start height), m/s2
BALL = f"""<robot name="ball">
  <link name="body">
    <inertial><origin xyz="0 0 0"/><mass value="{MASS}"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="{RADIUS}"/></geometry></collision>
  </link>
</robot>
"""
FORCE = "contact.body_contact.force[3]"


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def ball(tmp_path_factory, request):
    folder = tmp_path_factory.mktemp("ball")
    (folder / "ball.urdf").write_text(BALL)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fmugen.load_model(folder / "ball.urdf", floating_base=True, contacts="collision-spheres")
        return fmugen.build_fmu(model, folder / "ball.fmu", fmi_version=request.param, derivatives=False)


def simulate(fmu, stop, **starts):
    from fmpy import simulate_fmu

    return simulate_fmu(fmu, stop_time=stop, output_interval=1e-3, start_values={"q[3]": DROP, **starts},
                        output=["q[3]", "qd[3]", "T", "E", FORCE])


def independent_apex(k: float, d: float) -> float:
    """The first apex after the bounce of m z'' = -m g + f_n, by scipy: the force's kinks (the
    sphere touching or leaving, 1 + d delta_dot reaching 0) end each piece, as terminal events."""
    from scipy.integrate import solve_ivp

    def rhs(t, y):
        depth, factor = RADIUS - y[0], 1 - d * y[1]
        return [y[1], -G + (k * depth * factor / MASS if depth > 0 and factor > 0 else 0.0)]

    def surface(t, y):
        return y[0] - RADIUS

    def clip(t, y):
        return 1 - d * y[1]

    def apex(t, y):
        return y[1]
    for event in (surface, clip, apex):
        event.terminal = True
    apex.direction = -1
    t, y, touched = 0.0, [DROP, 0.0], False
    for _ in range(20):
        # (an event that ended the last piece is zero where this one starts: it is left out)
        events = [e for e in (surface, clip) if abs(e(t, y)) > 1e-12] + ([apex] if touched else [])
        piece = solve_ivp(rhs, (t, t + 10), y, events=events, rtol=1e-12, atol=1e-14, method="DOP853")
        t, y = piece.t[-1], piece.y[:, -1]
        if touched and piece.t_events[-1].size:
            return float(y[0])
        touched = touched or y[0] <= RADIUS + 1e-12
    raise AssertionError("no apex after the bounce")


def measured_apex(result) -> float:
    """The highest sample after the first contact, refined by the parabola through it and its
    neighbours (free flight is a parabola: exact up to the integration's error)."""
    z = result["q[3]"]
    first = int(np.argmax(result[FORCE] > 0))
    last = first + int(np.argmax(result[FORCE][first:] == 0))
    i = last + int(np.argmax(z[last:last + int(1.5 / 1e-3)]))
    t = result["time"][i - 1:i + 2]
    a, b, c = np.polyfit(t - t[1], z[i - 1:i + 2], 2)
    return float(c - b * b / (4 * a))


@pytest.mark.slow
def test_the_first_apex_is_the_independent_integrations(ball):
    result = simulate(ball, 1.2, **{"contact.dissipation": 1.0})
    expected = independent_apex(1e5, 1.0)
    assert 0.1 < expected < DROP - 0.01  # it did bounce, and lost energy
    assert measured_apex(result) == pytest.approx(expected, rel=1e-6)


@pytest.mark.slow
def test_without_dissipation_it_returns_to_its_drop_height(ball):
    result = simulate(ball, 0.6, **{"contact.dissipation": 0.0})
    assert measured_apex(result) == pytest.approx(DROP, rel=1e-6)
    assert independent_apex(1e5, 0.0) == pytest.approx(DROP, rel=1e-9)


@pytest.mark.slow
def test_energy_is_conserved_without_dissipation_and_friction(ball):
    starts = {"contact.dissipation": 0.0, "contact.static_friction": 0.0, "contact.dynamic_friction": 0.0,
              "qd[1]": 0.3}
    result = simulate(ball, 5.0, **starts)
    assert result[FORCE].max() > MASS * G * 10  # it bounced, hard
    drift = np.abs(result["E"] - result["E"][0]).max()
    assert drift <= 1e-6 * result["T"].max()


@pytest.mark.slow
def test_with_dissipation_the_energy_never_rises(ball):
    result = simulate(ball, 3.0, **{"qd[1]": 0.3})
    rises = np.diff(result["E"])
    assert result["E"][-1] < 0.5 * result["E"][0]  # it did lose energy (contact and friction)
    assert rises.max() <= 1e-9


@pytest.mark.slow
def test_under_cvode_the_apex_is_the_co_simulations(ball):
    """Model Exchange under FMPy's CVode at rtol 1e-10 (its default 1e-4 is far too loose for a
    stiff contact): within 1e-7 of co-simulation and of the independent apex (measured 6e-9)."""
    from fmpy import simulate_fmu

    starts = {"q[3]": DROP, "contact.dissipation": 1.0}
    me = simulate_fmu(ball, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10, stop_time=1.2,
                      output_interval=1e-3, start_values=starts, output=["q[3]", FORCE])
    cs = simulate(ball, 1.2, **{"contact.dissipation": 1.0})
    assert measured_apex(me) == pytest.approx(measured_apex(cs), rel=1e-7)
    assert measured_apex(me) == pytest.approx(independent_apex(1e5, 1.0), rel=1e-7)
