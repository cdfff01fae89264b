"""Spatial algebra on the tape: motion and force vectors and rigid-body inertias in joint frames.

Input: a :class:`~fmugen.derive.tape.Tape` and a :class:`~fmugen.derive.joints.Joint`. Output: tape
expressions of the vectors and inertias carried across that joint (components as lists).

Conventions (Featherstone's, angular part first): a motion vector is ``(omega, v)`` with
``v`` the velocity of the frame origin, a force vector ``(n, f)`` with ``n`` the moment about
the origin; an inertia is ``(m, h, I)`` with the first moment ``h = m c`` and the rotational
inertia ``I`` about the origin, so that ``I (omega, v) = (I omega + h x v, m v - h x omega)``.
Components are recorded one by one, so a quarter-turn rotation or a zero offset costs nothing.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..model.geometry import PRODUCT_ROUND_OFF, ROUND_OFF, snap
from .joints import Joint
from .tape import Tape, count_operations

Vec = list  # three SymPy expressions
Spatial = tuple  # (angular Vec, linear Vec)

ZERO3: Vec = [sp.S.Zero] * 3
#: Index pairs of the six entries of a symmetric 3 x 3 matrix, in storage order.
SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def cross(a: Vec, b: Vec) -> Vec:
    """``a x b``."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a: Vec, b: Vec) -> sp.Expr:
    """``a . b``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def add(a: Vec, b: Vec) -> Vec:
    """``a + b``."""
    return [x + y for x, y in zip(a, b)]


def matvec(R: sp.Matrix, v: Vec, transpose: bool = False) -> Vec:
    """``R v`` (or ``R^T v``)."""
    if transpose:
        return [R[0, i] * v[0] + R[1, i] * v[1] + R[2, i] * v[2] for i in range(3)]
    return [R[i, 0] * v[0] + R[i, 1] * v[1] + R[i, 2] * v[2] for i in range(3)]


@dataclass(frozen=True)
class Inertia:
    """A rigid-body inertia ``(m, h, I)`` about a frame origin; ``I`` as its six entries ``SYM``."""

    m: sp.Expr
    h: Vec
    I: tuple

    def matrix(self) -> sp.Matrix:
        """``I`` as a 3 x 3 matrix."""
        M = sp.zeros(3, 3)
        for (a, b), v in zip(SYM, self.I):
            M[a, b] = M[b, a] = v
        return M

    def times(self, t: Tape, v: Spatial) -> Spatial:
        """The momentum ``I v`` of a motion vector."""
        w, u = v
        Iw = matvec(self.matrix(), w)
        return t.vector(add(Iw, cross(self.h, u))), t.vector([self.m * u[i] - c for i, c in enumerate(cross(self.h, w))])

    def wrench(self, t: Tape, acc: Vec, U: list, euler: tuple | None = None) -> Spatial:
        """The force ``(n, f)`` that gives the body the origin's (classical) acceleration ``acc``
        and the spin ``U = [alpha]x + [omega]x^2`` (:func:`spin`).

        Each point ``r`` of the body has the acceleration ``acc + U r``, so ``f = m acc + U h`` and
        ``n = h x acc + int r x (U r) dm``, whose ``x`` component is ``(U S)_zy - (U S)_yz`` (and
        cyclically) with the second moment ``S = int r r^T dm = tr(I)/2 E - I``; a multiple of
        ``E`` added to ``U`` leaves it alone, so ``U`` enters through its off-diagonal entries
        and the differences of its diagonal ones. ``euler = (alpha, omega)``: Euler's
        ``n = h x acc + I alpha + omega x (I omega)`` instead (fewer operations where ``I`` has
        few entries). (Either is ``I a + v x* (I v)`` with the spatial acceleration
        ``a = (alpha, acc - omega x u)``, without the terms in the velocity ``u`` of the origin
        that cancel there.)
        """
        I, h = self.matrix(), self.h
        f = [self.m * acc[i] + sum((U[i][k] * h[k] for k in range(3)), sp.S.Zero) for i in range(3)]
        n = cross(h, acc)
        if euler is not None:
            alpha, omega = euler
            spin_ = t.vector(matvec(I, omega))
            n = [a + b + c for a, b, c in zip(n, matvec(I, alpha), cross(omega, spin_))]
            return t.vector(n), t.vector(f)
        S = (sp.eye(3) * (I.trace() / 2) - I).applyfunc(t)  # parameters only: prepared once
        for x in range(3):
            y, z = (x + 1) % 3, (x + 2) % 3
            d = t(U[z][z] - U[y][y]) if S[y, z] != 0 else 0
            n[x] += U[z][x] * S[x, y] + U[z][y] * S[y, y] - U[y][x] * S[x, z] - U[y][z] * S[z, z] + S[y, z] * d
        return t.vector(n), t.vector(f)

    def recorded(self, t: Tape) -> "Inertia":
        """The same inertia with every entry on the tape."""
        return Inertia(t(self.m), t.vector(self.h), tuple(t.vector(self.I)))

    def __add__(self, other: "Inertia") -> "Inertia":
        return Inertia(self.m + other.m, add(self.h, other.h), tuple(a + b for a, b in zip(self.I, other.I)))

    @staticmethod
    def zero() -> "Inertia":
        """No inertia."""
        return Inertia(sp.S.Zero, list(ZERO3), (sp.S.Zero,) * 6)


def spin(t: Tape, alpha: Vec, omega: Vec) -> list:
    """``U = [alpha]x + [omega]x^2`` (rows), so that a point at ``r`` has the acceleration
    ``a + U r``; ``[omega]x^2 = omega omega^T - |omega|^2 E`` through the six products."""
    P = {(a, b): t(omega[a] * omega[b]) for a in range(3) for b in range(a, 3)}
    ax = [[0, -alpha[2], alpha[1]], [alpha[2], 0, -alpha[0]], [-alpha[1], alpha[0], 0]]
    return [[t(-sum(P[k, k] for k in range(3) if k != a)) if a == b else t(P[min(a, b), max(a, b)] + ax[a][b])
             for b in range(3)] for a in range(3)]


def cross_motion(v: Spatial, w: Spatial) -> Spatial:
    """``v x w`` of two motion vectors."""
    return cross(v[0], w[0]), add(cross(v[0], w[1]), cross(v[1], w[0]))


def cross_force(v: Spatial, f: Spatial) -> Spatial:
    """``v x* f``, a motion vector acting on a force vector."""
    return add(cross(v[0], f[0]), cross(v[1], f[1])), cross(v[0], f[1])


def sdot(a: Spatial, b: Spatial) -> sp.Expr:
    """The pairing of a motion and a force vector."""
    return dot(a[0], b[0]) + dot(a[1], b[1])


class JointMap:
    """Moves vectors and inertias across one joint, between its parent's frame and its own.

    ``q`` is the joint's coordinate symbol; the joint variable is recorded on the tape with
    its sine and cosine (revolute) and, once needed, the double-angle terms.
    """

    def __init__(self, t: Tape, joint: Joint, q: sp.Symbol) -> None:
        self.t, self.joint = t, joint
        self.E, self.r = joint.fixed.rotation, list(joint.fixed.translation)
        self.x = t(joint.multiplier * q + joint.joint_offset)
        self.revolute = joint.kind == "revolute"
        if self.revolute:
            self.c, self.s = t(sp.cos(self.x)), t(sp.sin(self.x))
        self.axis: Spatial = ([0, 0, 1], list(ZERO3)) if self.revolute else (list(ZERO3), [0, 0, 1])

    # rotation about z: x_before = Rz x_after
    def _rz(self, v: Vec) -> Vec:
        c, s = self.c, self.s
        return self.t.vector([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])

    def _rz_t(self, v: Vec) -> Vec:
        c, s = self.c, self.s
        return self.t.vector([c * v[0] + s * v[1], c * v[1] - s * v[0], v[2]])

    def rotate_down(self, v: Vec) -> Vec:
        """A free vector from the parent's axes into this joint's axes."""
        v = self.t.vector(matvec(self.E, v, transpose=True))
        return self._rz_t(v) if self.revolute else v

    def motion_down(self, v: Spatial) -> Spatial:
        """A motion vector from the parent's frame into this joint's frame."""
        t = self.t
        w, u = v
        u = add(u, cross(w, self.r))
        w, u = t.vector(matvec(self.E, w, transpose=True)), t.vector(matvec(self.E, u, transpose=True))
        if self.revolute:
            return self._rz_t(w), self._rz_t(u)
        return w, t.vector(add(u, cross(w, [0, 0, self.x])))

    def force_before_motion(self, f: Spatial) -> Spatial:
        """A force vector in this joint's frame, expressed in the frame before the motion."""
        n, F = f
        if self.revolute:
            return self._rz(n), self._rz(F)
        return self.t.vector(add(n, cross([0, 0, self.x], F))), F

    def force_up(self, f: Spatial) -> Spatial:
        """A force vector from this joint's frame into the parent's frame."""
        t = self.t
        n, F = self.force_before_motion(f)
        F = t.vector(matvec(self.E, F))
        return t.vector(add(matvec(self.E, n), cross(self.r, F))), F

    def inertia_before_motion(self, body: Inertia) -> Inertia:
        """An inertia in this joint's frame, expressed in the frame before the motion."""
        if self.revolute:
            return rotate_about_z(self.t, body, self.c, self.s)
        return translate(self.t, body, [0, 0, self.x])

    def inertia_up(self, body: Inertia) -> Inertia:
        """An inertia from this joint's frame into the parent's frame."""
        return translate(self.t, rotate(self.t, self.inertia_before_motion(body), self.E), self.r)

    def inertia_rate(self, body: Inertia) -> Inertia:
        """The derivative of the carried inertia by the joint variable, in this joint's frame.

        Revolute: ``(0, z x h, [z]x I - I [z]x)``; prismatic: ``(0, m z, -([z]x [h]x + [h]x [z]x))``.
        Carried across the joint (:meth:`inertia_up`, which is linear) it is the derivative of
        the parent-frame inertia.
        """
        xx, yy, zz, xy, xz, yz = body.I
        hx, hy, hz = body.h
        if self.revolute:
            return Inertia(sp.S.Zero, [-hy, hx, sp.S.Zero], (-2 * xy, 2 * xy, sp.S.Zero, xx - yy, -yz, xz))
        # -([z][h] + [h][z]) = 2 h_z E - (h z^T + z h^T)
        return Inertia(sp.S.Zero, [sp.S.Zero, sp.S.Zero, body.m], (2 * hz, 2 * hz, sp.S.Zero, sp.S.Zero, -hx, -hy))


def translate(t: Tape, b: Inertia, p: Vec) -> Inertia:
    """The inertia about a point at ``-p``: the body described in a frame where its origin is ``p``.

    ``h' = h + m p`` and ``I' = I - m [p]x^2 - [p]x [h]x - [h]x [p]x`` (parallel axes), that is
    ``I'_ii = I_ii + sum_{k != i} p_k (h_k + h'_k)`` and ``I'_ij = I_ij - p_i h'_j - h_i p_j``.
    """
    if all(v == 0 for v in p):
        return b
    m, h = b.m, b.h
    hp = [t(h[i] + m * p[i]) if p[i] != 0 else h[i] for i in range(3)]
    w = [t(p[k] * t(h[k] + hp[k])) if p[k] != 0 else sp.S.Zero for k in range(3)]
    I = []
    for (i, j), v in zip(SYM, b.I):
        if i == j:
            I.append(t(v + sum(w[k] for k in range(3) if k != i)))
        else:
            I.append(t(v - p[i] * hp[j] - h[i] * p[j]))
    return Inertia(m, hp, tuple(I))


def rotate_about_z(t: Tape, b: Inertia, c: sp.Expr, s: sp.Expr) -> Inertia:
    """The inertia rotated by ``Rz`` (cosine ``c``, sine ``s``): ``h' = Rz h``, ``I' = Rz I Rz^T``.

    With ``d = Ixx - Iyy`` and ``k = s^2 d + 2 s c Ixy``: ``I'xx = Ixx - k``, ``I'yy = Iyy + k``,
    ``I'xy = s c d + (1 - 2 s^2) Ixy``; ``Izz`` does not change.
    """
    xx, yy, zz, xy, xz, yz = b.I
    h = t.vector([c * b.h[0] - s * b.h[1], s * b.h[0] + c * b.h[1], b.h[2]])
    ss, sc = snap(t(s * s), PRODUCT_ROUND_OFF), snap(t(s * c), PRODUCT_ROUND_OFF)
    s2, c2 = snap(t(2 * sc), PRODUCT_ROUND_OFF), snap(t(1 - 2 * ss), PRODUCT_ROUND_OFF)  # a numerical eighth turn: c2 = 0, s2 = +-1
    d = t(xx - yy)
    k = t(ss * d + s2 * xy)
    return Inertia(b.m, h, (t(xx - k), t(yy + k), zz, t(sc * d + c2 * xy), t(c * xz - s * yz), t(s * xz + c * yz)))


def rotate(t: Tape, b: Inertia, R: sp.Matrix) -> Inertia:
    """The inertia described in axes rotated by ``R``: ``h' = R h``, ``I' = R I R^T``."""
    if R == sp.eye(3):
        return b
    if R[2, 2] == 1 and R[0, 2] == 0 and R[1, 2] == 0 and R[2, 0] == 0 and R[2, 1] == 0:
        return rotate_about_z(t, b, R[0, 0], R[1, 0])
    RI = sp.Matrix(3, 3, [t(x) for x in R * b.matrix()])
    I = RI * R.T
    return Inertia(b.m, t.vector(matvec(R, b.h)), tuple(t(I[i, j]) for i, j in SYM))


def from_com(t: Tape, m: sp.Expr, c: Vec, Ic: sp.Matrix) -> Inertia:
    """``(m, h, I_o)`` of a body given by its mass, centre of mass and inertia about it.

    ``h = m c`` and the parallel axes ``I_o = I_c + m [c]x^T [c]x`` through the products
    ``h_k c_k``: ``I_o,xx = I_c,xx + h_y c_y + h_z c_z`` and ``I_o,xy = I_c,xy - h_x c_y``.
    """
    h = [t(m * x) for x in c]
    a = [t(h[k] * c[k]) for k in range(3)]
    I = []
    for i, j in SYM:
        I.append(t(Ic[i, i] + sum(a[k] for k in range(3) if k != i)) if i == j else t(Ic[i, j] - h[i] * c[j]))
    return Inertia(t(m), h, tuple(I))


def record_body(t: Tape, body) -> Inertia:
    """A :class:`~fmugen.model.Body` on the tape, built from its parts when it has them.

    Parts at the same place are summed first, parts with the same rotation are translated (in
    their rotated axes) and summed, and then rotated once: a hand and two fingers on a flange
    cost one rotation, not three. The body's own (summed) expressions are used instead when they
    are not longer.
    """
    flat = Inertia(body.mass, list(body.first_moment), tuple(body.inertia[i, j] for i, j in SYM))
    if body.parts is None:
        return flat.recorded(t)
    scratch = Tape(())
    _from_parts(scratch, body.parts)
    flat_ops = count_operations([flat.m, *flat.h, *flat.I])
    parts_ops = count_operations(e for _, e in scratch.entries)
    if parts_ops["adds"] + parts_ops["muls"] >= flat_ops["adds"] + flat_ops["muls"]:
        return flat.recorded(t)  # e.g. a primitive's inertia, which SymPy has already combined
    return _from_parts(t, body.parts)


def _from_parts(t: Tape, parts: tuple) -> Inertia:
    groups: list[tuple[sp.Matrix, list]] = []  # rotation -> [(shift, summed parts)]
    for m, c, Ic, frame in parts:
        R, p = frame.rotation, frame.translation
        group = next((g for R0, g in groups if _same(R, R0)), None)
        if group is None:
            group = []
            groups.append((R, group))
        shift = [snap(x, ROUND_OFF, (0,)) for x in R.T * p]
        part = from_com(t, m, list(c), Ic)
        same = next((k for k, (s0, _) in enumerate(group) if _same(sp.Matrix(shift), sp.Matrix(s0))), None)
        if same is None:
            group.append((shift, part))
        else:
            group[same] = (group[same][0], (group[same][1] + part).recorded(t))
    total = Inertia.zero()
    for R, group in groups:
        moved = Inertia.zero()
        for shift, part in group:
            moved = (moved + translate(t, part, shift)).recorded(t)
        total = (total + rotate(t, moved, R)).recorded(t)
    return total


def _same(A: sp.Matrix, B: sp.Matrix) -> bool:
    if A == B:
        return True
    if all(x.is_number for x in A) and all(x.is_number for x in B):
        return max(abs(float(a - b)) for a, b in zip(A, B)) < ROUND_OFF
    return False

