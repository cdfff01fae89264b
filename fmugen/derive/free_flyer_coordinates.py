"""The free-flyer joint's coordinates: Pinocchio's ``JointModelFreeFlyer`` at a tree's root.

Input: configuration and velocity symbols. Output: the sizes of the base's part of q and v, the
rotation of the base's quaternion and the configuration's rate along a velocity (SymPy
expressions), and the base's six motion axes.
"""
from __future__ import annotations

import sympy as sp

from .spatial import ZERO3, cross, dot

#: Entries of the configuration and of the velocity that the free-flyer joint takes.
NQ_BASE, NV_BASE = 7, 6


def quaternion_rotation(x, y, z, w) -> sp.Matrix:
    """The rotation of the unit quaternion ``w + x i + y j + z k`` (``x, y, z, w`` as stored)."""
    return sp.Matrix([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def configuration_rate(q, v) -> sp.Matrix:
    """The derivative of the configuration ``q`` (NQ) along the velocity ``v`` (NV): the base's
    position moves by ``R v_b`` (``v_b`` is in the base frame), its quaternion by
    ``1/2 quat (x) (omega_b, 0)`` (the product with the pure quaternion of the base-frame
    angular velocity, in the stored order x y z w) and each joint by its velocity."""
    x, y, z, w = q[3:7]
    vb, om = v[0:3], v[3:6]
    R = quaternion_rotation(x, y, z, w)
    position = [sum((R[a, b] * vb[b] for b in range(3)), sp.S.Zero) for a in range(3)]
    axis = (x, y, z)
    turn = cross(axis, om)
    quaternion = [(w * om[a] + turn[a]) / 2 for a in range(3)] + [-dot(axis, om) / 2]
    return sp.Matrix([*position, *quaternion, *v[NV_BASE:]])


def base_axes() -> list:
    """The free-flyer's six motion axes in the base frame, in the order of ``v`` (linear x y z,
    then angular x y z), as spatial motion vectors ``(angular, linear)``."""
    unit = [[sp.S.One if r == k else sp.S.Zero for r in range(3)] for k in range(3)]
    return [(list(ZERO3), e) for e in unit] + [(e, list(ZERO3)) for e in unit]


__all__ = ["NQ_BASE", "NV_BASE", "base_axes", "configuration_rate", "quaternion_rotation"]
