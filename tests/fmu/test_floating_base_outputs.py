"""A floating base's FMU outputs and its physics (FMI 2 and 3; co-simulation and model exchange
under FMPy's CVode), each output checked against an independent computation on the FMU's own
states: Pinocchio's ``centerOfMass``, ``computeCentroidalMomentum``, ``rpy.matrixToRpy`` and
``Quaternion.matrix()`` of the recorded q and v.

Free flight with gravity and no input: the FMU's ``com`` on the parabola of its start (the
centre of mass falls with g whatever the joints do) to 1e-9 m and E conserved to 1e-9 of the
largest T over 5 s. Without gravity (``g = 0``), from a spinning, moving base with moving joints,
the FMU's ``momentum.linear`` and ``momentum.angular`` (about the centre of mass) constant to
1e-10 of their size. (|quat| after every step and under CVode: test_floating_base_fmu.py.)
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin

#: The module builds the quadruped's FMUs once (most of its time): the full run only.
pytestmark = pytest.mark.slow

URDF = Path(__file__).resolve().parent.parent / "data" / "quadruped.urdf"
#: dopri5 and CVode tight enough that their errors stay far below the checks' tolerances
#: (CVode at 1e-10 leaves the momentum off by a few 1e-9 over 5 s).
INTERFACES = {"cs": ("CoSimulation", {"solver.rtol": 1e-12, "solver.atol": 1e-14}, {}),
              "me": ("ModelExchange", {}, {"solver": "CVode", "relative_tolerance": 1e-12})}
GROUPS = {"base.position": 3, "base.quaternion": 4, "base.rpy": 3, "base.velocity": 3,
          "base.angular_velocity": 3, "com": 3, "momentum.linear": 3, "momentum.angular": 3}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    dyn = fmugen.derive(fmugen.load_model(URDF, floating_base=True))
    folder = tmp_path_factory.mktemp("floating_outputs")
    return {v: fmugen.build_fmu(dyn, folder / f"quadruped_fb{v}.fmu", fmi_version=v, derivatives=False) for v in (2, 3)}


@pytest.fixture(scope="module")
def pm():
    return pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())


def tumbling(pm, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A random pose (unit quaternion x y z w), joint angles and velocities, the base spinning."""
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=4)
    q = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(-1, 1, pm.nq - 7)])
    v = rng.uniform(-1, 1, pm.nv)
    v[3:6] = [3.0, -2.0, 2.5]
    return q, v


def run(path, pm, q0, v0, interface: str, stop: float, extra: dict | None = None) -> dict[str, np.ndarray]:
    """Every output and state of a run, one row per 10 ms: name -> column (groups as matrices)."""
    from fmpy import simulate_fmu

    fmi_type, settings, options = INTERFACES[interface]
    start = {f"q[{k + 1}]": float(x) for k, x in enumerate(q0)}
    start.update({f"qd[{k + 1}]": float(x) for k, x in enumerate(v0)})
    names = [f"q[{k + 1}]" for k in range(pm.nq)] + [f"qd[{k + 1}]" for k in range(pm.nv)] + ["T", "E"]
    names += [f"{g}[{k}]" for g, n in GROUPS.items() for k in range(1, n + 1)]
    r = simulate_fmu(str(path), fmi_type=fmi_type, start_values={**start, **settings, **(extra or {})},
                     stop_time=stop, output_interval=0.01, output=names, **options)
    out = {"time": r["time"], "T": r["T"], "E": r["E"],
           "q": np.column_stack([r[f"q[{k + 1}]"] for k in range(pm.nq)]),
           "v": np.column_stack([r[f"qd[{k + 1}]"] for k in range(pm.nv)])}
    out.update({g: np.column_stack([r[f"{g}[{k}]"] for k in range(1, n + 1)]) for g, n in GROUPS.items()})
    return out


def independent(pm, q: np.ndarray, v: np.ndarray) -> dict[str, np.ndarray]:
    """The outputs by Pinocchio from the FMU's q (its quaternion normalised) and v."""
    data = pm.createData()
    q = q.copy()
    q[3:7] /= np.linalg.norm(q[3:7])
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).matrix()  # (the constructor takes w first)
    hg = pin.computeCentroidalMomentum(pm, data, q, v)
    return {"base.position": q[:3], "base.quaternion": q[3:7], "base.rpy": pin.rpy.matrixToRpy(R),
            "base.velocity": R @ v[:3], "base.angular_velocity": R @ v[3:6],
            "com": pin.centerOfMass(pm, data, q), "momentum.linear": hg.linear, "momentum.angular": hg.angular}


@pytest.mark.parametrize("version", [2, 3])
def test_outputs_against_pinocchio(fmus, pm, version):
    """Every output of every row of a tumbling flight against Pinocchio on the recorded states."""
    q0, v0 = tumbling(pm, 1)
    out = run(fmus[version], pm, q0, v0, "cs", stop=0.5)
    assert len(out["time"]) == 51
    for row in range(0, 51, 5):
        ref = independent(pm, out["q"][row], out["v"][row])
        for group, expected in ref.items():
            scale = max(1.0, float(np.max(np.abs(expected))))
            assert np.max(np.abs(out[group][row] - expected)) <= 1e-12 * scale, (group, row)
    rpy = out["base.rpy"]
    assert np.all(np.abs(rpy[:, [0, 2]]) <= np.pi) and np.all(np.abs(rpy[:, 1]) <= np.pi / 2)
    assert np.ptp(rpy[:, 2]) > 0.1 and np.ptp(out["base.angular_velocity"], axis=0).max() > 0.1  # it turned


@pytest.mark.parametrize("interface", ["cs", "me"])
@pytest.mark.parametrize("version", [2, 3])
def test_free_flight_parabola_and_energy(fmus, pm, version, interface):
    q0, v0 = tumbling(pm, 3)
    out = run(fmus[version], pm, q0, v0, interface, stop=5.0)
    t = out["time"]
    assert len(t) == 501 and t[-1] == pytest.approx(5.0)
    mass = pin.computeTotalMass(pm)
    c0, vc0 = out["com"][0], out["momentum.linear"][0] / mass
    parabola = c0 + np.outer(t, vc0) + 0.5 * np.outer(t * t, pm.gravity.linear)
    assert np.max(np.abs(out["com"] - parabola)) <= 1e-9
    assert np.max(np.abs(out["com"] - c0)) > 100.0  # (it fell: 1/2 g t^2 is 123 m)
    # the start of the parabola is Pinocchio's, not the FMU's own
    data = pm.createData()
    pin.centerOfMass(pm, data, q0, v0)
    assert np.max(np.abs(c0 - data.com[0])) <= 1e-12 and np.max(np.abs(vc0 - data.vcom[0])) <= 1e-12
    assert np.max(np.abs(out["E"] - out["E"][0])) <= 1e-9 * np.max(out["T"])
    q, v = out["q"][-1], out["v"][-1]
    E = pin.computeKineticEnergy(pm, data, q, v) + pin.computePotentialEnergy(pm, data, q)
    assert abs(E - out["E"][-1]) <= 1e-9 * np.max(out["T"])


@pytest.mark.parametrize("interface", ["cs", "me"])
@pytest.mark.parametrize("version", [2, 3])
def test_momentum_conserved_without_gravity(fmus, pm, version, interface):
    q0, v0 = tumbling(pm, 3)
    out = run(fmus[version], pm, q0, v0, interface, stop=5.0, extra={"g": 0.0})
    for group in ("momentum.linear", "momentum.angular"):
        h = out[group]
        size = np.linalg.norm(h[0])
        assert size > 0.1
        assert np.max(np.linalg.norm(h - h[0], axis=1)) <= 1e-10 * size, group
        ref = independent(pm, out["q"][-1], out["v"][-1])[group]
        assert np.linalg.norm(ref - h[0]) <= 1e-10 * size, group  # Pinocchio at the end agrees
    # not trivial: the joints and the base's spin moved
    assert np.ptp(out["v"][:, 6:], axis=0).max() > 0.1 and np.ptp(out["base.angular_velocity"], axis=0).max() > 0.1
