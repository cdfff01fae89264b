"""Results read off a kinematic tree's recorded recursions: the kinetic energy's gradients and
the frames' poses and Jacobians per coordinate.

Input: the tree of :mod:`fmugen.derive.recursions` after its velocity and pose recursions (its
composite momenta ``hc``, axis rates ``Sdot``, frames). Output: tape expressions per joint, or
:class:`~fmugen.derive.tape.KinematicFrame` records per coordinate.
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError
from .spatial import sdot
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
