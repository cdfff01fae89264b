"""A floating base's start state: its pose (position, roll-pitch-yaw or quaternion) and velocity.

Input: the vectors of a ``[base]`` table (an overlay's or a TOML model's) or of ``--start``
entries. Output: the start configuration of the base (position, unit quaternion x y z w) and
its velocity (linear, angular, base frame): the FMU's ``q[1..7]`` and ``qd[1..6]``.

Roll-pitch-yaw is URDF's ``rpy``, ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (Pinocchio's
``rpy.rpyToMatrix``); :func:`quaternion_rpy` inverts it as Pinocchio's ``rpy.matrixToRpy``
(roll and yaw in [-pi, pi], pitch in [-pi/2, pi/2]), as the FMU's ``base.rpy`` outputs do.
"""
from __future__ import annotations

import math
from pathlib import Path

from ..errors import ModelError
from .bounds import finite_number

#: Keys of a ``[base]`` start table and their lengths.
BASE_KEYS = {"position": 3, "rpy": 3, "quaternion": 4, "velocity": 3, "angular_velocity": 3}
#: The identity pose: at the origin, quaternion x y z w = 0 0 0 1.
IDENTITY = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def rpy_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """The unit quaternion (x y z w) of URDF's ``rpy``: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp_ = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp_ * sy, cr * sp_ * cy + sr * cp * sy, cr * cp * sy - sr * sp_ * cy,
            cr * cp * cy + sr * sp_ * sy)


def quaternion_rpy(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """Roll, pitch, yaw of a quaternion (x y z w; normalised here), the inverse of
    :func:`rpy_quaternion` with pitch in [-pi/2, pi/2] (the formulas of the FMU's ``base.rpy``)."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    r00, r10 = 1 - 2 * (y * y + z * z), 2 * (x * y + z * w)
    r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    return math.atan2(r21, r22), math.atan2(-r20, math.hypot(r00, r10)), math.atan2(r10, r00)


def read_base_table(path: Path, field: str, values: dict) -> dict[str, tuple[float, ...]]:
    """The start keys of a ``[base]`` table (``values``: only those keys): vectors of finite
    numbers, the quaternion of norm 1 (to 1e-9, then normalised), not both ``rpy`` and
    ``quaternion``; errors name ``<field>.<key>``."""
    base = {}
    for key, value in values.items():
        if not isinstance(value, list) or len(value) != BASE_KEYS[key]:
            raise ModelError(path, f"{field}.{key}", f"expected a list of {BASE_KEYS[key]} numbers")
        base[key] = tuple(float(finite_number(path, f"{field}.{key}[{i}]", v)) for i, v in enumerate(value))
    if "rpy" in base and "quaternion" in base:
        raise ModelError(path, f"{field}.quaternion", "give the orientation once: rpy or quaternion, not both")
    if "quaternion" in base:
        norm = math.sqrt(sum(x * x for x in base["quaternion"]))
        if abs(norm - 1.0) > 1e-9:
            raise ModelError(path, f"{field}.quaternion", f"must be a unit quaternion x y z w, its norm is {norm:.12g}")
        base["quaternion"] = tuple(x / norm for x in base["quaternion"])
    return base


def start_state(base: dict[str, tuple[float, ...]]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The start configuration (7: position, quaternion x y z w) and velocity (6: linear, angular,
    base frame) of a read ``[base]`` table; what it leaves out is the identity at rest."""
    quaternion = base.get("quaternion", IDENTITY[3:])
    if "rpy" in base:
        quaternion = rpy_quaternion(*base["rpy"])
    start = (*base.get("position", IDENTITY[:3]), *quaternion)
    return start, (*base.get("velocity", (0.0,) * 3), *base.get("angular_velocity", (0.0,) * 3))


__all__ = ["BASE_KEYS", "quaternion_rpy", "read_base_table", "rpy_quaternion", "start_state"]
