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

import sympy as sp

from .articulated import force_input_symbols
from .lagrange import Dynamics
from .tape import Tape, TapeSymbol


class _Tangents:
    """Forward-mode differentiation on one tape, with each entry's partials taken once."""

    def __init__(self, tape: Tape) -> None:
        self.tape = tape
        self._partials: dict[int, tuple[tuple[sp.Symbol, sp.Expr], ...]] = {}

    def _entry_partials(self, i: int) -> tuple[tuple[sp.Symbol, sp.Expr], ...]:
        if i not in self._partials:
            rhs = self.tape.entries[i][1]
            self._partials[i] = tuple((s, sp.diff(rhs, s)) for s in sorted(rhs.free_symbols, key=str))
        return self._partials[i]

    def derivatives(self, exprs: list[sp.Expr], wrt: sp.Symbol) -> list[sp.Expr]:
        """``d expr / d wrt`` for each of ``exprs`` (tape expressions), recorded on the tape."""
        t = self.tape
        tangent: dict[sp.Symbol, sp.Expr] = {wrt: sp.S.One}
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
        inverse dynamics ``tau = M qdd + c + g + f - J^T F`` at fixed qdd and F.
    dQe_dF
        ``d (J^T F) / d F`` (n x number of force inputs): the transposed force Jacobians.
    dT_dq, dT_dqd, dU_dq
        Gradients of the kinetic and potential energy (n x 1; U with the contacts' elastic energy).
    dQc_dq, dQc_dqd
        ``d (J^T f) / d q`` and ``d / d qd`` of the ground contact forces ``f(q, qd)`` (n x n; zero
        without contact points): forward dynamics has ``M qdd = rhs + J^T f``, inverse dynamics
        (as the generated ``inverse_dynamics``) leaves them out.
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


def jacobians(dyn: Dynamics) -> Jacobians:
    """The exact first derivatives of ``dyn`` (computed once per derivation, then cached)."""
    cache = dyn._expanded  # the derivation's own cache of derived results
    with _RECORDING:
        if "jacobians" not in cache:
            cache["jacobians"] = _jacobians(dyn)
    return cache["jacobians"]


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


def _jacobians(dyn: Dynamics) -> Jacobians:
    n = dyn.dof
    tangents = _Tangents(dyn.program.tape)
    out = dyn.program.outputs
    tau = list(inverse_dynamics_vector(dyn))
    T, U = out["T"][0], out["U"][0]
    Qc = list(out["Q_contact"]) if "Q_contact" in out else []
    cols_q = [tangents.derivatives([*tau, T, U, *Qc], x) for x in dyn.q]
    if dyn.model.lagrangian is None and dyn.model.links:
        # a kinematic tree: tau = M qdd + S qd + g + f - J^T F with the Christoffel S, so
        # d(S qd)/dqd = 2 S (the Christoffel symbols are symmetric); only the friction f = -Q
        # (and T) need tangents in qd. About half the work of differentiating the recursion.
        t = dyn.program.tape
        S = out["S"]
        friction = [-e for e in dyn.Q]
        cols_qd = []
        for i, x in enumerate(dyn.qd):
            d = tangents.derivatives([*friction, T, *Qc], x)
            cols_qd.append([t(_twice(t, S[k, i]) + d[k]) for k in range(n)] + d[n:])
    else:
        cols_qd = [tangents.derivatives([*tau, T, *Qc], x) for x in dyn.qd]
    Qe = list(out["Q_ext"]) if dyn.inputs else []
    cols_F = [tangents.derivatives(Qe, w) for w in dyn.inputs]
    return Jacobians(
        dtau_dq=sp.Matrix(n, n, lambda k, i: cols_q[i][k]),
        dtau_dqd=sp.Matrix(n, n, lambda k, i: cols_qd[i][k]),
        dQe_dF=sp.Matrix(n, len(dyn.inputs), lambda k, j: cols_F[j][k]),
        dT_dq=sp.Matrix([cols_q[i][n] for i in range(n)]),
        dT_dqd=sp.Matrix([cols_qd[i][n] for i in range(n)]),
        dU_dq=sp.Matrix([cols_q[i][n + 1] for i in range(n)]),
        dQc_dq=sp.Matrix(n, n, lambda k, i: cols_q[i][n + 2 + k] if Qc else 0),
        dQc_dqd=sp.Matrix(n, n, lambda k, i: cols_qd[i][n + 1 + k] if Qc else 0),
    )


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
    J = jacobians(dyn)
    cache = dyn._expanded
    with _RECORDING:
        if "lagrangian_derivatives" not in cache:
            n = dyn.dof
            tangents = _Tangents(dyn.program.tape)
            Qe = dyn.program.outputs["Q_ext"] if dyn.inputs else sp.zeros(n, 1)
            phi = [dyn.program.tape(J.dT_dq[k] - J.dU_dq[k] + friction_force(dyn)[k] + Qe[k]) for k in range(n)]
            mom = list(J.dT_dqd)
            cols_q = [tangents.derivatives([*phi, *mom], x) for x in dyn.q]
            cols_qd = [tangents.derivatives(phi, x) for x in dyn.qd]
            cache["lagrangian_derivatives"] = LagrangianDerivatives(
                phi=sp.Matrix(phi),
                dphi_dq=sp.Matrix(n, n, lambda k, i: cols_q[i][k]),
                dphi_dqd=sp.Matrix(n, n, lambda k, i: cols_qd[i][k]),
                dmom_dq=sp.Matrix(n, n, lambda k, i: cols_q[i][n + k]),
            )
    return cache["lagrangian_derivatives"]


__all__ = ["Jacobians", "LagrangianDerivatives", "forward_dynamics_rhs", "friction_force", "inverse_dynamics_vector",
           "jacobians", "lagrangian_derivatives"]
