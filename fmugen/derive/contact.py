"""Ground contact: compliant point contacts with regularized friction, recorded on the tape.

Input: a derived :class:`~fmugen.derive.tape.Program` whose model has contact points (each a
force point, :class:`~fmugen.model.Contact`). Output: the same program with the contact forces
(``contact_forces``, 3 per point, world frame, ground on robot), the penetrations
(``contact_depth``), forward dynamics ``qdd`` with the forces as ``J^T f`` added to the points'
force inputs, that ``J^T f`` alone (``Q_contact``) and ``U`` with the contacts' elastic energy.

The law (Drake's compliant point contact; Hunt-Crossley with linear stiffness): with the depth
``delta = radius - (z - ground.height)`` of the sphere's centre and its rate ``delta_dot = -z'``,
``f_n = k delta (1 + d delta_dot)`` while ``delta > 0`` and ``1 + d delta_dot > 0``, else 0.
Friction is regularized Coulomb, ``f_t = -mu(s) f_n v_t / |v_t|`` with ``s = |v_t| / v_s``::

    mu(s) = mu_s s (2 - s)                              0 <= s < 1
          = mu_s - (mu_s - mu_d) x^2 (3 - 2 x),         x = (s - 1) / 2, 1 <= s < 3
          = mu_d                                        s >= 3

C^1 everywhere (slope 2 mu_s at 0, 0 at s = 1 and s = 3), and f_t is written with
``mu(s) / s`` (``mu_s (2 - s)`` below s = 1), so it has no division by |v_t| near rest.

Why on the tape and not a hand-written runtime function: the points' heights and velocities are
tape entries already (the frames' poses and Jacobians, the links' velocities), the law is a few Piecewise entries on top
of them, and recorded there it reaches the standalone C library (``<name>_contact_forces``, float
and double), the FMU and forward dynamics through one definition, with no second C copy to keep
in step (docs/contact.md).
"""
from __future__ import annotations

import sympy as sp

from ..errors import DerivationError
from ..model import Model
from .tape import Program, Tape

#: The law's parameter names (declared by the model readers, :mod:`fmugen.model.urdf.contacts`).
STIFFNESS, DISSIPATION = "contact.stiffness", "contact.dissipation"
STATIC, DYNAMIC, STICTION = "contact.static_friction", "contact.dynamic_friction", "contact.stiction_velocity"
GROUND = "ground.height"


def friction_ratio(s: sp.Expr, mu_s: sp.Expr, mu_d: sp.Expr) -> sp.Expr:
    """``mu(s) / s`` of the Stribeck-shaped regularization (module docstring), finite at s = 0."""
    x = (s - 1) / 2
    return sp.Piecewise((mu_s * (2 - s), s < 1), ((mu_s - (mu_s - mu_d) * x**2 * (3 - 2 * x)) / s, s < 3),
                        (mu_d / s, True))


def point_force(t: Tape, depth: sp.Expr, velocity: list[sp.Expr], law: dict[str, sp.Expr]) -> list[sp.Expr]:
    """The ground's force (world frame) on a point at ``depth`` below the contact surface moving
    at ``velocity`` (world frame), recorded on ``t``."""
    vx, vy, vz = velocity
    rate = t(1 + law[DISSIPATION] * -vz)
    normal = t(sp.Piecewise((law[STIFFNESS] * depth * rate, sp.And(depth > 0, rate > 0)), (0, True)))
    square = t(vx**2 + vy**2)
    # |v_t| guarded at 0, where sqrt's derivative is infinite: its tangent there is 0 (and f_t's
    # derivative the finite -2 mu_s f_n / v_s), not 0 * inf (derive/derivatives.py)
    speed = t(t(sp.Piecewise((sp.sqrt(square), square > 0), (0, True))) / law[STICTION])
    scale = t(-friction_ratio(speed, law[STATIC], law[DYNAMIC]) * normal / law[STICTION])
    return [t(scale * vx), t(scale * vy), normal]


def add_contacts(model: Model, program: Program, qd: tuple[sp.Symbol, ...], values: dict | None) -> None:
    """Record the contact forces on ``program``'s tape and put them into its forward dynamics
    and potential energy (the module docstring); ``values``: the parameters built in as numbers.

    A point's velocity has two forms: ``J v`` with the frame's Jacobian (whose columns forward
    dynamics shares with ``J^T f``) and the link's spatial velocity moved to the point
    (``Program.velocity``: a few entries on the recursion's velocities, where ``J v`` takes a
    column per joint on the path). Each is recorded, and forward dynamics and ``contact_forces``
    each keep the one with fewer operations (bench/RESULTS.md, "Ground contact").
    """
    from .newton_euler import cheaper

    t = program.tape
    out = program.outputs
    if "qdd" not in out:
        raise DerivationError(f"{model.source}: contact points need the articulated-body forward dynamics "
                              "(a kinematic tree whose coordinates each drive one joint: no mimic joints)")
    law = {name: sp.Symbol(name) for name in (STIFFNESS, DISSIPATION, STATIC, DYNAMIC, STICTION, GROUND)}
    if values:
        law = {k: s.xreplace(values) for k, s in law.items()}
    frames = {f.name: f for f in program.frames}
    slots, k = {}, 0
    for force in model.forces:
        slots[force.name] = k
        k += 6 if force.moment else 3
    depths, energy = [], sp.Integer(0)
    for contact in model.contacts:
        depth = t(sp.Float(contact.radius) - (frames[contact.name].origin[2] - law[GROUND]))
        depths.append(depth)
        energy += t(sp.Piecewise((law[STIFFNESS] * depth**2 / 2, depth > 0), (0, True)))

    def jacobian(name: str) -> list[sp.Expr]:
        J = frames[name].jacobian
        return [t(sum((J[3 + r, c] * qd[c] for c in range(len(qd))), sp.Integer(0))) for r in range(3)]

    candidates = []
    for velocity in (jacobian, program.velocity):
        forces, substitute, alone = [], {}, {s: sp.S.Zero for s in program.inputs}
        for contact, depth in zip(model.contacts, depths):
            f = point_force(t, depth, velocity(contact.name), law)
            forces += f
            symbols = program.inputs[slots[contact.name]:slots[contact.name] + 3]
            substitute.update({s: t(s + fr) for s, fr in zip(symbols, f)})
            alone.update(zip(symbols, f))
        candidates.append((forces, substituted(t, list(out["qdd"]), substitute), alone))
    prepared = values is None
    chosen = cheaper(t, candidates, lambda c: c[1], prepared)
    out["qdd"] = sp.Matrix(chosen[1])
    # J^T f of the contacts alone (the external force inputs zero), for the exact derivatives
    out["Q_contact"] = sp.Matrix(substituted(t, list(out["Q_ext"]), chosen[2]))
    out["U"] = sp.Matrix([t(out["U"][0] + energy)])
    out["contact_forces"] = sp.Matrix(cheaper(t, candidates, lambda c: c[0], prepared)[0])
    out["contact_depth"] = sp.Matrix(depths)


def substituted(t: Tape, exprs: list[sp.Expr], mapping: dict[sp.Symbol, sp.Expr]) -> list[sp.Expr]:
    """``exprs`` with the symbols of ``mapping`` replaced, the tape entries that read them
    recorded anew (the old ones stay for whoever else reads them)."""
    new = dict(mapping)
    for i in t.closure(exprs):
        sym, rhs = t.entries[i]
        if any(s in new for s in rhs.free_symbols):
            new[sym] = t(rhs.xreplace(new))
    return [sp.sympify(e).xreplace(new) for e in exprs]
