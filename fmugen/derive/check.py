"""The build-time check of a derivation: is M(q) positive definite with the default parameters?

Input: :class:`~fmugen.derive.Dynamics`. Output: the warnings (one line each) about
configurations where M is singular, or a :class:`~fmugen.errors.DerivationError` when M is
singular everywhere it was evaluated, naming the cause (a link whose inertia is not physical,
or the joints that drive no inertia) and a fix that the model's kind of file allows.

M is evaluated numerically from the tape (each entry once, vectorised over the configurations),
so the check costs milliseconds even for a 40-joint humanoid: the first configuration is q = 0
(moved into the joint limits), the others are seeded random ones within the URDF's position
limits (or within [-pi, pi] rad and [-1, 1] m where a joint has none).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import sympy as sp

from ..errors import SingularInertiaError
from ..model import Model
from .lagrange import Dynamics

#: An eigenvalue of M at most this fraction of the largest one counts as 0 (M singular).
SINGULAR = 1e-12
#: numpy functions for the SymPy functions an expression may hold (see model/expressions.py).
_FUNCTIONS = {
    "sin": np.sin, "cos": np.cos, "tan": np.tan, "asin": np.arcsin, "acos": np.arccos,
    "atan": np.arctan, "atan2": np.arctan2, "sinh": np.sinh, "cosh": np.cosh, "tanh": np.tanh,
    "exp": np.exp, "log": np.log, "Abs": np.abs, "sign": np.sign,
}


def evaluate(expr: sp.Expr, values: dict[sp.Symbol, object]):
    """``expr`` with numpy arrays (or floats) for its symbols, walked in NumPy (a tape entry is a
    few operations; anything but sums, products, powers and the common functions goes through
    SymPy's own translation)."""
    if expr.is_Symbol:
        return values[expr]
    if expr.is_Atom:
        return float(expr)  # a number, or pi
    args = [evaluate(a, values) for a in expr.args]
    if expr.is_Add:
        return sum(args[1:], args[0])
    if expr.is_Mul:
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if expr.is_Pow:
        return np.power(np.asarray(args[0], dtype=float), args[1])
    function = _FUNCTIONS.get(type(expr).__name__)
    if function is not None:
        return function(*args)
    symbols = sorted(expr.free_symbols, key=str)  # anything else: SymPy's own printer
    return sp.lambdify(symbols, expr, "numpy")(*(values[s] for s in symbols))


def mass_matrices(dyn: Dynamics, q: np.ndarray) -> np.ndarray:
    """M at each row of ``q`` (shape ``(k, n)``) with the default parameters: ``(k, n, n)``."""
    values: dict[sp.Symbol, object] = {s: float(v) for s, v in dyn.defaults.items()}
    values.update({s: q[:, i] for i, s in enumerate(dyn.q)})
    tape, M = dyn.program.tape, dyn.program.outputs["M"]
    n, k = dyn.nv, q.shape[0]
    out = np.empty((k, n, n))
    # an M that is not finite somewhere (T in 1/x at x = 0) fails the check as not positive
    # definite; numpy's warnings would only print a line of this file before that message
    with np.errstate(all="ignore"):
        for i in tape.closure(list(M)):
            symbol, rhs = tape.entries[i]
            values[symbol] = evaluate(rhs, values)
        for r in range(n):
            for c in range(n):
                out[:, r, c] = np.broadcast_to(evaluate(M[r, c], values), (k,))
    return out


#: How the messages name the velocities of a floating base (base frame: linear, then angular).
BASE_VELOCITIES = ("base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz")


def configurations(dyn: Dynamics, count: int, seed: int) -> np.ndarray:
    """``count`` configurations: q = 0 moved into the limits, then seeded random ones in them."""
    rng = np.random.default_rng(seed)
    lower, upper = np.empty(dyn.dof), np.empty(dyn.dof)
    for i, c in enumerate(dyn.model.coordinates):
        if c.limits is not None and c.limits.bounded:
            lower[i], upper[i] = c.limits.lower, c.limits.upper
        else:
            lower[i], upper[i] = (-math.pi, math.pi) if c.kind == "revolute" else (-1.0, 1.0)
    joints = dyn.model.dof
    first = np.clip(np.zeros(joints), lower[:joints], upper[:joints])
    q = np.vstack([first, rng.uniform(lower[:joints], upper[:joints], (count - 1, joints))])
    if not dyn.floating_base:
        return q
    # the base at the origin, turned by the identity and then by random unit quaternions (x y z w)
    turns = rng.normal(size=(count, 4))
    turns[0] = (0, 0, 0, 1)
    turns /= np.linalg.norm(turns, axis=1, keepdims=True)
    return np.hstack([np.zeros((count, 3)), turns, q])


def _weak_joints(M: np.ndarray, names: tuple[str, ...]) -> tuple[list[str], str]:
    """The joints where M fails and how: ``"empty"`` (no inertia about their axis: a zero
    diagonal entry), else ``"singular"`` or ``"indefinite"`` along the eigenvector of the
    smallest eigenvalue (the joints it moves)."""
    eig, vectors = np.linalg.eigh(M)
    scale = max(float(np.max(np.abs(eig))), 1e-300)
    empty = [names[k] for k in range(len(names)) if M[k, k] <= SINGULAR * scale]
    if empty:
        return empty, "empty"
    moved = [names[k] for k in np.flatnonzero(np.abs(vectors[:, 0]) > 0.1)]
    return moved, "indefinite" if eig[0] < -SINGULAR * scale else "singular"


def _positive_definite(M: np.ndarray) -> bool:
    eig = np.linalg.eigvalsh(M)
    return bool(np.all(np.isfinite(eig)) and eig[0] > SINGULAR * max(float(np.max(np.abs(eig))), 1e-300))


def check_mass_matrix(dyn: Dynamics, samples: int = 5, seed: int = 0) -> tuple[str, ...]:
    """Check that M(q) is positive definite, with the default parameters, at a few configurations.

    Parameters
    ----------
    dyn
        A derivation (tunable or fixed parameters).
    samples
        Configurations to evaluate M at: q = 0 (moved into the joint limits) and random ones.
    seed
        Seed of the random configurations (the check is deterministic).

    Returns
    -------
    tuple of str
        One warning line (``<file>: M is not positive definite at q = [...] ...``) if M is
        singular or indefinite at some but not all of the configurations; empty if it is
        positive definite at all of them.

    Raises
    ------
    SingularInertiaError
        A :class:`~fmugen.errors.DerivationError`, if M is not positive definite at any of
        them: the message names a link whose inertia is not physical (a negative mass or
        principal moment), else the joints whose subtree has no inertia about their axis (or,
        for a free Lagrangian, the velocities in which T is not positive definite), and
        suggests a fix that applies to the file (``--lock`` only for a URDF); its ``joints``
        are the joints M fails along.
    """
    q = configurations(dyn, samples, seed)
    matrices = mass_matrices(dyn, q)
    bad = [k for k in range(len(q)) if not _positive_definite(matrices[k])]
    if not bad:
        return ()
    names = (BASE_VELOCITIES if dyn.floating_base else ()) + dyn.joint_names
    joints, how = _weak_joints(matrices[bad[0]], names)
    listed = ", ".join(joints)
    source = dyn.model.source
    if len(bad) < len(q):
        where = "[" + ", ".join(f"{v:.4g}" for v in q[bad[0]]) + "]"
        return (f"{source}: M is not positive definite at q = {where} (along {listed}), "
                f"positive definite at {len(q) - len(bad)} of {len(q)} configurations tested: "
                "forward dynamics fails where it is singular",)
    if dyn.model.lagrangian is not None:
        velocities = ", ".join(f"{j}_dot" for j in joints)
        raise SingularInertiaError(
            f"{source}: lagrangian.kinetic: T is not positive definite in the velocities "
            f"(the inertia matrix is singular or indefinite along {velocities} at every "
            f"configuration tested, with the default parameters)", tuple(joints))
    field, cause, fix = _diagnosis(dyn.model, joints, how, q[0])
    raise SingularInertiaError(
        f"{source}: {field + ': ' if field else ''}the inertia matrix M is not positive definite at any of "
        f"the {len(q)} configurations tested (default parameters): {cause}; {fix}", tuple(joints))


def _diagnosis(model: Model, joints: list[str], how: str, first: np.ndarray) -> tuple[str, str, str]:
    """The field to blame (or ``""``), the cause and the fix of an M that is nowhere positive
    definite, in the terms of the model's file: a TOML chain is fixed in the file (it takes no
    ``--lock``), a URDF tree also by locking a joint that moves no inertia."""
    urdf = Path(model.source).suffix.lower() == ".urdf"
    bad = _unphysical(model, urdf)
    if bad:
        field, cause = bad[0]
        fix = ("correct that <inertia> (--strict-inertia refuses such tensors when the file is read)" if urdf
               else "correct it in the file (or the --parameters overlay that sets it)")
        return field, cause, fix
    listed, plural = ", ".join(joints), len(joints) > 1
    if how == "empty":
        cause = (f"joint{'s' if plural else ''} {listed} drive{'' if plural else 's'} no inertia about "
                 f"{'their' if plural else 'its'} axis (a massless subtree, or all its mass on the axis)")
    elif how == "singular":
        cause = f"M is singular along joint{'s' if plural else ''} {listed} (they move no inertia together)"
    else:
        cause = f"M is indefinite along joint{'s' if plural else ''} {listed}"
    if how == "indefinite":  # and no body is to blame: a sum of valid bodies is not indefinite
        return "", cause, ("check the links' <inertial> (--strict-inertia refuses tensors that are not physical)"
                           if urdf else "check the links' mass and inertia (and the --parameters overlay)")
    names = [link.name for link in model.links]
    if not urdf:
        fields = ", ".join(f"links[{names.index(j)}]" for j in joints if j in names)
        return "", cause, (f"give {fields or 'the links'} (or a link after {'them' if plural else 'it'}) inertia "
                           "about the joint axis in the file: a mass off the axis, or a moment about it")
    values = {j: float(first[model.joint_names.index(j)]) for j in joints}  # 0, moved into the limits
    flags = " ".join(f"--lock {j}={v:g}" for j, v in values.items())
    keywords = ", ".join(f"{j!r}: {v!r}" for j, v in values.items())
    return "", cause, (f"lock {'them' if plural else 'it'} ({flags}, or lock={{{keywords}}} in load_model) "
                       "or give the links inertia")


def _unphysical(model: Model, urdf: bool) -> list[tuple[str, str]]:
    """(field, what is wrong) of each body that is not physical with the default parameters (a
    negative mass, or a negative principal moment about its centre of mass: then M is indefinite
    whatever the joints do), then of each negative reflected rotor inertia ``n**2 Im``.

    A URDF link merged into the body of a joint is found through its frame (:attr:`Model.frames`)."""
    values = model.defaults()
    found = []
    for k, link in enumerate(model.links):
        parts = link.body.parts or ((None, None, None, None),)
        for mass, _, inertia, frame in parts:
            if mass is None:  # the body as a whole: its inertia about the CoM from the first moment
                m = float(link.body.mass.xreplace(values))
                h = np.array(link.body.first_moment.xreplace(values), dtype=float).ravel()
                I = np.array(link.body.inertia.xreplace(values), dtype=float)
                I = I - (h @ h * np.eye(3) - np.outer(h, h)) / m if m > 0 else I
            else:
                m, I = float(mass.xreplace(values)), np.array(inertia.xreplace(values), dtype=float)
            moments = np.linalg.eigvalsh(I)
            if m >= 0 and moments[0] >= -1e-9 * max(float(np.abs(moments).max()), 1e-300):
                continue
            what = (f"mass {m:g} kg" if m < 0 else "principal moments (" + ", ".join(f"{w:.3g}" for w in moments)
                    + ") kg.m2 about its centre of mass, not all >= 0: not a physical inertia")
            if not urdf:
                found.append((f"links[{k}].{'mass' if m < 0 else 'inertia'}", f"link {link.name} has {what}"))
                continue
            owners = [f.name for f in model.frames if f.link == k and frame is not None and f.pose == frame]
            field = f"link[{owners[0]}].inertial.{'mass' if m < 0 else 'inertia'}" if len(owners) == 1 else ""
            found.append((field, f"the {'link ' + owners[0] if len(owners) == 1 else 'body'} moved by joint "
                                 f"{link.name} has {what}"))
    for k, (link, drive) in enumerate(zip(model.links, model.drives)):
        rotor = float((drive.gear_ratio**2 * drive.motor_inertia).xreplace(values))
        if rotor < 0:
            found.append((f"links[{k}].motor.inertia" if not urdf else "",
                          f"the rotor of joint {link.name} reflects a negative inertia n**2 Im = {rotor:g} kg.m2"))
    return found
