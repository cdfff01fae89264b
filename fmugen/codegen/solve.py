"""Cholesky factorization and substitutions of a small dense SPD matrix, unrolled into C lines.

Input: the dimension n, the C expressions of the matrix entries and of each right-hand side, and
the :class:`~fmugen.codegen.config.CConfig`. Output: lines of straight-line C (strings only) and
their operation counts.

Used where one factor serves many right-hand sides (``dqdd/dx = -M^-1 dtau/dx``, 3n columns):
unrolled, the factor and the substitutions are one basic block with the expressions around them,
so the compiler schedules them together, and each row costs one reciprocal instead of one
division per right-hand side (the divisions of a loop-based substitution are a serial chain).
Entries known to be zero (the unit columns of ``M^-1``) are skipped.

Above :attr:`~fmugen.codegen.config.CConfig.unrolled_max` coordinates the unrolled solves'
O(n^3) lines dominate the code and its compile: :func:`tree_solve_lines` calls the loops of
fmugen_linalg.h instead, on the tree pattern of M (:func:`tree_parents`), whose factor has no
fill-in.
"""
from __future__ import annotations

from collections.abc import Callable

from .config import CConfig


def _ops(adds: int = 0, muls: int = 0) -> dict[str, int]:
    return {"adds": adds, "muls": muls, "funcs": 0}


def factor_lines(n: int, entry: Callable[[int, int], str], config: CConfig) -> tuple[list[str], dict[str, int]]:
    """``M = L L^T``: declares ``L<i>_<j>`` (j <= i) and ``r<i> = 1 / L<i>_<i>``, then returns
    ``FMUGEN_ERR_NOT_PD`` unless every pivot is positive and finite.

    Parameters
    ----------
    n
        The dimension.
    entry
        ``entry(i, j)`` is the C expression of ``M[i][j]`` for ``j <= i`` (the lower triangle).
    config
        The real type and its literals.
    """
    real, one = config.real, config.literal(1.0)
    sqrt = "sqrtf" if config.precision == "float" else "sqrt"
    lines, ops = [], _ops()
    for i in range(n):
        for j in range(i + 1):
            products = [f"L{i}_{k}*L{j}_{k}" for k in range(j)]
            s = " - ".join([f"({entry(i, j)})", *products])
            ops["adds"] += len(products)
            ops["muls"] += len(products)
            if i == j:
                lines += [f"const {real} d{i} = {s};", f"const {real} L{i}_{i} = {sqrt}(d{i});",
                          f"const {real} r{i} = {one}/L{i}_{i};"]
                ops["funcs"] += 1
                ops["muls"] += 1
            else:
                lines.append(f"const {real} L{i}_{j} = ({s})*r{j};")
                ops["muls"] += 1
    positive = " && ".join(f"d{i} > 0" for i in range(n))
    total = " + ".join(f"d{i}" for i in range(n))
    lines += [f"if (!({positive}) || !isfinite({total})) {{", "    return FMUGEN_ERR_NOT_PD;", "}"]
    return lines, ops


def substitute_lines(n: int, rhs: Callable[[int], str | None], out: Callable[[int], str],
                     config: CConfig) -> tuple[list[str], dict[str, int]]:
    """One solve ``x = L^-T L^-1 b`` after :func:`factor_lines`, in a block of its own.

    ``rhs(i)`` is the C expression of ``b_i`` (``None`` for a zero), ``out(i)`` the lvalue that
    receives ``x_i``.
    """
    real = config.real
    lines, ops = ["{"], _ops()
    z: dict[int, bool] = {}
    for i in range(n):  # L z = b
        b = rhs(i)
        products = [f"L{i}_{k}*z{k}" for k in range(i) if z[k]]
        z[i] = bool(products) or b is not None
        if not z[i]:
            continue
        s = " - ".join([f"({b})", *products]) if b is not None else "-(" + " + ".join(products) + ")"
        lines.append(f"    const {real} z{i} = ({s})*r{i};")
        ops["adds"] += len(products) - (b is None)
        ops["muls"] += len(products) + 1
    w: dict[int, bool] = {}
    for i in reversed(range(n)):  # L^T x = z
        products = [f"L{k}_{i}*w{k}" for k in range(i + 1, n) if w[k]]
        w[i] = bool(products) or z[i]
        if not w[i]:
            lines.append(f"    {out(i)} = {config.literal(0.0)};")
            continue
        s = " - ".join([f"z{i}", *products]) if z[i] else "-(" + " + ".join(products) + ")"
        lines.append(f"    const {real} w{i} = ({s})*r{i};")
        lines.append(f"    {out(i)} = w{i};")
        ops["adds"] += len(products) - (not z[i])
        ops["muls"] += len(products) + 1
    return lines + ["}"], ops


def solve_lines(n: int, matrix: Callable[[int, int], str], rhs: Callable[[int], str], out: Callable[[int], str],
                config: CConfig) -> tuple[list[str], dict[str, int]]:
    """``x = M^-1 b``: :func:`factor_lines` of M (``matrix(i, j)``, j <= i, its lower triangle)
    and one :func:`substitute_lines` of b, with their operation counts added."""
    lines, ops = factor_lines(n, matrix, config)
    more, solve_ops = substitute_lines(n, rhs, out, config)
    return lines + more, add_ops(ops, solve_ops)


def tree_parents(M) -> list[int]:
    """The parent of each row of the symmetric matrix ``M`` (SymPy, zeros known) in the
    elimination tree of its ``L^T L`` factorization: rows are eliminated from the last one up,
    eliminating row ``k`` couples the rows of its nonzeros below the diagonal with each other
    (fill), and ``parent[k]`` is the last of them (-1 if none). Every nonzero of row ``k`` of L is
    then on the path from ``k`` to the root. A kinematic tree's mass matrix (coordinates numbered
    parents first) has no fill and the tree's own parents; a floating base's 6 x 6 block, whose
    zeros are not a tree's, becomes a chain with each root joint below its last row; a dense
    matrix, the chain ``parent[i] = i - 1``."""
    n = M.shape[0]
    below = [{j for j in range(i) if M[i, j] != 0} for i in range(n)]
    parent = [-1] * n
    for k in range(n - 1, -1, -1):
        rows = sorted(below[k])
        if rows:
            parent[k] = rows[-1]
        for a, b in ((a, b) for a in rows for b in rows if b < a):
            below[a].add(b)
    return parent


def ancestors(parent: list[int], i: int) -> list[int]:
    """The rows on the path from row ``i`` (excluded) to the root."""
    out, j = [], parent[i]
    while j >= 0:
        out.append(j)
        j = parent[j]
    return out


def tree_factor_lines(parent: list[int], config: CConfig, matrix: str = "L") -> tuple[list[str], dict[str, int]]:
    """``M = L^T L`` in place in the local array ``matrix`` (its rows filled on the tree
    pattern, :func:`tree_store_lines`) by ``fmugen_tree_factor``; returns ``FMUGEN_ERR_NOT_PD``
    unless every pivot is positive and finite. Declares ``parent``; the count is the loops'."""
    n, f = len(parent), config.suffix
    paths = [ancestors(parent, k) for k in range(n)]
    pairs = sum(len(paths[i]) + 1 for k in range(n) for i in paths[k])
    ops = {"adds": pairs, "muls": pairs + sum(len(p) for p in paths), "funcs": n}
    lines = [f"static const int parent[{n}] = {{{', '.join(map(str, parent))}}};",
             f"if (fmugen_tree_factor{f}({matrix}, parent, {n}) != FMUGEN_OK) {{",
             "    return FMUGEN_ERR_NOT_PD;", "}"]
    return lines, ops


def tree_store_lines(parent: list[int], entry: Callable[[int, int], str], matrix: str = "L") -> list[str]:
    """The stores of the lower triangle of M on the tree pattern (``entry(i, j)``, j <= i)."""
    n = len(parent)
    return [f"{matrix}[{i * n + j}] = {entry(i, j)};" for i in range(n) for j in [i, *ancestors(parent, i)]]


def tree_solve_lines(parent: list[int], out: str, cols: int, config: CConfig,
                     matrix: str = "L") -> tuple[list[str], dict[str, int]]:
    """Solve in place for each of the ``cols`` columns of the row-major n x cols array ``out``
    after :func:`tree_factor_lines` (``fmugen_tree_solve``); the count is the loops'."""
    n = len(parent)
    below = sum(len(ancestors(parent, k)) for k in range(n))
    ops = {"adds": 2 * below * cols, "muls": (2 * below + 2 * n) * cols, "funcs": 0}
    return [f"fmugen_tree_solve{config.suffix}({matrix}, parent, {n}, {out}, {cols});"], ops


def add_ops(*counts: dict[str, int]) -> dict[str, int]:
    """The sum of operation counts (keys of the first)."""
    return {k: sum(c.get(k, 0) for c in counts) for k in counts[0]}


__all__ = ["add_ops", "ancestors", "factor_lines", "solve_lines", "substitute_lines", "tree_factor_lines",
           "tree_parents", "tree_solve_lines", "tree_store_lines"]
