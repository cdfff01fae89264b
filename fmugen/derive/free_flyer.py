"""The free-flyer joint at the root: a floating-base tree's results on a tape, in Pinocchio's coordinates.

Input: a :class:`~fmugen.model.Model` whose ``floating_base`` is set. Output: a
:class:`~fmugen.derive.tape.Program` of M, S, g, c, inverse and forward dynamics, T, U and the
frames' world poses and Jacobians, per entry of the velocity ``v``.

The coordinates are Pinocchio's ``JointModelFreeFlyer`` followed by the joints:
``q = (p, x, y, z, w, q_joints)`` with ``p`` the base's origin in the world and the unit
quaternion ``(x, y, z, w)`` of its orientation ``R`` (NQ = 7 + n); ``v = (v_b, omega_b,
qd_joints)``, the velocity of the base's origin and its angular velocity, both in the base
frame (NV = 6 + n); a generalized force has NV entries, the first six the force and then the
moment (about the base's origin) on the base, in the base frame. Accelerations are the
derivative of ``v``. ``R`` is the rotation of the unit quaternion (Eigen's formula, as
Pinocchio's); the quaternion is not normalised here.

Everything is computed in the base frame, where the joints' recursions of
:mod:`fmugen.derive.recursions` run unchanged with the base's velocity at their root and the
gravity ``g_b = R^T g`` (the model's gravity is in the world frame):

* M: the joints' block is the fixed base's; the base column of joint ``j`` is ``F_j = Ic_j s_j``
  carried into the base frame, and the base's block is the inertia of the whole robot there
  (composite, ``(m, h, I)``: ``[[m 1, -[h]x], [[h]x, I]]`` in the order linear, angular).
* g: the joints' as on a fixed base with ``g_b``; the base's ``(-m g_b, -h x g_b)``.
  ``U = -m g . p - g_b . h`` with the whole robot's mass ``m`` and first moment ``h``.
* inverse dynamics, c, c + g: Newton-Euler from the base's classical accelerations
  ``alpha = omega_b'``, ``a = v_b' + omega_b x v_b - g_b``; the base's entries are the wrench
  of the base's body plus the roots' forces carried into the base frame.
* S: the fixed base's recursion (:mod:`fmugen.derive.recursions`: ``S_jk = F_j . Sdot_k + 1/2
  s_k . (D_j - K_j)``, ``S_kj = 1/2 s_k . (D_j + K_j)`` along each path) with the base's velocity
  at its root, and the base as a joint of six axes ``e`` fixed in the base frame
  (``Sdot_e = V_b x e``): its rows and columns are those formulas with ``k = e``, the vectors
  carried into the base frame, and its 6 x 6 block is ``1/2 e_r . (D_c + K_c)`` with the whole
  robot's inertia (``F_c = Ic e_c``, ``Fdot_c`` from the rate of ``Ic`` in the base frame) and
  momentum (``hc``). Those formulas are the vector form of ``S = sum_b J_b^T (I_b Jdot_b + B_b
  J_b)`` over the bodies, ``B_b m = 1/2 (v x* I m - I (v x m) + m x* I v)`` (Pinocchio's
  ``computeCoriolisMatrix``, which it equals): ``S v = c`` and ``Mdot = S + S^T``, with ``Mdot``
  the derivative of ``M`` along ``qdot = configuration_rate(q, v)`` (M depends on the joints'
  positions alone). The fixed base's Christoffel factorization needs ``v = qdot``, and here
  ``v`` is a quasi-velocity; of the many ``S`` with both properties this is Pinocchio's, so a
  controller written against either gets the same matrix.
* forward dynamics: the articulated-body algorithm with the base as its root (a 6 x 6 solve,
  :class:`~fmugen.derive.articulated.FloatingRoot`).
* centre of mass and centroidal momentum: ``c = p + R h / m``; the base rows of ``M v`` are the
  whole robot's momentum in the base frame, linear ``L`` and angular ``K`` about the base's
  origin (``dT/dv``; the rotors spin with their joints only and add nothing there), so the
  momentum about the centre of mass is ``(R L, R (K - h / m x L))`` in world axes, as
  Pinocchio's ``computeCentroidalMomentum``.
* frames: the base-frame pose ``(R_l, x_l)`` and Jacobian of the fixed-base recursions, moved
  into the world: ``(R R_l, p + R x_l)``; the joints' columns turn by ``R``, the base's linear
  velocity ``e_k`` moves every point by ``R e_k`` and its angular velocity ``e_k`` turns the
  frame by ``R e_k`` and moves its origin by ``R (e_k x x_l)``. The external forces are inputs in
  the world frame.

The bodies are not regrouped (the regrouping of :mod:`fmugen.derive.regroup` drops at a root
what a fixed base cannot move; a floating base would have to take it instead).
"""
from __future__ import annotations

import sympy as sp

from ..model import Body, Frame, Model, acceleration_symbols
from .articulated import FloatingRoot, articulated_body, force_input_symbols, representable
from .newton_euler import accelerations, body_forces, cheaper
from .recursions import _Tree, force_inputs
from .rnea_derivatives import position_derivatives
from .spatial import Inertia, ZERO3, add, cross, cross_force, cross_motion, dot, matvec, record_body, sdot, spin
from .tape import DeferredOutputs, KinematicFrame, Program, Tape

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


def _base_axes() -> list:
    """The free-flyer's six motion axes in the base frame, in the order of ``v`` (linear x y z,
    then angular x y z), as spatial motion vectors ``(angular, linear)``."""
    unit = [[sp.S.One if r == k else sp.S.Zero for r in range(3)] for k in range(3)]
    return [(list(ZERO3), e) for e in unit] + [(e, list(ZERO3)) for e in unit]


def _skew_rows(h) -> list:
    return [[0, -h[2], h[1]], [h[2], 0, -h[0]], [-h[1], h[0], 0]]


def _substituted(body: Body, sub) -> Body:
    return Body(sub(body.mass), body.first_moment.applyfunc(sub), body.inertia.applyfunc(sub))


class _FreeFlyer:
    """The tree of the joints with the base's motion at its root, and the base's own terms."""

    def __init__(self, model: Model, q, qd, qdd, values, force_symbols: list, tape: Tape | None = None,
                 bodies: tuple[Inertia, list[Inertia]] | None = None) -> None:
        self.model, self.q, self.qd, self.qdd = model, q, qd, qdd
        nv = len(qd)
        self.tree = tree = _Tree(model, q[NQ_BASE:], qd[NV_BASE:], qdd[NV_BASE:], values, force_symbols,
                                 regrouped=False,
                                 varying=(*q[:NQ_BASE], *qd[:NV_BASE], *qdd[:NV_BASE], *force_input_symbols(nv)),
                                 tape=tape, bodies=bodies[1] if bodies is not None else None)
        t = self.t = tree.t
        self.p = list(q[:3])
        self.R = quaternion_rotation(*q[3:7]).applyfunc(t)
        self.gravity_world = list(tree.gravity)
        tree.gravity = t.vector(matvec(self.R, self.gravity_world, transpose=True))  # g_b
        self.v_lin, self.omega = list(qd[0:3]), list(qd[3:6])
        tree.base_velocity = (self.omega, self.v_lin)
        assert model.floating_base is not None
        self.body = bodies[0] if bodies is not None else record_body(t, _substituted(model.floating_base.body, tree.sub))
        self.roots = [i for i, j in enumerate(tree.joints) if j.parent < 0]

    def total_inertia(self) -> Inertia:
        """The whole robot's inertia about the base's origin, in the base frame."""
        tree, total = self.tree, self.body
        for i in self.roots:
            total = total + tree.maps[i].inertia_up(tree.Ic[i])
        return total.recorded(self.t)

    def base_column(self, i: int) -> list:
        """``F_i = Ic_i s_i`` carried into the base frame, as (force, moment): M's base rows of joint i."""
        tree = self.tree
        F, k = tree.Ic[i].times(self.t, tree.maps[i].axis), i
        while True:
            F = tree.maps[k].force_up(F)
            k = tree.joints[k].parent
            if k < 0:
                return [*F[1], *F[0]]

    def root_accelerations(self, with_qdd: bool, with_gravity: bool) -> tuple:
        """The base's ``(alpha, acc, U)`` in its frame (acc: its origin's classical acceleration)."""
        t = self.t
        alpha = list(self.qdd[3:6]) if with_qdd else list(ZERO3)
        acc = cross(self.omega, self.v_lin)
        if with_qdd:
            acc = add(acc, self.qdd[0:3])
        if with_gravity:
            acc = [a - g for a, g in zip(acc, self.tree.gravity)]
        return alpha, t.vector(acc), spin(t, alpha, self.omega)

    def newton_euler(self, with_qdd: bool, with_gravity: bool) -> list:
        """The generalized forces (NV, base first) by Newton-Euler from the base's motion."""
        tree, t = self.tree, self.t
        root = self.root_accelerations(with_qdd, with_gravity)
        a = accelerations(t, tree.joints, tree.down, tree, tree.xd, tree.xdd if with_qdd else None, None, root)
        alpha, acc, U = root
        candidates = [(f, self.body.wrench(t, acc, U, (alpha, self.omega) if euler else None))
                      for euler, f in zip((False, True), body_forces(t, tree, a))]
        tau, forces = cheaper(t, [self._forces_up(f, fb) for f, fb in candidates], lambda c: c[0],
                              tree.values is None)
        if with_qdd and with_gravity:  # what the derivatives of inverse dynamics read
            tree.inverse_dynamics = a, forces
        return tau

    def _forces_up(self, f: list, base: tuple) -> tuple[list, list]:
        """Per velocity entry, the forces ``f`` of the bodies and ``base`` of the base's, carried
        up; and the joints' subtrees' forces (each in its joint's frame)."""
        tree, t, f = self.tree, self.t, list(f)
        tau: list = [sp.S.Zero] * len(f)
        n, F = list(base[0]), list(base[1])
        for i in tree.up:
            tau[i] = t(sdot(tree.maps[i].axis, f[i]))
            p = tree.joints[i].parent
            up = tree.maps[i].force_up(f[i])
            if p >= 0:
                f[p] = (t.vector(add(f[p][0], up[0])), t.vector(add(f[p][1], up[1])))
            else:
                n, F = t.vector(add(n, up[0])), t.vector(add(F, up[1]))
        return [*F, *n, *tau], f

    def coriolis_matrix(self) -> tuple[dict, list, list, list]:
        """S per joint pair (the fixed base's recursion with the base's motion at the root),
        the base's rows ``S_bj`` and columns ``S_jb`` per joint, and its 6 x 6 block (see the
        module docstring; the base's entries in the order of ``v``: linear, then angular)."""
        tree, t = self.tree, self.t
        at_base: list = []
        Sx = tree.coriolis_matrix(at_base)
        V = tree.base_velocity
        axes = _base_axes()
        rates = [tuple(t.vector(x) for x in cross_motion(V, e)) for e in axes]  # Sdot of the base's axes
        rows, columns = {}, {}
        for i, F, P, Q in at_base:
            rows[i] = [t(sdot(e, Q) / 2) for e in axes]
            columns[i] = [t(sdot(r, F) + sdot(e, P) / 2) for e, r in zip(axes, rates)]
        total, rate, hc = self.total_inertia(), Inertia.zero(), self.body.times(t, V)
        for i in self.roots:
            rate = rate + tree.rate_up(i)
            up = tree.maps[i].force_up(tree.hc[i])
            hc = (t.vector(add(hc[0], up[0])), t.vector(add(hc[1], up[1])))
        rate = rate.recorded(t)
        block = [[sp.S.Zero] * NV_BASE for _ in range(NV_BASE)]
        for c, (e, r) in enumerate(zip(axes, rates)):
            F = total.times(t, e)
            D = [add(a, b) for a, b in zip(rate.times(t, e), cross_force(V, F))]
            K = [add(a, b) for a, b in zip(cross_force(e, hc), total.times(t, r))]
            Q = tuple(t.vector(add(a, b)) for a, b in zip(D, K))
            for k, f in enumerate(axes):
                block[k][c] = t(sdot(f, Q) / 2)
        return Sx, rows, columns, block

    def world_frames(self) -> list[tuple[str, sp.Matrix, sp.Matrix, list, dict]]:
        """Every kinematic frame: name, world rotation and origin, its Jacobian's six base columns
        ``[(angular, linear), ...]`` and its joints' columns ``{joint: (angular, linear)}``."""
        t, R = self.t, self.R
        out = []
        for name, Rl, xl, columns in self.tree.frames():
            Rw = (R * Rl).applyfunc(t)
            xw = [t(a + b) for a, b in zip(self.p, matvec(R, list(xl)))]
            cols = [(list(ZERO3), list(R[:, k])) for k in range(3)]
            for k in range(3):
                e = [sp.S.One if r == k else sp.S.Zero for r in range(3)]
                cols.append((list(R[:, k]), t.vector(matvec(R, cross(e, list(xl))))))
            joints = {i: (t.vector(matvec(R, w)), t.vector(matvec(R, v))) for i, (w, v) in columns.items()}
            out.append((name, Rw, sp.Matrix(xw), cols, joints))
        return out


def free_flyer_program(model: Model, q, qd, values: dict | None = None, friction: sp.Matrix | None = None) -> Program:
    """Record every result of a floating-base model on one tape (see the module docstring).

    Parameters
    ----------
    model
        A model with links and a floating base.
    q, qd
        The configuration (NQ) and velocity (NV) symbols.
    values
        Numbers for the parameter symbols (fixed-parameter mode), or ``None``.
    friction
        The friction's generalized force (NV x 1; zero on the base), or ``None``: zero.
    """
    nv = len(qd)
    n = nv - NV_BASE
    qdd = acceleration_symbols(nv)
    force_symbols = []
    for force in model.forces:
        force_symbols += [sp.Symbol(f"F_{force.name}_{i}") for i in (1, 2, 3)]
        if force.moment:
            force_symbols += [sp.Symbol(f"M_{force.name}_{i}") for i in (1, 2, 3)]
    ff = _FreeFlyer(model, q, qd, qdd, values, force_symbols)
    tree, t, joints = ff.tree, ff.t, ff.tree.joints
    tree.composites()
    tree.velocities()
    Mx = tree.mass_matrix()
    g_x, _ = tree.gravity_and_potential()
    tree.poses()
    total = ff.total_inertia()
    mult = [j.multiplier for j in joints]
    rotors = [tree.sub(d.gear_ratio) ** 2 * tree.sub(d.motor_inertia) for d in model.drives]
    rotors = [t(r) for r in rotors] + [sp.S.Zero] * (n - len(rotors))

    M = sp.zeros(nv, nv)
    H = _skew_rows(total.h)
    I = total.matrix()
    for a in range(3):
        M[a, a] = total.m
        for b in range(3):
            M[a, 3 + b] = -H[a][b]
            M[3 + a, b] = H[a][b]
            M[3 + a, 3 + b] = I[a, b]
    for i, j in enumerate(joints):
        c = NV_BASE + j.coordinate
        for r, value in enumerate(ff.base_column(i)):
            M[r, c] += mult[i] * value
            M[c, r] += mult[i] * value
    for (i, k), val in Mx.items():
        a, b = NV_BASE + joints[i].coordinate, NV_BASE + joints[k].coordinate
        M[a, b] += mult[i] * mult[k] * val
        if i != k:
            M[b, a] += mult[i] * mult[k] * val
    for c, rotor in enumerate(rotors):
        M[NV_BASE + c, NV_BASE + c] += rotor

    gb = tree.gravity
    g = sp.zeros(nv, 1)
    for a in range(3):
        g[a] = -total.m * gb[a]
    for a, x in enumerate(cross(total.h, gb)):
        g[3 + a] = -x
    for i, j in enumerate(joints):
        g[NV_BASE + j.coordinate] += mult[i] * g_x[i]
    U = t(-total.m * dot(ff.gravity_world, ff.p) - dot(gb, total.h))

    T = sum((sdot(tree.v[i], tree.h[i]) for i in tree.down), sp.S.Zero)
    T = T + sdot(tree.base_velocity, ff.body.times(t, tree.base_velocity))
    T = t(T) / 2 + sum((rotor * qd[NV_BASE + c] ** 2 / 2 for c, rotor in enumerate(rotors)), sp.S.Zero)

    frames = ff.world_frames()
    Q_ext = _external(ff, frames, force_symbols, nv)
    outputs = {"M": M.applyfunc(t), "T": sp.Matrix([t(T)]), "U": sp.Matrix([U]), "g": g.applyfunc(t),
               "Q_ext": Q_ext.applyfunc(t)}
    Q = outputs["Q"] = friction if friction is not None else sp.zeros(nv, 1)
    if representable(joints):
        tau = [sp.Add(u, Q[k], outputs["Q_ext"][k]) for k, u in enumerate(force_input_symbols(nv))]
        alpha, acc, U0 = ff.root_accelerations(False, True)
        root = FloatingRoot(ff.body, (alpha, acc, U0), (tau[3:6], tau[0:3]), ff.omega)
        aba = articulated_body(tree, tau[NV_BASE:], rotors, root)
        outputs["qdd"] = sp.Matrix([*aba.base[1], *aba.base[0], *aba.qdd])
        outputs["pivots"] = sp.Matrix([*aba.base_pivots, *aba.pivots])

    def newton_euler() -> dict[str, sp.Matrix]:
        """Inverse dynamics, c + g and c, recorded when first read."""
        vecs = {}
        for name, with_qdd, with_gravity in (("tau", True, True), ("cg", False, True), ("c", False, False)):
            per = ff.newton_euler(with_qdd, with_gravity)
            vec = sp.zeros(nv, 1)
            vec[:NV_BASE, 0] = sp.Matrix(per[:NV_BASE])
            for i, j in enumerate(joints):
                vec[NV_BASE + j.coordinate] += mult[i] * per[NV_BASE + i]
            if with_qdd:
                for c, rotor in enumerate(rotors):
                    vec[NV_BASE + c] += rotor * qdd[NV_BASE + c]
            vecs[name] = vec.applyfunc(t)
        vecs["S"] = coriolis_matrix()
        return vecs

    def coriolis_matrix() -> sp.Matrix:
        """S (NV x NV), recorded after the Newton-Euler vectors (whose entries keep their numbers)."""
        Sx, rows, columns, block = ff.coriolis_matrix()
        S = sp.zeros(nv, nv)
        S[:NV_BASE, :NV_BASE] = sp.Matrix(block)
        for i, j in enumerate(joints):
            c = NV_BASE + j.coordinate
            for r in range(NV_BASE):
                S[r, c] += mult[i] * rows[i][r]
                S[c, r] += mult[i] * columns[i][r]
        for (i, k), val in Sx.items():
            S[NV_BASE + joints[i].coordinate, NV_BASE + joints[k].coordinate] += mult[i] * mult[k] * val
        return S.applyfunc(t)

    def tau_derivatives() -> dict[str, sp.Matrix]:
        """``d tau / d q`` (tangent space, ``tau_q``; in the NQ entries of q, ``tau_q_configuration``)
        and ``d tau / d v`` (``tau_v``) of the Newton-Euler vector, recorded when first read (by the
        first derivatives), after S. See :func:`_tau_derivatives`."""
        return _tau_derivatives(ff, outputs["M"], outputs["S"], mult)

    outputs.update(_centroidal(ff, total, outputs["M"], qd))
    outputs = DeferredOutputs(outputs, ("tau", "cg", "c", "S"), newton_euler,
                              later=((("tau_q", "tau_q_configuration", "tau_v"), tau_derivatives),))

    def velocity(name: str) -> list:
        """A frame's origin's velocity in the world: the base frame's of the recursions, turned by R."""
        return t.vector(matvec(ff.R, tree.frame_velocity(name)))

    return Program(t, outputs, qdd, tuple(force_symbols), _kinematic_frames(ff, frames, nv), velocity)


def _tau_derivatives(ff: _FreeFlyer, M: sp.Matrix, S: sp.Matrix, mult: list) -> dict[str, sp.Matrix]:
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
    rates = [cross_motion(V, e) for e in _base_axes()]
    rates = sp.Matrix([[*r[1], *r[0]] for r in rates]).T.applyfunc(t)  # column c: V x e_c, in v's order
    Dv = 2 * S
    Dv[:, :NV_BASE] -= M[:, :NV_BASE] * rates
    return {"tau_q": Dq.applyfunc(t), "tau_q_configuration": Dc.applyfunc(t), "tau_v": Dv.applyfunc(t)}


def _centroidal(ff: _FreeFlyer, total: Inertia, M: sp.Matrix, qd) -> dict[str, sp.Matrix]:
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


def regressor_forces(model: Model, q, qd, qdd, values: dict | None, tape: Tape, base: Inertia,
                     bodies: list[Inertia]) -> list:
    """The inverse dynamics (NV, at ``fext = 0``, without rotors and friction) recorded on
    ``tape`` with the given inertias of the base (``base``, in its frame) and of the joints'
    links (in their joint frames): the regressor's, whose inertias are symbols."""
    ff = _FreeFlyer(model, q, qd, qdd, values, [], tape, (base, bodies))
    ff.tree.velocities()
    per = ff.newton_euler(True, True)
    tau = list(per[:NV_BASE]) + [sp.S.Zero] * (len(qd) - NV_BASE)
    for i, j in enumerate(ff.tree.joints):
        tau[NV_BASE + j.coordinate] += j.multiplier * per[NV_BASE + i]
    return [tape(e) for e in tau]


def _external(ff: _FreeFlyer, frames: list, symbols: list, nv: int) -> sp.Matrix:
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


def _kinematic_frames(ff: _FreeFlyer, frames: list, nv: int) -> tuple[KinematicFrame, ...]:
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


__all__ = ["NQ_BASE", "NV_BASE", "free_flyer_program", "quaternion_rotation", "regressor_forces"]
