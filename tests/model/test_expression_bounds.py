"""Model values a double cannot hold (regressions of the fuzzing campaign of issue 13):
expressions whose value would be astronomically large are refused quickly, not evaluated;
tiny and large but representable values still load. ``test_model_errors.py`` checks the
messages of such files and that nothing is written.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import sympy as sp

import fmugen
from model_helpers import CHAIN

HUGE = ["9**9**9", "10**400", "2**(2**64)", "2^2^2^2^2^2", "9**9**9**9", "exp(10**300)",
        "(1/2)**(2**64)", "1e100000000", "l1**(10**10)", "sin(*(9**9**9,))"]
_TIMED = """
import sys, time
from pathlib import Path
from fmugen import ModelError, load_model  # (imported before the clock starts)
path = Path(sys.argv[1])
base = path.read_text()
for text in sys.argv[2:]:
    path.write_text(base.replace('a = "l1"', 'a = "l1 + %s"' % text))
    start = time.perf_counter()
    try:
        load_model(path)
        print("accepted", text)
    except ModelError as exc:
        print(f"{time.perf_counter() - start:.3f}", exc.field, exc.reason)
"""


def test_huge_expressions_are_refused_in_well_under_a_second(tmp_path: Path) -> None:
    """Without the bound SymPy computes 9**9**9 exactly (370 million digits) and the reader
    hangs; run in a child process so that a regression fails on the timeout instead."""
    path = tmp_path / "model.toml"
    path.write_text(CHAIN, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(Path(fmugen.__file__).parent.parent), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", _TIMED, str(path), *HUGE], capture_output=True,
                         text=True, timeout=60, env=env, check=True).stdout.splitlines()
    assert len(out) == len(HUGE), out
    for text, line in zip(HUGE, out):
        assert not line.startswith("accepted"), f"{text} was accepted"
        seconds, field, reason = line.split(" ", 2)
        assert float(seconds) < 0.25, f"{text}: {seconds} s"
        assert field == "links[0].a"
        assert "range of a double" in reason or "power" in reason, reason


def test_tiny_values_keep_their_value(tmp_path: Path) -> None:
    """A small but positive mass is not rounded to 0 by the finiteness check (it is no error)."""
    path = tmp_path / "model.toml"
    path.write_text(CHAIN.replace('mass = "m1"', 'mass = "m1*1e-40"'), encoding="utf-8")
    model = fmugen.load_model(path)
    assert float(model.links[0].body.mass.xreplace(model.defaults())) == pytest.approx(1e-40)


@pytest.mark.parametrize(("text", "value"), [
    ("10**300/10**299", 10.0), ("2**-1000", 2.0**-1000), ("1e308", 1e308), ("(-8)**(1/3)*0 + 1", 1.0),
    ("exp(700)", math.exp(700)), ("9**9", 9.0**9), ("x**100", None), ("2^3^2", 512.0),
])
def test_large_but_representable_values_still_load(text: str, value: float | None) -> None:
    """The bound refuses only what a double cannot hold (positive controls of the above)."""
    from fmugen.model.expressions import parse

    x = sp.Symbol("x")
    expr = parse("model.toml", "f", text, {"x": x})
    if value is not None:
        assert float(expr) == pytest.approx(value, rel=1e-15)
