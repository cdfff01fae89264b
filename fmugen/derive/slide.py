"""Joint frames slid along their axes for the articulated-body algorithm: fewer offsets to carry.

Input: the recursions' tree (:class:`fmugen.derive.recursions._Tree`: joints, maps, bodies,
velocities). Output: :class:`Slid`, the joint maps, bodies, velocities and axis rates of the
same tree in joint frames whose origins are moved along their own joint axes.

A joint frame's origin may slide by ``delta`` along its z axis without changing the joint: the
motion about (or along) z commutes with the slide. The fixed offset of joint ``j`` from its parent
``p`` becomes ``r' = r + delta_j E z - delta_p z`` (``E z`` the joint's axis in its parent's
frame), its body is described about the new origin (parameters only) and its velocity is the
velocity of the new origin. The articulated-body algorithm carries every inertia, force and
acceleration across each offset, at a cost that grows with its nonzero components; a slide that
zeroes the component of ``r`` along ``E z`` (the Denavit-Hartenberg ``d`` of the joint) moves
that component to the children's offsets, where it vanishes again for a child whose axis is
parallel (the UR5's shoulder, elbow and first wrist joint) and costs a component for the others.
The slides are chosen (exhaustively, base to tip) to minimise the carrying cost; the pivots and
accelerations do not depend on them (the joint axes, as lines, stay where they are).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import sympy as sp

from ..model import Frame
from ..model.geometry import ROUND_OFF, snap
from .spatial import Inertia, JointMap, Spatial, add, cross_motion, translate

#: Rough operations of carrying an articulated inertia across an offset with 0..3 nonzero components.
COST = (0, 3, 5, 7)


@dataclass(frozen=True)
class Slid:
    """The tree in slid joint frames (per joint, as the tree's own lists)."""

    maps: list
    bodies: list
    v: list
    sdot: list


def _axis(E: sp.Matrix) -> tuple[int, int] | None:
    """``(k, sign)`` with ``E z = sign e_k``, or ``None`` if ``E z`` is not a coordinate axis."""
    col = [E[r, 2] for r in range(3)]
    hits = [r for r in range(3) if col[r] != 0]
    if len(hits) == 1 and col[hits[0]] in (1, -1):
        return hits[0], int(col[hits[0]])
    return None


def _offset(joint, delta_parent, delta) -> list:
    """``r + delta E z - delta_parent z``, the along-axis component exactly zero when slid."""
    r = [joint.fixed.translation[k] - (delta_parent if k == 2 else 0) for k in range(3)]
    if delta != 0:
        k, _ = _axis(joint.fixed.rotation)
        r[k] = sp.S.Zero
    return [snap(sp.sympify(x), ROUND_OFF, (0,)) for x in r]


def slides(joints) -> list:
    """The slide ``delta_j`` of each joint frame (0: not moved), cheapest carrying first."""
    children = [[k for k, c in enumerate(joints) if c.parent == j] for j in range(len(joints))]

    @lru_cache(maxsize=None)
    def best(j: int, delta_parent) -> tuple[int, tuple]:
        joint = joints[j]
        options = [sp.S.Zero]
        axis = _axis(joint.fixed.rotation)
        if axis is not None:
            k, sign = axis
            along = joint.fixed.translation[k] - (delta_parent if k == 2 else 0)
            if snap(sp.sympify(along), ROUND_OFF, (0,)) != 0:
                options.append(sp.sympify(-sign * along))
        found = None
        for delta in options:
            own = 0 if joint.parent < 0 else COST[sum(1 for x in _offset(joint, delta_parent, delta) if x != 0)]
            below = [best(k, delta) for k in children[j]]
            cost = own + sum(b[0] for b in below)
            if found is None or cost < found[0]:  # ties: not moved
                found = (cost, ((j, delta),) + sum((b[1] for b in below), ()))
        return found

    out = [sp.S.Zero] * len(joints)
    for root in (j for j, joint in enumerate(joints) if joint.parent < 0):
        for j, delta in best(root, sp.S.Zero)[1]:
            out[j] = delta
    return out


def slid(tree) -> Slid | None:
    """The tree in slid joint frames, or ``None`` where no slide helps."""
    joints, t = tree.joints, tree.t
    delta = slides(joints)
    if all(d == 0 for d in delta):
        return None
    maps, bodies = [], []
    for j, joint in enumerate(joints):
        dp = delta[joint.parent] if joint.parent >= 0 else sp.S.Zero
        fixed = Frame(joint.fixed.rotation, sp.Matrix(_offset(joint, dp, delta[j])))
        m = tree.maps[j]
        maps.append(JointMap(t, replace(joint, fixed=fixed), tree.q[joint.coordinate]) if delta[j] != 0 or dp != 0 else m)
        body: Inertia = tree.bodies[j]
        bodies.append(translate(t, body, [0, 0, -delta[j]]) if delta[j] != 0 else body)
    v: list[Spatial] = [None] * len(joints)
    for i in tree.down:
        p, m = joints[i].parent, maps[i]
        w, u = m.motion_down(v[p] if p >= 0 else ([sp.S.Zero] * 3, [sp.S.Zero] * 3))
        v[i] = (t.vector(add(w, [a * tree.xd[i] for a in m.axis[0]])),
                t.vector(add(u, [a * tree.xd[i] for a in m.axis[1]])))
    sdot = [tuple(t.vector(x) for x in cross_motion(v[i], maps[i].axis)) for i in range(len(joints))]
    return Slid(maps, bodies, v, sdot)


__all__ = ["COST", "Slid", "slid", "slides"]
