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
  dynamics against ``pin.crba`` and ``pin.rnea`` (a floating base: of its free-flyer model);
  otherwise one skipped row that says why.

A floating base is checked in its NQ configuration and NV velocity entries with unit quaternions;
its ``Mdot`` is taken along ``integrate(q, v h)`` (the motion whose configuration rate is
``configuration_rate(q, v)``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..derive import Dynamics
from ..derive.check import evaluate

#: A relative difference below this passes (far above double round-off, far below a wrong term).
TOLERANCE = 1e-8
#: The seeded states every report evaluates.
STATES, SEED = 8, 27


@dataclass(frozen=True)
class Check:
    """One verification: what, its worst number, whether it passed, and how it was measured.

    ``passed`` is ``None`` for a check that was not made: ``worst`` is then NaN and ``detail``
    says why it was skipped (a report never leaves a comparison out silently).
    """

    name: str
    worst: float
    passed: bool | None
    detail: str

    @property
    def result(self) -> str:
        """``pass``, ``FAIL`` or ``skipped``."""
        return "skipped" if self.passed is None else "pass" if self.passed else "FAIL"

    @property
    def shown_worst(self) -> str:
        """The worst number as printed (``-`` when skipped)."""
        return "-" if self.passed is None else f"{self.worst:.3g}"


PINOCCHIO = "agreement with Pinocchio"


def skipped(why: str) -> Check:
    """The row of the Pinocchio comparison when it is not made, with the reason."""
    return Check(PINOCCHIO, float("nan"), None, f"not compared: {why}")


def _values(dyn: Dynamics, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict:
    values = {s: float(v) for s, v in dyn.defaults.items()} if not dyn.fixed_parameters else {}
    for k in range(dyn.nq):
        values[dyn.q[k]] = q[:, k]
    for k in range(dyn.nv):
        values[dyn.qd[k]], values[dyn.program.qdd[k]] = qd[:, k], qdd[:, k]
    return values


def _moved(dyn: Dynamics, q: np.ndarray, qd: np.ndarray, h: float) -> np.ndarray:
    """The configurations reached from ``q`` at the velocities ``qd`` after ``h`` (a floating
    base's on its Lie group, as ``pinocchio.integrate``)."""
    if not dyn.floating_base:
        return q + h * qd
    from ..derive.lie_group import integrate

    return np.array([integrate(a, h * b, True) for a, b in zip(q, qd)])


def _evaluate(tape, exprs: list, values: dict) -> list:
    """``exprs`` at the states of ``values``, each tape entry they read computed once, in order.

    Walked here in NumPy rather than printed as code and compiled (:func:`fmugen.derive.base.evaluate`):
    for a large model printing the closure costs seconds and the walk a fraction of one; the
    report's checks need no more (bench/RESULTS.md, the report block)."""
    env = dict(values)
    for i in tape.closure(list(exprs)):
        symbol, rhs = tape.entries[i]
        env[symbol] = evaluate(rhs, env)
    return [evaluate(e, env) for e in exprs]


def _matrices(dyn: Dynamics, names: tuple[str, ...], values: dict, m: int) -> dict[str, np.ndarray]:
    """Each output in ``names`` at the ``m`` states: shape (m, rows, cols)."""
    out = dyn.program.outputs
    exprs = [e for name in names for e in out[name]]
    flat = iter(_evaluate(dyn.program.tape, exprs, values))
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

    nv, m = dyn.nv, STATES
    rng = np.random.default_rng(SEED)
    q = configurations(dyn, m, SEED)
    qd, qdd = rng.uniform(-2, 2, (m, nv)), rng.uniform(-3, 3, (m, nv))
    h = 1e-5
    # the states, then q moved by +h and -h along qd (for Mdot), in one evaluation: printing the
    # tape's closure for numpy is the costly part, and it is printed once for all of them
    stacked = np.concatenate([q, _moved(dyn, q, qd, h), _moved(dyn, q, qd, -h)])
    at = _matrices(dyn, ("M", "S", "g", "tau"), _values(dyn, stacked, np.tile(qd, (3, 1)), np.tile(qdd, (3, 1))),
                   3 * m)
    M, S, g, tau = at["M"][:m], at["S"][:m], at["g"][:m, :, 0], at["tau"][:m, :, 0]
    rows = []
    sym = _relative(M - M.transpose(0, 2, 1), M)
    rows.append(Check("M symmetric", sym, sym <= TOLERANCE, "max |M - Mᵀ| / max |M|"))
    eig = np.linalg.eigvalsh(0.5 * (M + M.transpose(0, 2, 1)))
    ratio = float(np.min(eig[:, 0] / eig[:, -1]))
    rows.append(Check("M positive definite", ratio, ratio > 0, "min λ_min(M) / λ_max(M)"))
    Mdot = (at["M"][m:2 * m] - at["M"][2 * m:]) / (2 * h)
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
    """M and the inverse dynamics against Pinocchio's where that comparison means something, else
    one skipped row that says why."""
    source = str(dyn.model.source)
    if not source.endswith(".urdf"):
        return [skipped("the model is not a URDF file (Pinocchio reads the same robot from URDF only)")]
    if dyn.fixed_parameters:
        return [skipped("the parameters are built in as numbers (the comparison evaluates the symbolic ones)")]
    if dyn.model.drives and any(d.motor_inertia != 0 for d in dyn.model.drives):
        return [skipped("the drives have rotor inertia, which Pinocchio's URDF model does not have")]
    try:
        import pinocchio as pin
    except ImportError:
        return [skipped("Pinocchio (the pin package) is not installed")]
    try:
        pm = pin.buildModelFromUrdf(source, pin.JointModelFreeFlyer()) if dyn.floating_base else \
            pin.buildModelFromUrdf(source)
    except Exception as exc:  # noqa: BLE001 - a URDF Pinocchio cannot read is not compared
        return [skipped(f"Pinocchio cannot read the URDF ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})")]
    names = list(pm.names)[2 if dyn.floating_base else 1:]  # (the universe; a free-flyer's root_joint)
    if pm.nq != dyn.nq or names != list(dyn.joint_names):
        return [skipped(_unmatched(dyn, names))]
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


def _unmatched(dyn: Dynamics, names: list[str]) -> str:
    """Why Pinocchio's joints are not fmugen's coordinates: mimic or locked joints, or another order."""
    mine = list(dyn.joint_names)
    # a link named after its joint (the URDF reader's names) driven by another joint's coordinate
    follows = {link.name for link in dyn.model.links if link.coordinate >= 0 and mine[link.coordinate] != link.name}
    extra = [n for n in names if n not in mine]
    mimic = [n for n in extra if n in follows]
    if mimic:
        return (f"Pinocchio's URDF reader gives the mimic joint{'s' if len(mimic) > 1 else ''} {', '.join(mimic)} "
                "a coordinate of its own; fmugen drives it by its leader's")
    if extra:
        return f"Pinocchio has joints that are not fmugen's coordinates (locked or left out): {', '.join(extra)}"
    return (f"Pinocchio's {len(names)} joints are not fmugen's {len(mine)} coordinates in the same order "
            f"({', '.join(names)} against {', '.join(mine)})")
