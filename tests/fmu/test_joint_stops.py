"""Joint stops (``joint_stops=True``): a frictionless pendulum against an independent scipy
integration with events, in co-simulation (the FMU's own event location) and in model exchange
(FMPy's CVode with the FMU's event indicators), resting against a stop under gravity, and the
one-line refusals of stops the model cannot have."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fmugen import load_model
from fmugen.errors import ModelError

DATA = Path(__file__).parent.parent / "data"
MODEL = DATA / "stop_pendulum.toml"
LOWER, UPPER, G, L = -0.5, 0.5, 9.81, 1.0
A = 1.5 * G / L  # qdd = -A sin q: a uniform rod about its end (I = m l^2 / 3, torque m g l/2 sin q)
TIGHT = {"solver.rtol": 1e-12, "solver.atol": 1e-12}


def _rhs(t, y):
    return [y[1], -A * np.sin(y[0])]


def _limit_events():
    def lower(t, y):
        return y[0] - LOWER

    def upper(t, y):
        return UPPER - y[0]

    for f in (lower, upper):
        f.terminal, f.direction = True, -1
    return [lower, upper]


def reference_impacts(q0: float, qd0: float, e: float, stop: float) -> list[tuple[float, float]]:
    """(time, velocity just before) of each impact up to ``stop``: solve_ivp (rtol 1e-12) with
    the limits as events and the velocity reversed by -e at each."""
    from scipy.integrate import solve_ivp

    t, y, impacts = 0.0, np.array([q0, qd0]), []
    while t < stop:
        sol = solve_ivp(_rhs, (t, stop), y, rtol=1e-12, atol=1e-12, events=_limit_events())
        if sol.status != 1:
            return impacts
        t, y = sol.t[-1], sol.y[:, -1].copy()
        impacts.append((t, y[1]))
        y[1] *= -e
    return impacts


def impact_behind(t: float, q: float, qd: float) -> tuple[float, float]:
    """The last impact before ``(t, q, qd)`` as the FMU's own state says it: the trajectory
    through that state integrated backwards (scipy) to the limit: (its time, the velocity
    leaving the limit)."""
    from scipy.integrate import solve_ivp

    events = _limit_events()
    for f in events:
        f.direction = 0
    sol = solve_ivp(_rhs, (t, t - 1.0), [q, qd], rtol=1e-12, atol=1e-12, events=events)
    assert sol.status == 1, "no limit behind this state"
    return sol.t[-1], sol.y[1, -1]


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def stop_fmu(request, tmp_path_factory) -> Path:
    from fmugen.pipeline import build_fmu

    path = tmp_path_factory.mktemp(f"stops{request.param}") / "stop_pendulum.fmu"
    build_fmu(load_model(MODEL, joint_stops=True), path, fmi_version=request.param)
    return path


def _simulate(fmu: Path, interface: str, starts: dict, stop: float, step: float = 0.01, **kw):
    import fmpy

    return fmpy.simulate_fmu(fmu, fmi_type=interface, stop_time=stop, output_interval=step,
                             start_values=starts, output=["q[1]", "qd[1]", "stop_mode[1]", "stop_torque[1]"],
                             **kw)


def _impacts_seen(result, impacts) -> list[tuple[float, float]]:
    """For each reference impact, the impact behind the first sample after it (and before the
    next): (time, leaving velocity)."""
    seen = []
    for i, (t_imp, _) in enumerate(impacts):
        t_next = impacts[i + 1][0] if i + 1 < len(impacts) else np.inf
        rows = [r for r in result if t_imp + 1e-4 < r["time"] < t_next - 1e-4]
        if rows:
            r = rows[0]
            seen.append(impact_behind(r["time"], r["q[1]"], r["qd[1]"]))
    return seen


@pytest.mark.slow
def test_co_simulation_impacts_match_scipy(stop_fmu):
    """Impact times to 1e-9 s and the velocity after each impact -e times the one before ± 1e-9."""
    e = 0.8
    impacts = reference_impacts(0.3, 3.0, e, 3.0)
    assert len(impacts) >= 5
    result = _simulate(stop_fmu, "CoSimulation", {"qd[1]": 3.0, "stops.restitution": e, **TIGHT}, 3.0)
    seen = _impacts_seen(result, impacts)
    assert len(seen) == len(impacts)
    for (t_ref, v_before), (t_fmu, v_after) in zip(impacts, seen):
        assert abs(t_fmu - t_ref) < 1e-9
        assert abs(v_after + e * v_before) < 1e-9
    assert LOWER - 1e-9 <= result["q[1]"].min() and result["q[1]"].max() <= UPPER + 1e-9


@pytest.mark.slow
def test_model_exchange_impacts_match_scipy_and_co_simulation(stop_fmu):
    """Under FMPy's CVode the FMU's event indicators give each impact to 1e-6 s (and the same
    impacts as co-simulation to 1e-6 s)."""
    e = 0.8
    impacts = reference_impacts(0.3, 3.0, e, 3.0)
    starts = {"qd[1]": 3.0, "stops.restitution": e}
    me = _seen = _impacts_seen(_simulate(stop_fmu, "ModelExchange", starts, 3.0, relative_tolerance=1e-10),
                               impacts)
    cs = _impacts_seen(_simulate(stop_fmu, "CoSimulation", {**starts, **TIGHT}, 3.0), impacts)
    assert len(me) == len(impacts) == len(cs)
    for (t_ref, _), (t_me, _), (t_cs, _) in zip(impacts, me, cs):
        assert abs(t_me - t_ref) < 1e-6
        assert abs(t_me - t_cs) < 1e-6


@pytest.fixture(scope="module")
def rest_fmu(tmp_path_factory) -> Path:
    """The rod with its lower stop at 0.1 rad, started at 0.3: gravity pulls it onto the stop."""
    from fmugen.pipeline import build_fmu

    folder = tmp_path_factory.mktemp("rest")
    path = folder / "stop_pendulum.fmu"
    build_fmu(load_model(_toml(folder, "lower = 0.1\nupper = 0.5\n"), joint_stops=True), path)
    return path


@pytest.mark.slow
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_inelastic_stop_rests_under_gravity(rest_fmu, interface):
    """e = 0: the rod falls onto the stop at 0.1 rad and rests there after at most 3 events; the
    stop's torque equals the gravity torque m g l/2 sin(0.1) to 1e-9."""
    rest = _simulate(rest_fmu, interface, {"stops.restitution": 0.0, **TIGHT}, 2.0, record_events=True)
    if interface == "ModelExchange":
        times = rest["time"]
        events = len(times) - len(np.unique(times))  # an event repeats its time in FMPy's result
        assert 1 <= events <= 3
    else:  # co-simulation's events are inside doStep: the mode changes once, from free to resting
        assert np.count_nonzero(np.diff(rest["stop_mode[1]"])) == 1
    last = rest[-1]
    assert last["stop_mode[1]"] == -1.0 and last["q[1]"] == 0.1 and last["qd[1]"] == 0.0
    assert abs(last["stop_torque[1]"] - 1.0 * G * L / 2 * np.sin(0.1)) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("interface", ["CoSimulation", "ModelExchange"])
def test_an_input_that_pulls_releases_the_resting_joint(rest_fmu, interface):
    """Resting on the stop at 0.1 rad, the rod is pulled away by u = 1 N.m from t = 0.5 s (more
    than the gravity torque there): it leaves the stop at once and moves as scipy says."""
    import fmpy
    from scipy.integrate import solve_ivp

    inputs = np.array([(0.0, 0.0), (0.5, 0.0), (0.5, 1.0), (1.0, 1.0)], dtype=[("time", float), ("u[1]", float)])
    result = fmpy.simulate_fmu(rest_fmu, fmi_type=interface, stop_time=1.0, output_interval=0.01,
                               start_values={"q[1]": 0.1, "stops.restitution": 0.0, **TIGHT}, input=inputs,
                               relative_tolerance=1e-10, output=["q[1]", "stop_mode[1]"])
    before = result[result["time"] < 0.5 - 1e-9]
    assert np.all(before["q[1]"] == 0.1) and np.all(before["stop_mode[1]"] == -1.0)
    inertia = 1.0 * L**2 / 3
    ref = solve_ivp(lambda t, y: [y[1], -A * np.sin(y[0]) + 1.0 / inertia], (0.5, 1.0), [0.1, 0.0],
                    rtol=1e-12, atol=1e-12, dense_output=True)
    after = result[result["time"] > 0.5 + 1e-9]
    assert after["stop_mode[1]"].max() == 0.0
    assert np.abs(after["q[1]"] - ref.sol(after["time"])[0]).max() < (1e-9 if interface == "CoSimulation" else 1e-6)


@pytest.mark.slow
def test_stop_fmus_validate(stop_fmu):
    """fmpy validate and (where installed) fmutool -check find no problem."""
    import subprocess

    import fmpy
    from fmpy.validation import validate_fmu

    from conftest import require_tool

    assert validate_fmu(str(stop_fmu)) == []
    tool = require_tool("fmutool", "pip package fmu-manipulation-toolbox, in the test extra")
    out = subprocess.run([tool, "-input", str(stop_fmu), "-check"], capture_output=True, text=True)
    text = out.stdout + out.stderr
    version = fmpy.read_model_description(stop_fmu).fmiVersion[0]
    assert out.returncode == 0 and f"seems to be compliant with FMI-{version}.0" in text, text
    assert "No semantic error" in text and "ERROR" not in text.replace("INFO    ", ""), text


@pytest.mark.slow
def test_event_indicators_in_the_descriptions():
    from fmugen.fmu.description import event_indicators, model_description
    from fmugen.fmu.variables import variable_table
    from fmugen.pipeline import as_dynamics

    dyn = as_dynamics(load_model(MODEL, joint_stops=True))
    table = variable_table(dyn)
    assert [v.name for v in event_indicators(table)] == ["stop_lower[1]", "stop_upper[1]"]
    assert 'numberOfEventIndicators="2"' in model_description(dyn, table, "", [], 2)
    xml3 = model_description(dyn, table, "", [], 3)
    assert all(f'<EventIndicator valueReference="{v.vr}"/>' in xml3 for v in event_indicators(table))
    names = {v.name for v in table}
    assert {"stops.restitution", "stops.v_min", "stop_torque[1]", "stop_mode[1]"} <= names
    plain = variable_table(as_dynamics(load_model(MODEL)))
    assert not any(v.name.startswith("stop") for v in plain)


def _toml(tmp_path: Path, extra: str) -> Path:
    text = MODEL.read_text().replace("lower = -0.5\nupper = 0.5\n", extra)
    path = tmp_path / "m.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("extra, option, message", [
    ("", True, "joint_stops: no joint has position limits"),
    ('stop = "impact"\n', None, "shoulder.stop: a stop needs position limits (lower and upper): joint shoulder "
                               "has none (a continuous joint)"),
    ("lower = 0.5\nupper = 0.5\n", True, "shoulder.limit: lower (0.5) must be below upper (0.5)"),
    ("lower = -0.1\nupper = 0.1\n", True, "shoulder.start: start 0.3 is outside the stop's limits"),
    ('lower = -1\nupper = 1\nstop = "bounce"\n', None, "stop: expected one of impact, penalty, none"),
    ("lower = -1\n", True, "shoulder.limit: a stop needs both lower and upper"),
])
def test_refusals_are_one_line(tmp_path, extra, option, message):
    with pytest.raises(ModelError) as err:
        load_model(_toml(tmp_path, extra), joint_stops=option)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_joints_own_stop_wins(tmp_path):
    path = _toml(tmp_path, 'lower = -1\nupper = 1\nstop = "penalty"\n')
    assert load_model(path).coordinates[0].stop == "penalty"
    assert load_model(path, joint_stops=True).coordinates[0].stop == "penalty"
    path = _toml(tmp_path, 'lower = -1\nupper = 1\nstop = "none"\n')
    assert load_model(path).coordinates[0].stop is None
    with pytest.raises(ModelError, match="or each says stop"):
        load_model(path, joint_stops=True)
    assert load_model(MODEL, joint_stops="penalty").coordinates[0].stop == "penalty"
    assert load_model(MODEL).coordinates[0].stop is None


@pytest.fixture(scope="module")
def penalty_fmu(tmp_path_factory) -> Path:
    """The rod with penalty stops and its torque clipped to 2 N.m."""
    from fmugen.pipeline import build_fmu

    folder = tmp_path_factory.mktemp("penalty")
    path = folder / "stop_pendulum.fmu"
    model = load_model(_toml(folder, "lower = -0.5\nupper = 0.5\neffort = 2\n"), joint_stops="penalty",
                       clip_effort=True)
    build_fmu(model, path)
    return path


@pytest.mark.slow
def test_penalty_stop_and_clipped_effort_match_scipy(penalty_fmu):
    """The penalty force d (k + c d') beyond the limit and u clipped to 2 N.m, integrated by
    scipy (rtol 1e-12) from the formulas of docs/fmu.md: the states agree to 1e-7; no events."""
    from scipy.integrate import solve_ivp

    k, c, u, inertia = 1e4, 50.0, 10.0, 1.0 * L**2 / 3

    def rhs(t, y):
        q, qd = y
        force = 0.0
        if q > UPPER:
            force = min(0.0, -(q - UPPER) * (k + c * qd))
        elif q < LOWER:
            force = max(0.0, (LOWER - q) * (k - c * qd))
        return [qd, -A * np.sin(q) + (min(u, 2.0) + force) / inertia]

    times = np.arange(0.0, 2.0 + 1e-9, 0.01)
    ref = solve_ivp(rhs, (0.0, 2.0), [0.3, 0.0], t_eval=times, rtol=1e-12, atol=1e-12, max_step=1e-3)
    import fmpy

    result = fmpy.simulate_fmu(penalty_fmu, fmi_type="CoSimulation", stop_time=2.0, output_interval=0.01,
                               start_values={"stops.stiffness": k, "stops.damping": c, **TIGHT},
                               input=np.array([(0.0, u)], dtype=[("time", float), ("u[1]", float)]),
                               output=["q[1]", "qd[1]", "u_applied[1]", "stop_torque[1]"])
    assert result["q[1]"].max() > UPPER  # it went into the stop
    assert np.abs(result["q[1]"] - ref.y[0]).max() < 1e-7
    assert np.abs(result["qd[1]"] - ref.y[1]).max() < 1e-6
    assert np.all(result["u_applied[1]"] == 2.0)
    assert result["stop_torque[1]"].min() < 0.0 and result["stop_torque[1]"].max() <= 0.0


@pytest.fixture(scope="module")
def chain_fmu(tmp_path_factory) -> Path:
    """The bundled double pendulum (no friction) with stops at ±1 and ±1.5 rad."""
    from fmugen.pipeline import build_fmu
    from fmugen.resources import bundled_models

    text = Path(bundled_models()["double_pendulum"]).read_text()
    text = text.replace('friction = { viscous = "b1" }', 'friction = { viscous = "b1" }\nlower = -1.0\nupper = 1.0\nstart = 0.5')
    text = text.replace('friction = { viscous = "b2" }', 'friction = { viscous = "b2" }\nlower = -1.5\nupper = 1.5')
    folder = tmp_path_factory.mktemp("chain")
    (folder / "chain.toml").write_text(text)
    build_fmu(load_model(folder / "chain.toml", joint_stops=True), folder / "chain.fmu")
    return folder / "chain.fmu"


def _chain_run(fmu: Path, e: float, **starts):
    import fmpy

    messages: list[str] = []
    result = fmpy.simulate_fmu(fmu, stop_time=20.0, output_interval=0.01, debug_logging=True,
                               logger=lambda *args: messages.append(args[-1].decode()),
                               start_values={"qd[1]": 6.0, "qd[2]": -8.0, "stops.restitution": e, **starts, **TIGHT},
                               output=["E", "T", "q[1]", "q[2]"])
    events = sum(int(m.split()[0]) for m in messages if m.endswith(tuple("0123456789")) and "stop events" in m)
    return result, events


@pytest.mark.slow
def test_elastic_chain_keeps_its_energy_over_100_impacts(chain_fmu):
    """e = 1, no gravity: over 20 s (more than 100 impacts, counted from the solver log) E stays
    within 1e-9 of max T; no joint is beyond a limit by more than 1e-9 rad."""
    result, events = _chain_run(chain_fmu, 1.0, g=0.0)
    assert events >= 100
    assert np.ptp(result["E"]) < 1e-9 * result["T"].max()
    assert np.abs(result["q[1]"]).max() <= 1.0 + 1e-9 and np.abs(result["q[2]"]).max() <= 1.5 + 1e-9


@pytest.mark.slow
def test_energy_never_rises_across_impacts(chain_fmu):
    """e = 0.5 under gravity: E between samples never rises by more than the integration's
    1e-9 of max T, and it falls at the impacts."""
    result, events = _chain_run(chain_fmu, 0.5)
    assert events >= 3
    assert np.diff(result["E"]).max() < 1e-9 * result["T"].max()
    assert result["E"][-1] < result["E"][0] - 0.1


@pytest.mark.slow
def test_panda_driven_into_its_limits(tmp_path):
    """The Panda (fingers locked, no friction) under constant torques for 5 s, e = 0.3: no joint
    beyond a limit by more than 1e-9 rad, and E - u.q (the energy with the constant torques'
    potential, conserved between impacts) never rises by more than 1e-9 of max T."""
    import fmpy

    from fmugen.pipeline import build_fmu

    overlay = tmp_path / "act.toml"
    overlay.write_text("[joints.panda_joint4]\nstart = -1.5\n[joints.panda_joint6]\nstart = 1.5\n")
    model = load_model(DATA / "panda.urdf", joint_stops=True, friction=False, actuators=overlay,
                       lock={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})
    path = build_fmu(model, tmp_path / "panda.fmu", derivatives=False)
    u = [20.0, -30.0, 15.0, 25.0, 5.0, -4.0, 3.0]
    messages: list[str] = []
    result = fmpy.simulate_fmu(path, stop_time=5.0, output_interval=0.01, debug_logging=True,
                               logger=lambda *args: messages.append(args[-1].decode()),
                               start_values={**{f"u[{k}]": v for k, v in enumerate(u, start=1)},
                                             "stops.restitution": 0.3, "solver.rtol": 1e-10, "solver.atol": 1e-12},
                               output=["E", "T"] + [f"q[{k}]" for k in range(1, 8)])
    assert sum(int(m.split()[0]) for m in messages if "stop events" in m) >= 7
    for k, c in enumerate(model.coordinates, start=1):
        assert c.limits.lower - 1e-9 <= result[f"q[{k}]"].min() and result[f"q[{k}]"].max() <= c.limits.upper + 1e-9
    energy = result["E"] - sum(v * result[f"q[{k}]"] for k, v in enumerate(u, start=1))
    assert np.diff(energy).max() < 1e-9 * result["T"].max()


def _indicators(fmu: Path, starts: dict[str, float]) -> tuple[list[float], dict[str, float]]:
    """The event indicators and some variables of a model-exchange instance just initialized."""
    import fmpy
    from fmpy.fmi2 import FMU2Model

    md = fmpy.read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = fmpy.extract(fmu)
    model = FMU2Model(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.modelExchange.modelIdentifier,
                      instanceName="stops")
    model.instantiate()
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.setReal([vr[k] for k in starts], list(starts.values()))
    model.exitInitializationMode()
    model.newDiscreteStates()
    from ctypes import POINTER, c_double

    buffer = np.zeros(md.numberOfEventIndicators)
    model.getEventIndicators(buffer.ctypes.data_as(POINTER(c_double)), buffer.size)
    z = list(buffer)
    names = ["q[1]", "stop_torque[1]", "stop_mode[1]", "stop_lower[1]"]
    values = dict(zip(names, model.getReal([vr[n] for n in names])))
    model.terminate()
    model.freeInstance()
    return z, values


@pytest.mark.slow
def test_event_indicators_are_distances_and_the_resting_force(rest_fmu):
    """Free: the signed distances to the limits (not signs); resting on the stop: its pushing
    force, the gravity torque, not 0 (an FMI 2 instance; FMI 3's indicators are the same C)."""
    z, _ = _indicators(rest_fmu, {"q[1]": 0.3})
    assert z == pytest.approx([0.3 - 0.1, 0.5 - 0.3], abs=1e-15)
    z, values = _indicators(rest_fmu, {"q[1]": 0.1, "stops.restitution": 0.0})
    gravity = 1.0 * G * L / 2 * np.sin(0.1)
    assert values["stop_mode[1]"] == -1.0
    assert z[0] == pytest.approx(gravity, abs=1e-12) and z[1] == pytest.approx(0.5 - 0.1, abs=1e-15)
    assert values["stop_lower[1]"] == z[0]


@pytest.mark.slow
def test_the_c_librarys_impact_is_the_impulsive_law(tmp_path):
    """<name>_impact of the C library on the two-link chain: qd + dv with
    dv = -(1 + e) M^-1 J^T (J M^-1 J^T)^-1 J qd, M from the library's own mass matrix (not the
    forward dynamics the impact uses), and the kinetic energy falls by (1 - e^2) of J's part."""
    from fmugen.pipeline import compile_library
    from fmugen.resources import bundled_models

    text = Path(bundled_models()["double_pendulum"]).read_text().replace(
        'friction = { viscous = "b2" }', 'friction = { viscous = "b2" }\nlower = -1.5\nupper = 1.5')
    (tmp_path / "chain.toml").write_text(text)
    lib = compile_library(load_model(tmp_path / "chain.toml", joint_stops=True), tmp_path / "c")
    q, qd, e = np.array([0.4, 1.5]), np.array([0.7, 2.3]), 0.6
    M = lib.M(q)
    J = np.array([0.0, 1.0])
    w = np.linalg.solve(M, J)
    expected = qd - (1 + e) * w * (J @ qd) / (J @ w)
    out = lib.impact(q, qd, 1, e)
    assert out == pytest.approx(expected, abs=1e-12) and out[1] == -e * qd[1]
    T = lambda v: 0.5 * v @ M @ v  # noqa: E731
    assert T(out) == pytest.approx(T(qd) - 0.5 * (1 - e**2) * (J @ qd) ** 2 / (J @ w), abs=1e-12)


@pytest.mark.slow
def test_the_actuator_overlay_sets_a_joints_stop(tmp_path):
    """A URDF joint's own stop (overlay ``stop``) wins over --joint-stops; a bad one is one line."""
    overlay = tmp_path / "act.toml"
    overlay.write_text('[joints.panda_joint1]\nstop = "penalty"\n[joints.panda_joint2]\nstop = "none"\n'
                       "[joints.panda_joint4]\nstart = -1.5\n[joints.panda_joint6]\nstart = 1.5\n")
    lock = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    model = load_model(DATA / "panda.urdf", joint_stops=True, actuators=overlay, lock=lock)
    assert [c.stop for c in model.coordinates] == ["penalty", None] + ["impact"] * 5
    overlay.write_text('[joints.panda_joint1]\nstop = "soft"\n')
    with pytest.raises(ModelError, match=r"joints.panda_joint1.stop: expected one of impact, penalty, none"):
        load_model(DATA / "panda.urdf", actuators=overlay, lock=lock)


@pytest.mark.slow
def test_a_saved_state_carries_the_stops_modes(rest_fmu):
    """fmi2GetFMUstate while resting, a release by an input, fmi2SetFMUstate: resting again, and
    the steps after it repeat bit for bit."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(rest_fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(rest_fmu),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="state")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setReal([vr["q[1]"], vr["stops.restitution"]], [0.1, 0.0])
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.1)
    watched = [vr[n] for n in ("q[1]", "qd[1]", "stop_mode[1]")]
    state, resting = slave.getFMUstate(), slave.getReal(watched)
    assert resting == [0.1, 0.0, -1.0]

    def pulled() -> list[float]:
        slave.setReal([vr["u[1]"]], [1.0])
        for k in range(10):
            slave.doStep(0.1 + 0.01 * k, 0.01)
        return slave.getReal(watched)

    first = pulled()
    assert first[2] == 0.0 and first[0] > 0.1
    slave.setReal([vr["u[1]"]], [0.0])
    slave.setFMUstate(state)
    assert slave.getReal(watched) == resting
    assert pulled() == first
    slave.freeFMUstate(state)
    slave.terminate()
    slave.freeInstance()
