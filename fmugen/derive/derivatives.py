"""Exact first derivatives of the derived model, recorded on the same tape (forward mode).

Input: :class:`~fmugen.derive.Dynamics`. Output: :class:`Jacobians`: the partial derivatives
of inverse dynamics in q and qd, of ``J^T F`` in the force inputs and of T and U, as tape
expressions; forward dynamics follows from them (``dqdd/dx = -M^-1 dtau/dx`` at fixed qdd).

Each tape entry ``x_k = f_k(x_j, ..., q, qd, ...)`` is a few operations long, so its partial
derivatives ``df_k/dx_j`` are taken once with SymPy and reused for every direction; a direction
``d`` (one coordinate, velocity or input) then costs one pass over the entries it reaches:
``dx_k/dd = sum_j df_k/dx_j dx_j/dd + df_k/dd``, each recorded as a new entry (hash-consed,
so tangents that coincide are shared). This is the chain rule applied to the recorded
recursions, not a finite difference, and it works for the free Lagrangian models too (their
results are plain expressions: the direct partials). For a kinematic tree the velocity Jacobian
takes a shortcut: ``d tau / d qd = 2 S + d f / d qd`` with the Christoffel-consistent S.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import reduce

import sympy as sp

from .articulated import force_input_symbols
from .lagrange import Dynamics
from .tape import Tape, TapeSymbol


def _partial(e: sp.Expr, s: sp.Symbol) -> sp.Expr:
    """``sp.diff(e, s)``, the same expression, for a tape entry's right-hand side: sums and
    products are taken apart here as SymPy's own ``_eval_derivative`` does (term by term, each
    product as SymPy multiplies it), without the ``Derivative`` dispatch that was most of the
    first derivatives' time (bench/RESULTS.md, "Derivatives at scale"); anything else by
    ``sp.diff``."""
    if e == s:
        return sp.S.One
    if s not in e.free_symbols:
        return sp.S.Zero
    if e.is_Add:
        return e.func(*[_partial(a, s) for a in e.args])
    if e.is_Mul:
        args, terms = list(e.args), []
        for i, a in enumerate(args):
            d = _partial(a, s)
            if d:
                terms.append(reduce(lambda x, y: x * y, args[:i] + [d] + args[i + 1:], sp.S.One))
        return sp.Add.fromiter(terms)
    return sp.diff(e, s)


class _Tangents:
    """Forward-mode differentiation on one tape, with each entry's partials taken once."""

    def __init__(self, tape: Tape) -> None:
        self.tape = tape
        self._partials: dict[int, tuple[tuple[sp.Symbol, sp.Expr], ...]] = {}

    def _entry_partials(self, i: int) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
        if i not in self._partials:
            rhs = self.tape.entries[i][1]
            self._partials[i] = tuple((s, _partial(rhs, s)) for s in sorted(rhs.free_symbols, key=str))
        return self._partials[i]

    def derivatives(self, exprs: list[sp.Expr], wrt: sp.Symbol | dict[sp.Symbol, sp.Expr]) -> list[sp.Expr]:
        """``d expr / d wrt`` for each of ``exprs`` (tape expressions), recorded on the tape; ``wrt``
        a symbol, or a direction: the seed tangent of each argument it moves."""
        t = self.tape
        tangent: dict[sp.Symbol, sp.Expr] = dict(wrt) if isinstance(wrt, dict) else {wrt: sp.S.One}
        for i in t.closure(exprs):
            sym = t.entries[i][0]
            terms = [d * tangent[s] for s, d in self._entry_partials(i) if s in tangent]
            if terms:
                value = t(sp.Add(*terms))
                if value != 0:
                    tangent[sym] = value
        out = []
        for e in exprs:
            e = sp.sympify(e)
            terms = [sp.diff(e, s) * tangent[s] for s in sorted(e.free_symbols, key=str) if s in tangent]
            out.append(t(sp.Add(*terms)) if terms else sp.S.Zero)
        return out


@dataclass(frozen=True)
class Jacobians:
    """Partial derivatives of a derived model, as expressions of tape entries.

    Attributes
    ----------
    dtau_dq, dtau_dqd
        ``d tau / d q`` and ``d tau / d qd`` (n x n, row k, column i: ``d tau_k / d x_i``) of the
        inverse dynamics ``tau = M qdd + c + g + f - J^T F`` at fixed qdd and F (a floating base:
        NV rows; NV columns, or NQ in the entries of q, :func:`jacobians`).
    dQe_dF
        ``d (J^T F) / d F`` (n x number of force inputs): the transposed force Jacobians.
    dT_dq, dT_dqd, dU_dq
        Gradients of the kinetic and potential energy (n x 1; in q as many as dtau_dq's columns;
        U with the contacts' elastic energy).
    dQc_dq, dQc_dqd
        ``d (J^T f) / d q`` and ``d / d qd`` of the ground contact forces ``f(q, qd)`` (n rows, as
        many columns as dtau_dq and dtau_dqd; zero without contact points): forward dynamics has
        ``M qdd = rhs + J^T f``, inverse dynamics (as the generated ``inverse_dynamics``) leaves them out.
    """

    dtau_dq: sp.Matrix
    dtau_dqd: sp.Matrix
    dQe_dF: sp.Matrix
    dT_dq: sp.Matrix
    dT_dqd: sp.Matrix
    dU_dq: sp.Matrix
    dQc_dq: sp.Matrix
    dQc_dqd: sp.Matrix


def friction_force(dyn: Dynamics) -> sp.Matrix:
    """The friction's generalized force Q as the generated code evaluates it (a tunable Coulomb
    level guarded, so that the tanh is skipped where the level is zero at run time)."""
    return dyn.program.outputs.get("Q", dyn.Q)


def inverse_dynamics_vector(dyn: Dynamics) -> sp.Matrix:
    """``tau = M qdd + c + g + f - J^T F`` as tape expressions (f = -Q, the friction)."""
    out = dyn.program.outputs
    Qe = out["Q_ext"] if dyn.inputs else sp.zeros(dyn.nv, 1)
    return out["tau"] - friction_force(dyn) - Qe


def forward_dynamics_rhs(dyn: Dynamics) -> sp.Matrix:
    """``u - c - g - f + J^T F``, the right-hand side that ``M qdd`` equals, with ``u`` the
    symbols ``u1..un`` (forward dynamics solves ``M qdd = rhs``)."""
    out = dyn.program.outputs
    u = sp.Matrix(force_input_symbols(dyn.nv))
    Qe = out["Q_ext"] if dyn.inputs else sp.zeros(dyn.nv, 1)
    rhs = u + friction_force(dyn) + Qe - out["cg"]
    return rhs + out["Q_contact"] if "Q_contact" in out else rhs


#: Recording the tangents appends to the derivation's tape: one thread at a time (a library and
#: an FMU of one derivation may be generated in parallel threads).
_RECORDING = threading.Lock()


def jacobians(dyn: Dynamics, configuration: bool = False) -> Jacobians:
    """The exact first derivatives of ``dyn`` (computed once per derivation, then cached).

    A floating base's derivatives in q are taken in the tangent space, as Pinocchio's
    ``computeRNEADerivatives`` and ``computeABADerivatives`` (NV columns: the base's displacement
    in the base frame, :func:`q_directions`), or with ``configuration`` in the NQ entries of q
    themselves (what the FMU, whose states they are, needs). A fixed base's are the same either way.
    """
    key = "jacobians_configuration" if configuration and dyn.floating_base else "jacobians"
    cache = dyn._expanded  # the derivation's own cache of derived results
    with _RECORDING:
        if key not in cache:
            cache[key] = _jacobians(dyn, configuration)
    return cache[key]


def q_directions(dyn: Dynamics, configuration: bool = False) -> list[sp.Symbol | dict[sp.Symbol, sp.Expr]]:
    """The directions of the derivatives in q: each entry of q, or, on a floating base (unless
    ``configuration``), the tangent space's NV: ``d/de f(integrate(q, e))`` at ``e = 0`` for the
    base's six (seeds ``dq/de_k = configuration_rate(q, e_k)``: ``R e_k`` on the position, ``1/2
    quat (x) (e_k, 0)`` on the quaternion), then each joint's coordinate."""
    if not dyn.floating_base or configuration:
        return list(dyn.q)
    from .free_flyer import NQ_BASE, NV_BASE, configuration_rate

    t = dyn.program.tape
    seeds = []
    for k in range(NV_BASE):
        rate = configuration_rate(dyn.q, [1 if j == k else 0 for j in range(dyn.nv)])
        seeds.append({dyn.q[j]: t(rate[j]) for j in range(NQ_BASE) if rate[j] != 0})
    return seeds + list(dyn.q[NQ_BASE:])


def _twice(tape: Tape, e: sp.Expr) -> sp.Expr:
    """``2 e``, the factor folded into ``e``'s own entry when that is a number times a product
    (most Christoffel entries are ``-1/2 x``: then ``2 e`` is ``-x``, not one more multiplication)."""
    sign = 1
    if e.is_Mul and len(e.args) == 2 and e.args[0] is sp.S.NegativeOne:
        sign, e = -1, e.args[1]
    if isinstance(e, TapeSymbol):
        rhs = tape.definition(e)
        if rhs.is_Mul and rhs.args[0].is_Number:
            return sign * 2 * rhs
    return sign * 2 * e


def _jacobians(dyn: Dynamics, configuration: bool) -> Jacobians:
    n = dyn.nv
    t = dyn.program.tape
    tangents = _Tangents(t)
    out = dyn.program.outputs
    T, U = out["T"][0], out["U"][0]
    directions = q_directions(dyn, configuration)
    Qc = list(out["Q_contact"]) if "Q_contact" in out else []
    if "tau_q" in out and dyn.model.lagrangian is None:
        # a tree: the Newton-Euler vector's derivatives by its analytical recursion
        # (fmugen/derive/rnea_derivatives.py, O(1) entries per pair of joints on a path); tangents
        # only of the rest of tau (friction, J^T F), of T, U and of the contact forces
        Qe = out["Q_ext"] if dyn.inputs else sp.zeros(n, 1)
        rest = [-(a + b) for a, b in zip(friction_force(dyn), Qe)]
        ne_q = out["tau_q_configuration" if configuration and dyn.floating_base else "tau_q"]
        cols_q = [tangents.derivatives([*rest, T, U, *Qc], x) for x in directions]
        cols_q = [[t(ne_q[k, i] + col[k]) for k in range(n)] + col[n:] for i, col in enumerate(cols_q)]
        if dyn.floating_base:
            cols_qd = [tangents.derivatives([*rest, T, *Qc], x) for x in dyn.qd]
            cols_qd = [[t(out["tau_v"][k, i] + col[k]) for k in range(n)] + col[n:] for i, col in enumerate(cols_qd)]
        else:
            cols_qd = _velocity_columns(dyn, tangents, T, Qc)
    else:
        tau = list(inverse_dynamics_vector(dyn))
        cols_q = [tangents.derivatives([*tau, T, U, *Qc], x) for x in directions]
        cols_qd = [tangents.derivatives([*tau, T, *Qc], x) for x in dyn.qd]
    Qe = list(out["Q_ext"]) if dyn.inputs else []
    cols_F = [tangents.derivatives(Qe, w) for w in dyn.inputs]
    nd = len(directions)
    return Jacobians(
        dtau_dq=sp.Matrix(n, nd, lambda k, i: cols_q[i][k]),
        dtau_dqd=sp.Matrix(n, n, lambda k, i: cols_qd[i][k]),
        dQe_dF=sp.Matrix(n, len(dyn.inputs), lambda k, j: cols_F[j][k]),
        dT_dq=sp.Matrix([cols_q[i][n] for i in range(nd)]),
        dT_dqd=sp.Matrix([cols_qd[i][n] for i in range(n)]),
        dU_dq=sp.Matrix([cols_q[i][n + 1] for i in range(nd)]),
        dQc_dq=sp.Matrix(n, nd, lambda k, i: cols_q[i][n + 2 + k] if Qc else 0),
        dQc_dqd=sp.Matrix(n, n, lambda k, i: cols_qd[i][n + 1 + k] if Qc else 0),
    )


def _velocity_columns(dyn: Dynamics, tangents: _Tangents, T: sp.Expr, Qc: list) -> list[list]:
    """A fixed tree's ``d tau / d qd`` columns (then ``dT/dqd`` and the contact forces').

    ``tau = M qdd + S qd + g + f - J^T F`` with the Christoffel S, so ``d(S qd)/dqd = 2 S`` (the
    Christoffel symbols are symmetric); only the friction ``f = -Q`` (and T) need tangents in qd.
    (A floating base's S, Pinocchio's Coriolis matrix in the base-frame velocity, is not
    Christoffel's: :func:`fmugen.derive.free_flyer._tau_derivatives` corrects its base columns.)
    """
    n, t = dyn.nv, dyn.program.tape
    S = dyn.program.outputs["S"]
    friction = [-e for e in dyn.Q]
    cols_qd = []
    for i, x in enumerate(dyn.qd):
        d = tangents.derivatives([*friction, T, *Qc], x)
        cols_qd.append([t(_twice(t, S[k, i]) + d[k]) for k in range(n)] + d[n:])
    return cols_qd


def energy_gradients(dyn: Dynamics, J: Jacobians) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """``(dT/dq, dT/dqd = M qd, dU/dq = g)``: a tree's from its velocity recursion (O(n) entries:
    :func:`~fmugen.derive.tree_results.kinetic_gradient`, recorded after ``J``'s tangents), any
    other model's from the tangents in ``J`` (O(n) entries per coordinate)."""
    out = dyn.program.outputs
    if "T_q" in out:  # (U has the contacts' elastic energy too, which g leaves out)
        return out["T_q"], out["p"], J.dU_dq if dyn.model.contacts else out["g"]
    return J.dT_dq, J.dT_dqd, J.dU_dq


@dataclass(frozen=True)
class LagrangianDerivatives:
    """What a Newton step of the variational (discrete Lagrange-d'Alembert) integrator needs.

    Attributes
    ----------
    phi
        ``dL/dq + Q + J^T F`` (n x 1): the generalized force of the Lagrangian and of the
        friction and external forces (the inputs u excluded), at (q, qd).
    dphi_dq, dphi_dqd
        Its Jacobians in q and qd (n x n, row k, column i: ``d phi_k / d x_i``): second
        derivatives of T and U, first of the friction and of ``J^T F``.
    dmom_dq
        ``d (M qd) / d q`` (n x n): the momentum's Jacobian in q (its Jacobian in qd is M).
    """

    phi: sp.Matrix
    dphi_dq: sp.Matrix
    dphi_dqd: sp.Matrix
    dmom_dq: sp.Matrix


def lagrangian_derivatives(dyn: Dynamics) -> LagrangianDerivatives:
    """Second derivatives of the Lagrangian by the tape's forward mode applied to its own first
    derivatives (computed once per derivation, then cached)."""
    if dyn.floating_base:  # (a Newton step in the tangent space: not made)
        from ..errors import DerivationError

        raise DerivationError(f"{dyn.name}: the Lagrangian's second derivatives (the symplectic integrator's) "
                              "are not available for a floating base")
    J = jacobians(dyn)
    cache = dyn._expanded
    with _RECORDING:
        if "lagrangian_derivatives" not in cache:
            n, out = dyn.dof, dyn.program.outputs
            tangents = _Tangents(dyn.program.tape)
            Qe = out["Q_ext"] if dyn.inputs else sp.zeros(n, 1)
            T_q, mom, U_q = energy_gradients(dyn, J)
            mom = list(mom)
            t = dyn.program.tape
            phi = [t(T_q[k] - U_q[k] + friction_force(dyn)[k] + Qe[k]) for k in range(n)]
            if "Y" in out:
                # a tree: Y = d(M qd)/dq and d^2 T/dq^2 from the Coriolis recursion's pairings, and
                # the T part of d phi/d qd is Y's transpose (d^2 T / dq dqd); tangents only of the
                # rest of phi (-U_q = -g, friction, J^T F) in q and of the friction in qd
                Y, H = out["Y"], out["T_qq"]
                rest = [t(-U_q[k] + friction_force(dyn)[k] + Qe[k]) for k in range(n)]
                cols_q = [[t(H[k, i] + d) for k, d in enumerate(tangents.derivatives(rest, x))]
                          + [Y[k, i] for k in range(n)] for i, x in enumerate(dyn.q)]
                friction = list(friction_force(dyn))
                cols_qd = [[t(Y[i, k] + d) for k, d in enumerate(tangents.derivatives(friction, x))]
                           for i, x in enumerate(dyn.qd)]
            else:
                cols_q = [tangents.derivatives([*phi, *mom], x) for x in dyn.q]
                cols_qd = [tangents.derivatives(phi, x) for x in dyn.qd]
            cache["lagrangian_derivatives"] = LagrangianDerivatives(
                phi=sp.Matrix(phi),
                dphi_dq=sp.Matrix(n, n, lambda k, i: cols_q[i][k]),
                dphi_dqd=sp.Matrix(n, n, lambda k, i: cols_qd[i][k]),
                dmom_dq=sp.Matrix(n, n, lambda k, i: cols_q[i][n + k]),
            )
    return cache["lagrangian_derivatives"]


__all__ = ["Jacobians", "LagrangianDerivatives", "energy_gradients", "forward_dynamics_rhs", "friction_force",
           "inverse_dynamics_vector", "jacobians", "lagrangian_derivatives"]
