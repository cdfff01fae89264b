"""The inertial parameters regrouped in closed form (Gautier and Khalil): fewer in every body.

Input: the joints of a tree in joint frames (:func:`~fmugen.derive.joints.joint_tree`) and the
gravity vector. Output: :class:`Regrouped`, a body per joint that gives the same M, S, c, g,
inverse dynamics, T and articulated-body pivots, and the first moment dropped at the base (U
changes by the constant ``-g . dropped``, which the derivation adds back).

The dynamics is linear in each body's ``(m, h = m c, I_O)`` about its joint frame's origin, and
every joint frame moves about (revolute) or along (prismatic) its own z axis. Part ``V`` of a
body that the joint's motion cannot change, and that the motion does not move (``V s = 0`` for
the joint axis ``s``), has the same effect on the tree whether it is attached to the link or to
its parent: carried into the parent's frame (``V.moved(joint.fixed)``) it moves with the parent
exactly as it moved with the link, and it never sees the joint's own velocity or acceleration.
Such a ``V`` is carried to the parent, and the child keeps the rest:

* revolute: ``V = (m, (0, 0, h_z), diag(YY, YY, 0))``, invariant under rotation about z and with
  zero momentum for it (a point mass on the axis, plus an inertia symmetric about the axis with
  no ``ZZ``); the link keeps ``(0, (h_x, h_y, 0), I - diag(YY, YY, 0))`` (so ``m = h_z = YY = 0``);
* prismatic: ``V = (0, 0, I)`` (a pure rotational inertia does not change along a translation,
  and a translation has no angular velocity); the link keeps ``(m, h, 0)``.

The joints are visited tip to base, so a parent regroups what its children gave it. The kinetic
energy ``v . I v / 2`` of a ``V`` is the same on either side of the joint (``v_child = X v_parent +
s xd`` with ``V s = 0`` and ``V`` invariant under ``X``'s motion), so M, S (from M) and T are
unchanged; so is the Newton-Euler force, hence c, g and tau; the pivots ``D_i = s . I^A_i s`` of
the articulated-body algorithm see no ``V`` either. At a root (parent: the fixed base) ``V`` is
dropped: it does not move at all, and only shifts the potential U by a constant. A revolute root
then needs only ``ZZ`` (its inertia about the axis) and ``h_x, h_y`` (its moment under gravity),
and not even those when the gravity vector in its joint frame (``joint.fixed.rotation^T g``) has
structurally zero x and y components; a prismatic root needs only ``m``. The first moment dropped
at the base, in the base frame: ``V.moved(fixed).first_moment`` of every root, plus
``fixed.rotation h`` of a prismatic root (its ``h`` stays fixed in the base frame too); the
``h_x, h_y`` of a revolute root with vertical gravity give ``g . R h = 0`` and drop out of U.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import sympy as sp

from ..model import Body
from .joints import Joint


@dataclass(frozen=True)
class Regrouped:
    """The regrouped bodies of a tree.

    Attributes
    ----------
    bodies
        Per joint (the order of the joint list): the body, about its joint frame's origin.
    dropped
        3 x 1, the first moment dropped at the base, in the base frame: the potential of the
        tree is ``U = U_regrouped - g . dropped``.
    """

    bodies: tuple[Body, ...]
    dropped: sp.Matrix


def _structurally_zero(e: sp.Expr) -> bool:
    e = sp.sympify(e)
    return e == 0 or sp.expand(e) == 0


def _split(joint: Joint, body: Body) -> tuple[Body, Body]:
    """``(kept, V)``: what the link keeps and the part carried to the parent, in the joint frame."""
    I, h, zero = body.inertia, body.first_moment, sp.S.Zero
    if joint.kind == "revolute":
        yy = I[1, 1]
        V = Body(sp.sympify(body.mass), sp.Matrix([0, 0, h[2]]), sp.diag(yy, yy, 0))
        return Body(zero, sp.Matrix([h[0], h[1], 0]), I - sp.diag(yy, yy, 0)), V
    return Body(sp.sympify(body.mass), sp.Matrix(h), sp.zeros(3, 3)), Body(zero, sp.zeros(3, 1), sp.Matrix(I))


def _root(joint: Joint, kept: Body, gravity: sp.Matrix) -> tuple[Body, sp.Matrix]:
    """What a root link keeps of ``kept`` and the first moment it drops (base frame)."""
    zero = sp.S.Zero
    if joint.kind == "revolute":
        g = joint.fixed.rotation.T * gravity
        h = kept.first_moment
        if _structurally_zero(g[0]) and _structurally_zero(g[1]):
            h = sp.zeros(3, 1)
        return Body(zero, sp.Matrix(h), sp.diag(0, 0, kept.inertia[2, 2])), sp.zeros(3, 1)
    return Body(kept.mass, sp.zeros(3, 1), sp.zeros(3, 3)), joint.fixed.rotation * kept.first_moment


def regroup(joints: Sequence[Joint], gravity: Sequence[sp.Expr], start: Sequence[Body] | None = None,
            record: Callable[[sp.Expr], sp.Expr] | None = None) -> Regrouped:
    """The bodies of ``joints`` with their parameters regrouped (see the module docstring).

    Parameters
    ----------
    joints
        The tree in joint frames, parents before children; ``joint.body`` is read, not changed.
    gravity
        The gravity vector in the base frame (3 expressions).
    start
        The bodies to regroup, if not the joints' own (the same bodies as tape entries, say).
    record
        Applied to each entry of a parent's body after something is carried into it (a tape:
        the sums stay short and shared, instead of expanding down the chain).

    Returns
    -------
    Regrouped
        A body per joint and the first moment dropped at the base.
    """
    gravity = sp.Matrix(list(gravity))
    bodies = list(start) if start is not None else [j.body for j in joints]
    dropped = sp.zeros(3, 1)
    for i in range(len(joints) - 1, -1, -1):  # children before parents
        joint = joints[i]
        kept, V = _split(joint, bodies[i])
        carried = V.moved(joint.fixed)
        if joint.parent >= 0:
            merged = bodies[joint.parent] + carried
            if record is not None:
                merged = Body(record(merged.mass), merged.first_moment.applyfunc(record),
                              merged.inertia.applyfunc(record))
            bodies[joint.parent] = merged
        else:
            kept, moment = _root(joint, kept, gravity)
            dropped += carried.first_moment + moment
        bodies[i] = kept
    return Regrouped(tuple(bodies), dropped)


__all__ = ["Regrouped", "regroup"]
