"""Generated-artefact layer: the tree-sparse solves of a floating base's forward-dynamics
derivatives follow its legs (the elimination tree of M), not the dense chain."""
from __future__ import annotations

import pytest

import fmugen
from fmugen.codegen.solve import tree_parents
from conftest import DATA
from pin_helpers import pin_model


@pytest.mark.slow
def test_floating_base_rows_are_a_chain_and_the_legs_hang_below_it():
    path = DATA / "anymal_b.urdf"
    dyn = fmugen.derive(fmugen.load_model(path, floating_base=True))
    model = pin_model(path)  # fixed base: its joint k (1-based) is the floating model's row 5 + k
    legs = [model.parents[k] - 1 for k in range(1, model.njoints)]
    expected = [-1, 0, 1, 2, 3, 4] + [5 if p < 0 else 6 + p for p in legs]
    assert legs.count(-1) == 4  # four hips on the trunk
    assert tree_parents(dyn.program.outputs["M"]) == expected
