"""Results read off a floating-base tree: the derivatives of its inverse dynamics, its centre of
mass and centroidal momentum, the external forces' generalized force and the frames' Jacobians.

Input: the free-flyer tree of :mod:`fmugen.derive.free_flyer` (its joints' recursions with the
base at their root) and what its program recorded (M, S, the world frames). Output: tape
expressions, per entry of v (and of q).
"""
from __future__ import annotations

import sympy as sp

from .free_flyer_coordinates import NQ_BASE, NV_BASE, base_axes, quaternion_rotation
from .rnea_derivatives import position_derivatives
from .spatial import Inertia, cross, cross_motion, dot, matvec
from .tape import KinematicFrame
from .tree_results import force_inputs

def tau_derivatives(ff, M: sp.Matrix, S: sp.Matrix, mult: list) -> dict[str, sp.Matrix]:
    """The derivatives of the inverse dynamics of a floating base, from the joints' analytical
    recursion (:mod:`fmugen.derive.rnea_derivatives`) with the base as their root.

    * In q: the joints' pairs as on a fixed base, and the base's rows ``e . G_i`` (the rate of
      joint i's subtree force in the base frame). Moving the base moves nothing in its own frame
      but the gravity ``g_b = R^T g``: as the root's acceleration is ``v' - g_b``,
      ``d tau = -M[:, linear] d g_b``: in the tangent space, turning about ``e_k`` gives
      ``d g_b = -e_k x g_b``; in the entries of q, ``d g_b / d quat`` of the quaternion's rotation
      (and a shift of the position, nothing).
    * In v: ``2 S`` but in the base's columns. The recursion's S takes the base's axes as moving
      with the base (their rates ``V x e``), while a change of the base's velocity leaves its
      parent, the world, at rest: ``d tau / d v = 2 S - M[:, base] [V x e]`` (the rates as
      columns, in the order of v).
    """
    tree, t = ff.tree, ff.t
    joints, nv = tree.joints, len(ff.qd)
    d = position_derivatives(tree, at_root=True)
    Dq = sp.zeros(nv, nv)
    for (j, k), val in d.pairs.items():
        Dq[NV_BASE + joints[j].coordinate, NV_BASE + joints[k].coordinate] += mult[j] * mult[k] * val
    for i, _, _, G in d.at_root:
        for r, x in enumerate([*G[1], *G[0]]):
            Dq[r, NV_BASE + joints[i].coordinate] += mult[i] * x
    Dc = sp.zeros(nv, nv + 1)  # in the entries of q: position, quaternion, joints
    Dc[:, NQ_BASE:] = Dq[:, NV_BASE:]

    def gravity_change(dg) -> list:
        return [t(-sum((M[r, c] * dg[c] for c in range(3)), sp.S.Zero)) for r in range(nv)]

    gb = tree.gravity
    for k in range(3):
        column = gravity_change([-x for x in cross([1 if r == k else 0 for r in range(3)], gb)])
        for r in range(nv):
            Dq[r, 3 + k] = column[r]
    x, y, z, w = ff.q[3:7]
    g_b = matvec(quaternion_rotation(x, y, z, w), ff.gravity_world, transpose=True)
    for m, e in enumerate((x, y, z, w)):
        column = gravity_change([sp.diff(c, e) for c in g_b])
        for r in range(nv):
            Dc[r, 3 + m] = column[r]
    V = tree.base_velocity
    rates = [cross_motion(V, e) for e in base_axes()]
    rates = sp.Matrix([[*r[1], *r[0]] for r in rates]).T.applyfunc(t)  # column c: V x e_c, in v's order
    Dv = 2 * S
    Dv[:, :NV_BASE] -= M[:, :NV_BASE] * rates
    return {"tau_q": Dq.applyfunc(t), "tau_q_configuration": Dc.applyfunc(t), "tau_v": Dv.applyfunc(t)}


def centroidal(ff, total: Inertia, M: sp.Matrix, qd) -> dict[str, sp.Matrix]:
    """The centre of mass in the world (``com``, 3) and the centroidal momentum (``momentum``, 6:
    linear, then angular about the centre of mass, world axes); see the module docstring."""
    t, R = ff.t, ff.R
    c = t.vector([h / total.m for h in total.h])  # in the base frame, from its origin
    com = [t(p + x) for p, x in zip(ff.p, matvec(R, c))]
    rows = [t(sum((M[r, k] * qd[k] for k in range(len(qd))), sp.S.Zero)) for r in range(NV_BASE)]
    linear, angular = rows[0:3], rows[3:6]
    about_com = t.vector([a - b for a, b in zip(angular, cross(c, linear))])
    momentum = [*t.vector(matvec(R, linear)), *t.vector(matvec(R, about_com))]
    return {"com": sp.Matrix(com), "momentum": sp.Matrix(momentum)}


def external_forces(ff, frames: list, symbols: list, nv: int) -> sp.Matrix:
    """``J^T F + J_w^T M`` of the external forces (world-frame inputs), with the frames' Jacobians."""
    by_name = {name: (cols, joints) for name, _, _, cols, joints in frames}
    tau = sp.zeros(nv, 1)
    for force, F, Mo in force_inputs(ff.model.forces, symbols):
        cols, joints = by_name[force.name]
        columns = list(enumerate(cols)) + [(NV_BASE + ff.tree.joints[i].coordinate, c) for i, c in joints.items()]
        mults = [1] * NV_BASE + [ff.tree.joints[i].multiplier for i in joints]
        for (r, (w, v)), m in zip(columns, mults):
            tau[r] = ff.t(tau[r] + m * (dot(v, F) + (dot(w, Mo) if Mo is not None else 0)))
    return tau


def kinematic_frames(ff, frames: list, nv: int) -> tuple[KinematicFrame, ...]:
    """The frames' world poses and their Jacobians in the velocity (6 x NV)."""
    out = []
    for name, R, x, cols, joints in frames:
        J = sp.zeros(6, nv)
        for c, (w, v) in enumerate(cols):
            for r, value in enumerate([*w, *v]):
                J[r, c] = value
        for i, (w, v) in joints.items():
            joint = ff.tree.joints[i]
            for r, value in enumerate([*w, *v]):
                J[r, NV_BASE + joint.coordinate] += joint.multiplier * value
        out.append(KinematicFrame(name, R, x, J.applyfunc(ff.t)))
    return tuple(out)


__all__ = ["centroidal", "external_forces", "kinematic_frames", "tau_derivatives"]
