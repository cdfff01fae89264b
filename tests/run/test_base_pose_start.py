"""A floating base's pose as start values (``--start 'base.rpy[3]=pi/2'``, ``base.position[k]``):
converted to the FMU's q (fmugen.run.case.base_pose_values), the quaternion against Pinocchio's
``rpy.rpyToMatrix``; bad entries refused in one line."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import pin
from fmugen.errors import OptionError
from fmugen.model.base_pose import quaternion_rpy, rpy_quaternion
from fmugen.run.case import base_pose_values


def stand_in(start_rpy=(0.0, 0.0, 0.0), floating: bool = True) -> SimpleNamespace:
    """What base_pose_values reads of an unpacked FMU: its variables' start values and its path."""
    names = [f"q[{k}]" for k in range(1, 8)] + (["base.rpy[1]"] if floating else [])
    quat = rpy_quaternion(*start_rpy)
    starts = dict(zip(names, [0.0, 0.0, 0.5, *quat, 0.0]))
    return SimpleNamespace(path=Path("robot.fmu"), variables={n: SimpleNamespace(start=str(starts[n])) for n in names})


def quaternion(values) -> np.ndarray:
    return np.array([values[f"q[{k}]"] for k in range(4, 8)])


def test_rpy_and_position_become_q():
    rpy = (0.3, -0.7, 2.5)
    out = base_pose_values(stand_in(), {"base.rpy[1]": rpy[0], "base.rpy[2]": rpy[1], "base.rpy[3]": rpy[2],
                                        "base.position[3]": 1.25, "qd[4]": 2.0})
    x, y, z, w = quaternion(out)
    assert np.allclose(pin.Quaternion(w, x, y, z).matrix(), pin.rpy.rpyToMatrix(*rpy), atol=1e-14)
    assert out["q[3]"] == 1.25 and out["qd[4]"] == 2.0 and not any(n.startswith("base.") for n in out)


def test_angles_not_given_keep_the_start_orientation():
    start = (0.1, 0.2, 1.5)
    out = base_pose_values(stand_in(start), {"base.rpy[1]": -0.4})
    assert np.allclose(quaternion_rpy(*quaternion(out)), (-0.4, 0.2, 1.5), atol=1e-14)
    assert base_pose_values(stand_in(start), {"q[1]": 2.0}) == {"q[1]": 2.0}  # no pose entry: unchanged


def test_quaternion_rpy_is_pinocchios_matrix_to_rpy():
    rng = np.random.default_rng(0)
    for _ in range(200):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        R = pin.Quaternion(quat[3], *quat[:3]).matrix()
        assert np.allclose(quaternion_rpy(*quat), pin.rpy.matrixToRpy(R), atol=1e-12)


@pytest.mark.parametrize("values, reason", [
    ({"base.rpy[4]": 1.0}, "expected base.rpy[1], base.rpy[2] or base.rpy[3]"),
    ({"base.position": 1.0}, "expected base.position[1]"),
    ({"base.rpy[1]": 1.0, "q[5]": 0.0}, "base.rpy and q[5] both set the orientation"),
    ({"base.position[2]": 1.0, "q[2]": 0.0}, "the same start value as q[2]"),
])
def test_bad_entries_refused(values, reason):
    with pytest.raises(OptionError, match=reason.replace("[", r"\[").replace("]", r"\]")):
        base_pose_values(stand_in(), values)


def test_fixed_base_refuses_a_pose():
    with pytest.raises(OptionError, match="has no floating base"):
        base_pose_values(stand_in(floating=False), {"base.rpy[3]": 1.0})


@pytest.mark.slow
def test_cli_start_sets_the_pose(tmp_path):
    """End to end: build the quadruped's FMU, simulate one step from a pose given as rpy."""
    urdf = Path(__file__).resolve().parent.parent / "data" / "quadruped.urdf"
    fmu = tmp_path / "q.fmu"
    subprocess.run([sys.executable, "-m", "fmugen", "build", str(urdf), "--floating-base", "--no-derivatives", "-o", str(fmu)],
                   check=True, capture_output=True)
    names = ",".join([f"q[{k}]" for k in range(1, 8)] + [f"base.rpy[{k}]" for k in (1, 2, 3)])
    run = [sys.executable, "-m", "fmugen", "simulate", str(fmu), "--stop-time", "1e-4", "--step", "1e-4",
           "--output-variables", names]
    r = subprocess.run(run + ["--start", "base.rpy[1]=0.2", "--start", "base.rpy[3]=pi/2",
                              "--start", "base.position[3]=1"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    final = dict(line.strip().split(" = ") for line in r.stdout.splitlines() if " = " in line)
    assert float(final["base.rpy[1]"]) == pytest.approx(0.2, abs=1e-3)
    assert float(final["base.rpy[3]"]) == pytest.approx(np.pi / 2, abs=1e-3)
    bad = subprocess.run(run + ["--start", "base.rpy[1]=1", "--start", "q[7]=1"], capture_output=True, text=True)
    assert bad.returncode != 0 and bad.stderr.count("\n") == 1 and bad.stderr.startswith("fmugen: error: --start:")
