"""Results read off a kinematic tree's recorded recursions: the kinetic energy's gradients and
second derivatives, the external forces' ``J^T F`` and the frames' poses and Jacobians per coordinate.

Input: the tree of :mod:`fmugen.derive.recursions` after its velocity and pose recursions (its
composite momenta ``hc``, axis rates ``Sdot``, frames). Output: tape expressions per joint, or
:class:`~fmugen.derive.tape.KinematicFrame` records per coordinate.
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError
from ..model import Frame
from .spatial import dot, sdot
from .tape import KinematicFrame


def kinetic_gradient(tree) -> tuple[list, list]:
    """``dT/dx_j`` and ``dT/dxd_j`` per joint, each one pairing of the composite momentum.

    Turning joint ``j`` turns its subtree about ``s_j`` and leaves its parent's velocity ``v_p``
    behind; the subtree's rotation cancels in ``T``, which leaves ``dT/dx_j = hc_j . (v_p x s_j)
    = Sdot_j . hc_j`` (``v_j - v_p`` is along ``s_j``) and ``dT/dxd_j = s_j . hc_j`` (``M xd``):
    O(1) per joint after the velocity recursion, where forward-mode tangents of T cost O(n) each.
    """
    t = tree.t
    joints = range(len(tree.joints))
    return [t(sdot(tree.sdot[i], tree.hc[i])) for i in joints], [t(sdot(tree.maps[i].axis, tree.hc[i])) for i in joints]


def kinetic_second_derivatives(tree) -> tuple[dict, dict]:
    """``Y = d(M xd)/dx`` and the Hessian ``H = d^2 T / dx^2`` per joint pair along each path
    to the root, from the Coriolis recursion's vectors (``tree.coriolis_matrix`` recorded first,
    its carried vectors ``tree.carried``). For ``k`` = ``j`` or an ancestor of ``j``:

    * ``Y_jk = F_j . Sdot_k`` and ``Y_kj = S_kj - S_jk + Y_jk`` (``2 S = Mdot + Y - Y^T``,
      ``Mdot_jk = F_j . Sdot_k + s_k . D_j``);
    * ``H_kj = H_jk = Sdot_k . K_j`` with ``K = (Q - P) / 2``: turning joint k changes the
      velocity of every body of its subtree by the same ``Sdot_k`` (its parent's velocity does
      not turn with it), so ``dT/dx_j = Sdot_j . hc_j`` (:func:`kinetic_gradient`) changes by
      ``Sdot_k . (s_j x* hc_j + Ic_j Sdot_j)`` (for ``k = j``: the parent's velocity seen from
      the turned frame, the same ``Sdot_j``).
    """
    t, Sx, Y, H = tree.t, tree.Sx, {}, {}
    for i in tree.down:
        k = i
        while True:
            F, P, Q = tree.carried[i, k]
            sd = tree.sdot[k]
            Y[i, k] = t(sdot(sd, F))
            H[i, k] = H[k, i] = t((sdot(sd, Q) - sdot(sd, P)) / 2)
            if k != i:
                Y[k, i] = t(Sx[k, i] - Sx[i, k] + Y[i, k])
            parent = tree.joints[k].parent
            if parent < 0:
                break
            k = parent
    return Y, H


def external_forces(tree, symbols: list) -> list:
    """Per joint, ``J^T F + J_w^T M`` of the external forces (root-frame inputs), with the
    columns of the tree's ``jacobian`` (the same entries as the kinematics functions)."""
    tau: list = [sp.S.Zero] * len(tree.joints)
    for force, F, Mo in force_inputs(tree.model.forces, symbols):
        _, x = tree.point(force.link, Frame(sp.eye(3), sp.Matrix(force.point)))
        for i, (w, v) in tree.jacobian(force.link, x).items():
            tau[i] = tree.t(tau[i] + dot(v, F) + (dot(w, Mo) if Mo is not None else 0))
    return tau


def force_inputs(forces, symbols: list):
    """Each force point with its slice of the input symbols: ``(force, F, M)``, ``F`` three
    symbols, ``M`` three more where the point also takes a moment, else ``None``."""
    k = 0
    for force in forces:
        F, k = symbols[k:k + 3], k + 3
        moment = None
        if force.moment:
            moment, k = symbols[k:k + 3], k + 3
        yield force, F, moment


def kinematic_frames(tree, n: int) -> tuple[KinematicFrame, ...]:
    """The frames' poses and their Jacobians in the coordinates (``J_q = J_x N``)."""
    frames, seen = [], set()
    for name, R, x, columns in tree.frames():
        if name in seen:
            raise DerivationError(f"{tree.model.source}: two kinematic frames are called {name!r} "
                                  "(a force point named as a link?): rename the force point")
        seen.add(name)
        J = sp.zeros(6, n)
        for i, (w, v) in columns.items():
            joint = tree.joints[i]
            for r, value in enumerate([*w, *v]):
                J[r, joint.coordinate] += joint.multiplier * value
        frames.append(KinematicFrame(name, R, x, J.applyfunc(tree.t)))
    return tuple(frames)
