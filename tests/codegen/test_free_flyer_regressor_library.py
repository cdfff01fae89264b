"""A floating base's generated S and regressors in C (Library.S, regressor, base_regressor)
against Pinocchio's free-flyer model of tests/data/hopper.urdf: computeCoriolisMatrix and rnea."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin, rel

DATA = Path(__file__).resolve().parent.parent / "data"
TOL = 1e-9

#: Compiling the library (and the base parameters' structure) is most of the time: the full run only.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def hopper(tmp_path_factory):
    path = DATA / "hopper.urdf"
    lib = fmugen.compile_library(fmugen.derive(fmugen.load_model(path, floating_base=True)),
                                 tmp_path_factory.mktemp("ff_reg"))
    return lib, pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())


def test_library_S_and_regressors_agree_with_pinocchio(hopper):
    lib, pm = hopper
    data, rng = pm.createData(), np.random.default_rng(8)
    np.random.seed(8)  # randomConfiguration draws from numpy's global generator
    pi, pb = lib.standard_parameters(), lib.base_parameter_values()
    assert lib.regressor_parameters[:10] == tuple(f"{k}_base" for k in ("XX", "XY", "XZ", "YY", "YZ", "ZZ",
                                                                         "MX", "MY", "MZ", "M"))
    for _ in range(6):
        q = pin.randomConfiguration(pm, -np.pi * np.ones(pm.nq), np.pi * np.ones(pm.nq))
        v, a = rng.uniform(-2, 2, pm.nv), rng.uniform(-3, 3, pm.nv)
        S = lib.S(q, v)
        assert S.shape == (pm.nv, pm.nv)
        assert rel(S, pin.computeCoriolisMatrix(pm, data, q, v)) <= TOL
        tau = pin.rnea(pm, data, q, v, a)
        assert rel(lib.regressor(q, v, a) @ pi, tau) <= TOL
        assert rel(lib.base_regressor(q, v, a) @ pb, tau) <= TOL
    header = "".join((lib.paths[fn].parent / f"{lib.name}_dynamics.h").read_text()  # (each function's own folder)
                     for fn in ("coriolis_matrix", "regressor"))
    assert "NV x NV row-major: c = S qd" in header and "the floating base's first" in header
