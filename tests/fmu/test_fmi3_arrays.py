"""FMI 3 arrays (``fmugen build --arrays``): q, qd and u as Float64 arrays next to their scalars.

The importers are FMPy (its validator, its simulation, whose recorder reads the arrays with the
scalars in one fmi3GetFloat64 with nValues counting every element, and its low-level calls) and
fmi-sim. An array must hold its scalars' values at every output point, and setting the u array
must drive the FMU exactly as setting u[k] does; a refused set changes nothing.
"""
from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import ROOT, dynamics, require_tool
from fmugen.cli import main as cli
from fmugen.errors import OptionError

#: Marks the tests of the built FMUs (two builds, their runs); the refusal of FMI 2 is quick.
slow = pytest.mark.slow

DATA = Path(__file__).resolve().parent.parent / "data"
START = {"q[1]": 0.7, "qd[2]": -0.4}
STOP, STEP = 0.5, 1e-2


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    path = tmp_path_factory.mktemp("arrays") / "double_pendulum.fmu"
    return fmugen.build_fmu(dynamics("double_pendulum"), path, fmi_version=3, arrays=True)


@pytest.fixture(scope="module")
def floating(tmp_path_factory):
    model = fmugen.load_model(DATA / "double_pendulum.urdf", floating_base=True)
    path = tmp_path_factory.mktemp("arrays_floating") / "floating.fmu"
    return fmugen.build_fmu(model, path, fmi_version=3, arrays=True)


def _variables(path: Path) -> dict[str, ET.Element]:
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return {v.get("name"): v for v in root.find("ModelVariables")}


def _vr(path: Path) -> dict[str, int]:
    return {name: int(v.get("valueReference")) for name, v in _variables(path).items()}


@slow
def test_validates_and_declares_the_arrays(fmu, floating):
    from fmpy.validation import validate_fmu

    for path, nq, nv in ((fmu, 2, 2), (floating, 9, 8)):
        assert validate_fmu(str(path)) == []
        variables = _variables(path)
        for name, size, causality in (("q", nq, "output"), ("qd", nv, "output"), ("u", nv, "input")):
            v = variables[name]
            assert v.tag == "Float64" and v.get("causality") == causality
            assert [d.get("start") for d in v.findall("Dimension")] == [str(size)]
            assert f"{name}[{size}]" in variables and f"{name}[{size + 1}]" not in variables
        assert variables["u"].get("start").split() == ["0.0"] * nv
        refs = sorted(int(v.get("valueReference")) for v in variables.values())
        assert refs == list(range(len(refs)))  # one value reference each, no alias


@slow
@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_fmpy_records_arrays_equal_to_scalars(fmu, fmi_type):
    from fmpy import simulate_fmu

    result = simulate_fmu(str(fmu), fmi_type=fmi_type, stop_time=STOP, output_interval=STEP, start_values=START)
    for name in ("q", "qd"):
        array = result[name]
        assert array.shape == (len(result), 2)
        for k in (1, 2):
            assert np.array_equal(array[:, k - 1], result[f"{name}[{k}]"])
    assert np.ptp(result["q[1]"]) > 0.1 and result["q"][0, 0] == START["q[1]"]  # it moved, from its start


def _instance(path: Path, tmp: Path):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(path))
    unzipped = extract(str(path), str(tmp))
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    return slave


def _run(path: Path, tmp: Path, set_u) -> np.ndarray:
    """q and qd of a co-simulation with u(t) set each step by ``set_u(slave, vr, u)``; each row
    read through the arrays (nValues = their sizes), checked against the scalars."""
    vr = _vr(path)
    slave = _instance(path, tmp)
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    rows, t = [], 0.0
    for _ in range(40):
        set_u(slave, vr, [np.sin(3 * t), 0.5 * np.cos(2 * t)])
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        t += STEP
        arrays = slave.getFloat64([vr["q"], vr["qd"]], nValues=4)
        assert slave.getFloat64([vr["q"]], nValues=2) == arrays[:2]
        assert arrays == slave.getFloat64([vr[n] for n in ("q[1]", "q[2]", "qd[1]", "qd[2]")])
        assert slave.getFloat64([vr["u"]], nValues=2) == slave.getFloat64([vr["u[1]"], vr["u[2]"]])
        rows.append(arrays)
    slave.terminate()
    slave.freeInstance()
    return np.array(rows)


@slow
def test_setting_the_u_array_is_setting_the_scalars(fmu, tmp_path):
    by_array = _run(fmu, tmp_path / "a", lambda s, vr, u: s.setFloat64([vr["u"]], u))
    by_scalars = _run(fmu, tmp_path / "b", lambda s, vr, u: s.setFloat64([vr["u[1]"], vr["u[2]"]], u))
    unforced = _run(fmu, tmp_path / "c", lambda s, vr, u: None)
    assert np.array_equal(by_array, by_scalars)
    assert np.max(np.abs(by_array - unforced)) > 1e-3  # the input really acts
    # last write wins: an array and a scalar in one call
    mixed = _run(fmu, tmp_path / "d", lambda s, vr, u: s.setFloat64([vr["u"], vr["u[2]"]], [u[0], 7.0, u[1]]))
    assert np.array_equal(mixed, by_scalars)


@slow
def test_a_refused_set_changes_nothing(fmu, tmp_path):
    from fmpy.fmi1 import FMICallException

    vr = _vr(fmu)
    slave = _instance(fmu, tmp_path)
    slave.enterInitializationMode(startTime=0.0)
    before = slave.getFloat64([vr["u"], vr["q"], vr["qd"]], nValues=6)
    for refs, values in (([vr["u"], 99999], [1.0, 2.0, 3.0]),  # an unknown value reference
                         ([vr["u"], vr["u[1]"]], [1.0, 2.0, float("nan")]),  # a NaN after the array
                         ([vr["u"]], [1.0]),  # nValues short of the array
                         ([vr["u"], vr["q"]], [1.0, 2.0, 3.0, 4.0])):  # q is calculated
        with pytest.raises(FMICallException):
            slave.setFloat64(refs, values)
        assert slave.getFloat64([vr["u"], vr["q"], vr["qd"]], nValues=6) == before
    with pytest.raises(FMICallException):  # nValues counts each element
        slave.getFloat64([vr["q"]], nValues=1)
    slave.exitInitializationMode()
    slave.terminate()
    slave.freeInstance()


@slow
def test_floating_base_arrays_hold_nq_and_nv_entries(floating, tmp_path):
    vr = _vr(floating)
    slave = _instance(floating, tmp_path)
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    slave.setFloat64([vr["u"]], [float(k) for k in range(1, 9)])
    slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=STEP)
    assert slave.getFloat64([vr["q"]], nValues=9) == slave.getFloat64([vr[f"q[{k}]"] for k in range(1, 10)])
    assert slave.getFloat64([vr["qd"]], nValues=8) == slave.getFloat64([vr[f"qd[{k}]"] for k in range(1, 9)])
    assert slave.getFloat64([vr[f"u[{k}]"] for k in range(1, 9)]) == [float(k) for k in range(1, 9)]
    slave.terminate()
    slave.freeInstance()


def test_fmi2_is_refused_in_one_line(tmp_path, capsys):
    with pytest.raises(OptionError, match="FMI 3 only"):
        fmugen.build_fmu(ROOT / "models" / "pendulum.toml", tmp_path / "p.fmu", fmi_version=2, arrays=True)
    assert cli(["build", str(ROOT / "models" / "pendulum.toml"), "--arrays", "-o", str(tmp_path / "cli.fmu")]) != 0
    err = capsys.readouterr().err
    assert err.splitlines() == [err.strip()]
    assert err.startswith("fmugen: error: --arrays: ") and "FMI 3" in err
    assert list(tmp_path.iterdir()) == []


@slow
def test_fmi_sim(fmu, tmp_path):
    """fmi-sim 0.7.0 records every output as a scalar (nValues = 1 for an array): the FMU refuses
    that call cleanly, through its logger, and fmi-sim stops. Should a later fmi-sim read arrays,
    its run must agree with FMPy's."""
    from fmpy import simulate_fmu

    tool = require_tool("fmi-sim", "cargo install fmi-sim --version 0.7.0 --locked")
    out = tmp_path / "fmi_sim.csv"
    run = subprocess.run([tool, "--model", str(fmu), "-o", str(out), "co-simulation", "--step", str(STEP),
                          "-s", "0", "-f", str(STOP), "-n", "0"], capture_output=True, text=True, timeout=300,
                         env={"RUST_LOG": "info", "PATH": "/usr/bin:/bin"})
    if run.returncode != 0:
        assert run.returncode == 1, run.stderr[-2000:]  # an error, no signal
        assert "fmi3GetFloat64: nValues=1 but the value references have 2 values" in run.stderr, run.stderr[-2000:]
        pytest.xfail("fmi-sim reads no arrays: it asks for an array output with nValues = 1")
    theirs = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    ours = simulate_fmu(str(fmu), stop_time=STOP, output_interval=STEP)
    for n in ("q[1]", "q[2]"):
        assert np.max(np.abs(theirs[n] - ours[n])) <= 1e-9


@slow
def test_fmugen_runs_read_the_scalars(fmu, tmp_path, capsys):
    import shutil

    from fmugen.reference import add_reference, check

    csv = tmp_path / "run.csv"
    assert cli(["simulate", str(fmu), "--stop-time", "0.1", "--output-file", str(csv)]) == 0
    header = csv.read_text().splitlines()[0]
    assert '"q[1]"' in header and '"q"' not in header and '"qd"' not in header
    capsys.readouterr()
    assert cli(["simulate", str(fmu), "--output-variables", "q"]) != 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("fmugen: error: --output-variables: ") and "an array" in err
    copy = shutil.copy(fmu, tmp_path / "reference.fmu")
    add_reference(copy)
    assert check(copy).passed


@slow
def test_partial_derivatives_take_arrays(fmu, tmp_path):
    """An array among the unknowns or knowns of fmi3GetDirectionalDerivative and
    fmi3GetAdjointDerivative stands for its elements (one seed or sensitivity entry each)."""
    vr = _vr(fmu)
    slave = _instance(fmu, tmp_path)
    slave.enterInitializationMode(startTime=0.0)
    slave.setFloat64([vr["q[1]"], vr["qd[2]"], vr["u"]], [0.7, -0.4, 0.3, -0.2])
    slave.exitInitializationMode()
    unknowns = ["der(qd[1])", "der(qd[2])", "T"]
    seed = [0.3, -1.1, 0.5, 2.0, 0.7, 1.3]
    scalars_k = [vr[n] for n in ("u[1]", "u[2]", "q[1]", "q[2]", "qd[1]", "qd[2]")]
    forward = slave.getDirectionalDerivative([vr[n] for n in unknowns], scalars_k, seed)
    assert slave.getDirectionalDerivative([vr[n] for n in unknowns], [vr["u"], vr["q"], vr["qd"]], seed,
                                          nSensitivity=3) == forward
    assert any(abs(x) > 1e-6 for x in forward)
    adjoint_seed = [1.0, -0.5]
    accelerations = [vr["der(qd[1])"], vr["der(qd[2])"]]
    adjoint = slave.getAdjointDerivative(accelerations, scalars_k, adjoint_seed, nSensitivity=6)
    assert slave.getAdjointDerivative(accelerations, [vr["u"], vr["q"], vr["qd"]], adjoint_seed,
                                      nSensitivity=6) == adjoint
    slave.terminate()
    slave.freeInstance()
