"""``compile_library`` compiles each function on its first call, into a shared object of its
own, and reuses one already in the folder for the same C: every method gives the numbers of the
library compiled whole (one shared object with every function, as ``compile_library`` built it
before), bit for bit, and its operation counts are the whole C's.
"""
from __future__ import annotations

import numpy as np
import pytest

import fmugen
import fmugen.library_build
from fmugen.codegen import CConfig, c_files
from fmugen.codegen.c import sources
from fmugen.files import write_files
from fmugen.fmu.build import compile_shared
from fmugen.library import Library
from conftest import MODELS

MODEL = "pr_robot"


def _derived():
    return fmugen.derive(fmugen.load_model(MODELS / f"{MODEL}.toml"))


def test_nothing_is_compiled_before_it_is_called(tmp_path):
    lib = fmugen.compile_library(_derived(), tmp_path)
    assert lib.paths == {} and not list(tmp_path.glob("*/*.so"))
    lib.M(np.zeros(lib.nq))
    assert list(lib.paths) == ["mass_matrix"]
    assert [p.name for p in tmp_path.iterdir()] == [lib.paths["mass_matrix"].parent.name]
    assert lib.paths["mass_matrix"].parent.name.startswith("mass_matrix-")


def test_a_shared_object_in_the_folder_is_reused(tmp_path, monkeypatch):
    first = fmugen.compile_library(_derived(), tmp_path, functions=("gravity",))
    q = np.linspace(-1, 1, first.nq)

    def refuse(*args, **kwargs):
        raise AssertionError("compiled again")

    monkeypatch.setattr(fmugen.library_build, "compile_shared", refuse)
    again = fmugen.compile_library(_derived(), tmp_path)  # a fresh derivation: the same C
    assert np.array_equal(again.g(q), first.g(q)) and again.paths["gravity"] == first.paths["gravity"]


@pytest.mark.slow
def test_every_method_equals_the_library_compiled_whole(tmp_path):
    dyn = _derived()
    lazy = fmugen.compile_library(dyn, tmp_path / "lazy")
    code, files = c_files(dyn, CConfig(lagrangian_derivatives=True))
    folder = tmp_path / "whole"
    write_files(files, folder)
    whole = Library(compile_shared([folder / f for f in sources(code)], folder / "lib.so", [folder]), dyn,
                    code.operations)
    rng = np.random.default_rng(4)
    frame = whole.frame_names[-1]
    for _ in range(3):
        q, qd, qdd = (rng.uniform(-2, 2, whole.nv) for _ in range(3))
        calls = [("M", (q,)), ("S", (q, qd)), ("c", (q, qd)), ("g", (q,)), ("friction", (q, qd)),
                 ("inverse_dynamics", (q, qd, qdd)), ("forward_dynamics", (q, qd, qdd)), ("energy", (q, qd)),
                 ("inverse_dynamics_derivatives", (q, qd, qdd)), ("forward_dynamics_derivatives", (q, qd, qdd)),
                 ("energy_derivatives", (q, qd)), ("lagrangian_derivatives", (q, qd)),
                 ("frame_pose", (q, frame)), ("frame_jacobian", (q, frame)), ("regressor", (q, qd, qdd)),
                 ("base_regressor", (q, qd, qdd))]
        for name, args in calls:
            got, ref = getattr(lazy, name)(*args), getattr(whole, name)(*args)
            for a, b in zip(got if isinstance(got, tuple) else (got,), ref if isinstance(ref, tuple) else (ref,)):
                assert np.array_equal(a, b), name
    assert lazy.operations == whole.operations
    assert sorted(lazy.paths) == sorted(name for name in whole.operations if name != "prepare")
