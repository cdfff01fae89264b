"""The report and the animation in a real headless browser (Debian's chromium driven by
Playwright): they load with no console error and no network request, every MathML element is
laid out, the tree has one node per link, and the played animation draws the end effector where
the simulation put it."""
from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import fmugen
from browser_helpers import browser, open_page as _open  # noqa: F401 - browser is a fixture
from conftest import by_size

#: A real browser starts in each: the full run only.
pytestmark = [pytest.mark.toolchain, pytest.mark.slow]


@pytest.mark.parametrize("model", by_size("double_pendulum", "puma560"))
def test_report_in_the_browser(browser, tmp_path, model):
    path = tmp_path / f"{model}.html"
    fmugen.report(model, path, base_parameters=False)
    page, problems = _open(browser, path)
    boxes = page.eval_on_selector_all("math", "els => els.map(e => { const r = e.getBoundingClientRect(); "
                                      "return [r.width, r.height]; })")
    assert boxes, "no MathML"
    empty = [k for k, (w, h) in enumerate(boxes) if not (w > 0 and h > 0)]
    assert not empty, f"{len(empty)} of {len(boxes)} <math> elements have an empty box"
    nodes = page.eval_on_selector_all("svg.tree g.node.link", "els => els.map(e => e.dataset.link)")
    assert nodes == [link.name for link in fmugen.load_model(model).links]
    assert page.eval_on_selector_all("svg.tree g.node.base", "els => els.length") == 1
    page.close()
    assert problems == []


@pytest.mark.slow
def test_animation_follows_the_simulation(browser, tmp_path):
    """Played, the animation's time advances; at several drawn instants the end effector's
    circle is where the frame pose of the simulated q (the derivation's own frame expressions,
    projected with each view's projection) puts it."""
    from fmugen.derive.base import evaluate

    fmu = fmugen.build_fmu(fmugen.derive(fmugen.load_model("double_pendulum")), tmp_path / "dp.fmu")
    out = tmp_path / "anim.html"
    csv = tmp_path / "run.csv"
    fmugen.simulate(fmu, 2.0, 1e-3, {"q[1]": 1.0}, energy=False, animate_file=out, output_file=csv)
    page, problems = _open(browser, out)
    start = page.evaluate("fmugenAnimation.time")
    page.evaluate("fmugenAnimation.play()")
    page.wait_for_timeout(700)
    later = page.evaluate("fmugenAnimation.time")
    assert later > start + 0.2, f"time did not advance while playing: {start} -> {later}"
    page.evaluate("fmugenAnimation.pause()")

    dyn = fmugen.derive(fmugen.load_model("double_pendulum"))
    tip = dyn.program.frames[-1]  # the elbow link's frame: the end of the chain
    rows = np.loadtxt(csv, delimiter=",", skiprows=1)
    scene = page.evaluate("fmugenAnimation.scene")
    assert scene["names"][scene["effector"]] == tip.name
    for k in (0, len(scene["times"]) // 3, len(scene["times"]) - 1):
        page.evaluate(f"fmugenAnimation.show({k})")
        t = scene["times"][k]
        q = rows[np.argmin(np.abs(rows[:, 0] - t)), 1:3]
        values = {s: float(v) for s, v in dyn.defaults.items()} | {dyn.q[0]: q[0], dyn.q[1]: q[1]}
        p = [float(v) for v in evaluate(dyn.program.tape, list(tip.origin), values)]
        for view in ("front", "side", "top"):
            expected = page.evaluate(f"fmugenAnimation.project('{view}', {json.dumps(p)})")
            drawn = page.eval_on_selector(
                f"svg[data-view={view}] circle.effector",
                "c => [Number(c.getAttribute('cx')), Number(c.getAttribute('cy'))]")
            assert np.allclose(drawn, expected, atol=0.5), f"t = {t}, {view}: drawn {drawn}, simulated {expected}"
    page.close()
    assert problems == []
