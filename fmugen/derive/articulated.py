"""Forward dynamics by the articulated-body algorithm, recorded on the tape (no mass matrix, no Cholesky).

Input: the joints, maps, bodies and velocities of a kinematic tree on a tape (the recursions of
:mod:`fmugen.derive.recursions`) and the generalized forces. Output: :class:`ArticulatedBody`,
``qdd`` and the pivots ``D`` as tape expressions.

Featherstone's three passes (RBDA, table 7.1), per joint ``i`` with parent ``p`` and the motion
``S_i = n_i s_i`` of the joint per unit of its coordinate's velocity (``n_i`` the multiplier, ``s_i``
the joint axis), with the velocity products and gravity moved into the bias forces:

1. the velocities, as the other recursions have them (shared entries), and the body forces
   ``f_i`` of Newton-Euler at ``qdd = 0`` with gravity (:mod:`fmugen.derive.newton_euler`);
2. tip to base: ``I^A_i = I_i + sum X^T I^a_j X``, ``p^A_i = f_i + sum X^T p^a_j`` over the children,
   ``U_i = I^A_i S_i``, ``D_i = S_i . U_i + r_i`` with the rotor inertia ``r_i = G^2 J_m`` (the
   armature: fmugen's M adds ``r_i`` to its diagonal only, which is exactly a term added to the
   pivot), ``u_i = tau_i - S_i . p^A_i``, and to the parent ``I^a_i = I^A_i - U_i U_i^T / D_i`` and
   ``p^a_i = p^A_i + U_i u_i / D_i``;
3. base to tip, from rest: ``qdd_i = u_i / D_i - (X^T U_i / D_i) . a_p`` and
   ``a_i = X a_p + S_i qdd_i`` (``X^T U_i / D_i``, in the parent's frame, comes from the second
   pass: the chain of dependent operations from ``a_p`` to ``qdd_i`` is one pairing, not a
   transform and a pairing; a few more operations, less time: bench/RESULTS.md, "Forward
   dynamics: the third pass's pairing").

This is the algorithm of the table for the accelerations' parts that ``qdd`` adds, ``a_i - a0_i``
with ``a0_i`` those at ``qdd = 0``: the body forces are ``f_i + I_i (a_i - a0_i)``, and the parts
start from zero at the base and gain ``X`` and ``S_i qdd_i`` across each joint, without the
velocity products ``c_i = v_i x S_i qd_i``, which stay in ``a0_i``. Against the table's bias
``v x* I v`` and its terms ``I^a_i c_i`` this costs fewer operations on the arms
(bench/RESULTS.md, "Forward dynamics: bias forces"): the
Newton-Euler forces are short on regrouped links (``m = 0``) and the base's gravity no longer
rides along the third pass. Of the two forms of the body forces, the one with fewer operations
of its own is kept.
The passes run in joint frames slid along their axes (:mod:`fmugen.derive.slide`), the choice
with the fewest operations.

``tau_i`` is the whole generalized force on coordinate ``i``: the input u, friction and ``J^T F``
of the external forces. ``1 / D_i`` is recorded once per joint. The articulated inertias are
general symmetric 6 x 6 matrices (21 entries, not a rigid body's 10), kept as three 3 x 3 blocks
``[[A, B], [B^T, C]]`` (a rigid body: ``A = I``, ``B = [h]x``, ``C = m 1``) and moved across a joint
block by block, with the quarter-turn zeros of the fixed rotations folding away. Without a rotor,
``I^a_i S_i = 0``: its row and column along the axis are zero and recorded as such. The D_i are
the pivots of an LDL^T factorization of M: M is positive definite if and only if all are positive.

A coordinate that drives several joints (mimic joints) couples them; the recursion here does not
represent that, and :func:`representable` says so (forward dynamics then solves with M).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..model.geometry import PRODUCT_ROUND_OFF, snap
from .newton_euler import accelerations, body_forces, cheaper
from .spatial import Inertia, JointMap, Spatial, add, sdot
from .slide import choices, on_tape, slid
from .tape import Tape

Block = list  # 3 x 3, a list of rows


def force_input_symbols(n: int) -> tuple[sp.Symbol, ...]:
    """The generalized-force inputs ``u1..un`` of forward dynamics."""
    return tuple(sp.Symbol(f"u{i + 1}") for i in range(n))


def representable(joints) -> bool:
    """Whether each coordinate drives exactly one joint (no mimic joints), as the recursion needs."""
    coords = [j.coordinate for j in joints]
    return len(set(coords)) == len(coords)


def _skew(p) -> Block:
    return [[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]]


def _mul(a: Block, b: Block) -> Block:
    return [[sum((a[i][k] * b[k][j] for k in range(3)), sp.S.Zero) for j in range(3)] for i in range(3)]


def _transpose(a: Block) -> Block:
    return [[a[j][i] for j in range(3)] for i in range(3)]


def _record(t: Tape, a: Block, symmetric: bool = False) -> Block:
    out = [[sp.S.Zero] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i if symmetric else 0, 3):
            out[i][j] = t(a[i][j])
            if symmetric:
                out[j][i] = out[i][j]
    return out


@dataclass(frozen=True)
class Articulated:
    """A symmetric spatial inertia ``[[A, B], [B^T, C]]`` (angular part first), A and C symmetric."""

    A: Block
    B: Block
    C: Block

    @staticmethod
    def rigid(b: Inertia) -> "Articulated":
        """A rigid body's inertia: ``A = I``, ``B = [h]x``, ``C = m 1``."""
        m = b.m
        return Articulated(b.matrix().tolist(), _skew(b.h), [[m, 0, 0], [0, m, 0], [0, 0, m]])

    def __add__(self, other: "Articulated") -> "Articulated":
        def s(x, y):
            return [[x[i][j] + y[i][j] for j in range(3)] for i in range(3)]
        return Articulated(s(self.A, other.A), s(self.B, other.B), s(self.C, other.C))

    def recorded(self, t: Tape) -> "Articulated":
        """Every entry on the tape."""
        return Articulated(_record(t, self.A, True), _record(t, self.B), _record(t, self.C, True))

    def entry(self, r: int, c: int) -> sp.Expr:
        """Entry ``(r, c)`` of the 6 x 6 matrix."""
        if r < 3:
            return self.A[r][c] if c < 3 else self.B[r][c - 3]
        return self.B[c][r - 3] if c < 3 else self.C[r - 3][c - 3]

    def times(self, t: Tape, v: Spatial) -> Spatial:
        """``I v`` of a motion vector ``v = (omega, u)``: ``(A omega + B u, B^T omega + C u)``."""
        w, u = v
        top = [sum((self.A[i][k] * w[k] + self.B[i][k] * u[k] for k in range(3)), sp.S.Zero) for i in range(3)]
        bottom = [sum((self.B[k][i] * w[k] + self.C[i][k] * u[k] for k in range(3)), sp.S.Zero) for i in range(3)]
        return t.vector(top), t.vector(bottom)

    @staticmethod
    def from_entries(f) -> "Articulated":
        """The matrix whose entry ``(r, c)`` is ``f(r, c)`` (called for ``r <= c`` only)."""
        M = [[None] * 6 for _ in range(6)]
        for r in range(6):
            for c in range(r, 6):
                M[r][c] = M[c][r] = f(r, c)
        return Articulated([row[:3] for row in M[:3]], [row[3:] for row in M[:3]], [row[3:] for row in M[3:]])


def _rotate_z_block(t: Tape, b: Block, c, s, ss, sc, symmetric: bool) -> Block:
    """``Rz b Rz^T``: with ``d = b00 - b11``, ``e = b01 + b10``, ``k = ss d + sc e`` and
    ``m = sc d - ss e`` the 2 x 2 part is ``(b00 - k, b01 + m; b10 + m, b11 + k)`` (symmetric:
    ``k = ss d + s2 b01`` and ``b01 + m = sc d + c2 b01``, as in :func:`fmugen.derive.spatial.rotate_about_z`)."""
    d = t(b[0][0] - b[1][1])
    if symmetric:
        s2, c2 = snap(t(2 * sc), PRODUCT_ROUND_OFF), snap(t(1 - 2 * ss), PRODUCT_ROUND_OFF)
        k = t(ss * d + s2 * b[0][1])
        off = off_t = t(sc * d + c2 * b[0][1])
    else:
        e = t(b[0][1] + b[1][0])
        k, m = t(ss * d + sc * e), t(sc * d - ss * e)
        off, off_t = t(b[0][1] + m), t(b[1][0] + m)
    out = [[t(b[0][0] - k), off, t(c * b[0][2] - s * b[1][2])],
           [off_t, t(b[1][1] + k), t(s * b[0][2] + c * b[1][2])],
           [t(c * b[2][0] - s * b[2][1]), t(s * b[2][0] + c * b[2][1]), b[2][2]]]
    if symmetric:
        out[1][0], out[2][0], out[2][1] = out[0][1], out[0][2], out[1][2]
    return out


def rotate_z(t: Tape, X: Articulated, c, s) -> Articulated:
    """``X`` in axes turned by ``Rz`` (cosine ``c``, sine ``s``), block by block."""
    ss, sc = snap(t(s * s), PRODUCT_ROUND_OFF), snap(t(s * c), PRODUCT_ROUND_OFF)
    return Articulated(_rotate_z_block(t, X.A, c, s, ss, sc, True), _rotate_z_block(t, X.B, c, s, ss, sc, False),
                       _rotate_z_block(t, X.C, c, s, ss, sc, True))


def rotate(t: Tape, X: Articulated, R: sp.Matrix) -> Articulated:
    """``X`` in axes rotated by ``R``: each block ``R b R^T``."""
    if R == sp.eye(3):
        return X
    if R[2, 2] == 1 and R[0, 2] == 0 and R[1, 2] == 0 and R[2, 0] == 0 and R[2, 1] == 0:
        return rotate_z(t, X, R[0, 0], R[1, 0])
    Rl, Rt = R.tolist(), R.T.tolist()
    return Articulated(*(_record(t, _mul(_record(t, _mul(Rl, b)), Rt), sym)
                         for b, sym in ((X.A, True), (X.B, False), (X.C, True))))


def translate(t: Tape, X: Articulated, p) -> Articulated:
    """``X`` about a point at ``-p`` (as :func:`fmugen.derive.spatial.translate`): with ``P = [p]x``,
    ``W = P C``: ``A - B P - (B P)^T - W P``, ``B + W``, ``C`` (the diagonal of ``B P + (B P)^T`` as
    ``B (2 P)``, one multiplication less where ``p`` is a number)."""
    if all(v == 0 for v in p):
        return X
    P = _skew(p)
    W = _record(t, _mul(P, X.C))
    BP = _mul(X.B, P)
    BP2 = _mul(X.B, [[2 * x for x in row] for row in P])  # the diagonal's 2 (B P)_ii, 2 P folded
    BP = [[BP2[i][j] if i == j else t(BP[i][j]) for j in range(3)] for i in range(3)]
    WP = _mul(W, P)
    A = [[X.A[i][j] - (BP[i][i] if i == j else BP[i][j] + BP[j][i]) - WP[i][j] for j in range(3)] for i in range(3)]
    return Articulated(_record(t, A, True), _record(t, [[X.B[i][j] + W[i][j] for j in range(3)] for i in range(3)]),
                       X.C)


def carried_up(m: JointMap, X: Articulated) -> Articulated:
    """An articulated inertia from a joint's frame into its parent's (as ``JointMap.inertia_up``)."""
    t = m.t
    X = rotate_z(t, X, m.c, m.s) if m.revolute else translate(t, X, [0, 0, m.x])
    return translate(t, rotate(t, X, m.E), m.r)


@dataclass(frozen=True)
class ArticulatedBody:
    """Forward dynamics as tape expressions.

    Attributes
    ----------
    qdd
        n x 1: the accelerations, per coordinate.
    pivots
        The ``D_i`` per coordinate: all positive if and only if M is positive definite.
    base, base_pivots
        A floating base's acceleration ``(alpha, a)`` in its frame (the derivative of its
        velocity there) and the pivots of its articulated inertia; ``None`` and ``()`` else.
    """

    qdd: sp.Matrix
    pivots: tuple[sp.Expr, ...]
    base: Spatial | None = None
    base_pivots: tuple[sp.Expr, ...] = ()


def _scaled(v: Spatial, k) -> Spatial:
    return [x * k for x in v[0]], [x * k for x in v[1]]


def _plus(t: Tape, a: Spatial, b: Spatial) -> Spatial:
    return t.vector(add(a[0], b[0])), t.vector(add(a[1], b[1]))


@dataclass(frozen=True)
class FloatingRoot:
    """A base that moves freely, as the root of the recursion (Pinocchio's free-flyer).

    Attributes
    ----------
    body
        Its inertia, in its frame.
    a0
        Its accelerations at zero generalized acceleration, ``(alpha, acc, U)`` in its frame
        (as :func:`~fmugen.derive.newton_euler.accelerations` takes them, gravity in ``acc``).
    tau
        The generalized force on it, ``(moment, force)`` in its frame.
    omega
        Its angular velocity, in its frame.
    """

    body: Inertia
    a0: tuple
    tau: Spatial
    omega: list


def articulated_body(tree, tau, armature, root: FloatingRoot | None = None) -> ArticulatedBody:
    """Record the articulated-body algorithm on ``tree``'s tape.

    Parameters
    ----------
    tree
        The recursions' tree (``joints``, ``maps``, ``bodies``, ``xd``, velocities ``v``, axis
        rates ``sdot`` and momenta ``h`` already recorded, ``gravity``).
    tau
        The generalized force on each coordinate (n expressions).
    armature
        The rotor inertia added to each coordinate's pivot (n expressions, 0 where there is none).
    root
        A floating base (then :attr:`ArticulatedBody.base` is its acceleration), or ``None``.
    """
    options = choices(tree.joints)  # joint frames slid along their axes: the shortest recursion
    if len(options) == 1:
        return _recorded(tree, slid(tree, options[0]), tau, armature, root)
    trials = []  # each choice recorded on a copy of the tape; the shortest copy is kept
    for delta in options:
        trial = on_tape(tree, tree.t.copy())
        result = _recorded(trial, slid(trial, delta), tau, armature, root)
        ops = trial.t.operations(list(result.qdd), True)
        trials.append(((ops["adds"] + ops["muls"], sum(1 for d in delta if d != 0)), trial.t, result))
    _, tape, result = min(trials, key=lambda trial: trial[0])  # (ties: the first, no slide)
    tree.t.adopt(tape)
    return result


def _recorded(tree, frames, tau, armature, root: FloatingRoot | None = None) -> ArticulatedBody:
    """The three passes on ``tree``'s tape, in the joint frames of ``frames`` (:class:`Slid` or the tree),
    with the form of the bias forces that costs fewer operations (both are recorded; the passes
    read them alike)."""
    t = tree.t
    a0 = accelerations(t, tree.joints, tree.down, frames, tree.xd, None, tree.gravity,
                       root.a0 if root is not None else None)
    f = cheaper(t, body_forces(t, frames, a0), lambda f: [x for w in f for v in w for x in v], tree.values is None)
    return _passes(tree, frames, f, tau, armature, root)


def solve_positive_definite(t: Tape, A, b: list) -> tuple[list, list]:
    """``x`` with ``A x = b`` for a symmetric positive-definite ``A`` (``A(r, c)`` its entries),
    by ``L D L^T`` without pivoting, recorded on the tape; returns ``x`` and the pivots ``D``."""
    n = len(b)
    L = [[sp.S.Zero] * n for _ in range(n)]
    D, Dinv = [sp.S.Zero] * n, [sp.S.Zero] * n
    for j in range(n):
        LD = [t(L[j][k] * D[k]) for k in range(j)]
        D[j] = t(A(j, j) - sum((LD[k] * L[j][k] for k in range(j)), sp.S.Zero))
        Dinv[j] = t(1 / D[j])
        for i in range(j + 1, n):
            L[i][j] = t((A(i, j) - sum((L[i][k] * LD[k] for k in range(j)), sp.S.Zero)) * Dinv[j])
    y = [sp.S.Zero] * n
    for i in range(n):
        y[i] = t(b[i] - sum((L[i][k] * y[k] for k in range(i)), sp.S.Zero))
    x = [sp.S.Zero] * n
    for i in range(n - 1, -1, -1):
        x[i] = t(y[i] * Dinv[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), sp.S.Zero))
    return x, D


def _passes(tree, frames, f, tau, armature, root: FloatingRoot | None = None) -> ArticulatedBody:
    """The inward and outward passes with the bias forces ``f`` (Newton-Euler's at ``qdd = 0``);
    with a floating ``root``, the roots' articulated inertias and forces are carried into it,
    its acceleration is solved from its 6 x 6 articulated inertia, and the roots start from it."""
    t, joints, n = tree.t, tree.joints, len(tree.joints)
    maps = frames.maps
    S = [_scaled(maps[i].axis, joints[i].multiplier) for i in range(n)]
    IA = [Articulated.rigid(b) for b in frames.bodies]
    pA = list(f)
    U, Dinv, u, D, V = ([None] * n for _ in range(5))
    if root is not None:
        IA_root = Articulated.rigid(root.body)
        alpha, acc, U_root = root.a0
        pA_root = root.body.wrench(t, acc, U_root, (alpha, root.omega))
    for i in tree.up:
        j, k = joints[i], joints[i].coordinate
        X = IA[i].recorded(t)
        U[i] = X.times(t, S[i])
        D[i] = t(sdot(S[i], U[i]) + armature[k])
        Dinv[i] = t(1 / D[i])
        u[i] = t(tau[k] - sdot(S[i], pA[i]))
        if j.parent < 0 and root is None:
            continue
        flat = [*U[i][0], *U[i][1]]
        axis = [r for r in range(6) if [*S[i][0], *S[i][1]][r] != 0]
        free = armature[k] == 0 and len(axis) == 1  # then I^a S = 0: the axis row and column vanish
        # without a rotor, U_axis / D = 1 / n exactly (D = n U_axis)
        UD = [1 / j.multiplier if free and r in axis else t(x * Dinv[i]) for r, x in enumerate(flat)]
        Ia = Articulated.from_entries(
            lambda r, s: sp.S.Zero if free and (r in axis or s in axis) else t(X.entry(r, s) - flat[r] * UD[s]))
        pa = t.vector([pA[i][0][r] + UD[r] * u[i] for r in range(3)]), \
            t.vector([pA[i][1][r] + UD[r + 3] * u[i] for r in range(3)])
        m = maps[i]
        V[i] = m.force_up((UD[:3], UD[3:]))  # X^T U / D: qdd_i from the parent's acceleration
        if j.parent < 0:
            IA_root = IA_root + carried_up(m, Ia)
            pA_root = _plus(t, pA_root, m.force_up(pa))
            continue
        IA[j.parent] = IA[j.parent] + carried_up(m, Ia)
        pA[j.parent] = _plus(t, pA[j.parent], m.force_up(pa))
    rest, base, base_pivots = ([sp.S.Zero] * 3, [sp.S.Zero] * 3), None, ()  # rest: a fixed base
    if root is not None:  # I^A_0 a_0 = tau_0 - p^A_0, the 6 x 6 solve of the free-flyer
        X = IA_root.recorded(t)
        rhs = [t(x - y) for x, y in zip([*root.tau[0], *root.tau[1]], [*pA_root[0], *pA_root[1]])]
        acc, base_pivots = solve_positive_definite(t, X.entry, rhs)
        base = (acc[:3], acc[3:])
    qdd = [sp.S.Zero] * n
    a: list = [None] * n
    for i in tree.down:
        j = joints[i]
        ap = a[j.parent] if j.parent >= 0 else (base if root is not None else None)
        x = t(Dinv[i] * u[i] - (sdot(ap, V[i]) if ap is not None else 0))
        qdd[j.coordinate] = x
        if any(k.parent == i for k in joints):
            if j.parent >= 0:
                ap = maps[i].motion_down(a[j.parent])
            else:
                ap = maps[i].motion_down(base) if base is not None else rest
            a[i] = _plus(t, ap, _scaled(S[i], x))
    pivots = [sp.S.Zero] * n
    for i in range(n):
        pivots[joints[i].coordinate] = D[i]
    return ArticulatedBody(sp.Matrix(qdd), tuple(pivots), base, tuple(base_pivots))


__all__ = ["Articulated", "ArticulatedBody", "FloatingRoot", "articulated_body", "carried_up", "force_input_symbols",
           "representable", "rotate", "rotate_z", "solve_positive_definite", "translate"]
