"""The forward dynamics derivatives' solves above ``CConfig.unrolled_max`` coordinates: M factored
on its tree pattern (``fmugen_tree_factor``, ``fmugen_tree_solve`` of fmugen_linalg.h) instead
of the unrolled Cholesky, checked against Pinocchio's ``computeABADerivatives`` on a branched
model (four legs) on both sides of the size rule."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import fmugen
from conftest import DATA, pin
from fmugen.codegen import CConfig, c_files
from fmugen.codegen.c import sources
from fmugen.codegen.solve import tree_parents
from fmugen.files import write_files
from fmugen.fmu.build import compile_shared
from fmugen.library import Library
from pin_helpers import TOLERANCE, pin_model, urdf_fmugen

QUADRUPED = DATA / "quadruped.urdf"  # 8 revolute joints, four legs of two on a fixed trunk


def test_tree_parents_follow_the_legs_and_fall_back_to_the_chain():
    dyn = fmugen.derive(urdf_fmugen(QUADRUPED))
    model = pin_model(QUADRUPED)
    # Pinocchio's joint k (1-based, 0 the universe) is coordinate k - 1 (same order: check_joint_layout)
    expected = [model.parents[k] - 1 for k in range(1, model.njoints)]
    assert tree_parents(dyn.program.outputs["M"]) == expected
    assert expected.count(-1) == 4  # four independent legs: M is block diagonal
    a, b, c, d, e = sp.symbols("a b c d e")
    # rows 0 and 1 uncoupled, both coupled to 2: eliminating 2 would fill in (0, 1)
    assert tree_parents(sp.Matrix([[a, 0, b], [0, c, d], [b, d, e]])) == [-1, 0, 1]
    assert tree_parents(sp.Matrix([[a, 0, 0], [0, c, d], [0, d, e]])) == [-1, -1, 1]


def _library(dyn, config: CConfig, directory: Path) -> tuple[Library, str]:
    code, files = c_files(dyn, config)
    write_files(files, directory)
    output = directory / f"lib{dyn.name}.so"
    compile_shared([directory / f for f in sources(code)], output, [directory])
    return Library(output, dyn, code.operations, "double"), code.files[f"{dyn.name}_forward_dynamics_derivatives.c"] \
        if f"{dyn.name}_forward_dynamics_derivatives.c" in code.files else "".join(code.files.values())


@pytest.mark.slow
@pytest.mark.parametrize("below", [0, 1], ids=["unrolled at n", "loops above n - 1"])
def test_forward_dynamics_derivatives_agree_with_pinocchio(below, tmp_path):
    """The size rule's two sides: ``unrolled_max = n`` unrolls, ``n - 1`` loops."""
    dyn = fmugen.derive(urdf_fmugen(QUADRUPED))
    unrolled_max = dyn.dof - below
    config = CConfig(regressor=False, unrolled_max=unrolled_max, functions=("forward_dynamics_derivatives",))
    lib, text = _library(dyn, config, tmp_path)
    assert ("fmugen_tree_factor(" in text) == (dyn.dof > unrolled_max)
    model = pin_model(QUADRUPED)
    data = model.createData()
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, qd, u = (rng.uniform(-1.5, 1.5, dyn.dof) for _ in range(3))
        pin.computeABADerivatives(model, data, q, qd, u)
        Minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        for ours, ref in zip(lib.forward_dynamics_derivatives(q, qd, u), (data.ddq_dq, data.ddq_dv, Minv)):
            assert np.max(np.abs(ours - ref)) / max(1.0, np.max(np.abs(ref))) <= TOLERANCE
