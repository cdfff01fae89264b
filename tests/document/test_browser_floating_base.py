"""The animation of a floating base in a real headless browser: the drawn base follows the
simulated base position (the FMU's q[1..3], projected with each view's projection) while the
robot falls, over a drawn ground plane; contact forces (``contact.<point>.force[1..3]``) are
drawn as arrows from their points."""
from __future__ import annotations

import json

import numpy as np
import pytest

import fmugen
from browser_helpers import browser, open_page  # noqa: F401 - browser is a fixture
from conftest import DATA
from fmugen.run.animation import write_animation

pytestmark = [pytest.mark.toolchain, pytest.mark.slow]


def _drawn(page, view: str, selector: str) -> list[float]:
    return page.eval_on_selector(f"svg[data-view={view}] {selector}",
                                 "c => [Number(c.getAttribute('cx')), Number(c.getAttribute('cy'))]")


def test_the_drawn_base_follows_the_simulated_base(browser, tmp_path):
    fmu = fmugen.build_fmu(fmugen.load_model(DATA / "double_pendulum.urdf", floating_base=True), tmp_path / "fb.fmu",
                           fmi_version=3, derivatives=False)
    out, csv = tmp_path / "anim.html", tmp_path / "run.csv"
    fmugen.simulate(fmu, 0.6, 1e-3, {"qd[1]": 0.5, "qd[6]": 1.0}, energy=False, animate_file=out, output_file=csv)
    rows = np.genfromtxt(csv, delimiter=",", names=True, deletechars="")
    page, problems = open_page(browser, out)
    scene = page.evaluate("fmugenAnimation.scene")
    assert scene["names"][0] == "base" and scene["ground"] == 0.0
    assert page.eval_on_selector_all("svg line.ground", "els => els.length") == 2  # front and side
    moved = 0.0
    for k in (0, len(scene["times"]) // 2, len(scene["times"]) - 1):
        page.evaluate(f"fmugenAnimation.show({k})")
        t = scene["times"][k]
        row = rows[np.argmin(np.abs(rows["time"] - t))]
        p = [float(row[f"q[{i}]"]) for i in (1, 2, 3)]
        moved = max(moved, abs(p[2]))
        for view in ("front", "side", "top"):
            expected = page.evaluate(f"fmugenAnimation.project('{view}', {json.dumps(p)})")
            drawn = _drawn(page, view, "circle[data-name=base]")
            assert np.allclose(drawn, expected, atol=0.5), f"t = {t}, {view}: drawn {drawn}, simulated {expected}"
    assert moved > 1.0, "the base did not fall: the test would not see a base drawn where it started"
    page.close()
    assert problems == []


def test_contact_forces_are_arrows_from_their_points(browser, tmp_path):
    kin = {"format": "fmugen-kinematics-1", "model": "stick", "coordinates": ["j"],
           "links": [{"name": "j", "kind": "revolute", "parent": -1, "coordinate": 0, "multiplier": 1.0, "offset": 0.0,
                      "rotation": np.eye(3).tolist(), "translation": [0, 0, 0.5],
                      "to_link": {"rotation": np.eye(3).tolist(), "translation": [0, 0, 0]}}],
           "frames": [{"name": "foot", "link": 0, "rotation": np.eye(3).tolist(), "translation": [0.5, 0, 0]}],
           "floating_base": {"name": "body", "nq": 7}}
    times = np.linspace(0, 1, 11)
    q = np.zeros((11, 8))
    q[:, 2], q[:, 6], q[:, 7] = 1.0 - 0.5 * times, 1.0, times  # down, identity quaternion, the joint turns
    force = np.stack([np.zeros(11), np.zeros(11), 10 + 10 * times], axis=1)
    out = write_animation(tmp_path / "a.html", kin, times, q, {"foot": force, "nowhere": force})
    page, problems = open_page(browser, out)
    scene = page.evaluate("fmugenAnimation.scene")
    assert [a["name"] for a in scene["arrows"]] == ["foot"]  # a point not drawn has no arrow
    foot = scene["names"].index("foot")
    for k in (0, 10):
        page.evaluate(f"fmugenAnimation.show({k})")
        line = page.eval_on_selector("svg[data-view=front] line.force[data-name=foot]",
                                     "l => ['x1', 'y1', 'x2', 'y2'].map(a => Number(l.getAttribute(a)))")
        dot = _drawn(page, "front", "circle[data-name=foot]")
        assert np.allclose(line[:2], dot, atol=0.5)
        tip = np.array(scene["points"][k][foot]) + scene["arrows"][0]["scale"] * force[k]
        assert np.allclose(line[2:], page.evaluate(f"fmugenAnimation.project('front', {json.dumps(tip.tolist())})"),
                           atol=0.5)
        assert line[3] < line[1]  # an upward force points up on the screen
    page.close()
    assert problems == []
