"""A third FMI 3 importer: the Rust FMI crate's simulator (fmi-sim 0.7.0, ``cargo install fmi-sim
--version 0.7.0 --locked``; .ci/run installs it) simulates the FMI 3 FMU of every bundled model,
co-simulation and model exchange, and its results equal FMPy's to 1e-9 (co-simulation: the same
steps of the FMU's own integrator; model exchange: fmi-sim's forward Euler against FMPy's Euler
at the same step)."""
from __future__ import annotations

import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import BUNDLED, by_size, require_tool

pytestmark = pytest.mark.slow  # (twelve runs of two importers: the full run only)

START = {"q[1]": 0.7, "qd[1]": 0.5}
STEP, STOP = 1e-3, 1.0


@pytest.mark.parametrize("interface", ["co-simulation", "model-exchange"])
@pytest.mark.parametrize("name", by_size(*BUNDLED))
def test_fmi_sim_agrees_with_fmpy(name, interface, fmu, tmp_path):
    tool = require_tool("fmi-sim", "cargo install fmi-sim --version 0.7.0 --locked")
    path = fmu(name, 3)
    out = tmp_path / "fmi_sim.csv"
    run = subprocess.run([tool, "--model", str(path), "-o", str(out), interface, "--step", str(STEP), "-s", "0",
                          "-f", str(STOP), "-n", "0", *(a for k, v in START.items() for a in ("--init-values", f"{k}={v}"))],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    theirs = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    me = interface == "model-exchange"
    ours = simulate_fmu(str(path), stop_time=STOP, output_interval=STEP, start_values=START,
                        fmi_type="ModelExchange" if me else "CoSimulation", **({"solver": "Euler", "step_size": STEP} if me else {}))
    assert len(theirs) == len(ours) and np.allclose(theirs["time"], ours["time"], rtol=0, atol=1e-12)
    names = [n for n in theirs.dtype.names if n != "time"]
    assert {"q[1]", "qd[1]", "E"} <= set(names), names
    for n in names:
        scale = max(1.0, float(np.max(np.abs(ours[n]))))
        assert np.max(np.abs(theirs[n] - ours[n])) <= 1e-9 * scale, (n, float(np.max(np.abs(theirs[n] - ours[n]))))
    assert np.max(np.abs(ours["q[1]"] - ours["q[1]"][0])) > 1e-3  # the robot really moved
