"""Library.center_of_mass, Library.centroidal_momentum and Library.configuration_rate of a
floating base (the generated C) against Pinocchio's free-flyer model of the same URDF:
``centerOfMass``, ``computeCentroidalMomentum`` and the derivative of ``pinocchio.integrate``."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fmugen
from conftest import pin
from fmugen.errors import FmugenError

DATA = Path(__file__).resolve().parent.parent / "data"
TOL = 1e-9

#: Compiling the quadruped's library takes most of this module's time: the full run only.
pytestmark = pytest.mark.slow


def rel(a, b) -> float:
    """|a - b| / |b| (each part of a momentum on its own scale: a small robot's angular momentum
    is far below 1)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.fixture(scope="module")
def quadruped(tmp_path_factory):
    path = DATA / "quadruped.urdf"
    lib = fmugen.compile_library(fmugen.derive(fmugen.load_model(path, floating_base=True)),
                                 tmp_path_factory.mktemp("centroidal"))
    return lib, pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())


def random_states(pm, n: int, seed: int):
    """Random unit quaternions (normalised normal draws), positions, joints and velocities."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        quat = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-3, 3, 3), quat / np.linalg.norm(quat), rng.uniform(-np.pi, np.pi, pm.nq - 7)])
        yield q, rng.uniform(-2, 2, pm.nv)


def test_center_of_mass_and_centroidal_momentum(quadruped):
    lib, pm = quadruped
    data = pm.createData()
    for q, v in random_states(pm, 50, 8):
        assert rel(lib.center_of_mass(q), pin.centerOfMass(pm, data, q)) <= TOL
        hg = pin.computeCentroidalMomentum(pm, data, q, v)
        h = lib.centroidal_momentum(q, v)
        assert rel(h[:3], hg.linear) <= TOL and rel(h[3:], hg.angular) <= TOL
    # the momentum scales with v, the centre of mass moves with the base's position
    assert rel(lib.centroidal_momentum(q, 2 * v), 2 * hg.vector) <= TOL
    shifted = q.copy()
    shifted[:3] += [1.0, -2.0, 0.5]
    assert rel(lib.center_of_mass(shifted) - lib.center_of_mass(q), [1.0, -2.0, 0.5]) <= TOL
    assert np.linalg.norm(hg.angular) > 1e-3


def test_configuration_rate_is_the_derivative_of_integrate(quadruped):
    lib, pm = quadruped
    h = 1e-6
    for q, v in random_states(pm, 10, 9):
        central = (pin.integrate(pm, q, h * v) - pin.integrate(pm, q, -h * v)) / (2 * h)
        assert np.max(np.abs(lib.configuration_rate(q, v) - central)) <= 1e-8


def test_sizes_are_checked(quadruped):
    lib, pm = quadruped
    with pytest.raises(ValueError, match=f"q must have {pm.nq} entries"):
        lib.center_of_mass(np.zeros(pm.nv))
    with pytest.raises(ValueError, match=f"v must have {pm.nv} entries"):
        lib.centroidal_momentum(np.zeros(pm.nq), np.zeros(pm.nq))


def test_fixed_base_has_none(tmp_path):
    lib = fmugen.compile_library(fmugen.derive(fmugen.load_model("pendulum")), tmp_path)
    for call in (lambda: lib.center_of_mass(np.zeros(lib.nq)),
                 lambda: lib.centroidal_momentum(np.zeros(lib.nq), np.zeros(lib.nv)),
                 lambda: lib.configuration_rate(np.zeros(lib.nq), np.zeros(lib.nv))):
        with pytest.raises(FmugenError, match="floating base only"):
            call()
