"""Euler-Lagrange derivation: from a robot model to M, Christoffel-consistent S, c and g.

Input: a :class:`~fmugen.model.Model`. Output: :class:`Dynamics`, the model
``M(q) qdd + S(q, qd) qd + g(q) = u + Q(q, qd)`` on a tape and as SymPy matrices, with T and U.

The definitions: T by moving frames, ``M = d2T/dqd2``, ``g = dU/dq`` and the Christoffel
factorization ``S_kj = sum_i c_kij qd_i``, ``c_kij = 1/2 (dm_kj/dq_i + dm_ki/dq_j - dm_ij/dq_k)``.
A kinematic tree does not build them by differentiating large expressions; it uses

    S = 1/2 (Mdot + Y - Y^T),   Mdot = sum_i dM/dq_i qd_i,   Y = d(M qd)/dq.

Proof: split the Christoffel sum into its three terms.
``sum_i dm_kj/dq_i qd_i = Mdot_kj``; ``sum_i dm_ki/dq_j qd_i = d/dq_j sum_i m_ki qd_i = Y_kj``
(``qd`` does not depend on ``q``); ``sum_i dm_ij/dq_k qd_i = d/dq_k (M qd)_j = Y_jk`` (M is
symmetric). Hence ``S_kj = 1/2 (Mdot_kj + Y_kj - Y_jk)``, and ``S + S^T = Mdot``: ``Mdot - 2 S
= Y^T - Y`` is skew-symmetric. ``M qd`` is the generalized momentum; :mod:`fmugen.derive.recursions`
gets Mdot and Y from the composite-body recursion and the rate of its composite inertias, so
the cost is that of a few extra force vectors carried up the tree (O(n^2) entries, not the
O(n^3) derivatives of the Christoffel symbols). A free Lagrangian model is small: it is
differentiated directly (:func:`christoffel_matrix`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..errors import DerivationError
from ..model import Model, Parameter, acceleration_symbols, coordinate_symbols
from .articulated import force_input_symbols
from .recursions import tree_program
from .tape import Program, Tape


@dataclass(frozen=True)
class Dynamics:
    """The derived model ``M qdd + S qd + g = u + Q``.

    The results live on a tape (:attr:`program`): a straight-line program whose entries the
    code generator prints in order. ``M``, ``S``, ``c``, ``g``, ``T``, ``U`` and ``Q_ext`` are
    the same results as plain SymPy expressions in q, qd and the parameters, expanded from the
    tape the first time they are read.

    Attributes
    ----------
    model
        The model it was derived from.
    q, qd
        Symbols of the generalized coordinates and velocities.
    program
        The tape and the results as expressions of its entries (:class:`~fmugen.derive.tape.Program`).
    Q
        Non-conservative generalized forces besides ``u`` (friction), in q and qd.
    inputs
        Symbols of the external force and moment components (root frame), in FMU order.
    fixed_parameters
        Whether the parameter values are built in as numbers (then :attr:`parameters` is
        empty and the generated code takes no parameters).
    M
        Inertia matrix (symmetric), the Hessian of T in qd.
    S
        Christoffel factorization of the velocity terms, ``S_kj = sum_i c_kij qd_i``.
    c
        Coriolis and centrifugal terms, ``c = S qd``.
    g
        Gravity terms, ``dU/dq``.
    T, U
        Kinetic (links and rotors) and potential energy.
    Q_ext
        Generalized force of the external forces, ``J^T F``, linear in ``inputs``.
    """

    model: Model
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    program: Program
    Q: sp.Matrix
    inputs: tuple[sp.Symbol, ...] = ()
    fixed_parameters: bool = False
    _expanded: dict = field(default_factory=dict, repr=False, compare=False)

    def _get(self, name: str) -> sp.Matrix:
        if name not in self._expanded:
            self._expanded[name] = self.program.expanded(name)
        return self._expanded[name]

    @property
    def M(self) -> sp.Matrix:
        return self._get("M")

    @property
    def S(self) -> sp.Matrix:
        return self._get("S")

    @property
    def c(self) -> sp.Matrix:
        return self._get("c")

    @property
    def g(self) -> sp.Matrix:
        return self._get("g")

    @property
    def T(self) -> sp.Expr:
        return self._get("T")[0]

    @property
    def U(self) -> sp.Expr:
        return self._get("U")[0]

    @property
    def Q_ext(self) -> sp.Matrix:
        return self._get("Q_ext")

    @property
    def name(self) -> str:
        """The model name."""
        return self.model.name

    @property
    def dof(self) -> int:
        """Number of generalized coordinates (of a floating base: the length of q, :attr:`nq`)."""
        return len(self.q)

    @property
    def nq(self) -> int:
        """Length of the configuration q (n, or 7 + n for a floating base)."""
        return len(self.q)

    @property
    def nv(self) -> int:
        """Length of the velocity, acceleration and generalized forces (n, or 6 + n for a floating base)."""
        return len(self.qd)

    @property
    def floating_base(self) -> bool:
        """Whether the root moves freely (Pinocchio's free-flyer coordinates, see :mod:`fmugen.derive.free_flyer`)."""
        return self.model.floating_base is not None

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the generalized coordinates."""
        return self.model.joint_names

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Names of the kinematic frames (links, then force points), in C frame-index order."""
        return tuple(f.name for f in self.program.frames)

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """The tunable parameters, in the order of the C ``p[]`` array (none when fixed)."""
        return () if self.fixed_parameters else self.model.parameters

    @property
    def parameter_symbols(self) -> dict[str, sp.Symbol]:
        """Parameter names mapped to their symbols."""
        return {p.name: p.symbol for p in self.model.parameters}

    @property
    def defaults(self) -> dict[sp.Symbol, float]:
        """Parameter symbols mapped to their default values."""
        return self.model.defaults()


def _lagrangian_terms(model: Model, q: tuple[sp.Symbol, ...], qd: tuple[sp.Symbol, ...]):
    """T, U, M and Q of a free Lagrangian model, checking that T is quadratic in qd."""
    lag = model.lagrangian
    assert lag is not None
    T = lag.kinetic
    M = sp.hessian(T, qd)
    if M.free_symbols & set(qd):
        raise DerivationError(
            f"{model.source}: lagrangian.kinetic: T is not a quadratic form in the velocities "
            "(its second derivatives still depend on them)"
        )
    zero = {v: 0 for v in qd}
    rest = sp.expand(T - (sp.Matrix(qd).T * M * sp.Matrix(qd))[0] / 2)
    if rest != 0:
        linear = [c.name + "_dot" for c, v in zip(model.coordinates, qd) if sp.diff(T, v).subs(zero) != 0]
        why = (
            f"it has terms linear in {', '.join(linear)}" if linear
            else "it has terms of order zero in the velocities"
        )
        raise DerivationError(
            f"{model.source}: lagrangian.kinetic: T is not a quadratic form in the velocities ({why})"
        )
    return T, lag.potential, M, lag.forces


def christoffel_matrix(M: sp.Matrix, q: tuple[sp.Symbol, ...], qd: tuple[sp.Symbol, ...]) -> sp.Matrix:
    """The factorization ``S_kj = sum_i c_kij qd_i`` with the Christoffel symbols of the first kind.

    ``c_kij = 1/2 (dm_kj/dq_i + dm_ki/dq_j - dm_ij/dq_k)``; with this S, ``Mdot - 2 S`` is
    skew-symmetric. Each derivative ``dm_ab/dq_i`` is taken once (M is symmetric).
    """
    n = len(q)
    dM: dict[tuple[int, int, int], sp.Expr] = {}

    def dm(a: int, b: int, i: int) -> sp.Expr:
        key = (min(a, b), max(a, b), i)
        if key not in dM:
            dM[key] = sp.diff(M[key[0], key[1]], q[i])
        return dM[key]

    S = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            total = sp.Integer(0)
            for i in range(n):
                cijk = dm(k, j, i) + dm(k, i, j) - dm(i, j, k)
                if cijk != 0:
                    total += cijk * qd[i]
            S[k, j] = total / 2
    return S


def parameter_values(model: Model) -> dict[sp.Symbol, sp.Expr]:
    """The default parameter values as SymPy numbers (integers where they are integral)."""
    return {p.symbol: sp.Integer(int(p.value)) if float(p.value).is_integer() else sp.Float(p.value)
            for p in model.parameters}


def _lagrangian_program(model: Model, q, qd, values) -> tuple[Program, sp.Matrix]:
    T, U, M, Q = _lagrangian_terms(model, q, qd)
    if values:
        T, U, M, Q = T.xreplace(values), U.xreplace(values), M.xreplace(values), Q.xreplace(values)
    n = len(q)
    qdd = acceleration_symbols(n)
    S = christoffel_matrix(M, q, qd)
    c = S * sp.Matrix(qd)
    g = sp.Matrix([sp.diff(U, qi) for qi in q])
    outputs = {"M": M, "S": S, "c": c, "g": g, "tau": M * sp.Matrix(qdd) + c + g, "cg": c + g,
               "Q_ext": sp.zeros(n, 1), "T": sp.Matrix([T]), "U": sp.Matrix([U])}
    # q, qd, qdd and the inputs vary: an entry recorded later (the derivatives) that reads them
    # is not parameter-only
    varying = (*q, *qd, *qdd, *force_input_symbols(n))
    return Program(Tape(varying), outputs, qdd, ()), Q


def _friction(model: Model, qd, values, guarded: bool = False) -> sp.Matrix:
    """The friction's generalized force; ``guarded``: a tunable Coulomb level ``F_c`` as
    ``Piecewise((0, Eq(F_c, 0)), (F_c tanh(qd / v_c), True))``, so that the generated code skips
    the tanh where the level is zero at run time (the form the tape records for the C code)."""
    Q = sp.zeros(model.dof, 1)
    for i, drive in enumerate(model.drives):
        Q[i] = -(drive.viscous + drive.gear_ratio**2 * drive.motor_viscous) * qd[i]
        if drive.coulomb != 0:
            term = drive.coulomb * sp.tanh(qd[i] / drive.coulomb_velocity)
            tunable = guarded and not (drive.coulomb.xreplace(values) if values else drive.coulomb).is_number
            Q[i] -= sp.Piecewise((0, sp.Eq(drive.coulomb, 0)), (term, True)) if tunable else term
    return Q.xreplace(values) if values else Q


def derive(model: Model, fixed_parameters: bool = False) -> Dynamics:
    """Derive the Euler-Lagrange equations of a model.

    A kinematic tree is derived by the recursions of :mod:`fmugen.derive.recursions`, recorded on a
    tape (no ``sympy.diff`` of large expressions, no ``simplify``); a free Lagrangian by
    differentiating T and U.

    Parameters
    ----------
    model
        A model from :func:`fmugen.load_model`.
    fixed_parameters
        Build the parameters' default values in as numbers: the expressions fold and the
        generated code has no tunable parameters (for embedded targets that never tune).

    Returns
    -------
    Dynamics
        The tape and M, S, c, g, Q, T, U (SymPy, expanded from the tape when first read).
    """
    q, qd = coordinate_symbols(model.dof)
    values = parameter_values(model) if fixed_parameters else None
    if model.floating_base is not None:
        from .free_flyer import NV_BASE, free_flyer_program

        q, qd = coordinate_symbols(model.nq)[0], coordinate_symbols(model.nv)[1]
        base = sp.zeros(NV_BASE, 1)
        Q = base.col_join(_friction(model, qd[NV_BASE:], values))
        guarded = base.col_join(_friction(model, qd[NV_BASE:], values, guarded=True))
        program = free_flyer_program(model, q, qd, values, guarded)
    elif model.lagrangian is not None:
        program, Q = _lagrangian_program(model, q, qd, values)
    else:
        Q = _friction(model, qd, values)
        program = tree_program(model, q, qd, values, _friction(model, qd, values, guarded=True))
    allowed = set(q) | set(qd) | set(program.qdd) | ({p.symbol for p in model.parameters} if not values else set())
    # (inverse dynamics is made of what M, g, T and U are made of; it is recorded when first read)
    checks = [("M", "M"), ("g", "g"), ("T", "T"), ("U", "U"), ("Q_ext", "J^T F")]
    for name, label in checks:
        extra = sorted(str(s) for s in program.free_symbols(name) - allowed - set(program.inputs))
        if extra:
            raise DerivationError(f"{model.source}: {label} uses undeclared symbols {extra}")
    extra = sorted(str(s) for s in Q.free_symbols - allowed)
    if extra:
        raise DerivationError(f"{model.source}: Q uses undeclared symbols {extra}")
    if model.contacts:
        from .contact import add_contacts

        add_contacts(model, program, qd, values)
    return Dynamics(model, q, qd, program, Q, program.inputs, fixed_parameters)
