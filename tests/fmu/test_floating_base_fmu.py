"""The FMU of a floating base (FMI 2 and 3, co-simulation and model exchange) against Pinocchio's
free-flyer model of the same URDF: the states are Pinocchio's q (quaternion x y z w) and v, the
inputs its generalized force (the base's wrench in the base frame, then the joints').

Every reference is Pinocchio's or scipy's: the centre of mass (``pin.centerOfMass``) and the
energies (``computeKineticEnergy``, ``computePotentialEnergy``) of the simulated states, and one
trajectory integrated by ``solve_ivp`` from ``pin.aba`` and the derivative of ``pin.integrate``.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import fmugen
from fmi_helpers import unit_of
from conftest import ROOT, pin

#: The module builds the quadruped's FMUs once (most of its time): the full run only.
pytestmark = pytest.mark.slow


DATA = Path(__file__).resolve().parent.parent / "data"
URDF = DATA / "quadruped.urdf"
#: Tight enough that dopri5's error is far below the tolerances of the physics checks.
TIGHT = {"solver.rtol": 1e-12, "solver.atol": 1e-14}


@pytest.fixture(scope="module")
def model():
    return fmugen.derive(fmugen.load_model(URDF, floating_base=True))


@pytest.fixture(scope="module")
def fmus(model, tmp_path_factory):
    folder = tmp_path_factory.mktemp("floating_fmu")
    return {v: fmugen.build_fmu(model, folder / f"quadruped_fb{v}.fmu", fmi_version=v, derivatives=False) for v in (2, 3)}


@pytest.fixture(scope="module")
def pinocchio_model():
    return pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())


def random_state(pm, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A random configuration (a unit quaternion, Pinocchio's x y z w) and velocity, the same
    on every run (pin.randomConfiguration draws from a generator of its own)."""
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=4)
    q = np.concatenate([rng.uniform(-1.0, 1.0, 3), quat / np.linalg.norm(quat), rng.uniform(-1.0, 1.0, pm.nq - 7)])
    return q, rng.uniform(-1.0, 1.0, pm.nv)


def start_values(q, v, u=None) -> dict[str, float]:
    start = {f"q[{k + 1}]": float(x) for k, x in enumerate(q)}
    start.update({f"qd[{k + 1}]": float(x) for k, x in enumerate(v)})
    if u is not None:
        start.update({f"u[{k + 1}]": float(x) for k, x in enumerate(u)})
    return start


def simulate(path, pm, q0, v0, stop: float, interval: float, fmi_type: str = "CoSimulation", u=None, **kw):
    """The states of a run at its output points: (t, Q (rows of NQ), V (rows of NV))."""
    from fmpy import simulate_fmu

    names = [f"q[{k + 1}]" for k in range(pm.nq)] + [f"qd[{k + 1}]" for k in range(pm.nv)]
    extra = TIGHT if fmi_type == "CoSimulation" else {}
    r = simulate_fmu(str(path), fmi_type=fmi_type, start_values={**start_values(q0, v0, u), **extra},
                     stop_time=stop, output_interval=interval, output=names, **kw)
    X = np.column_stack([r[n] for n in names])
    return r["time"], X[:, :pm.nq], X[:, pm.nq:]


@pytest.mark.parametrize("version", [2, 3])
def test_valid_and_laid_out_as_pinocchio(fmus, pinocchio_model, version):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[version])) == []
    md = read_model_description(str(fmus[version]))
    var = {v.name: v for v in md.modelVariables}
    pm = pinocchio_model
    states = [v.name for v in md.modelVariables if v.name.startswith(("q[", "qd["))]
    assert states == [f"q[{k}]" for k in range(1, pm.nq + 1)] + [f"qd[{k}]" for k in range(1, pm.nv + 1)]
    assert [var[f"q[{k}]"].start for k in range(1, 8)] == ["0.0"] * 6 + ["1.0"]  # identity: w last
    assert [unit_of(var[f"u[{k}]"]) for k in range(1, 8)] == ["N"] * 3 + ["N.m"] * 4
    assert unit_of(var["der(q[4])"]) == "1/s" and unit_of(var["der(qd[1])"]) == "m/s2"
    derivatives = [d.variable.name for d in md.derivatives]
    assert derivatives == [f"der(q[{k}])" for k in range(1, pm.nq + 1)] + [f"der(qd[{k}])" for k in range(1, pm.nv + 1)]
    # built without exact derivatives here (test_floating_base_directional.py builds them):
    # dopri5 and rk4 only
    assert not md.modelExchange.providesDirectionalDerivative
    integrator = next(t for t in md.typeDefinitions if t.name == "Integrator")
    assert [i.name for i in integrator.items] == ["dopri5", "rk4"]


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_free_flight_co_simulation(fmus, pinocchio_model, version):
    """No input, gravity: the centre of mass on its parabola, E conserved, |quat| = 1 after every step."""
    pm = pinocchio_model
    data = pm.createData()
    q0, v0 = random_state(pm, 3)
    t, Q, V = simulate(fmus[version], pm, q0, v0, stop=2.0, interval=0.01)
    assert len(t) == 201

    # after every communication step (fmpy records one point per step)
    assert np.max(np.abs(np.linalg.norm(Q[:, 3:7], axis=1) - 1.0)) <= 1e-12

    pin.centerOfMass(pm, data, q0, v0)
    c0, cv = data.com[0].copy(), data.vcom[0].copy()
    parabola = c0 + np.outer(t, cv) + 0.5 * np.outer(t * t, pm.gravity.linear)
    com = np.array([pin.centerOfMass(pm, data, q) for q in Q])
    assert np.max(np.abs(com - parabola)) <= 1e-9
    assert np.max(np.abs(com - c0)) > 10.0  # (it fell: 1/2 g t^2 is 19.6 m)

    T = np.array([pin.computeKineticEnergy(pm, data, q, v) for q, v in zip(Q, V)])
    U = np.array([pin.computePotentialEnergy(pm, data, q) for q in Q])
    E = T + U
    assert np.max(np.abs(E - E[0])) <= 1e-9 * np.max(T)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("solver", [{"solver.integrator": 1, "solver.rtol": 1e-6, "solver.atol": 1e-8},
                                    {"solver.integrator": 2, "solver.max_step": 1e-2}], ids=["dopri5", "rk4"])
def test_quaternion_unit_after_every_step(fmus, pinocchio_model, version, solver):
    """Whatever the integrator's error, each co-simulation step ends on a unit quaternion."""
    from fmpy import simulate_fmu

    pm = pinocchio_model
    q0, v0 = random_state(pm, 11)
    v0[3:6] = [6.0, -4.0, 5.0]
    names = [f"q[{k}]" for k in range(4, 8)]
    r = simulate_fmu(str(fmus[version]), fmi_type="CoSimulation", start_values={**start_values(q0, v0), **solver},
                     stop_time=2.0, output_interval=0.05, output=names)
    assert len(r) == 41
    norm = np.linalg.norm(np.column_stack([r[n] for n in names]), axis=1)
    assert np.max(np.abs(norm - 1.0)) <= 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_keeps_the_quaternion_unit(fmus, pinocchio_model, version):
    """FMPy's CVode integrates der(x) itself, with no event: |quat| stays within 1e-9 of 1, and the
    stabilising term pulls the integrator's errors back (without it they add up: the norm at the
    end is then off by several times 1e-11)."""
    pm = pinocchio_model
    q0, v0 = random_state(pm, 5)
    v0[3:6] = [2.0, -3.0, 1.5]  # a fast tumble: a quaternion left alone drifts
    t, Q, _ = simulate(fmus[version], pm, q0, v0, stop=10.0, interval=0.01, fmi_type="ModelExchange",
                       solver="CVode", relative_tolerance=1e-10)
    assert t[-1] == pytest.approx(10.0)
    norm = np.linalg.norm(Q[:, 3:7], axis=1)
    assert np.max(np.abs(norm - 1.0)) <= 1e-9
    assert abs(norm[-1] - 1.0) <= 1e-11


def configuration_rate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """dq/dt along v by Pinocchio's own types: R v_b and 1/2 quat (x) (0, omega_b) with
    pin.Quaternion (whose constructor takes w first; coeffs() is x y z w)."""
    quat = pin.Quaternion(q[6], q[3], q[4], q[5])
    turn = quat * pin.Quaternion(0.0, *v[3:6])
    return np.concatenate([quat.matrix() @ v[0:3], 0.5 * turn.coeffs(), v[6:]])


def test_reference_kinematics_is_pinocchio_integrate(pinocchio_model):
    """The reference's dq/dt is the derivative of pin.integrate(q, h v) at h = 0."""
    pm = pinocchio_model
    for seed in range(3):
        q, v = random_state(pm, seed)
        h = 1e-6
        central = (pin.integrate(pm, q, h * v) - pin.integrate(pm, q, -h * v)) / (2 * h)
        assert np.max(np.abs(central - configuration_rate(q, v))) <= 1e-8


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_driven_trajectory_against_scipy(fmus, pinocchio_model, version):
    """A base wrench and joint torques for 0.5 s: the FMU's states against solve_ivp of pin.aba.

    Both integrators run at a relative tolerance of 1e-12 (DOP853, dopri5), so each one's global
    error over 0.5 s stays near 1e-10 of the states; 1e-8 leaves room for that and for the
    renormalisations, and is far below what a wrong sign, frame or order of an input entry
    moves (the inputs move the states by more than 1e-2).
    """
    from scipy.integrate import solve_ivp

    pm = pinocchio_model
    data = pm.createData()
    q0, v0 = random_state(pm, 7)
    u = np.concatenate([[3.0, -2.0, 40.0], [0.5, -0.8, 0.3], np.linspace(-0.2, 0.2, pm.nv - 6)])

    def rhs(_, x):
        q, v = x[:pm.nq], x[pm.nq:]
        return np.concatenate([configuration_rate(q, v), pin.aba(pm, data, q, v, u)])

    times = np.linspace(0.0, 0.5, 51)
    ref = solve_ivp(rhs, (0.0, 0.5), np.concatenate([q0, v0]), method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=times)
    t, Q, V = simulate(fmus[version], pm, q0, v0, stop=0.5, interval=0.01, u=u)
    assert np.allclose(t, times)
    X = np.column_stack([Q, V])
    scale = np.maximum(1.0, np.max(np.abs(ref.y.T), axis=0))
    assert np.max(np.abs(X - ref.y.T) / scale) <= 1e-8
    _, Q_free, V_free = simulate(fmus[version], pm, q0, v0, stop=0.5, interval=0.01)
    assert np.max(np.abs(np.column_stack([Q_free, V_free]) - X)) > 1e-2


@pytest.mark.slow
@pytest.mark.toolchain
def test_runs_clean_under_address_and_undefined_sanitizers(fmus, tmp_path):
    """The FMI 3 FMU's own sources, built with ASan and UBSan and stepped by a C importer while the
    base tumbles: no out-of-bounds access (qd and der(qd) have NV entries, q NQ), no undefined
    behaviour, and the quaternion unit after every step."""
    import zipfile

    from fmpy import read_model_description

    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("no gcc on the PATH")
    flags = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g", "-O1"]
    source = tmp_path / "sources"
    with zipfile.ZipFile(fmus[3]) as archive:
        for member in archive.namelist():
            if member.startswith("sources/") and member.endswith((".c", ".h")):
                (tmp_path / member).parent.mkdir(exist_ok=True)
                (tmp_path / member).write_bytes(archive.read(member))
    md = read_model_description(str(fmus[3]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    binary, driver = tmp_path / "fb.so", tmp_path / "driver"
    cs = sorted(str(p) for p in source.glob("*.c"))
    for cmd in ([gcc, "-std=c99", *flags, "-shared", "-fPIC", f"-I{source}", *cs, "-o", str(binary), "-lm"],
                [gcc, "-std=c99", *flags, f"-I{source}", str(ROOT / "tests" / "data" / "fmi3_step_driver.c"),
                 "-o", str(driver), "-ldl"]):
        built = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert built.returncode == 0, built.stderr[-3000:]
    quaternion = [str(vr[f"q[{k}]"]) for k in range(4, 8)]
    run = subprocess.run([str(driver), str(binary), md.instantiationToken, str(vr["qd[4]"]), "5.0", "50", "0.02",
                          *quaternion, str(vr["E"])], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "ASAN_OPTIONS": "detect_leaks=1"})
    assert run.returncode == 0, run.stderr[-3000:]
    assert "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, run.stderr[-3000:]
    rows = np.array([[float(x) for x in line.split()] for line in run.stdout.splitlines()])
    assert rows.shape == (50, 5)
    assert np.max(np.abs(np.linalg.norm(rows[:, :4], axis=1) - 1.0)) <= 1e-12
    assert abs(rows[-1, 0] - rows[0, 0]) > 0.1  # it turned
