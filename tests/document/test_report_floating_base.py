"""The report of a floating base: its NQ configuration and NV velocity entries in the tables and
equations, and its verification against Pinocchio's free-flyer model (an independent RNEA and
CRBA), its Ṁ − 2S check taken along the Lie group's integrate."""
from __future__ import annotations

import re

import pytest

from conftest import DATA, require_module
from fmugen.cli import main as cli


@pytest.mark.slow
def test_a_floating_base_report_shows_nq_nv_and_agrees_with_pinocchio(tmp_path):
    require_module("pinocchio", "pip install pin")
    out = tmp_path / "floating.html"
    assert cli(["report", str(DATA / "double_pendulum.urdf"), "--floating-base", "-o", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    nq, nv = 9, 8
    coordinates = re.search(r'<h2 id="coordinates">.*?</table>', html, re.S).group()
    assert coordinates.count("<tr><td>q<sub>") == nq and "base quaternion w" in coordinates
    assert f"NQ = {nq}" in coordinates and f"NV = {nv}" in coordinates

    def block(name: str) -> str:
        return re.search(rf'<section class="block" data-name="{name}".*?</section>', html, re.S).group()

    assert block("M").count("<msub><mi>M</mi>") == nv * (nv + 1) // 2
    assert len(re.findall(r"<msub><mi>g</mi>", block("g"))) == nv
    rows = dict(re.findall(r'<tr><td>([^<]*)</td><td class="num">[^<]*</td><td class="\w+">(\w+)</td>', html))
    assert rows["M = Pinocchio&#39;s crba"] == "pass" and rows["inverse dynamics = Pinocchio&#39;s rnea"] == "pass", rows
    assert rows["inverse dynamics = M q̈ + S q̇ + g"] == "pass" and rows["Ṁ − 2S skew-symmetric"] == "pass", rows
