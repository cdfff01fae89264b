"""FMUs without exact derivatives (``build_fmu(..., derivatives=False)``, ``fmugen build
--no-derivatives``): they validate, say so in
modelDescription.xml, refuse directional and adjoint derivatives and the symplectic integrator
with a message that names the option, and simulate exactly as the FMU with derivatives does;
the default includes them whatever the size."""
from __future__ import annotations

import types
import warnings
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import fmugen
from fmugen.fmu.package import fmu_derivatives
from conftest import dynamics
from fmi_helpers import Instance

MODEL = "double_pendulum"
REASON = "this FMU was built without exact derivatives (rebuild with --derivatives)"


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    """FMI version -> the FMU of MODEL built without derivatives."""
    cache = {}

    def get(fmi_version: int):
        if fmi_version not in cache:
            path = tmp_path_factory.mktemp(f"plain{fmi_version}") / f"{MODEL}.fmu"
            cache[fmi_version] = fmugen.build_fmu(dynamics(MODEL), path, fmi_version=fmi_version, derivatives=False)
        return cache[fmi_version]

    return get


def _flags(path) -> dict[str, str]:
    """interface/flag -> value of every derivative capability flag (FMPy reads no FMI 3 ones)."""
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    names = ("providesDirectionalDerivative", "providesDirectionalDerivatives", "providesAdjointDerivatives")
    return {f"{e.tag}/{n}": e.get(n) for e in root if e.tag in ("ModelExchange", "CoSimulation")
            for n in names if e.get(n) is not None}


def _integrators(path) -> list[str]:
    md = read_model_description(str(path))
    return [item.name for t in md.typeDefinitions if t.name == "Integrator" for item in t.items]


def test_validates_and_says_it_has_no_derivatives(plain, fmu, fmi_version):
    path = plain(fmi_version)
    assert validate_fmu(str(path)) == []
    flags = _flags(path)
    assert len(flags) == (2 if fmi_version == 2 else 4) and set(flags.values()) == {"false"}, flags
    assert set(_flags(fmu(MODEL, fmi_version)).values()) == {"true"}  # the default build of a small model
    assert _integrators(path) == ["dopri5", "rk4"]
    assert _integrators(fmu(MODEL, fmi_version)) == ["dopri5", "rk4", "symplectic"]
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        config = z.read("sources/fmugen_model_config.h").decode()
        generated = "".join(z.read(n).decode() for n in names if n.startswith(f"sources/{MODEL}_"))
    assert "#define FMUGEN_DERIVATIVES 0" in config
    assert "_derivatives(" not in generated  # no derivative function, not even a declaration


def _directional(inst: Instance, adjoint: bool = False):
    u, k = [inst.vr["der(qd[1])"]], [inst.vr["q[1]"]]
    if adjoint:
        return inst.fmu.getAdjointDerivative(u, k, [1.0], nSensitivity=1)
    return inst.fmu.getDirectionalDerivative(u, k, [1.0])


@pytest.mark.parametrize("fmi_version, adjoint", [(2, False), (3, False), (3, True)],
                         ids=["fmi2-directional", "fmi3-directional", "fmi3-adjoint"])  # FMI 2 has no adjoint
def test_derivative_functions_refuse_with_the_reason(plain, fmu, fmi_version, adjoint):
    inst = Instance(plain(fmi_version))
    inst.initialize(q_1=0.3)
    with pytest.raises(FMICallException):
        _directional(inst, adjoint)
    function = f"fmi{fmi_version}Get{'Adjoint' if adjoint else 'Directional'}Derivative"
    assert inst.errors() == [f"{function}: {REASON}"]
    inst.free()
    with_them = Instance(fmu(MODEL, fmi_version))  # the same call on the default build succeeds
    with_them.initialize(q_1=0.3)
    assert np.isfinite(_directional(with_them, adjoint)).all()
    with_them.free()


def test_symplectic_integrator_is_refused(plain, fmi_version):
    inst = Instance(plain(fmi_version))
    if fmi_version == 2:
        inst.fmu.setupExperiment(startTime=0.0)
    set_enum = inst.fmu.setInteger if fmi_version == 2 else inst.fmu.setInt64
    with pytest.raises(FMICallException):
        set_enum([inst.vr["solver.integrator"]], [3])
    assert inst.errors() == [
        f"fmi{fmi_version}Set{'Integer' if fmi_version == 2 else 'Int64'}: solver.integrator must be 1 (dopri5) "
        "or 2 (rk4), got 3; 3 (symplectic) needs the exact derivatives this FMU was built without "
        "(rebuild with --derivatives)"]
    set_enum([inst.vr["solver.integrator"]], [2])  # the others stay settable
    inst.fmu.freeInstance()


@pytest.mark.parametrize("integrator", [1, 2], ids=["dopri5", "rk4"])
def test_simulation_equals_the_build_with_derivatives(plain, fmu, fmi_version, integrator):
    start = {"q[1]": 1.0, "q[2]": -0.5, "qd[2]": 0.7, "solver.integrator": integrator}
    runs = [simulate_fmu(str(path), stop_time=2.0, output_interval=0.01, start_values=start,
                         output=["q[1]", "q[2]", "qd[1]", "qd[2]", "E"])
            for path in (plain(fmi_version), fmu(MODEL, fmi_version))]
    for name in runs[0].dtype.names:
        assert np.array_equal(runs[0][name], runs[1][name]), name  # the same code, bit for bit
    assert np.ptp(runs[0]["q[1]"]) > 0.1  # it moved


def test_default_is_on_whatever_the_size():
    def model(n: int):
        return types.SimpleNamespace(dof=n, name=f"chain{n}", floating_base=False,
                                     model=types.SimpleNamespace(contacts=()))

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no note: nothing is left out
        assert fmu_derivatives(model(12)) is True
        assert fmu_derivatives(model(13)) is True
        assert fmu_derivatives(model(100)) is True
        assert fmu_derivatives(dynamics(MODEL)) is True
        assert fmu_derivatives(model(50), True) is True
        assert fmu_derivatives(model(2), False) is False


def _planar_chain(n: int) -> str:
    """TOML of a planar n-link chain with numeric link data and one parameter (cheap to build)."""
    lines = ["[model]", f'name = "chain{n}"', 'dh_convention = "standard"', 'gravity = [0, -9.81, 0]', "",
             "[parameters]", 'm = { value = 1.0, unit = "kg", description = "mass of each link" }', ""]
    for _ in range(n):
        lines += ["[[links]]", 'joint = "revolute"', "a = 0.3", 'mass = "m"', "com = [-0.15, 0, 0]",
                  'inertia = { shape = "rod", length = 0.3, axis = "x" }', ""]
    return "\n".join(lines)


@pytest.mark.slow
def test_cli_default_keeps_them_above_the_unrolled_size(tmp_path, capsys):
    """13 coordinates: past the old 12-coordinate cut and CConfig.unrolled_max, so the forward
    dynamics derivatives solve by fmugen_linalg.h's loops; the FMU has every derivative flag."""
    from fmugen.cli import main

    model = tmp_path / "chain13.toml"
    model.write_text(_planar_chain(13))
    out = tmp_path / "chain13.fmu"
    assert main(["build", str(model), "-o", str(out)]) == 0
    assert "note" not in capsys.readouterr().err
    assert set(_flags(out).values()) == {"true"}
    assert "symplectic" in _integrators(out)
    assert validate_fmu(str(out)) == []


def test_cli_no_derivatives_on_a_small_model(tmp_path, capsys):
    from fmugen.cli import main

    out = tmp_path / "pendulum.fmu"
    assert main(["build", "pendulum", "-o", str(out), "--no-derivatives", "--fmi-version", "3"]) == 0
    assert "note" not in capsys.readouterr().err  # asked for: nothing to say
    assert set(_flags(out).values()) == {"false"} and _integrators(out) == ["dopri5", "rk4"]
