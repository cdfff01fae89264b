"""The content of a model's report: its tables, its equations and the operation counts.

Input: a :class:`~fmugen.derive.Dynamics`. Output: :class:`Equations`, everything the HTML and
LaTeX writers print, as plain data and SymPy expressions (the writers hold no mathematics).

Size rule: a result (M, the velocity terms, g, T, U) is shown *in full* (expanded, simplified,
every entry one expression in q, qd and the parameters) when evaluating it from the tape costs
at most :data:`FULL_OPS` operations; otherwise *entry by entry*: each entry as the expression of
the tape's named intermediates ``x_k`` it reads, followed by those intermediates in evaluation
order (the form the C code computes). In full, the velocity terms are the Christoffel symbols
``c_kij = 1/2 (dm_kj/dq_i + dm_ki/dq_j - dm_ij/dq_k)`` of M (the non-zero ones with ``i <= j``);
entry by entry they are the matrix S of the tape, whose ``S_kj = sum_i c_kij qd_i``.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..derive import Dynamics
from ..derive.tape import TapeSymbol

#: A result whose tape closure costs at most this many operations (adds + muls + function calls)
#: is shown expanded and simplified: the planar and Cartesian examples are (the double pendulum's
#: M, T, U and g), a spatial arm's are not; SymPy's simplify takes minutes on its g alone.
FULL_OPS = 40
#: The base parameters are computed by default for models of at most this many coordinates
#: (their exact regrouping costs seconds beyond it; ``base_parameters=True`` forces them).
BASE_MAX_COORDINATES = 6


@dataclass(frozen=True)
class Entry:
    """One typeset equation ``lhs = rhs``: ``lhs`` as (name, subscript indices), ``rhs`` SymPy."""

    name: str
    indices: tuple[int, ...]
    rhs: sp.Expr


@dataclass(frozen=True)
class Block:
    """A result as equations: its entries and, entry by entry, the intermediates they read."""

    title: str
    entries: tuple[Entry, ...]
    intermediates: tuple[tuple[sp.Symbol, sp.Expr], ...]
    full: bool
    note: str = ""


@dataclass(frozen=True)
class Equations:
    """Everything a report shows (see the module docstring)."""

    name: str
    description: str
    source: str
    parameters: tuple[tuple[str, str, str, str], ...]
    coordinates: tuple[tuple[str, str, str, str, str], ...]
    links: tuple[tuple[str, str, str, str], ...]
    tree: tuple[tuple[str, int], ...]
    blocks: tuple[Block, ...]
    operations: tuple[tuple[str, int, int, int], ...]
    base: tuple[tuple[str, sp.Expr], ...] | None
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    dimensions: str = ""


def _file_name(source: object) -> str:
    """The model file's name without its folder: a report (and the FMU carrying it) must not depend
    on where the file was read from."""
    from pathlib import PurePath

    return PurePath(str(source)).name


def _number(x: object) -> str:
    return f"{float(x):.6g}"


def _limits(c) -> str:
    if c.limits is None or c.limits.lower is None or c.limits.upper is None:
        return ""
    return f"[{_number(c.limits.lower)}, {_number(c.limits.upper)}]"


def _cost(dyn: Dynamics, exprs: list[sp.Expr]) -> int:
    ops = dyn.program.tape.operations(exprs)
    return ops["adds"] + ops["muls"] + ops["funcs"]


def _simplified(e: sp.Expr) -> sp.Expr:
    """Expanded, with sums of angles gathered (cos(q1) cos(q2) - sin(q1) sin(q2) -> cos(q1 + q2))
    and common factors pulled out; ``sympy.simplify`` reads no better here and costs seconds."""
    return sp.factor_terms(sp.trigsimp(sp.expand(sp.expand_trig(e))))


def _block(dyn: Dynamics, title: str, name: str, matrix: sp.Matrix, symmetric: bool = False) -> Block:
    """``matrix`` (tape expressions) in full or entry by entry, by :data:`FULL_OPS`."""
    tape = dyn.program.tape
    rows, cols = matrix.shape
    cells = [(r, c) for r in range(rows) for c in range(cols) if not symmetric or c >= r]
    full = _cost(dyn, [matrix[r, c] for r, c in cells]) <= FULL_OPS

    def label(r: int, c: int) -> tuple[int, ...]:
        return () if name in ("T", "U") else (r + 1,) if name == "g" else (r + 1, c + 1)

    if full:
        entries = tuple(Entry(name, label(r, c), _simplified(tape.expand(matrix[r, c]))) for r, c in cells)
        return Block(title, entries, (), True)
    entries = tuple(Entry(name, label(r, c), matrix[r, c]) for r, c in cells)
    order = tape.closure([matrix[r, c] for r, c in cells])
    return Block(title, entries, tuple(tape.entries[i] for i in order), False)


def christoffel_symbols(M: sp.Matrix, q: tuple[sp.Symbol, ...]) -> list[tuple[tuple[int, int, int], sp.Expr]]:
    """The non-zero ``c_kij`` with ``i <= j`` (0-based), simplified, of a plain-SymPy M."""
    n = len(q)
    found = []
    for k in range(n):
        for i in range(n):
            for j in range(i, n):
                c = (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k])) / 2
                c = _simplified(c)
                if c != 0:
                    found.append(((k, i, j), c))
    return found


def _velocity_block(dyn: Dynamics, M: Block) -> Block:
    S = dyn.program.outputs["S"]
    if dyn.floating_base:  # no Christoffel symbols in the base-frame velocity (derive/free_flyer.py)
        return _block(dyn, "S(q, v), with S v the Coriolis and centrifugal terms (Pinocchio's Coriolis matrix; "
                      "v the base's velocity in its frame, then the joints')", "S", S)
    if M.full:
        # the symbols of the M shown, so that what is typeset is what the test re-derives
        Mx = sp.zeros(dyn.dof, dyn.dof)
        for e in M.entries:
            r, c = e.indices[0] - 1, e.indices[1] - 1
            Mx[r, c] = Mx[c, r] = e.rhs
        entries = tuple(Entry("c", tuple(i + 1 for i in kij), c) for kij, c in christoffel_symbols(Mx, dyn.q))
        return Block("Christoffel symbols of the first kind", entries, (), True)
    return _block(dyn, "S(q, q̇), with S q̇ the Coriolis and centrifugal terms", "S", S)


def operation_counts(dyn: Dynamics) -> tuple[tuple[str, int, int, int], ...]:
    """(C function, additions, multiplications, function calls) of the C library's dynamics."""
    from ..codegen import CConfig
    from ..codegen.functions import functions

    config = CConfig(regressor=False, derivatives=False, lagrangian_derivatives=False)
    return tuple((f.name, f.ops["adds"], f.ops["muls"], f.ops["funcs"]) for f in functions(dyn, config, bodies=False))


def base_parameter_rows(dyn: Dynamics) -> tuple[tuple[str, sp.Expr], ...]:
    """Each base parameter's name and its regrouping expression in the standard parameters."""
    from ..derive.base import base_of

    base = base_of(dyn)
    return tuple(zip(base.names, base.expressions))


def equations(dyn: Dynamics, base_parameters: bool | None = None, results: bool = True) -> Equations:
    """The content of the report of ``dyn``.

    ``base_parameters``: include the base parameters (``None``: for at most
    :data:`BASE_MAX_COORDINATES` coordinates; never for a free Lagrangian model, which has no
    inertial parameters). ``results=False``: the model's tables and tree only, no equations and
    no operation counts (nothing is read from the tape, so nothing is derived or generated).
    """
    model = dyn.model
    params = tuple((p.name, _number(p.value), p.unit, p.description) for p in model.parameters)
    coords = []
    for i, c in enumerate(model.coordinates):
        driven = [link.name for link in model.links if link.coordinate == i]
        coords.append((c.name, c.kind, ", ".join(driven), _limits(c), _number(c.start)))
    names = [link.name for link in model.links]
    links = tuple((link.name, link.joint, names[link.parent] if link.parent >= 0 else "(base)",
                   model.coordinates[link.coordinate].name if link.coordinate >= 0 else "")
                  for link in model.links)
    tree = tuple((link.name, link.parent) for link in model.links)
    dimensions = ""
    if model.floating_base is not None:
        coords[:0] = _base_rows(model.floating_base)
        dimensions = (f"Floating base (Pinocchio's free-flyer): NQ = {dyn.nq} configuration entries "
                      f"q = (p, quaternion x y z w, joints) and NV = {dyn.nv} velocity entries "
                      "v = (v_b, ω_b, joint velocities), the base's linear and angular velocity in the base frame; "
                      "q̇ᵢ in the equations below is vᵢ, and M, g and the generalized forces have NV entries.")
    if not results:
        return Equations(model.name, model.description, _file_name(model.source), params, tuple(coords), links, tree,
                         (), (), None, dyn.q, dyn.qd, dimensions)
    out = dyn.program.outputs
    M = _block(dyn, "Inertia matrix M(q)", "M", out["M"], symmetric=True)
    blocks = (_block(dyn, "Kinetic energy T", "T", out["T"]), _block(dyn, "Potential energy U", "U", out["U"]),
              M, _velocity_block(dyn, M), _block(dyn, "Gravity terms g(q)", "g", out["g"]))
    wanted = base_parameters if base_parameters is not None else dyn.dof <= BASE_MAX_COORDINATES
    base = base_parameter_rows(dyn) if wanted and model.lagrangian is None and not dyn.fixed_parameters else None
    return Equations(model.name, model.description, _file_name(model.source), params, tuple(coords), links, tree, blocks,
                     operation_counts(dyn), base, dyn.q, dyn.qd, dimensions)


def _base_rows(base) -> list[tuple[str, str, str, str, str]]:
    """The coordinates table's rows of a floating base's seven configuration entries."""
    names = ("base x", "base y", "base z", "base quaternion x", "base quaternion y", "base quaternion z",
             "base quaternion w")
    kinds = ("free-flyer position (world)",) * 3 + ("free-flyer orientation",) * 4
    return [(n, k, base.name, "", _number(v)) for n, k, v in zip(names, kinds, base.start)]


def is_intermediate(symbol: sp.Basic) -> bool:
    """Whether ``symbol`` is one of the tape's named intermediates."""
    return isinstance(symbol, TapeSymbol)
