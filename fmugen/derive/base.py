"""The base parameters: the linear combinations of the standard parameters the torques can see.

Input: a :class:`~fmugen.derive.regressor.Regressor` and the model's parameter values. Output:
:class:`BaseParameters`: the independent columns of ``Y`` (the base regressor ``Y_b``), and each
base parameter as a SymPy expression in the standard parameters, with ``Y pi = Y_b pi_b``.

Method (numeric rank, exact recovery). *Structure*: ``Y`` is evaluated at random states (the
parameters at their values) and stacked; the columns are taken in the order of ``pi`` (base to
tip, ``XX .. M`` per link, then the drives) and a column is kept when it is not in the span of
the kept ones (Gram-Schmidt, twice, relative tolerance 1e-8). This greedy order reproduces the
regrouping of Gautier and Khalil: what a link's ``YY``, ``MZ``, ``M`` contribute is carried to
the earlier parameters (``XXR_j = XX_j - YY_j``, ``ZZR_{j-1} = ZZ_{j-1} + YY_j + ...``). The
dependent columns' coefficients ``Y_D = Y_I K`` are solved by least squares, which gives each
one's *support* (the kept columns it depends on), also at perturbed parameter values.
*Exact coefficients*: ``Y`` is then evaluated exactly (:mod:`fmugen.derive.exact`) at a few
rational states, as polynomials in the tunable parameters it depends on (``a2``, ``d3``, ...;
the gravity parameters instead vary per state), each dependent column is solved on its support
over the rational functions of those parameters, and the result is checked to be polynomial
and to reproduce the column at every exact state. So ``ZZR_waist`` of the PUMA reads
``... + M_elbow*a2**2 + ...``, valid for any value of ``a2``. Where the dependencies hold only
at the default values, the same is done with the parameters at their values (the shortest
decimals of their doubles: ``0.4318`` is ``2159/5000``), exact at those values. Where neither
works (a rotation by a general angle has float entries whose squares do not add up to exactly
1, so no exact relation holds), the least-squares coefficients stay, made rational when one of
denominator at most 10^4 matches to 1e-10, floats to about 1e-13 otherwise, and
:attr:`BaseParameters.exact` is false. The coefficients are checked once more at fresh states.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from ..errors import DerivationError
from .exact import QQ, Evaluator, NotExact, circle_point, rational
from .regressor import Regressor
from .tape import Tape, TapeSymbol


class _Printer(NumPyPrinter):
    def __init__(self, names: dict) -> None:
        super().__init__({"fully_qualified_modules": True, "strict": True})
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        if isinstance(expr, TapeSymbol):
            return expr.name
        return self._names[expr]


def evaluate(tape: Tape, exprs: list[sp.Expr], values: dict[sp.Symbol, object]) -> list[np.ndarray]:
    """Tape expressions evaluated with numpy (vectorized: a value may be an array of samples)."""
    symbols = tuple(sorted(values, key=str))
    code = _compiled(tape, len(tape.entries), tuple(sp.sympify(e) for e in exprs), symbols)
    scope = {"numpy": np, **{f"a{k}": values[s] for k, s in enumerate(symbols)}}
    exec(code, scope)  # noqa: S102 - our own printed code
    return scope["out"]


@lru_cache(maxsize=16)
def _compiled(tape: Tape, size: int, exprs: tuple, symbols: tuple):
    """The printed and compiled evaluation of ``exprs`` (cached: printing is the costly part)."""
    names = {s: f"a{k}" for k, s in enumerate(symbols)}
    missing = set()
    order = tape.closure(list(exprs))
    for e in [tape.entries[i][1] for i in order] + list(exprs):
        missing |= {s for s in e.free_symbols if not isinstance(s, TapeSymbol) and s not in names}
    if missing:
        raise DerivationError(f"no value for {sorted(map(str, missing))}")
    pr = _Printer(names)
    lines = [f"{tape.entries[i][0].name} = {pr.doprint(tape.entries[i][1])}" for i in order]
    lines.append("out = [" + ", ".join(pr.doprint(e) for e in exprs) + "]")
    return compile("\n".join(lines), "<regressor>", "exec")


def stacked(reg: Regressor, inputs: tuple, parameters: dict, states: tuple) -> np.ndarray:
    """``Y`` at states ``(q, qd, qdd)`` (m x nq, m x n, m x n), stacked: (m n) x P, rows sample-major."""
    q, qd, qdd = (np.asarray(x, dtype=float) for x in states)
    m, n = qd.shape
    values = dict(parameters)
    for symbols, samples in zip(inputs, (q, qd, qdd)):
        values.update({a: samples[:, k] for k, a in enumerate(symbols)})
    flat = evaluate(reg.tape, list(reg.Y), values)
    W = np.zeros((m, n, reg.Y.shape[1]))
    for idx, v in enumerate(flat):
        W[:, idx // reg.Y.shape[1], idx % reg.Y.shape[1]] = v
    return W.reshape(m * n, -1)


def random_states(n: int, m: int, seed: int = 0, floating_base: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``m`` random states (q, qd, qdd), each m x n, of order one; with ``floating_base`` n is
    NV and q has NQ = n + 1 columns, a random position and unit quaternion (x y z w) first."""
    rng = np.random.default_rng(seed)
    if floating_base:
        turns = rng.normal(size=(m, 4))
        base = np.hstack([rng.uniform(-1, 1, (m, 3)), turns / np.linalg.norm(turns, axis=1, keepdims=True)])
        q = np.hstack([base, rng.uniform(-np.pi, np.pi, (m, n - 6))])
        return q, rng.uniform(-2, 2, (m, n)), rng.uniform(-3, 3, (m, n))
    return rng.uniform(-np.pi, np.pi, (m, n)), rng.uniform(-2, 2, (m, n)), rng.uniform(-3, 3, (m, n))


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a regressor.

    Attributes
    ----------
    independent
        Indices of the standard parameters whose columns make ``Y_b`` (in order).
    names
        The base parameters' names: the kept standard name with an ``R`` when it was regrouped.
    expressions
        Each as a SymPy expression of the standard parameters' symbols.
    matrix
        r x P (floats): ``pi_b = matrix @ pi``.
    rank
        The numeric rank of the stacked regressor (equal to the number of base parameters).
    exact
        Whether every coefficient is exact (else some are floats to about 1e-13).
    coefficients
        r x P, exact: ``pi_b = coefficients pi``, entries polynomial in :attr:`symbolic`.
    symbolic
        The model parameters the coefficients are written in (the tunable ones ``Y`` depends
        on, when the dependencies hold for any of their values; else none, and the
        coefficients are those at the default values).
    """

    independent: tuple[int, ...]
    names: tuple[str, ...]
    expressions: tuple[sp.Expr, ...]
    matrix: np.ndarray
    rank: int
    exact: bool
    coefficients: sp.Matrix
    symbolic: tuple[sp.Symbol, ...]

    def matrix_at(self, values: dict) -> np.ndarray:
        """:attr:`coefficients` as floats at the parameter values ``{symbol: value}``."""
        if not self.symbolic:
            return np.array(self.coefficients.tolist(), dtype=float)
        f = sp.lambdify([self.symbolic], self.coefficients, "numpy")
        return np.array(f([float(values[s]) for s in self.symbolic]), dtype=float)


def _independent(W: np.ndarray, tol: float = 1e-8) -> list[int]:
    scale = np.linalg.norm(W, axis=0)
    top = scale.max() if scale.size else 1.0
    basis: list[np.ndarray] = []
    kept = []
    for j in range(W.shape[1]):
        if scale[j] <= tol * top:
            continue
        v = W[:, j] / scale[j]
        for _ in range(2):
            for b in basis:
                v = v - (b @ v) * b
        if np.linalg.norm(v) > tol:
            kept.append(j)
            basis.append(v / np.linalg.norm(v))
    return kept


def _rational(x: float) -> sp.Expr | None:
    if abs(x) < 1e-12:
        return sp.S.Zero
    r = sp.Rational(x).limit_denominator(10**4)  # a chance match is then ~1e-2 likely at 1e-10
    return r if abs(float(r) - x) <= 1e-10 * max(1.0, abs(x)) else None


def _support(K: np.ndarray, d: int) -> set[int]:
    col = np.abs(K[:, d])
    return set(np.flatnonzero(col > 1e-9 * max(1.0, col.max(initial=0.0))).tolist())


def _float_coefficients(K: np.ndarray) -> tuple[sp.Matrix, bool]:
    exact_all = True
    Kx = sp.zeros(*K.shape)
    for a in range(K.shape[0]):
        for b in range(K.shape[1]):
            e = _rational(K[a, b])
            if e is None:
                exact_all = False
                e = sp.Float(K[a, b], 17)
            Kx[a, b] = e
    return Kx, exact_all


def _exact_coefficients(reg: Regressor, inputs: tuple, parameters: dict, kept: list[int],
                        dependent: list[int], K: np.ndarray, states: tuple,
                        gravity: frozenset) -> tuple[sp.Matrix, tuple] | None:
    """``K`` exactly, polynomial in the tunable parameters ``Y`` depends on where that holds for
    any of their values (else in rationals at their defaults); ``None`` where either fails."""
    free = set()
    for i in reg.tape.closure(list(reg.Y)):
        e = sp.sympify(reg.tape.entries[i][1])
        free |= e.xreplace({t: sp.S.Zero for t in e.atoms(sp.tanh)}).free_symbols
    tunable = tuple(sorted((s for s in parameters if s in free and s not in gravity), key=str))
    supports = {d: _support(K, d) for d in dependent}
    attempts = []
    if tunable and dependent:  # the supports at other values of the parameters, too (a2 = d4 in the PUMA)
        rng = np.random.default_rng(3)
        moved = {s: v * rng.uniform(0.8, 1.25) for s, v in parameters.items()}
        Wp = stacked(reg, inputs, moved, states)
        Kp, *_ = np.linalg.lstsq(Wp[:, kept], Wp[:, dependent], rcond=None)
        if np.linalg.norm(Wp[:, kept] @ Kp - Wp[:, dependent]) <= 1e-9 * np.linalg.norm(Wp):
            wide = np.zeros_like(K)
            wide[:, dependent] = Kp
            attempts.append(({d: supports[d] | _support(wide, d) for d in dependent}, tunable))
    attempts.append((supports, ()))
    for support, symbolic in attempts:
        for samples in (8, 24):  # more exact states only when a support needs more rows
            try:
                return _solve(reg, inputs, parameters, kept, support, symbolic, gravity, samples), symbolic
            except _TooFew:
                continue
            except (NotExact, ArithmeticError, ValueError):
                break
    return None


class _TooFew(ValueError):
    """The exact states do not determine a dependent column's coefficients."""


def _solve(reg: Regressor, inputs: tuple, parameters: dict, kept: list[int], supports: dict,
           symbolic: tuple, gravity: frozenset = frozenset(), samples: int = 8) -> sp.Matrix:
    """Solve ``Y_I k = y_d`` exactly for each dependent column on its support, at rational states
    (and a different value of each gravity parameter per state: ``k`` must not depend on it)."""
    import random

    from scipy.linalg import qr
    from sympy.polys.matrices import DomainMatrix

    n, P = reg.Y.shape
    ev = Evaluator(reg.tape, symbolic)
    R = ev.ring
    field = R.to_domain().get_field()
    values = {s: rational(sp.Float(v)) for s, v in parameters.items() if s not in symbolic}
    rng = random.Random(11)
    rows: list[list] = []
    for k in range(samples):
        vals = dict(values)
        vals.update({s: values[s] * QQ(rng.randint(5, 15), 10) for s in gravity if s in values})
        angles = {}
        for a, b, c in zip(*inputs):
            angles[a] = circle_point(rng)
            vals[a] = QQ(rng.randint(-12, 12), 4)
            vals[b], vals[c] = QQ(rng.randint(-12, 12), 4), QQ(rng.randint(-12, 12), 4)
        # a floating base's last entry of q (NQ = NV + 1: zip stopped before it). Its quaternion
        # need not be a unit one here: it enters Y only through the gravity in the base frame,
        # R^T g, which the base's arbitrary acceleration already covers (v_b' - R^T g), so no
        # relation between the columns depends on it
        for a in inputs[0][len(inputs[1]):]:
            angles[a] = circle_point(rng)
            vals[a] = QQ(rng.randint(-12, 12), 4)
        flat = ev.sample(list(reg.Y), angles, vals, seed=k)
        rows += [flat[i * P:(i + 1) * P] for i in range(n)]
    at = [(R.gens[k], rational(sp.Float(parameters[s]))) for k, s in enumerate(symbolic)]
    numeric = np.array([[float(x.evaluate(at)) if at else float(x.LC if x else 0) for x in r] for r in rows])
    Kx = sp.zeros(len(kept), P)
    for a, j in enumerate(kept):
        Kx[a, j] = 1
    for d, S in supports.items():
        S = sorted(S)
        if not S:
            if any(r[d] for r in rows):
                raise ValueError("a dependent column with an empty support is not zero")
            continue
        cols = [kept[a] for a in S]
        _, Rq, piv = qr(numeric[:, cols].T, pivoting=True, mode="economic")
        if abs(Rq[len(S) - 1, len(S) - 1]) <= 1e-10 * abs(Rq[0, 0]):
            raise _TooFew("too few exact samples for a support")
        pick = piv[:len(S)]
        A = DomainMatrix([[field.convert(rows[i][c]) for c in cols] for i in pick], (len(S), len(S)), field)
        b = DomainMatrix([[field.convert(rows[i][d])] for i in pick], (len(S), 1), field)
        k = []
        for x in A.lu_solve(b).to_list_flat():  # polynomial coefficients: constant denominators
            den = R(x.denom)
            if not den.is_ground:
                raise ValueError("a coefficient is not polynomial in the parameters")
            k.append(R(x.numer) * R(1 / den.LC))
        if any(sum((r[c] * kc for c, kc in zip(cols, k)), R.zero) != r[d] for r in rows):
            raise ValueError("the exact coefficients do not reproduce the column")
        for a, kc in zip(S, k):
            Kx[a, d] = sp.expand(kc.as_expr())
    return Kx


def _structure(reg: Regressor, inputs: tuple, parameters: dict, samples: int = 40) -> tuple:
    """The numeric step: stacked states and ``Y``, the kept and dependent columns, ``K`` (floats)."""
    n, P = reg.Y.shape
    states = random_states(n, samples, seed=1, floating_base=reg.floating_base)
    W = stacked(reg, inputs, parameters, states)
    kept = _independent(W)
    dependent = [j for j in range(P) if j not in kept]
    K = np.zeros((len(kept), P))
    K[np.arange(len(kept)), kept] = 1.0
    if dependent:
        coef, *_ = np.linalg.lstsq(W[:, kept], W[:, dependent], rcond=None)
        K[:, dependent] = coef
    return states, W, kept, dependent, K


def base_parameters(reg: Regressor, inputs: tuple, parameters: dict, samples: int = 40,
                    gravity: frozenset = frozenset(), structure: tuple | None = None) -> BaseParameters:
    """The base parameters of ``reg`` at the given parameter values (see the module docstring).

    ``gravity``: the parameters of the gravity vector (never in a coefficient; varied per state).
    ``structure``: the result of the numeric step, if it was already computed.
    """
    n, P = reg.Y.shape
    states, W, kept, dependent, K = structure or _structure(reg, inputs, parameters, samples)
    found = _exact_coefficients(reg, inputs, parameters, kept, dependent, K, states, frozenset(gravity))
    if found is None:
        (Kx, exact_all), symbolic = _float_coefficients(K), ()
    else:
        (Kx, symbolic), exact_all = found, True
    base = BaseParameters(tuple(kept), (), (), np.zeros((0, P)), 0, exact_all, Kx, symbolic)
    Kr = base.matrix_at(parameters)
    check = stacked(reg, inputs, parameters, random_states(n, 10, seed=2, floating_base=reg.floating_base))
    err = np.linalg.norm(check[:, kept] @ Kr - check) / max(np.linalg.norm(check), 1e-300)
    if err > 1e-9:
        raise DerivationError(f"the base parameters do not reproduce the regressor ({err:.2e} relative)")
    rank = int(np.linalg.matrix_rank(W, tol=1e-9 * np.linalg.svd(W, compute_uv=False)[0]))
    symbols = reg.symbols
    exprs = tuple(sp.Add(*[Kx[a, b] * symbols[b] for b in range(P) if Kx[a, b] != 0]) for a in range(len(kept)))
    names = tuple(reg.names[j] if exprs[a] == symbols[j] else reg.names[j].replace("_", "R_", 1)
                  for a, j in enumerate(kept))
    return BaseParameters(tuple(kept), names, exprs, Kr, rank, exact_all, Kx, symbolic)


def _inputs(dyn) -> tuple[tuple, dict]:
    values = {} if dyn.fixed_parameters else {p.symbol: float(p.value) for p in dyn.model.parameters}
    return (dyn.q, dyn.qd, dyn.program.qdd), values


def base_columns(dyn) -> tuple[int, ...]:
    """The indices of the base regressor's columns in ``Y`` (the numeric step only, all the
    generated C needs; cached)."""
    from .regressor import _LOCK, regressor

    reg = regressor(dyn)
    with _LOCK:
        if "base" in dyn._expanded:
            return dyn._expanded["base"].independent
        if "base_structure" not in dyn._expanded:
            dyn._expanded["base_structure"] = _structure(reg, *_inputs(dyn))
    return tuple(dyn._expanded["base_structure"][2])


def base_of(dyn) -> BaseParameters:
    """The base parameters of a derivation's regressor (computed once, then cached)."""
    from .regressor import _LOCK, regressor

    reg = regressor(dyn)
    with _LOCK:
        if "base" not in dyn._expanded:
            inputs, values = _inputs(dyn)
            gravity = frozenset().union(*(sp.sympify(g).free_symbols for g in dyn.model.gravity))
            dyn._expanded["base"] = base_parameters(reg, inputs, values, gravity=gravity & set(values),
                                                    structure=dyn._expanded.get("base_structure"))
    return dyn._expanded["base"]


__all__ = ["BaseParameters", "base_columns", "base_of", "base_parameters", "evaluate", "random_states", "stacked"]
