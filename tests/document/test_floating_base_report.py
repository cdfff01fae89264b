"""The report of a floating base (fmugen report --floating-base): its S in the base-frame
velocity, its base parameters, and a verification table that passes, Pinocchio's free-flyer
crba and rnea included; the checks find an S that is wrong only in the base's rows."""
from __future__ import annotations

import re

import pytest
import sympy as sp

import fmugen
from conftest import DATA
from fmugen.cli import main as cli

HOPPER = DATA / "hopper.urdf"

#: Deriving, the base parameters and the checks: the full run only.
pytestmark = pytest.mark.slow


def test_floating_base_report(tmp_path):
    out = tmp_path / "hopper.html"
    assert cli(["report", str(HOPPER), "--floating-base", "--base-parameters", "-o", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    rows = re.findall(r'<td class="(pass|fail)">', html)
    assert len(rows) == 6 and set(rows) == {"pass"}, rows  # the four properties and Pinocchio's two
    assert "inverse dynamics = Pinocchio&#39;s rnea" in html
    assert "S(q, v), with S v the Coriolis and centrifugal terms" in html
    assert 'id="base"' in html and "XXR" in html  # the base parameters
    assert "NQ = 10" in html and "quaternion x y z w" in html


def test_verification_finds_a_wrong_base_row():
    """A term in the base's rows of S that c does not see (zero along v) but that is not skew:
    only the check of Mdot - 2 S can find it."""
    from fmugen.document.verify import checks

    dyn = fmugen.derive(fmugen.load_model(HOPPER, floating_base=True))
    out = dyn.program.outputs
    v = dyn.qd
    wrong = sp.zeros(*out["S"].shape)
    wrong[0, 1], wrong[0, 0] = v[0], -v[1]  # (S + wrong) v = S v, wrong + wrong^T != 0
    out["S"] = out["S"] + wrong
    rows = {c.name: c for c in checks(dyn)}
    assert not rows["Ṁ − 2S skew-symmetric"].passed
    assert rows["inverse dynamics = M q̈ + S q̇ + g"].passed and rows["M = Pinocchio's crba"].passed
