"""A report says when it does not compare with Pinocchio, and why, instead of leaving the rows out."""
from __future__ import annotations

import pytest

import fmugen
from conftest import DATA, MODELS, require_module
from fmugen.document import checks


def _skipped(dyn) -> dict[str, str]:
    return {c.name: c.detail for c in checks(dyn) if c.passed is None}


def test_a_toml_model_says_pinocchio_reads_urdf_only():
    found = _skipped(fmugen.derive(fmugen.load_model(MODELS / "double_pendulum.toml")))
    assert "not a URDF file" in found["agreement with Pinocchio"], found


@pytest.mark.slow
def test_the_pandas_mimic_finger_is_named_as_the_reason():
    require_module("pinocchio", "pip install pin")
    found = _skipped(fmugen.derive(fmugen.load_model(DATA / "panda.urdf")))
    reason = found["agreement with Pinocchio"]
    assert "mimic joint panda_finger_joint2" in reason, reason


@pytest.mark.slow
def test_a_report_shows_the_skipped_row(tmp_path):
    out = tmp_path / "r.html"
    fmugen.report(MODELS / "double_pendulum.toml", out)
    html = out.read_text(encoding="utf-8")
    assert '<td class="skipped">skipped</td><td>not compared: the model is not a URDF file' in html
