"""The frames of a Denavit-Hartenberg joint, standard or modified, as the TOML reader's links need.

Input: a convention, a joint kind and the four DH numbers (SymPy expressions). Output: the fixed
frames before and after the joint's motion (:class:`~fmugen.model.Frame`).
"""
from __future__ import annotations

import sympy as sp

from .data import Frame


def dh_frames(convention: str, joint: str, a: sp.Expr, alpha: sp.Expr, d: sp.Expr, theta: sp.Expr) -> tuple[Frame, Frame]:
    """The fixed frames around a DH joint's motion (see :class:`~fmugen.model.Link`).

    Standard DH: ``A = Rz(theta + q) Tz(d) Tx(a) Rx(alpha)`` for a revolute joint (``d + q`` for
    a prismatic one): the motion about the parent's z comes first. Modified DH (Craig):
    ``A = Rx(alpha) Tx(a) Rz(theta) Tz(d)`` with the motion last.
    """
    rest = Frame(rot_z(theta), sp.Matrix([0, 0, d])).then(Frame(rot_x(alpha), sp.Matrix([a, 0, 0])))
    if convention == "standard":
        return Frame.identity(), rest
    before = Frame(rot_x(alpha), sp.Matrix([a, 0, 0])).then(Frame(rot_z(theta), sp.Matrix([0, 0, d])))
    return before, Frame.identity()


def rot_x(angle: sp.Expr) -> sp.Matrix:
    """Rotation about x."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_z(angle: sp.Expr) -> sp.Matrix:
    """Rotation about z."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
