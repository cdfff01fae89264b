"""Shared fixtures and facts of the test tree: where things are, the bundled models derived
once and compiled once per session, the Panda as the tests use it, the strict C flags, and the
one switch for missing tools.

Test modules live in tests/<stage>/ (the package's stages) and import this module, the
``*_helpers`` modules beside it and nothing of each other; tests/test_layout.py checks that.
"""
from __future__ import annotations

import importlib
import os
import shutil
from functools import lru_cache
from pathlib import Path
from types import ModuleType
from typing import NoReturn

import numpy as np
import pytest

import fmugen
from fmugen.fmu.build import C_FLAGS

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
#: The robot files of tests/data (see its README for where they come from).
DATA = TESTS / "data"
MODELS = ROOT / "models"
BUNDLED = sorted(p.stem for p in MODELS.glob("*.toml"))

#: The robots whose derivation, library or FMU takes seconds to make (the 6-joint PUMA, the
#: URDF arms and trees, model_helpers' tree): a test over them is ``slow``, so that the quick run
#: (``pytest -m "not slow"``) exercises every path on the small models only.
HEAVY = frozenset({"puma560", "panda", "ur5", "branched", "quadruped", "tree", "tree_no_mimic"})


def by_size(*names: str) -> list:
    """``names`` as the values of a parametrized model name, the :data:`HEAVY` ones marked slow."""
    return [pytest.param(n, marks=pytest.mark.slow) if n in HEAVY else n for n in names]


def quick_first(count: int, *values) -> list:
    """``values`` as parameters, all but the first ``count`` marked slow: the quick run makes
    the check on a few of them, the full run on all."""
    return [v if k < count else pytest.param(v, marks=pytest.mark.slow) for k, v in enumerate(values)]


#: The package's own compile flags with every warning an error: generated C must pass them.
STRICT_C = (*C_FLAGS, "-Werror")
#: What float C must pass besides: no promotion to double, no implicit narrowing.
STRICT_FLOAT_C = (*STRICT_C, "-Wdouble-promotion", "-Wfloat-conversion")


def rel(a, b) -> float:
    """max|a - b| / max(1, max|b|): the tests' relative error (an absolute one below 1)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def relative(a, b) -> float:
    """max|a - b| / max|b|: the relative error of the float bounds (no absolute floor)."""
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


# -- missing tools ---------------------------------------------------------------------------
#: ``FMUGEN_REQUIRE_TOOLCHAINS=1`` (.ci/run sets it): a test whose compiler, emulator, sanitizer
#: runtime or test-extra package is missing fails instead of skipping, so that a broken CI
#: machine cannot show green. Locally such a test skips and says what to install.
REQUIRE_TOOLCHAINS = os.environ.get("FMUGEN_REQUIRE_TOOLCHAINS", "") not in ("", "0")


def missing(reason: str) -> NoReturn:
    """Skip the running test because something it needs is missing, or fail it under
    ``FMUGEN_REQUIRE_TOOLCHAINS``."""
    if REQUIRE_TOOLCHAINS:
        pytest.fail(f"{reason} (FMUGEN_REQUIRE_TOOLCHAINS is set: a missing tool is a failure)", pytrace=False)
    pytest.skip(reason)


def require_tool(name: str, why: str) -> str:
    """The full path of the program ``name`` on the PATH, or :func:`missing` with ``why`` (what
    provides it, e.g. the Debian package)."""
    found = shutil.which(name)
    if found is None:
        missing(f"{name} is not installed ({why})")
    return found


def require_module(name: str, why: str) -> ModuleType:
    """The imported Python module ``name``, or :func:`missing` with ``why``. An import that
    fails on a missing shared library (ecospy without libtbb) counts as missing too."""
    try:
        return importlib.import_module(name)
    except (ImportError, OSError) as exc:
        missing(f"{name} cannot be imported: {exc} ({why})")


@pytest.fixture(scope="session")
def dask_distributed() -> ModuleType:
    """dask.distributed, which fmugen.sweep runs on (``pytestmark =
    pytest.mark.usefixtures("dask_distributed")`` in a module of sweeps)."""
    return require_module("distributed", "pip package dask[distributed], in the test extra")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--update-golden", action="store_true", help="rewrite tests/golden/ from the current output"
    )
    parser.addoption("--agreement-states", type=int, default=50,
                     help="random states per robot in tests/derive/test_pinocchio.py (50)")
    parser.addoption("--agreement-report", default=None, metavar="PATH",
                     help="write test_pinocchio.py's agreement table (Markdown) to PATH")


class _Pinocchio:
    """Pinocchio, imported when a test first uses it: a test that calls it is skipped (with the
    reason) where it is not installed, and every other test of the module still runs."""

    def __getattr__(self, name: str):
        if name.startswith(("_", "pytest")):  # pytest probes module attributes while collecting
            raise AttributeError(name)
        return getattr(require_module("pinocchio", "pip package 'pin', in the test extra"), name)


#: ``from conftest import pin`` instead of a module-level ``importorskip``.
pin = _Pinocchio()


@lru_cache(maxsize=None)
def dynamics(name: str) -> fmugen.Dynamics:
    """The derived dynamics of a bundled model (cached for the session)."""
    return fmugen.derive(fmugen.load_model(MODELS / f"{name}.toml"))


@pytest.fixture(scope="session")
def library(tmp_path_factory: pytest.TempPathFactory):
    """A function name -> compiled :class:`fmugen.library.Library`, cached for the session."""
    cache: dict[str, object] = {}

    def get(name: str):
        if name not in cache:
            cache[name] = fmugen.compile_library(dynamics(name), tmp_path_factory.mktemp(f"lib_{name}"))
        return cache[name]

    return get


@pytest.fixture(scope="session")
def fmu(tmp_path_factory: pytest.TempPathFactory):
    """A function (name, FMI version 2 or 3, exact derivatives or not) -> path of the built FMU,
    cached for the session; ``derivatives=None`` is :func:`fmugen.build_fmu`'s default."""
    from fmugen.fmu.package import fmu_derivatives

    cache: dict[tuple[str, int, bool], Path] = {}

    def get(name: str, fmi_version: int = 2, derivatives: bool | None = None) -> Path:
        key = (name, fmi_version, fmu_derivatives(dynamics(name), derivatives))
        if key not in cache:
            label = "" if key[2] else "_no_derivatives"
            path = tmp_path_factory.mktemp(f"fmu{fmi_version}_{name}{label}") / f"{name}.fmu"
            cache[key] = fmugen.build_fmu(dynamics(name), path, fmi_version=fmi_version, derivatives=key[2])
        return cache[key]

    return get


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def fmi_version(request) -> int:
    """Run an FMI-level test for FMI 2.0 and for FMI 3.0."""
    return request.param


#: The Panda of tests/data, and the Panda as the tests use it: fingers locked at 0 (7 joints).
PANDA_URDF = DATA / "panda.urdf"
PANDA_LOCK = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}


@lru_cache(maxsize=None)
def robot_dynamics(name: str, fixed_parameters: bool = False) -> fmugen.Dynamics:
    """A bundled model, ``"panda"`` (tests/data/panda.urdf, fingers locked) or ``"quadruped_fb"``
    (tests/data/quadruped.urdf on a floating base), derived once."""
    if name == "panda":
        model = fmugen.load_model(PANDA_URDF, lock=PANDA_LOCK)
    elif name == "quadruped_fb":
        model = fmugen.load_model(DATA / "quadruped.urdf", floating_base=True)
    else:
        model = fmugen.load_model(MODELS / f"{name}.toml")
    return fmugen.derive(model, fixed_parameters=fixed_parameters)


@pytest.fixture(scope="session")
def robot_library(tmp_path_factory: pytest.TempPathFactory):
    """``(name, precision) -> Library`` of :func:`robot_dynamics`, compiled once per session."""
    cache: dict[tuple[str, str], object] = {}

    def get(name: str, precision: str = "double"):
        if (name, precision) not in cache:
            folder = tmp_path_factory.mktemp(f"lib_{name}_{precision}")
            cache[name, precision] = fmugen.compile_library(robot_dynamics(name), folder, precision=precision)
        return cache[name, precision]

    return get
