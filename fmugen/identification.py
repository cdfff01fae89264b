"""Identification of the inertial parameters from measured joint data: tau = Y_b(q, qd, qdd) pi_b.

Input: a model (or its derivation), samples of q, qd, qdd and tau (m x n each). Output:
:class:`Identification`: least-squares base parameters with their standard deviations, a
physically consistent standard estimate, the residual, the condition number of the stacked
base regressor, and :meth:`Identification.write_toml`, a parameter overlay for ``--parameters``.

The fit is ordinary (or weighted) least squares on the stacked base regressor, evaluated with
numpy from the regressor's tape (no compiler needed). The standard estimate is found by
alternating projections: start from the model's own standard parameters moved onto the affine
set ``{pi : K pi = pi_b}`` (the smallest change), then alternately clip each link's 4 x 4
pseudo-inertia ``J = [[1/2 tr(I) E - I, h], [h^T, m]]`` to the positive semi-definite cone (and
rotor inertias and friction coefficients to >= 0) and go back to the affine set; the last
PSD-clipped iterate is returned (physically consistent), with its base mismatch reported.
The overlay's model parameters are fitted to that estimate and then, unless the condition
number is above the limit, refined to reproduce the fitted torques with every link kept valid:
Gauss-Newton steps with the validity conditions linearised (each step a least-squares problem
with linear inequality constraints, solved through non-negative least squares), to a
stationarity test, so that the result is the solution of the problem, not of the data's round-off.
CSV layout of ``fmugen identify``: a header row, then one row per sample with the columns
``q[1]..q[n], qd[1]..qd[n], qdd[1]..qdd[n], tau[1]..tau[n]`` (any other columns, e.g. time, are ignored).
A floating base has Pinocchio's free-flyer coordinates (:mod:`fmugen.derive.free_flyer`):
``q[1]..q[NQ]`` (the base's position and quaternion x y z w, then the joints) and NV entries of
the others, the first six of ``tau`` the wrench on the base in its frame (force, then moment),
zero where nothing pushes it (a robot in flight).
"""
from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .derive import Dynamics, derive
from .derive.base import base_of, stacked
from .derive.regressor import regressor
from .errors import ModelError
from .model import Model

#: Above this condition number of the stacked base regressor the fit is not to be trusted.
CONDITION_LIMIT = 1e4
#: The torque refinement stops when its undamped Gauss-Newton step could lower the cost by less
#: than this fraction of it (a stationarity test, see :func:`_refine`).
STATIONARY = 1e-10
#: ... or after this many steps.
MAX_STEPS = 200
#: The margin, relative to each body's scale, the refinement keeps on masses and principal
#: moments (never more than the starting point has).
MARGIN = 1e-6


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify` (see the module docstring)."""

    names: tuple[str, ...]
    base: np.ndarray
    base_std: np.ndarray
    standard_names: tuple[str, ...]
    standard: np.ndarray
    standard_base_error: float
    residual: np.ndarray
    condition: float
    parameter_values: dict[str, float]

    def write_toml(self, path: str | Path) -> Path:
        """Write the fitted model parameters (see the module docstring) as ``[parameters]`` name =
        value, the overlay ``fmugen build MODEL --parameters FILE`` reads."""
        lines = ["# identified by fmugen identify: model parameter values fitted to the consistent standard"
                 " estimate, then to the identified torques (unless above the condition limit)",
                 f"# condition number of the stacked base regressor: {self.condition:.3g}", "[parameters]"]
        lines += [f"{k} = {v!r}" for k, v in self.parameter_values.items()]
        path = Path(path)
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        return path


def _pseudo(p: np.ndarray) -> np.ndarray:
    XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M = p
    I = np.array([[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = (MX, MY, MZ)
    J[3, 3] = M
    return J


def _from_pseudo(J: np.ndarray) -> np.ndarray:
    S = J[:3, :3]
    I = np.trace(S) * np.eye(3) - S
    return np.array([I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2], *J[:3, 3], J[3, 3]])


def _consistent(x: np.ndarray, n_bodies: int) -> np.ndarray:
    y = x.copy()
    for b in range(n_bodies):
        w, V = np.linalg.eigh(_pseudo(y[10 * b:10 * b + 10]))
        y[10 * b:10 * b + 10] = _from_pseudo((V * np.clip(w, 0, None)) @ V.T)
    y[10 * n_bodies:] = np.clip(y[10 * n_bodies:], 0, None)
    return y


def physically_consistent(K: np.ndarray, base: np.ndarray, prior: np.ndarray, n_bodies: int,
                          iterations: int = 500) -> np.ndarray:
    """A standard parameter vector with PSD pseudo-inertias close to ``K pi = base``."""
    Kp = np.linalg.pinv(K)
    x = prior + Kp @ (base - K @ prior)
    y = _consistent(x, n_bodies)
    for _ in range(iterations):
        x = y + Kp @ (base - K @ y)
        y = _consistent(x, n_bodies)
    return y


def _body_moments(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per body of a stack of ten standard parameters (``p`` of length 10 k): the masses, the
    principal moments about the centre of mass and the eigenvalues of the CoM part of the
    pseudo-inertia (all >= 0: the triangle inequality), batched (k, k x 3, k x 3)."""
    XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M = np.reshape(p, (-1, 10)).T
    I = np.stack([np.stack([XX, XY, XZ], -1), np.stack([XY, YY, YZ], -1), np.stack([XZ, YZ, ZZ], -1)], -2)
    h = np.stack([MX, MY, MZ], -1)
    eye = np.eye(3)
    S = 0.5 * np.trace(I, axis1=-2, axis2=-1)[:, None, None] * eye - I
    m = np.where(M > 0, M, np.inf)  # no CoM for a massless body: its pseudo-inertia as it is
    S = S - h[:, :, None] * h[:, None, :] / m[:, None, None]
    return M, np.linalg.eigvalsh(np.trace(S, axis1=-2, axis2=-1)[:, None, None] * eye - S), np.linalg.eigvalsh(S)


def _model_values(dyn: Dynamics, standard: np.ndarray, fit_torques: tuple | None = None) -> dict[str, float]:
    """Model parameters whose values reproduce ``standard`` best (least squares from the defaults).

    With ``fit_torques = (R, K, pb, prior)`` they are then refined by :func:`_refine` to
    reproduce the fitted torques.
    """
    import sympy as sp
    from scipy.optimize import least_squares

    reg = regressor(dyn)
    params = [p for p in dyn.model.parameters]
    kinematic = set()
    for link in dyn.model.links:
        for m in (link.origin.rotation, link.origin.translation, link.axis, link.offset.rotation,
                  link.offset.translation):
            kinematic |= sp.Matrix(m).free_symbols
    kinematic |= set().union(*(sp.sympify(g).free_symbols for g in dyn.model.gravity))
    for d in dyn.model.drives:
        kinematic |= sp.sympify(d.gear_ratio).free_symbols | sp.sympify(d.motor_viscous).free_symbols
        kinematic |= sp.sympify(d.coulomb_velocity).free_symbols
    free = [p for p in params if p.symbol not in kinematic and any(p.symbol in sp.sympify(e).free_symbols
                                                                   for e in reg.standard)]
    if not free:
        return {}
    fixed = {p.symbol: p.value for p in params if p not in free}
    exprs = sp.Matrix([sp.sympify(e).xreplace(fixed) for e in reg.standard])
    symbols = [p.symbol for p in free]
    f = sp.lambdify([symbols], list(exprs), "numpy")
    jac = sp.lambdify([symbols], exprs.jacobian(symbols), "numpy")
    pi = lambda v: np.array(f(v), dtype=float)  # noqa: E731
    scale = np.maximum(np.abs(standard), 1e-6)
    x = least_squares(lambda v: (pi(v) - standard) / scale, np.array([p.value for p in free], dtype=float),
                      jac=lambda v: np.array(jac(v), dtype=float) / scale[:, None]).x
    if fit_torques is not None:
        x = _refine(pi, lambda v: np.array(jac(v), dtype=float), x, standard, len(reg.links), *fit_torques)
    return {p.name: float(v) for p, v in zip(free, x)}


def _refine(pi: Callable[[np.ndarray], np.ndarray], jac: Callable[[np.ndarray], np.ndarray], x: np.ndarray,
            standard: np.ndarray, n_bodies: int, R: np.ndarray, K: np.ndarray, pb: np.ndarray,
            prior: np.ndarray) -> np.ndarray:
    """Model parameters ``x`` refined to reproduce the fitted torques, ``R (K pi(x) - pb)`` (``R``
    the triangular factor of the weighted stacked base regressor), with a small pull towards
    ``standard`` for what the torques do not see, every body kept a valid model link (positive
    mass and principal moments, and the triangle inequality where the model's defaults ``prior``
    have it: a model file may relax that check for published data that violate it).

    Gauss-Newton with the validity conditions linearised at each step (see :func:`_step`),
    damped (Levenberg-Marquardt) only when a step does not lower the cost as the linear model
    predicts, until the undamped step could lower the cost by less than :data:`STATIONARY` of
    it: the step of the linearised problem vanishes exactly at a constrained stationary point,
    so the test does not depend on how the solver got there. The refinement is kept only if it
    ends valid, so that the file loads.
    """
    start = pi(x)
    if not np.isfinite(start).all() or not np.linalg.norm(R @ pb) > 0:
        return x  # no torques to reproduce (an all-zero record, say)
    norm, pull = float(np.linalg.norm(R @ pb)), 1e-3 / np.sqrt(len(standard))
    scale = np.empty_like(standard)  # per group: a body's inertia, first moment, mass; the drives
    groups = [g for b in range(n_bodies) for g in (range(10 * b, 10 * b + 6), range(10 * b + 6, 10 * b + 9),
                                                   range(10 * b + 9, 10 * b + 10))]
    for g in [list(g) for g in groups + [range(10 * n_bodies, len(standard))]]:
        if g:
            scale[g] = max(float(np.abs(standard[g]).max()), 1e-300)
    strict = _body_moments(prior[:10 * n_bodies])[2].min(1) >= 0
    masses = start[9:10 * n_bodies:10]
    scales = (np.where(masses > 0, masses, 1.0),
              np.array([max(abs(np.trace(_pseudo(start[10 * b:10 * b + 10])[:3, :3])), 1e-300)
                        for b in range(n_bodies)]), scale[10 * n_bodies:])
    A, fitted = R @ K / norm, R @ pb / norm
    # each condition keeps the margin, or what the start has of it (a rotor inertia of 0 stays valid)
    bound = np.clip(_validity(start, n_bodies, strict, scales)[0], 0.0, MARGIN)

    def linearised(v: np.ndarray) -> tuple[np.ndarray, ...]:
        p, J = pi(v), jac(v)
        c, C = _validity(p, n_bodies, strict, scales)
        return (np.concatenate([A @ p - fitted, pull * (p - standard) / scale]),
                np.vstack([A @ J, pull * J / scale[:, None]]), c, C @ J)

    def violation(c: np.ndarray) -> float:
        return float(np.clip(-c, 0, None).max(initial=0.0))

    refined, damping = x, 0.0
    try:
        r, J, c, C = linearised(x)
        for _ in range(MAX_STEPS):
            cost, columns = float(r @ r), np.linalg.norm(J, axis=0)
            columns = np.maximum(columns, 1e-12 * columns.max())
            # "undamped" keeps 1e-12 of Marquardt's scaling, so that the QR of _step never meets a
            # parameter the residual does not see
            step = _step(J, r, C, bound - c, np.sqrt(max(damping, 1e-12)) * columns)
            if step is None:
                break  # the linearised conditions cannot be met: keep what is valid so far
            gain = cost - float(np.sum((J @ step + r) ** 2))
            if damping == 0 and violation(c) == 0 and gain <= STATIONARY * cost:
                break
            trial = linearised(refined + step)
            if not np.isfinite(trial[0]).all():
                accept = False
            elif violation(c) > 0:  # restoring validity first, whatever the cost
                accept = violation(trial[2]) < violation(c)
            else:
                accept = violation(trial[2]) == 0 and cost - float(trial[0] @ trial[0]) > 0.25 * gain
            if accept:
                refined, (r, J, c, C) = refined + step, trial
                damping = damping / 10 if damping > 1e-9 else 0.0
            else:
                damping = max(10 * damping, 1e-8)
                if damping > 1e8:
                    break  # no step lowers the cost: stationary to round-off
    except (np.linalg.LinAlgError, ValueError, RuntimeError):
        return x
    p = pi(refined)
    return refined if np.isfinite(p).all() and violation(_validity(p, n_bodies, strict, scales)[0]) == 0 else x


def _validity(p: np.ndarray, n_bodies: int, strict: np.ndarray,
              scales: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """What keeps the standard parameters ``p`` a set of valid model links, as values that are
    >= 0 when it does, and their derivatives with respect to ``p``: per body its mass and the
    principal moments about its centre of mass, and, where ``strict``, the eigenvalues of the CoM
    part of its pseudo-inertia (the triangle inequality); then the drive parameters. Each is
    divided by its scale (``scales``: the bodies' masses, the bodies' inertias, the drives').

    An eigenvalue ``w`` of a symmetric matrix ``X(p)`` with unit eigenvector ``u`` changes as
    ``dw = u^T dX u``; the matrices are ``I - (|h|^2 E - h h^T) / m`` (the inertia about the CoM)
    and ``tr(I) E / 2 - I - h h^T / m``, with ``I``, ``h``, ``m`` the body's inertia about its
    frame's origin, first moment and mass (``1/m`` taken as 0 for a massless body).
    """
    mass, inertia, drives = scales
    values, rows = [], []
    for k, (XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M) in enumerate(np.reshape(p[:10 * n_bodies], (-1, 10))):
        I = np.array([[XX, XY, XZ], [XY, YY, YZ], [XZ, YZ, ZZ]])
        h, inv = np.array([MX, MY, MZ]), (1 / M if M > 0 else 0.0)
        row = np.zeros(len(p))
        row[10 * k + 9] = 1 / mass[k]
        values.append(M / mass[k])
        rows.append(row)
        for triangle in (False, True) if strict[k] else (False,):
            X = (0.5 * np.trace(I) * np.eye(3) - I - np.outer(h, h) * inv if triangle
                 else I - (h @ h * np.eye(3) - np.outer(h, h)) * inv)
            w, V = np.linalg.eigh(X)
            for wk, u in zip(w, V.T):
                uu = np.outer(u, u)
                dI = np.array([uu[0, 0], 2 * uu[0, 1], 2 * uu[0, 2], uu[1, 1], 2 * uu[1, 2], uu[2, 2]])
                if triangle:
                    dI = 0.5 * np.array([1, 0, 0, 1, 0, 1]) - dI
                    dh, dm = -2 * (u @ h) * u * inv, (u @ h) ** 2 * inv ** 2
                else:
                    dh, dm = -2 * (h - (u @ h) * u) * inv, (h @ h - (u @ h) ** 2) * inv ** 2
                row = np.zeros(len(p))
                row[10 * k:10 * k + 10] = np.concatenate([dI, dh, [dm]]) / inertia[k]
                values.append(wk / inertia[k])
                rows.append(row)
    rest = np.eye(len(p))[10 * n_bodies:] / drives[:, None]
    return np.concatenate([values, p[10 * n_bodies:] / drives]), np.vstack([*rows, rest])


def _step(J: np.ndarray, r: np.ndarray, C: np.ndarray, lower: np.ndarray, damping: np.ndarray) -> np.ndarray | None:
    """The ``d`` that minimises ``|J d + r|^2 + |damping * d|^2`` subject to ``C d >= lower``
    (``None`` if no ``d`` meets the constraints).

    A least-squares problem with linear inequality constraints, solved as C. L. Lawson and R. J.
    Hanson do it ("Solving Least Squares Problems", 1974, ch. 23): with ``[J; diag(damping)] = Q T``
    and ``z = T d + Q^T [r; 0]`` it is the least-distance problem ``min |z|`` subject to
    ``G z >= g``, ``G = C T^-1``, ``g = lower + G Q^T [r; 0]``, whose solution is ``z = -s / s_n``
    from the non-negative least-squares residual ``s`` of ``[G^T; g^T] y = e_n`` (``y >= 0``).
    """
    from scipy.linalg import solve_triangular
    from scipy.optimize import nnls

    n = J.shape[1]
    Q, T = np.linalg.qr(np.vstack([J, np.diag(damping)]))
    f = Q.T @ np.concatenate([r, np.zeros(n)])
    G = solve_triangular(T, C.T, trans="T").T
    g = lower + G @ f
    target = np.zeros(n + 1)
    target[n] = 1.0
    stacked_ = np.vstack([G.T, g])
    s = stacked_ @ nnls(stacked_, target)[0] - target
    if not -s[n] > 1e-12:
        return None
    return solve_triangular(T, -s[:n] / s[n] - f)


def identify(model: Model | Dynamics, q, qd, qdd, tau, *, weights=None,
             condition_limit: float = CONDITION_LIMIT) -> Identification:
    """Fit the base parameters to measured data and find a physically consistent standard estimate.

    Parameters
    ----------
    model
        A kinematic-tree model or its derivation (tunable parameters: the kinematics' values are
        the model's defaults).
    q, qd, qdd, tau
        Samples, m x n each (a floating base: q m x NQ, the others m x NV).
    weights
        Per joint (n) or per sample and joint (m x n) weights of the least squares (e.g. one
        over the torque noise's standard deviation), or ``None``.
    condition_limit
        Warn when the condition number of the stacked base regressor exceeds it.
    """
    dyn = model if isinstance(model, Dynamics) else derive(model)
    reg, base = regressor(dyn), base_of(dyn)
    values = {p.symbol: float(p.value) for p in dyn.model.parameters} if not dyn.fixed_parameters else {}
    q, qd, qdd, tau = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd, tau))
    for label, x, size in (("q", q, dyn.nq), ("qd", qd, dyn.nv), ("qdd", qdd, dyn.nv), ("tau", tau, dyn.nv)):
        if x.shape != (len(q), size):
            raise ValueError(f"{label} must be {len(q)} x {size} (samples x entries), got shape {x.shape}")
    W = stacked(reg, (dyn.q, dyn.qd, dyn.program.qdd), values, (q, qd, qdd))[:, list(base.independent)]
    y = tau.reshape(-1)
    w = np.ones_like(tau) if weights is None else np.broadcast_to(np.asarray(weights, dtype=float), tau.shape)
    w = w.reshape(-1)
    Ww, yw = W * w[:, None], y * w
    condition = float(np.linalg.cond(Ww))
    if condition > condition_limit:
        warnings.warn(f"the stacked base regressor has condition number {condition:.3g} (> {condition_limit:g}):"
                      " the data do not excite every base parameter, do not trust the fit", stacklevel=2)
    pb, *_ = np.linalg.lstsq(Ww, yw, rcond=None)
    res = yw - Ww @ pb
    dof = max(len(yw) - len(pb), 1)
    sigma2 = float(res @ res) / dof
    cov = sigma2 * np.linalg.pinv(Ww.T @ Ww)
    import sympy as sp

    prior = np.array([float(sp.sympify(e).xreplace(values)) for e in reg.standard])
    std = physically_consistent(base.matrix, pb, prior, len(reg.links))
    err = float(np.linalg.norm(base.matrix @ std - pb) / max(np.linalg.norm(pb), 1e-300))
    torques = None if condition > condition_limit else (np.linalg.qr(Ww, mode="r"), base.matrix, pb, prior)
    return Identification(base.names, pb, np.sqrt(np.clip(np.diag(cov), 0, None)), reg.names, std, err,
                          (y - W @ pb).reshape(tau.shape), condition, _model_values(dyn, std, torques))


def read_csv(path: str | Path, n: int, nq: int | None = None) -> tuple[np.ndarray, ...]:
    """``q, qd, qdd, tau`` from a CSV of the layout in the module docstring (``n`` columns each,
    ``q`` ``nq`` if given: a floating base's NQ)."""
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header = [h.strip() for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:] if r], dtype=float)
    out = []
    for key in ("q", "qd", "qdd", "tau"):
        size = nq if key == "q" and nq else n
        missing = [f"{key}[{k}]" for k in range(1, size + 1) if f"{key}[{k}]" not in header]
        if missing:
            raise ModelError(path, "header", f"no column {missing[0]} (the model needs {key}[1]..{key}[{size}]"
                             + (": a floating base's q has its position and quaternion first" if nq and nq != n
                                and key == "q" else "") + ")")
        cols = [header.index(f"{key}[{k}]") for k in range(1, size + 1)]
        out.append(data[:, cols])
    return tuple(out)


__all__ = ["CONDITION_LIMIT", "Identification", "identify", "physically_consistent", "read_csv"]
