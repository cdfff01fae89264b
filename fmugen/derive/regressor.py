"""The dynamics' linearity in the inertial parameters: the regressor ``tau = Y(q, qd, qdd) pi``.

Input: :class:`~fmugen.derive.Dynamics` of a kinematic tree. Output: :class:`Regressor`, the
n x P matrix ``Y`` as expressions of its own tape, the names of the standard parameters ``pi``
and their values as expressions of the model's parameters.

The standard parameters, in this order (P = 10 per link + the drive columns):

* per link (model link order), about the origin of its *joint frame* (z along the joint axis,
  :mod:`fmugen.derive.joints`; for a URDF joint with axis z it is the link frame) and in its
  axes: ``XX, XY, XZ, YY, YZ, ZZ`` (the inertia about the origin, ``I_o = I_c + m [c]x^T [c]x``),
  ``MX, MY, MZ`` (the first moment ``m c``) and ``M``, named ``<key>_<joint name>``;
* per coordinate whose drive has them: ``Ia`` (the rotor inertia ``n^2 I_m``, column
  ``qdd_j``), ``Fv`` (the viscous coefficient ``b + n^2 b_m``, column ``qd_j``) and ``Fc`` (the
  Coulomb level, column ``tanh(qd_j / v_c)``), named ``<key>_<coordinate name>``.

``Y`` is derived by recording the Newton-Euler recursion again on a fresh tape, with the ten
parameters of each body as symbols, and taking each column as the exact forward-mode
derivative ``d tau / d pi_j`` (:class:`~fmugen.derive.derivatives._Tangents`): tau is linear in
them, so the columns contain no parameter symbol. The kinematics (and gravity) keep the model's
parameters, so ``Y`` takes ``p`` like every other function. External forces are not part of
``Y pi`` (it is the inverse dynamics at ``fext = 0``).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

import sympy as sp

from ..errors import DerivationError
from ..model import Body
from .derivatives import _Tangents
from .lagrange import Dynamics, parameter_values
from .recursions import _Tree
from .spatial import Inertia, SYM
from .tape import Tape

#: The ten barycentric keys of a body, in the order of ``pi``.
BODY_KEYS = ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M")
_INERTIA = {"XX": (0, 0), "XY": (0, 1), "XZ": (0, 2), "YY": (1, 1), "YZ": (1, 2), "ZZ": (2, 2)}


@dataclass(frozen=True)
class Regressor:
    """``tau = Y pi`` of a derived model (see the module docstring for the order of ``pi``).

    Attributes
    ----------
    tape
        The tape ``Y`` is recorded on (its own, not the derivation's).
    Y
        n x P, expressions of tape entries, q, qd, qdd and the model's (kinematic) parameters.
    names
        The standard parameters' names.
    standard
        Their values as expressions of the model's parameters (numbers when fixed).
    links
        Per body: the index of its link in ``model.links`` (bodies come first in ``pi``; -1 a
        floating base's body, the first).
    coordinates
        Per drive column after the bodies: ``(key, coordinate index)``.
    floating_base
        Whether the rows are a floating base's (NV, the base's six first; q of NQ entries).
    """

    tape: Tape
    Y: sp.Matrix
    names: tuple[str, ...]
    standard: tuple[sp.Expr, ...]
    links: tuple[int, ...]
    coordinates: tuple[tuple[str, int], ...]
    floating_base: bool = False

    @property
    def symbols(self) -> tuple[sp.Symbol, ...]:
        """A symbol per standard parameter (named as it), for the base parameters' expressions."""
        return tuple(sp.Symbol(name) for name in self.names)


_LOCK = threading.Lock()


def regressor(dyn: Dynamics) -> Regressor:
    """The regressor of ``dyn`` (derived once per derivation, then cached)."""
    with _LOCK:
        if "regressor" not in dyn._expanded:
            dyn._expanded["regressor"] = _regressor(dyn)
    return dyn._expanded["regressor"]


def _regressor(dyn: Dynamics) -> Regressor:
    model = dyn.model
    if model.lagrangian is not None or not (model.links or model.floating_base):
        raise DerivationError(f"{model.source}: the regressor needs a kinematic tree (links), "
                              "not a free Lagrangian model")
    values = parameter_values(model) if dyn.fixed_parameters else None
    n = dyn.nv
    qdd = dyn.program.qdd
    tree = _Tree(model, dyn.q, dyn.qd, qdd, values, [])
    names, standard, pis = [], [], []
    base = model.floating_base
    if base is not None:  # the base's body first (about the base frame's origin, in its axes)
        if base.name in {j.name for j in tree.joints}:
            raise DerivationError(f"{model.source}: floating_base: the base {base.name!r} is named as a joint; "
                                  "the regressor's parameters would share names (rename the link)")
        _standard(Body(tree.sub(base.body.mass), base.body.first_moment.applyfunc(tree.sub),
                       base.body.inertia.applyfunc(tree.sub)), base.name, names, standard, pis)
    for joint in tree.joints:
        _standard(joint.body, joint.name, names, standard, pis)
    inv = {v: k for k, v in _INERTIA.items()}
    bodies = [Inertia(pis[10 * i + 9], [pis[10 * i + 6], pis[10 * i + 7], pis[10 * i + 8]],
                      tuple(pis[10 * i + BODY_KEYS.index(inv[tuple(sorted(ab))])] for ab in SYM))
              for i in range(len(pis) // 10)]
    t = Tape([*dyn.q, *dyn.qd, *qdd], prefix="r")  # a clean tape: only what Y needs
    if base is not None:
        from .free_flyer import regressor_forces

        tau = regressor_forces(model, dyn.q, dyn.qd, qdd, values, t, bodies[0], bodies[1:])
    else:
        tree.t = t
        tree.maps = [type(m)(t, j, dyn.q[j.coordinate]) for m, j in zip(tree.maps, tree.joints)]
        tree.xd = [t(j.multiplier * dyn.qd[j.coordinate]) for j in tree.joints]
        tree.xdd = [t(j.multiplier * qdd[j.coordinate]) for j in tree.joints]
        tree.gravity = [t(g) for g in tree.gravity]
        tree.bodies = bodies
        tree.velocities()
        tau_x = tree.newton_euler(True, True)
        tau = [sp.S.Zero] * n
        for i, j in enumerate(tree.joints):
            tau[j.coordinate] += j.multiplier * tau_x[i]
        tau = [t(e) for e in tau]
    tangents = _Tangents(t)
    columns = [tangents.derivatives(tau, s) for s in pis]
    coords = []
    first = n - model.dof  # the joints' first entry of qd (after a floating base's six)
    for c, drive in enumerate(model.drives):
        name = model.coordinates[c].name
        unit = [sp.S.Zero] * n
        rotor = tree.sub(drive.gear_ratio) ** 2 * tree.sub(drive.motor_inertia)
        viscous = tree.sub(drive.viscous + drive.gear_ratio ** 2 * drive.motor_viscous)
        coulomb = tree.sub(drive.coulomb)
        k = first + c
        for key, value, column in (("Ia", rotor, qdd[k]), ("Fv", viscous, dyn.qd[k]),
                                   ("Fc", coulomb, sp.tanh(dyn.qd[k] / tree.sub(drive.coulomb_velocity)))):
            if sp.sympify(value) == 0:
                continue
            col = list(unit)
            col[k] = t(column)
            columns.append(col)
            names.append(f"{key}_{name}")
            standard.append(sp.sympify(value))
            coords.append((key, c))
    Y = sp.Matrix(n, len(columns), lambda k, j: columns[j][k])
    used = [t.entries[i][1] for i in t.closure(list(Y))] + list(Y)
    leftover = set().union(*(sp.sympify(e).free_symbols for e in used)) & set(pis)
    if leftover:  # cannot happen for a linear recursion; a guard against a future change
        raise DerivationError(f"{model.source}: the regressor is not linear in {sorted(map(str, leftover))}")
    links = ((-1,) if base is not None else ()) + tuple(range(len(tree.joints)))
    return Regressor(t, Y, tuple(names), tuple(sp.sympify(e) for e in standard), links, tuple(coords),
                     base is not None)


def _standard(b: Body, label: str, names: list, standard: list, pis: list) -> None:
    """A body's ten standard parameters: their names, values and symbols appended."""
    symbols = {k: sp.Symbol(f"_pi_{len(pis)}_{k}") for k in BODY_KEYS}
    pis.extend(symbols[k] for k in BODY_KEYS)
    names += [f"{k}_{label}" for k in BODY_KEYS]
    for k in BODY_KEYS:
        if k in _INERTIA:
            standard.append(b.inertia[_INERTIA[k]])
        elif k == "M":
            standard.append(b.mass)
        else:
            standard.append(b.first_moment["XYZ".index(k[1])])


__all__ = ["BODY_KEYS", "Regressor", "regressor"]
