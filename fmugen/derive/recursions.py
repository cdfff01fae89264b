"""The recursions of a kinematic tree, recorded on a tape: M, S, c, g, inverse dynamics, T, U, J^T F.

Input: a :class:`~fmugen.model.Model` with links. Output: a :class:`~fmugen.derive.tape.Program`,
the tape and every result as an expression of its entries, per generalized coordinate.

Each joint ``j`` has the motion axis ``s_j`` (constant in its joint frame), the velocity
``v_j = X_j v_p + s_j xd_j``, the composite inertia ``Ic_j`` of its subtree and the composite
momentum ``hc_j``. With ``F_j = Ic_j s_j`` and the hat ``^(k)`` for a force vector carried up
into the frame of an ancestor ``k``:

* ``M_jk = s_k . F_j^(k)`` for ``k`` on the path from ``j`` to the root (zero off the path): the
  Hessian of ``T = 1/2 sum_i v_i . I_i v_i`` in qd, summed over subtrees (composite bodies).
* ``S`` from ``S = 1/2 (Mdot + Y - Y^T)``, ``Y = d(M qd)/dq`` (see :mod:`fmugen.derive.lagrange` for
  why this is the Christoffel factorization), with ``Sdot_k = v_k x s_k``,
  ``D_j = Fdot_j + v_j x* F_j`` (the rate of ``F_j`` seen from the ground) and
  ``K_j = s_j x* hc_j + Ic_j Sdot_j``. For ``k`` an ancestor of ``j`` (or ``j``), with the
  momentum ``p_j = s_j . hc_j``:

  - ``Y_jk = F_j . Sdot_k``: turning joint k turns the axis of j and j's subtree with their
    velocities relative to k, which leaves ``p_j`` alone; only ``v_k`` does not turn with them,
    so ``Y_jk = -s_j . Ic_j (s_k x v_k)``;
  - ``Y_kj = s_k . K_j^(k)``: turning joint j leaves the axis of k, turns the momenta of j's
    subtree (``s_j x* hc_j``) and changes their velocities by ``s_j x (v_i - v_j)``;
  - ``Mdot_jk = d/dt (s_k . F_j) = F_j . Sdot_k + s_k . D_j^(k)``;

  hence ``S_jk = F_j^(k) . Sdot_k + 1/2 s_k . (D_j - K_j)^(k)``, ``S_kj = 1/2 s_k . (D_j + K_j)^(k)``
  and on the diagonal ``S_jj = 1/2 Mdot_jj = 1/2 s_j . Fdot_j``. The pairings do not depend on
  the frame, so each is evaluated in the frame of k. ``Fdot_j`` is the derivative of
  ``Ic_j s_j`` along the motion, carried through the same composite recursion (forward-mode
  differentiation of the inertia recursion: :meth:`~fmugen.derive.spatial.JointMap.inertia_rate`).
* ``g_j = z . (g^(j) x h_j)`` (revolute) with the first moment ``h_j`` of ``Ic_j``, the
  derivative of ``U = -g . (first moment of the tree)``.
* inverse dynamics and ``c`` by Newton-Euler (equal to ``M qdd + S qd + g``).

The bodies are regrouped first (:mod:`fmugen.derive.regroup`): the parts of a body its joint
cannot move are carried to the parent or, at the base, dropped, which leaves every result above
unchanged and shortens them; U gets the dropped part's constant back, so it stays exact. (The
regressor records the recursions again with the links' own bodies.)

A coordinate may drive several joints (mimic joints, ``x_j = n_j q_c + o_j``): the results
per joint are contracted with the multipliers, ``M_q = N^T M_x N`` and likewise S, g, tau.
"""
from __future__ import annotations

import sympy as sp

from ..model import Body, Frame, Model, acceleration_symbols
from .articulated import articulated_body, force_input_symbols, representable
from .joints import joint_tree, snapped
from .newton_euler import accelerations, body_forces, cheaper
from .regroup import regroup
from .rnea_derivatives import position_derivatives
from .spatial import Inertia, JointMap, Spatial, ZERO3, add, cross, cross_force, cross_motion, dot, matvec, record_body, sdot
from .tape import DeferredOutputs, Program, Tape
from .tree_results import external_forces, kinematic_frames, kinetic_gradient, kinetic_second_derivatives


def _sum(t: Tape, a: Spatial, b: Spatial, sign: int = 1) -> Spatial:
    return t.vector([x + sign * y for x, y in zip(a[0], b[0])]), t.vector([x + sign * y for x, y in zip(a[1], b[1])])


def _scale_inertia(b: Inertia, k: sp.Expr) -> Inertia:
    return Inertia(b.m * k, [x * k for x in b.h], tuple(x * k for x in b.I))


def _body(b: Inertia) -> Body:
    """A recorded inertia as a :class:`~fmugen.model.Body` (whose entries are its tape symbols)."""
    return Body(b.m, sp.Matrix(b.h), b.matrix())


def _zero() -> Spatial:
    return list(ZERO3), list(ZERO3)


class _Tree:
    """The joints of a model on one tape, and the recursions over them (per joint, not per coordinate)."""

    def __init__(self, model: Model, q, qd, qdd, values: dict | None, force_symbols: list,
                 regrouped: bool = False, varying: tuple = (), tape: Tape | None = None,
                 bodies: list[Inertia] | None = None) -> None:
        self.model, self.values, self.q = model, values, q
        self.joints = joint_tree(model, values)
        # (a given tape and bodies: the regressor's, the bodies' parameters as symbols)
        self.t = t = tape if tape is not None else Tape([*q, *qd, *qdd, *force_symbols,
                                                          *force_input_symbols(len(q)), *varying])
        #: the velocity of the base (the joints' parent -1) in its frame: zero unless it floats
        self.base_velocity: Spatial = _zero()
        self.gravity = [self.sub(v) for v in model.gravity]
        self.maps = [JointMap(t, j, q[j.coordinate]) for j in self.joints]
        self.xd = [t(j.multiplier * qd[j.coordinate]) for j in self.joints]
        self.xdd = [t(j.multiplier * qdd[j.coordinate]) for j in self.joints]
        # the regrouped bodies (same dynamics, fewer parameters) or the links' own (the regressor's)
        # (the links' bodies recorded first, from their parts where that is shorter, and each
        # parent's sum recorded as it grows: short, shared parameter-only entries)
        own = list(bodies) if bodies is not None else [record_body(t, j.body) for j in self.joints]
        grouped = regroup(self.joints, self.gravity, [_body(b) for b in own], t) if regrouped else None
        self.bodies = [record_body(t, b) for b in grouped.bodies] if grouped else own
        self.dropped = list(grouped.dropped) if grouped else list(ZERO3)  # first moment dropped at the base
        self.down = range(len(self.joints))  # parents before children
        self.up = range(len(self.joints) - 1, -1, -1)

    def sub(self, e) -> sp.Expr:
        """A model expression with the fixed parameter values put in (if any)."""
        e = sp.sympify(e)
        return e.xreplace(self.values) if self.values else e

    def composites(self) -> None:
        """Composite inertias ``Ic`` of the subtrees and their rates ``Ic_rate`` along the motion."""
        t, n = self.t, len(self.joints)
        self.Ic: list[Inertia] = [Inertia.zero()] * n
        self.Ic_rate: list[Inertia] = [Inertia.zero()] * n
        carried, carried_rate = [Inertia.zero()] * n, [Inertia.zero()] * n
        for i in self.up:
            self.Ic[i] = (self.bodies[i] + carried[i]).recorded(t)
            self.Ic_rate[i] = carried_rate[i].recorded(t)
            p, m = self.joints[i].parent, self.maps[i]
            if p >= 0:
                carried[p] = carried[p] + m.inertia_up(self.Ic[i])
                carried_rate[p] = carried_rate[p] + self.rate_up(i)

    def rate_up(self, i: int) -> Inertia:
        """The rate of ``Ic_i`` along the motion, carried into the parent's frame (its own
        joint's motion included): what joint ``i`` adds to its parent's ``Ic_rate``."""
        m = self.maps[i]
        return m.inertia_up((self.Ic_rate[i] + _scale_inertia(m.inertia_rate(self.Ic[i]), self.xd[i])).recorded(self.t))

    def velocities(self) -> None:
        """Velocities ``v``, axis rates ``Sdot = v x s``, momenta ``h`` and composite momenta ``hc``."""
        t, n = self.t, len(self.joints)
        self.v: list[Spatial] = [_zero()] * n
        for i in self.down:
            p, m = self.joints[i].parent, self.maps[i]
            w, u = m.motion_down(self.v[p] if p >= 0 else self.base_velocity)
            s = m.axis
            self.v[i] = t.vector(add(w, [a * self.xd[i] for a in s[0]])), t.vector(add(u, [a * self.xd[i] for a in s[1]]))
        self.sdot = [tuple(t.vector(x) for x in cross_motion(self.v[i], self.maps[i].axis)) for i in range(n)]
        self.h = [self.bodies[i].times(t, self.v[i]) for i in range(n)]
        self.hc: list[Spatial] = [_zero()] * n
        carried = [_zero()] * n
        for i in self.up:
            self.hc[i] = _sum(t, self.h[i], carried[i])
            p = self.joints[i].parent
            if p >= 0:
                carried[p] = _sum(t, carried[p], self.maps[i].force_up(self.hc[i]))

    def mass_matrix(self) -> dict:
        """``M`` per joint pair along each path to the root (see the module docstring)."""
        t, Mx = self.t, {}
        for i in self.down:
            F, k = self.Ic[i].times(t, self.maps[i].axis), i
            while True:
                Mx[i, k] = t(sdot(self.maps[k].axis, F))
                parent = self.joints[k].parent
                if parent < 0:
                    break
                F, k = self.maps[k].force_up(F), parent
        return Mx

    def coriolis_matrix(self, at_base: list | None = None) -> dict:
        """``S`` per joint pair along each path to the root (see the module docstring; the
        ``F`` carried up are :meth:`mass_matrix`'s, found again on the tape). ``at_base``, if
        given, receives per joint ``(i, F, P, Q)`` carried into the base's frame (a floating
        base's rows and columns of S, :mod:`fmugen.derive.free_flyer`). The carried vectors are
        kept as ``carried[i, k]`` (``k = -1``: in the base's frame) for the derivatives that pair
        them again (:mod:`fmugen.derive.rnea_derivatives`, :func:`~fmugen.derive.tree_results.kinetic_second_derivatives`)."""
        t, Sx, self.carried = self.t, {}, {}
        for i in self.down:
            F, Fdot, P, Q = self.coriolis_vectors(i)
            k = i
            while True:
                self.carried[i, k] = F, P, Q
                sk = self.maps[k].axis
                if k == i:  # s.K = F.Sdot and s.D = s.Fdot - F.Sdot, so S_jj = 1/2 s.Fdot = 1/2 dM_jj/dt
                    Sx[i, i] = t(sdot(sk, Fdot) / 2)
                else:
                    Sx[i, k] = t(sdot(self.sdot[k], F) + sdot(sk, P) / 2)
                    Sx[k, i] = t(sdot(sk, Q) / 2)
                parent = self.joints[k].parent
                if parent < 0:
                    if at_base is not None:
                        self.carried[i, -1] = tuple(self.maps[k].force_up(x) for x in (F, P, Q))
                        at_base.append((i, *self.carried[i, -1]))
                    break
                F, P, Q = (self.maps[k].force_up(x) for x in (F, P, Q))
                k = parent
        self.Sx = Sx
        return Sx

    def coriolis_vectors(self, i: int) -> tuple[Spatial, Spatial, Spatial, Spatial]:
        """``(F, Fdot, P, Q)`` of joint ``i`` in its frame: ``F = Ic s``, its rate ``Fdot`` along
        the motion, ``P = D - K`` and ``Q = D + K`` (see the module docstring)."""
        t, s = self.t, self.maps[i].axis
        F = self.Ic[i].times(t, s)
        Fdot = self.Ic_rate[i].times(t, s)
        D = _sum(t, Fdot, tuple(t.vector(x) for x in cross_force(self.v[i], F)))
        K = _sum(t, tuple(t.vector(x) for x in cross_force(s, self.hc[i])), self.Ic[i].times(t, self.sdot[i]))
        return F, Fdot, _sum(t, D, K, -1), _sum(t, D, K)

    def gravity_and_potential(self) -> tuple[list, sp.Expr]:
        """``g`` per joint from the composite first moments (in the frame before the motion), and U."""
        t, out = self.t, []
        g_after: list[list] = [list(ZERO3)] * len(self.joints)
        for i in self.down:
            j, m = self.joints[i], self.maps[i]
            g_parent = g_after[j.parent] if j.parent >= 0 else self.gravity
            g_after[i] = m.rotate_down(g_parent)
            if m.revolute:
                g = t.vector(matvec(j.fixed.rotation, g_parent, transpose=True))
                hb = m.inertia_before_motion(self.Ic[i]).h  # the rotated first moment, shared with M
                out.append(t(g[0] * hb[1] - g[1] * hb[0]))
            else:
                out.append(t(-self.Ic[i].m * g_after[i][2]))
        U = -sum((dot(self.gravity, self.maps[i].inertia_up(self.Ic[i]).h) for i in self.down
                  if self.joints[i].parent < 0), dot(self.gravity, self.dropped))
        return out, t(U)

    def newton_euler(self, with_qdd: bool, with_gravity: bool) -> list:
        """Generalized forces per joint by Newton-Euler (gravity as a base acceleration): the
        accelerations and body forces of :mod:`fmugen.derive.newton_euler`, carried up the tree."""
        t = self.t
        a = accelerations(t, self.joints, self.down, self, self.xd, self.xdd if with_qdd else None,
                          self.gravity if with_gravity else None)
        # both forms of the body moments (Inertia.wrench), the one with fewer operations kept
        tau, forces = cheaper(t, [self._forces_up(f) for f in body_forces(t, self, a)], lambda c: c[0],
                              self.values is None)
        if with_qdd and with_gravity:  # what the derivatives of inverse dynamics read
            self.inverse_dynamics = a, forces
        return tau

    def _forces_up(self, f: list) -> tuple[list, list]:
        """The generalized forces of the body forces ``f`` and those carried from their
        subtrees, and those forces (each joint's subtree's, in its frame)."""
        t, f = self.t, list(f)
        tau: list = [sp.S.Zero] * len(f)
        for i in self.up:
            tau[i] = t(sdot(self.maps[i].axis, f[i]))
            p = self.joints[i].parent
            if p >= 0:
                f[p] = _sum(t, f[p], self.maps[i].force_up(f[i]))
        return tau, f

    def poses(self) -> None:
        """The pose of every joint frame in the base frame: rotation ``R`` (its columns the joint
        frame's axes, so ``R[:, 2]`` is the joint axis) and origin ``o``, base to tip."""
        t, n = self.t, len(self.joints)
        self.R: list[sp.Matrix] = [sp.eye(3)] * n
        self.o: list[sp.Matrix] = [sp.zeros(3, 1)] * n
        for i in self.down:
            j, m = self.joints[i], self.maps[i]
            Rp, op = (self.R[j.parent], self.o[j.parent]) if j.parent >= 0 else (sp.eye(3), sp.zeros(3, 1))
            R = (Rp * j.fixed.rotation).applyfunc(t)  # the frame before the motion
            o = (op + Rp * j.fixed.translation).applyfunc(t)
            if m.revolute:  # R Rz(x): the first two columns turn, the axis stays
                x_axis, y_axis = R[:, 0], R[:, 1]
                R = sp.Matrix.hstack((m.c * x_axis + m.s * y_axis).applyfunc(t),
                                     (m.c * y_axis - m.s * x_axis).applyfunc(t), R[:, 2])
            else:
                o = (o + R[:, 2] * m.x).applyfunc(t)
            self.R[i], self.o[i] = R, o

    def point(self, link: int, frame) -> tuple[sp.Matrix, sp.Matrix]:
        """Rotation and origin in the base frame of a frame given in a link's frame (-1: the base)."""
        t = self.t
        frame = Frame(frame.rotation.applyfunc(self.sub), frame.translation.applyfunc(self.sub))
        if link < 0:
            return frame.rotation, frame.translation
        local = snapped(self.joints[link].to_link.then(frame))  # in the joint frame
        R, o = self.R[link], self.o[link]
        return (R * local.rotation).applyfunc(t), (o + R * local.translation).applyfunc(t)

    def velocity(self, link: int, frame) -> list:
        """The velocity (base-frame components) of the origin of a frame given in a link's frame
        (-1: the base), from the link's spatial velocity of :meth:`velocities`: ``R_i (u_i + w_i x r)``
        with ``r`` the point in the joint frame (a few entries on top of the recursion's, where a
        Jacobian would take a column per joint on the path and a product with the velocity)."""
        t = self.t
        r = [self.sub(x) for x in frame.translation]
        if link < 0:
            w, u = self.base_velocity
            return t.vector(add(u, cross(w, r)))
        local = snapped(self.joints[link].to_link.then(Frame(sp.eye(3), sp.Matrix(r))))
        w, u = self.v[link]
        return t.vector(matvec(self.R[link], t.vector(add(u, cross(w, list(local.translation))))))

    def frame_velocity(self, name: str) -> list:
        """:meth:`velocity` of the model's kinematic frame ``name``."""
        frame = next(f for f in self.model.kinematic_frames() if f.name == name)
        return self.velocity(frame.link, frame.pose)

    def jacobian(self, link: int, x: sp.Matrix) -> dict[int, tuple[list, list]]:
        """The columns of the Jacobian of a point ``x`` (base frame) fixed to ``link``, per joint
        on its path to the root: angular velocity ``z_j`` (revolute) and the velocity of the point,
        ``z_j x (x - o_j)`` (revolute) or ``z_j`` (prismatic), in base-frame components."""
        t, columns = self.t, {}
        i = link
        while i >= 0:
            z = list(self.R[i][:, 2])
            if self.maps[i].revolute:
                arm = [t(a - b) for a, b in zip(x, self.o[i])]
                columns[i] = (z, t.vector(cross(z, arm)))
            else:
                columns[i] = (list(ZERO3), z)
            i = self.joints[i].parent
        return columns

    def frames(self) -> list[tuple[str, sp.Matrix, sp.Matrix, dict]]:
        """Every kinematic frame of the model: name, rotation, origin and Jacobian columns."""
        out = []
        for frame in self.model.kinematic_frames():
            R, x = self.point(frame.link, frame.pose)
            out.append((frame.name, R, x, self.jacobian(frame.link, x) if frame.link >= 0 else {}))
        return out


def tree_program(model: Model, q, qd, values: dict | None = None, friction: sp.Matrix | None = None) -> Program:
    """Record every result of a kinematic-tree model on one tape.

    Parameters
    ----------
    model
        A model with links.
    q, qd
        The coordinate and velocity symbols.
    values
        Numbers for the parameter symbols (fixed-parameter mode), or ``None``.
    friction
        The friction's generalized force ``Q(q, qd)`` (n x 1, the output ``Q``: the form the
        generated code evaluates), for forward dynamics by the articulated-body algorithm
        (outputs ``qdd`` and ``pivots``, recorded last, when no coordinate drives several
        joints); ``None``: zero.
    """
    n = len(q)
    qdd = acceleration_symbols(n)
    force_symbols = []
    for force in model.forces:
        force_symbols += [sp.Symbol(f"F_{force.name}_{i}") for i in (1, 2, 3)]
        if force.moment:
            force_symbols += [sp.Symbol(f"M_{force.name}_{i}") for i in (1, 2, 3)]
    tree = _Tree(model, q, qd, qdd, values, force_symbols, regrouped=True)
    t, joints = tree.t, tree.joints
    tree.composites()
    tree.velocities()
    Mx = tree.mass_matrix()
    g_x, U = tree.gravity_and_potential()
    tree.poses()  # recorded after the dynamics, whose entries keep their numbers
    per_joint = {"g": g_x, "Q_ext": external_forces(tree, force_symbols)}
    T = t(sum((sdot(tree.v[i], tree.h[i]) for i in tree.down), sp.S.Zero) / 2)

    # joints -> coordinates (M_q = N^T M_x N with the multipliers N), then the rotors
    mult = [j.multiplier for j in joints]
    rotors = [tree.sub(d.gear_ratio) ** 2 * tree.sub(d.motor_inertia) for d in model.drives]
    rotors = [t(r) for r in rotors] + [sp.S.Zero] * (n - len(rotors))

    def coordinates(per: dict[str, list]) -> dict[str, sp.Matrix]:
        vecs = {name: sp.zeros(n, 1) for name in per}
        for i, j in enumerate(joints):
            for name, values_ in per.items():
                vecs[name][j.coordinate] += mult[i] * values_[i]
        return vecs

    M = sp.zeros(n, n)
    for (i, k), val in Mx.items():
        a, b = joints[i].coordinate, joints[k].coordinate
        M[a, b] += mult[i] * mult[k] * val
        if i != k:
            M[b, a] += mult[i] * mult[k] * val
    for c, rotor in enumerate(rotors):
        M[c, c] += rotor
        T = T + rotor * qd[c] ** 2 / 2
    outputs = {"M": M.applyfunc(t), "T": sp.Matrix([t(T)]), "U": sp.Matrix([U]),
               **{k: v.applyfunc(t) for k, v in coordinates(per_joint).items()}}
    Q = outputs["Q"] = friction if friction is not None else sp.zeros(n, 1)
    if representable(joints):  # recorded after everything else, whose entries keep their numbers
        tau = [sp.Add(u, Q[k], outputs["Q_ext"][k]) for k, u in enumerate(force_input_symbols(n))]
        aba = articulated_body(tree, tau, rotors)
        outputs["qdd"] = aba.qdd
        outputs["pivots"] = sp.Matrix(aba.pivots)

    def per_coordinate(pairs: dict) -> sp.Matrix:
        """Joint pairs -> coordinates (``N^T X N``), recorded."""
        X = sp.zeros(n, n)
        for (i, k), val in pairs.items():
            X[joints[i].coordinate, joints[k].coordinate] += mult[i] * mult[k] * val
        return X.applyfunc(t)

    def coriolis_and_newton_euler() -> dict[str, sp.Matrix]:
        """S and the Newton-Euler vectors: recorded when first read (an FMU without exact
        derivatives reads neither; they are most of a long chain's derivation)."""
        S = per_coordinate(tree.coriolis_matrix())
        vecs = coordinates({"tau": tree.newton_euler(True, True), "cg": tree.newton_euler(False, True),
                            "c": tree.newton_euler(False, False)})
        for c, rotor in enumerate(rotors):
            vecs["tau"][c] += rotor * qdd[c]
        return {"S": S, **{k: v.applyfunc(t) for k, v in vecs.items()}}

    def kinetic_gradients() -> dict[str, sp.Matrix]:
        """``dT/dq`` and the momentum ``M qd = dT/dqd`` by the velocity recursion (see
        :func:`kinetic_gradient`): recorded when first read, after the first derivatives'
        tangents (the symplectic integrator's second derivatives are their tangents)."""
        T_q, p = kinetic_gradient(tree)
        vecs = coordinates({"T_q": T_q, "p": p})
        for c, rotor in enumerate(rotors):
            vecs["p"][c] += rotor * qd[c]
        return {k: v.applyfunc(t) for k, v in vecs.items()}

    # recorded when first read: d tau / d q of the Newton-Euler vector by the analytical recursion
    # (fmugen/derive/rnea_derivatives.py; the first derivatives'), and Y = d(M qd)/dq with
    # d^2 T/dq^2 (the symplectic integrator's; the rotors' terms do not depend on q), after S
    outputs = DeferredOutputs(outputs, ("S", "tau", "cg", "c"), coriolis_and_newton_euler,
                              later=((("tau_q",), lambda: {"tau_q": per_coordinate(position_derivatives(tree).pairs)}),
                                     (("T_q", "p"), kinetic_gradients),
                                     (("Y", "T_qq"), lambda: dict(zip(("Y", "T_qq"), map(
                                         per_coordinate, kinetic_second_derivatives(tree)))))))
    return Program(t, outputs, qdd, tuple(force_symbols), kinematic_frames(tree, n), tree.frame_velocity)
