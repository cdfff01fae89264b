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
number is above the limit, refined to reproduce the fitted torques (keeping every link valid).
CSV layout of ``fmugen identify``: a header row, then one row per sample with the columns
``q[1]..q[n], qd[1]..qd[n], qdd[1]..qdd[n], tau[1]..tau[n]`` (any other columns, e.g. time, are ignored).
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
from .model import Model

#: Above this condition number of the stacked base regressor the fit is not to be trusted.
CONDITION_LIMIT = 1e4
#: At most this many solves of the torque refinement, each from where the last one stopped.
RESTARTS = 4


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


def _violations(pi: np.ndarray, n_bodies: int, strict: np.ndarray, scales: np.ndarray,
                margin: float = 0.0) -> np.ndarray:
    """How far each body is from a valid model link (all 0 when it is one; see :func:`_refine`)."""
    m, moments, S = _body_moments(pi[:10 * n_bodies])
    out = [np.clip(-m, 0, None), np.clip(margin - moments.min(1) / scales, 0, None),
           np.where(strict, np.clip(margin - S.min(1) / scales, 0, None), 0.0), np.clip(-pi[10 * n_bodies:], 0, None)]
    return np.concatenate(out)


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
    ``standard`` for what the torques do not see and a penalty that keeps every body a valid
    model link: positive mass and principal moments, and the triangle inequality where the
    model's defaults ``prior`` have it (a model file may relax that check for published data
    that violate it). The refinement is kept only if it ends valid, so that the file loads."""
    from scipy.optimize import least_squares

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
    scales = np.array([max(abs(np.trace(_pseudo(start[10 * b:10 * b + 10])[:3, :3])), 1e-300)
                       for b in range(n_bodies)])
    A = R @ K / norm
    penalty = lambda p: 1e3 * _violations(p, n_bodies, strict, scales, 1e-6)  # noqa: E731

    def residual(v):
        p = pi(v)
        return np.concatenate([A @ p - R @ pb / norm, pull * (p - standard) / scale, penalty(p)])

    def jacobian(v):
        p, J = pi(v), jac(v)
        base = penalty(p)
        steps = 1e-7 * np.maximum(np.abs(v), 1e-3)
        fd = np.zeros((len(base), len(v)))  # the hinge is flat where no constraint is active
        if base.any():
            fd = np.column_stack([(penalty(pi(v + h * e)) - base) / h for h, e in zip(steps, np.eye(len(v)))])
        return np.vstack([A @ J, pull * J / scale[:, None], fd])

    # least_squares can stop on its step tolerance where the hinge's (finite-difference) Jacobian
    # changes under it; started again from there, with its scaling taken afresh, it goes on: the
    # PUMA record of test_identification ends at 1.3e-3 of the torques after one solve and at
    # 1.8e-4 after two, depending on round-off in the data. So solve until the cost stops falling.
    refined, cost = x, np.inf
    try:
        for _ in range(RESTARTS):
            sol = least_squares(residual, refined, jac=jacobian, x_scale="jac", ftol=1e-12, xtol=1e-12, gtol=1e-12)
            if not sol.cost < cost * (1 - 1e-6):
                break
            refined, cost = sol.x, sol.cost
    except (np.linalg.LinAlgError, ValueError):
        return x
    p = pi(refined)
    return refined if np.isfinite(p).all() and not _violations(p, n_bodies, strict, scales).any() else x


def identify(model: Model | Dynamics, q, qd, qdd, tau, *, weights=None,
             condition_limit: float = CONDITION_LIMIT) -> Identification:
    """Fit the base parameters to measured data and find a physically consistent standard estimate.

    Parameters
    ----------
    model
        A kinematic-tree model or its derivation (tunable parameters: the kinematics' values are
        the model's defaults).
    q, qd, qdd, tau
        Samples, m x n each.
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


def read_csv(path: str | Path, n: int) -> tuple[np.ndarray, ...]:
    """``q, qd, qdd, tau`` from a CSV of the layout in the module docstring."""
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header = [h.strip() for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:] if r], dtype=float)
    out = []
    for key in ("q", "qd", "qdd", "tau"):
        cols = [header.index(f"{key}[{k}]") for k in range(1, n + 1)]
        out.append(data[:, cols])
    return tuple(out)


__all__ = ["CONDITION_LIMIT", "Identification", "identify", "physically_consistent", "read_csv"]
