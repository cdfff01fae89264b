"""The analytical derivatives of a tree's inverse dynamics in its positions, recorded on the tape.

Input: a kinematic tree (:class:`~fmugen.derive.recursions._Tree`) after its composite-inertia,
velocity and Newton-Euler recursions (the latter's accelerations and subtree forces at the
given qdd, with gravity). Output: ``d tau_j / d x_k`` per pair of joints on one path to the root,
and, for a floating base, each joint's vectors carried into the base's frame.

This is the derivative of Carpentier and Mansard (RSS 2018), taken in the joints' own frames
instead of the world's. Turning joint ``k`` moves its subtree rigidly about the axis ``s_k``; if
everything moved with it (velocities, accelerations, inertias and the axes of the joints below),
every pairing ``s_j . f_j`` would keep its value. What does not move with it is the motion of
``k``'s parent: seen from the subtree, every body's velocity changes by the same ``dV_k = v_p x
s_k = Sdot_k`` and its acceleration by ``dA_k - v_b x dV_k`` with ``dA_k = a_p x s_k + v_p x
Sdot_k = a_k x s_k + v_k x Sdot_k`` (spatial accelerations ``a``, gravity as the base's, in frame
k). A body's force ``I a + v x* I v`` then changes by ``I dA + (v x* I - I v x) dV + dV x* I v``,
summed over a subtree: ``Ic dA + Ic_dot dV + dV x* hc`` with the composite inertia ``Ic``, its rate
``Ic_dot`` seen from the ground and the composite momentum ``hc``. With the subtree's force ``f_j``
(Newton-Euler's) and the vectors of the Coriolis matrix (``F_j = Ic_j s_j``, ``P_j = D_j - K_j =
Ic_dot_j s_j - s_j x* hc_j``, :meth:`~fmugen.derive.recursions._Tree.coriolis_vectors`):

* for ``k`` a proper ancestor of ``j``: ``d tau_j / d x_k = F_j . dA_k + P_j . Sdot_k`` (the
  pairings in the frame of k, where the S recursion has carried F and P already);
* for ``k`` = ``j`` or a descendant: ``d tau_j / d x_k = s_j . G_k`` with the rate of the
  subtree's force ``G_k = s_k x* f_k + Ic_k dA_k + Ic_dot_k Sdot_k + Sdot_k x* hc_k``, carried up
  (``Ic_dot m = Ic_rate m + v x* (Ic m) - Ic (v x m)``, ``Ic_rate`` the rate of ``Ic`` in frame k:
  ``G_k = s_k x* f_k + Ic_k (a_k x s_k) + Ic_rate_k Sdot_k + v_k x* (Ic_k Sdot_k) + Sdot_k x* hc_k``).

That is a few dozen operations per pair (a force vector carried up one joint and three pairings)
where forward-mode tangents of the recursion take hundreds (bench/RESULTS.md, "Derivatives at
scale"). The derivatives in the joint velocities need nothing new: ``2 S`` of the Christoffel S
(:mod:`fmugen.derive.derivatives`).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .newton_euler import Accelerations
from .spatial import Spatial, add, cross, cross_force, cross_motion, sdot


@dataclass(frozen=True)
class PositionDerivatives:
    """``d tau / d x`` of a tree's inverse dynamics, per joint.

    Attributes
    ----------
    pairs
        ``(j, k) -> d tau_j / d x_k`` for every pair on one path to the root (both orders).
    at_root
        Per joint ``i``: ``(i, F_i, P_i, G_i)`` carried into the root's frame (a floating base's
        rows: ``d tau_base / d x_i = e . G_i``; empty unless asked for).
    """

    pairs: dict
    at_root: list


def _sum(t, *vectors: Spatial) -> Spatial:
    return tuple(t.vector([sum(parts, sp.S.Zero) for parts in zip(*(v[k] for v in vectors))]) for k in (0, 1))


def position_derivatives(tree, at_root: bool = False) -> PositionDerivatives:
    """Record ``d tau / d x`` of ``tree``'s inverse dynamics (see the module docstring); the
    Coriolis recursion (``tree.carried``) and Newton-Euler with qdd and gravity
    (``tree.inverse_dynamics``) must have been recorded."""
    t, maps, joints = tree.t, tree.maps, tree.joints
    acc, forces = tree.inverse_dynamics
    assert isinstance(acc, Accelerations)
    n = len(joints)
    dA: list = [None] * n
    G: list = [None] * n
    for i in tree.down:
        s, v, sd = maps[i].axis, tree.v[i], tree.sdot[i]
        w, u = v
        a = (acc.alpha[i], t.vector([x - y for x, y in zip(acc.acc[i], cross(w, u))]))  # spatial
        a_s = tuple(t.vector(x) for x in cross_motion(a, s))
        dA[i] = tuple(t.vector(add(x, y)) for x, y in zip(a_s, cross_motion(v, sd)))
        Ic_sd = tree.Ic[i].times(t, sd)  # (K's, shared)
        G[i] = _sum(t, cross_force(s, forces[i]), tree.Ic[i].times(t, a_s), tree.Ic_rate[i].times(t, sd),
                    cross_force(v, Ic_sd), cross_force(sd, tree.hc[i]))
    pairs, root = {}, []
    for i in tree.down:  # (F and P carried up as the Coriolis recursion did: tree.carried)
        Gi, k = G[i], i
        pairs[i, i] = t(sdot(maps[i].axis, Gi))
        while True:
            parent = joints[k].parent
            if parent < 0:
                if at_root:
                    F, P, _ = tree.carried[i, -1]
                    root.append((i, F, P, maps[k].force_up(Gi)))
                break
            Gi, k = maps[k].force_up(Gi), parent
            F, P, _ = tree.carried[i, k]
            pairs[i, k] = t(sdot(dA[k], F) + sdot(tree.sdot[k], P))
            pairs[k, i] = t(sdot(maps[k].axis, Gi))
    return PositionDerivatives(pairs, root)


__all__ = ["PositionDerivatives", "position_derivatives"]
