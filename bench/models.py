"""The benchmark models: bundled TOML models, URDF robots, and spatial N-link chains.

Input: a model name (``double_pendulum``, ``puma560``, ``ur5``, ``panda``, ``chain<N>``, ``g1``,
``g1_floating``, ``anymal_b``; a URDF robot's name with ``:floating``, ``panda:floating``, reads it
with its floating base).
Output: a :class:`fmugen.Model`. UR5 and Panda come from ``tests/data/*.urdf`` through the URDF
reader (Panda with the fingers locked at 0); ``ur5_standin`` and ``panda_standin`` (also used
when a checkout has no URDF reader) are built here with the same joint placements (URDF
convention: fixed origin, then the motion) and nominal inertias, every inertial parameter
declared. ``g1`` is the Unitree G1 humanoid with hands of example-robot-data
(``g1_29dof_with_hand_rev_1_0.urdf``, 43 revolute joints; its floating base is read as fixed),
``g1_floating`` the same with its floating base (Pinocchio's free-flyer), ``anymal_b`` the
quadruped of ``tests/data/anymal_b.urdf`` with its floating base.
"""
from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import sympy as sp  # noqa: E402

import fmugen  # noqa: E402
from fmugen.model import Body, Coordinate, Drive, Frame, Link, Model, Parameter  # noqa: E402

HALF_PI = math.pi / 2
#: Panda arm (franka_description): joint origins xyz, rpy and the link inertias (m, com, Ixx,
#: Iyy, Izz, Ixy, Ixz, Iyz) after Gaz et al., RA-L 2019. The fingers are locked (hand merged).
PANDA = [
    ((0, 0, 0.333), (0, 0, 0), (4.970684, (0.003875, 0.002081, -0.04762), (0.70337, 0.70661, 0.009117, -0.000139, 0.006772, 0.019169))),
    ((0, 0, 0), (-HALF_PI, 0, 0), (0.646926, (-0.003141, -0.02872, 0.003495), (0.007962, 0.02811, 0.025995, -0.003925, 0.010254, 0.000704))),
    ((0, -0.316, 0), (HALF_PI, 0, 0), (3.228604, (0.027518, 0.039252, -0.066502), (0.037242, 0.036155, 0.01083, -0.004761, -0.011396, -0.012805))),
    ((0.0825, 0, 0), (HALF_PI, 0, 0), (3.587895, (-0.05317, 0.104419, 0.027454), (0.025853, 0.019552, 0.028323, 0.007796, -0.001332, 0.008641))),
    ((-0.0825, 0.384, 0), (-HALF_PI, 0, 0), (1.225946, (-0.011953, 0.041065, -0.038437), (0.035549, 0.029474, 0.008627, -0.002117, -0.004037, 0.000229))),
    ((0, 0, 0), (HALF_PI, 0, 0), (1.666555, (0.060149, -0.014117, -0.010517), (0.001964, 0.004354, 0.005433, 0.000109, -0.001158, 0.000341))),
    ((0.088, 0, 0), (HALF_PI, 0, 0), (1.335, (0.010517, -0.004252, 0.061597), (0.012516, 0.010027, 0.004815, -0.000428, -0.001196, -0.000741))),
]
#: UR5 (ur_description): joint origins, axes and link inertias (m, com, Ixx, Iyy, Izz).
UR5 = [
    ((0, 0, 0.089159), (0, 0, 0), (0, 0, 1), (3.7, (0, 0, 0), (0.010267, 0.010267, 0.00666))),
    ((0, 0.13585, 0), (0, HALF_PI, 0), (0, 1, 0), (8.393, (0, 0, 0.28), (0.22689, 0.22689, 0.0151074))),
    ((0, -0.1197, 0.425), (0, 0, 0), (0, 1, 0), (2.275, (0, 0, 0.25), (0.049443, 0.049443, 0.004095))),
    ((0, 0, 0.39225), (0, HALF_PI, 0), (0, 1, 0), (1.219, (0, 0, 0), (0.111172, 0.111172, 0.21942))),
    ((0, 0.093, 0), (0, 0, 0), (0, 0, 1), (1.219, (0, 0, 0), (0.111172, 0.111172, 0.21942))),
    ((0, 0, 0.09465), (0, 0, 0), (0, 1, 0), (0.1879, (0, 0, 0), (0.0171364, 0.0171364, 0.033822))),
]


def rpy_matrix(r: float, p: float, y: float) -> sp.Matrix:
    """The URDF rotation ``Rz(y) Ry(p) Rx(r)``, numerically."""
    cr, sr, cp, spp, cy, sy = (sp.Float(f(a)) for a in (r, p, y) for f in (math.cos, math.sin))
    Rx = sp.Matrix([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = sp.Matrix([[cp, 0, spp], [0, 1, 0], [-spp, 0, cp]])
    Rz = sp.Matrix([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz * Ry * Rx


def _serial(name: str, rows: list, full_inertia: bool) -> Model:
    params = [Parameter("g", 9.81, "m/s2", "gravity")]
    links = []
    for i, row in enumerate(rows, start=1):
        if full_inertia:
            xyz, rpy, (m, com, inertia) = row
            axis = (0, 0, 1)
            names = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
        else:
            xyz, rpy, axis, (m, com, inertia) = row
            names = ("Ixx", "Iyy", "Izz")
        sym = {}
        for key, value, unit in [("m", m, "kg"), *((f"c{a}", v, "m") for a, v in zip("xyz", com)),
                                 *((k, v, "kg.m2") for k, v in zip(names, inertia))]:
            params.append(Parameter(f"{key}{i}", float(value), unit, f"{key} of link {i}"))
            sym[key] = sp.Symbol(f"{key}{i}")
        I = sp.zeros(3, 3)
        for k, (a, b) in zip(names, ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))):
            I[a, b] = I[b, a] = sym[k]
        body = Body.from_com(sym["m"], sp.Matrix([sym["cx"], sym["cy"], sym["cz"]]), I)
        origin = Frame(rpy_matrix(*rpy), sp.Matrix([sp.Float(v) if v else sp.Integer(0) for v in xyz]))
        links.append(Link(f"joint{i}", "revolute", i - 2, origin, sp.Matrix(axis), Frame.identity(), body, i - 1))
    coords = tuple(Coordinate(link.name, "revolute") for link in links)
    return Model(name, f"{name} (benchmark stand-in)", name, tuple(params), coords,
                 sp.Matrix([0, 0, -sp.Symbol("g")]), links=tuple(links), drives=tuple(Drive() for _ in links))


def load(name: str) -> Model:
    """A benchmark model by name; ``<robot>:floating`` (``panda:floating``, ``g1:floating``) reads
    a URDF robot with its floating base (``g1:floating`` is ``g1_floating``)."""
    if name.endswith(":floating"):
        robot = name[: -len(":floating")]
        urdf = {"ur5": ROOT / "tests" / "data" / "ur5_robot.urdf", "panda": ROOT / "tests" / "data" / "panda.urdf",
                "anymal_b": ROOT / "tests" / "data" / "anymal_b.urdf",
                "g1": example_robot_data() / "g1_description" / "urdf" / "g1_29dof_with_hand_rev_1_0.urdf"}.get(robot)
        if urdf is None:
            raise SystemExit(f"{name}: only ur5, panda, anymal_b and g1 are read with a floating base")
        lock = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0} if robot == "panda" else {}
        return fmugen.load_model(urdf, floating_base=True, **({"lock": lock} if lock else {}))
    if name.startswith("chain"):
        from chain import chain_model

        path = Path(tempfile.mkdtemp(prefix="fmugen-bench-")) / f"{name}.toml"
        path.write_text(chain_model(int(name[5:])))
        return fmugen.load_model(path)
    if name in ("ur5", "panda", "panda_standin", "ur5_standin"):
        urdf = ROOT / "tests" / "data" / {"ur5": "ur5_robot.urdf", "panda": "panda.urdf"}.get(name, "-")
        if urdf.exists():
            try:
                lock = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0} if name == "panda" else {}
                return fmugen.load_model(urdf, lock=lock) if lock else fmugen.load_model(urdf)
            except fmugen.ModelError:
                pass
        return _serial(name, PANDA, True) if name.startswith("panda") else _serial(name, UR5, False)
    if name == "anymal_b":
        return fmugen.load_model(ROOT / "tests" / "data" / "anymal_b.urdf", floating_base=True)
    if name == "g1_floating":
        return fmugen.load_model(example_robot_data() / "g1_description" / "urdf" / "g1_29dof_with_hand_rev_1_0.urdf",
                                 floating_base=True)
    if name == "g1":
        return fmugen.load_model(example_robot_data() / "g1_description" / "urdf" / "g1_29dof_with_hand_rev_1_0.urdf")
    return fmugen.load_model(ROOT / "models" / f"{name}.toml")


def example_robot_data() -> Path:
    """The robots folder of the installed example-robot-data package (cmeel layout)."""
    import sysconfig

    for key in ("purelib", "platlib"):
        folder = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if folder.is_dir():
            return folder
    raise SystemExit("example-robot-data is not installed (pip install '.[bench]')")


def source(model: Model) -> str:
    """Where a benchmark model came from: its file (and ``floating base`` if it has one), or ``stand-in``."""
    if model.description.endswith("(benchmark stand-in)"):
        return "stand-in"
    return Path(model.source).name + (", floating base" if model.floating_base is not None else "")
