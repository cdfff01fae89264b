"""What ``fmugen identify`` writes is the second parameter set of ``fmugen ssp MODEL --parameters
FILE`` (named after the file): FMPy's SSP simulation of the package with that set equals FMPy's
simulation of the FMU alone with the identified values to 1e-12, and differs from the model's own set."""
from __future__ import annotations

import csv
import tomllib
import zipfile

import numpy as np
import pytest

import fmugen
from conftest import MODELS
from fmugen.cli import main as cli
from fmugen.derive.base import evaluate
from fmugen.ssp import simulate_ssp


def _measurements(path, heavier: dict[str, float]) -> None:
    """Torques of the double pendulum with some parameters changed, at seeded random states, in
    the CSV layout of ``fmugen identify``."""
    dyn = fmugen.derive(fmugen.load_model(MODELS / "double_pendulum.toml"))
    rng = np.random.default_rng(28)
    q, qd, qdd = (rng.uniform(-2, 2, (200, 2)) for _ in range(3))
    values = {p.symbol: heavier.get(p.name, float(p.value)) for p in dyn.model.parameters}
    for k in range(2):
        values[dyn.q[k]], values[dyn.qd[k]], values[dyn.program.qdd[k]] = q[:, k], qd[:, k], qdd[:, k]
    tau = np.stack([np.broadcast_to(t, (200,)) for t in evaluate(dyn.program.tape, list(dyn.program.outputs["tau"]), values)], 1)
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow([f"{n}[{k}]" for n in ("q", "qd", "qdd", "tau") for k in (1, 2)])
        out.writerows(np.hstack([q, qd, qdd, tau]).tolist())


@pytest.mark.slow
def test_the_identified_set_of_an_ssp_package_is_the_fmu_with_those_values(tmp_path, capsys):
    from fmpy import simulate_fmu

    data, identified, package = tmp_path / "data.csv", tmp_path / "identified.toml", tmp_path / "dp.ssp"
    model = tmp_path / "dp.toml"  # started off its rest, so that the runs move
    model.write_text((MODELS / "double_pendulum.toml").read_text().replace('a = "l1"\n', 'a = "l1"\nstart = 1.2\n', 1))
    _measurements(data, {"m2": 1.6, "m1": 1.3})
    assert cli(["identify", str(model), str(data), "-o", str(identified)]) == 0
    assert cli(["ssp", str(model), "--parameters", str(identified), "-o", str(package)]) == 0
    capsys.readouterr()
    values = tomllib.loads(identified.read_text())["parameters"]
    with zipfile.ZipFile(package) as z:
        (tmp_path / "alone.fmu").write_bytes(z.read("resources/double_pendulum.fmu"))
    finals = []
    for name, chosen in (("identified", values), ("model", {})):
        ours = simulate_ssp(package, stop_time=1.0, step=0.01, parameter_set=name)
        alone = simulate_fmu(str(tmp_path / "alone.fmu"), stop_time=1.0, step_size=0.01, output_interval=0.01,
                             start_values=chosen, output=["q[1]", "q[2]", "E"])
        assert len(ours) == len(alone) - 1
        for column in ("q[1]", "q[2]", "E"):
            np.testing.assert_allclose(ours[column], alone[column][1:], rtol=0, atol=1e-12)
        assert np.ptp(ours["q[2]"]) > 1e-2  # it moved
        finals.append(ours["q[2]"][-1])
    assert abs(finals[0] - finals[1]) > 1e-3, "the identified set ran as the model's own"
