"""``fmugen info`` of a floating base numbers each joint as Pinocchio's free-flyer model does:
q[8].. and qd[7].. for the first joint, after the base's seven and six entries."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import require_module
from fmugen.cli import main as cli

URDF = Path(__file__).resolve().parents[1] / "data" / "quadruped.urdf"


@pytest.mark.slow  # (derives the quadruped and generates its C for the op counts)
def test_joint_numbers_are_pinocchios(capsys):
    pin = require_module("pinocchio", "the free-flyer numbering is Pinocchio's")
    assert cli(["info", str(URDF), "--floating-base"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "q[4..7]" in lines[1] and "x y z w" in lines[1]
    listed = {m[2]: (int(m[1]), int(m[3])) for m in
              (re.match(r"  q\[(\d+)\] (\S+) .*qd\[(\d+)\]\)$", line) for line in lines) if m}
    model = pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())
    expected = {model.names[j]: (model.idx_qs[j] + 1, model.idx_vs[j] + 1) for j in range(2, model.njoints)}
    assert listed == expected
