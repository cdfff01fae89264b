"""The verification table of a report: properties of the derived model checked numerically.

Input: a :class:`~fmugen.derive.Dynamics`. Output: :class:`Check` rows, each with its worst
number over seeded random states (the same states on every run, so a report is reproducible):

- M symmetric (largest ``|M - M^T|`` relative to ``|M|``) and positive definite (smallest
  eigenvalue of M, relative to the largest);
- ``Mdot - 2 S`` skew-symmetric, with ``Mdot`` by central differences along ``qd`` (largest
  ``|N + N^T|`` relative to ``|Mdot|``);
- inverse dynamics (the Newton-Euler recursion of the tape) equal to ``M qdd + S qd + g``
  (largest difference relative to the torques; the friction ``f`` is the same term on both);
- with Pinocchio importable and a URDF model whose joints are Pinocchio's, M and the inverse
  dynamics against ``pin.crba`` and ``pin.rnea``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..derive import Dynamics

#: A relative difference below this passes (far above double round-off, far below a wrong term).
TOLERANCE = 1e-8
#: The seeded states every report evaluates.
STATES, SEED = 8, 27


@dataclass(frozen=True)
class Check:
    """One verification: what, its worst number, whether it passed, and how it was measured."""

    name: str
    worst: float
    passed: bool
    detail: str


def _values(dyn: Dynamics, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict:
    values = {s: float(v) for s, v in dyn.defaults.items()} if not dyn.fixed_parameters else {}
    for k in range(dyn.dof):
        values[dyn.q[k]], values[dyn.qd[k]], values[dyn.program.qdd[k]] = q[:, k], qd[:, k], qdd[:, k]
    return values


def _matrices(dyn: Dynamics, names: tuple[str, ...], values: dict, m: int) -> dict[str, np.ndarray]:
    """Each output in ``names`` at the ``m`` states: shape (m, rows, cols)."""
    from ..derive.base import evaluate

    out = dyn.program.outputs
    exprs = [e for name in names for e in out[name]]
    flat = iter(evaluate(dyn.program.tape, exprs, values))
    found = {}
    for name in names:
        rows, cols = out[name].shape
        found[name] = np.stack([np.broadcast_to(np.asarray(next(flat), float), (m,))
                                for _ in range(rows * cols)], axis=1).reshape(m, rows, cols)
    return found


def _relative(a: np.ndarray, scale: np.ndarray) -> float:
    return float(np.max(np.abs(a)) / max(float(np.max(np.abs(scale))), 1e-300))


def checks(dyn: Dynamics, pinocchio: bool = True) -> tuple[Check, ...]:
    """The verification rows of ``dyn`` (see the module docstring); ``pinocchio``: also the
    comparison with Pinocchio where it applies."""
    from ..derive.check import configurations

    n, m = dyn.dof, STATES
    rng = np.random.default_rng(SEED)
    q = configurations(dyn, m, SEED)
    qd, qdd = rng.uniform(-2, 2, (m, n)), rng.uniform(-3, 3, (m, n))
    h = 1e-5
    # the states, then q + h qd and q - h qd (for Mdot), in one evaluation: printing the tape's
    # closure for numpy is the costly part, and it is printed once for all of them
    stacked = np.concatenate([q, q + h * qd, q - h * qd])
    at = _matrices(dyn, ("M", "S", "g", "tau"), _values(dyn, stacked, np.tile(qd, (3, 1)), np.tile(qdd, (3, 1))), 3 * m)
    M, S, g, tau = at["M"][:m], at["S"][:m], at["g"][:m, :, 0], at["tau"][:m, :, 0]
    plus, minus = at["M"][m:2 * m], at["M"][2 * m:]
    rows = []
    sym = _relative(M - M.transpose(0, 2, 1), M)
    rows.append(Check("M symmetric", sym, sym <= TOLERANCE, "max |M - Mᵀ| / max |M|"))
    eig = np.linalg.eigvalsh(0.5 * (M + M.transpose(0, 2, 1)))
    ratio = float(np.min(eig[:, 0] / eig[:, -1]))
    rows.append(Check("M positive definite", ratio, ratio > 0, "min λ_min(M) / λ_max(M)"))
    Mdot = (plus - minus) / (2 * h)
    N = Mdot - 2 * S
    skew = _relative(N + N.transpose(0, 2, 1), Mdot)
    # central differences are exact to about h^2 = 1e-10 relative, hence the looser bound
    rows.append(Check("Ṁ − 2S skew-symmetric", skew, skew <= 1e-6, "max |N + Nᵀ| / max |Ṁ|, Ṁ by central differences"))
    # (the friction f is one term added to both sides: it is left out of the comparison)
    lagrange = np.einsum("kij,kj->ki", M, qdd) + np.einsum("kij,kj->ki", S, qd) + g
    ident = _relative(tau - lagrange, lagrange)
    rows.append(Check("inverse dynamics = M q̈ + S q̇ + g", ident, ident <= TOLERANCE,
                      "max |τ_NE − (M q̈ + S q̇ + g)| / max |τ|: the Newton-Euler recursion against the "
                      "Lagrangian terms"))
    if pinocchio:
        rows += _pinocchio(dyn, q, qd, qdd, M, tau)
    return tuple(rows)


def _pinocchio(dyn: Dynamics, q, qd, qdd, M, tau) -> list[Check]:
    """M and the inverse dynamics against Pinocchio's, where that comparison means something."""
    source = str(dyn.model.source)
    if not source.endswith(".urdf") or dyn.fixed_parameters or dyn.model.drives and any(
            d.motor_inertia != 0 for d in dyn.model.drives):
        return []
    try:
        import pinocchio as pin
    except ImportError:
        return []
    try:
        pm = pin.buildModelFromUrdf(source)
    except Exception:  # noqa: BLE001 - a URDF Pinocchio cannot read is not compared
        return []
    names = list(pm.names)[1:]
    if pm.nq != dyn.dof or names != list(dyn.joint_names):
        return []
    pm.gravity.linear = np.array([float(x.subs(dyn.defaults)) for x in dyn.model.gravity])
    data = pm.createData()
    dM = dtau = 0.0
    for k in range(q.shape[0]):
        Mp = pin.crba(pm, data, q[k])
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        dM = max(dM, _relative(Mp - M[k], Mp))
        dtau = max(dtau, _relative(pin.rnea(pm, data, q[k], qd[k], qdd[k]) - tau[k], tau[k]))
    return [Check("M = Pinocchio's crba", dM, dM <= TOLERANCE, "max |M − M_pin| / max |M_pin|"),
            Check("inverse dynamics = Pinocchio's rnea", dtau, dtau <= TOLERANCE, "max |τ − τ_pin| / max |τ_pin|")]
