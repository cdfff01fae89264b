"""The tape: a straight-line program of named intermediates, the form the recursions build.

Input: small SymPy expressions, recorded in evaluation order. Output: a :class:`Tape` whose
entries ``(symbol, expression)`` the code generator prints in order, and the full SymPy
expression of any result on demand (:meth:`Tape.expand`).

Every non-trivial value of a recursion (a sine, a rotated vector component, a composite
inertia entry) becomes one entry whose expression refers only to earlier entries, the
coordinates and the parameters. Expressions therefore stay a few operations long: building
the tape is linear in its length, and identical entries are shared when they are recorded
(hash-consing, also of negated expressions), so the code generator has little left to find.
"""
from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import sympy as sp


class TapeSymbol(sp.Symbol):
    """The symbol of a tape entry (a subclass, so it never equals a model's own symbol)."""


def count_operations(exprs: Iterable[sp.Basic]) -> dict[str, int]:
    """Additions, multiplications (divisions included) and function calls in ``exprs``.

    A factor of -1 costs nothing (it folds into a subtraction), as do integer powers' bases.
    """
    counts = {"adds": 0, "muls": 0, "funcs": 0}

    def visit(e: sp.Basic) -> None:
        if e.is_Atom:
            return
        if e.is_Add:
            counts["adds"] += len(e.args) - 1
        elif e.is_Mul:
            factors = [a for a in e.args if a not in (sp.S.NegativeOne, sp.S.One)]
            counts["muls"] += max(len(factors) - 1, 0)
        elif e.is_Pow:
            if e.exp.is_Integer:
                counts["muls"] += abs(int(e.exp)) - 1 + (1 if e.exp < 0 else 0)
            else:
                counts["funcs"] += 1
        elif isinstance(e, sp.Function):
            counts["funcs"] += 1
        for a in e.args:
            visit(a)

    for e in exprs:
        visit(e)
    return counts


class Tape:
    """A straight-line program under construction.

    Parameters
    ----------
    varying
        The run-time inputs (q, qd, qdd, u, external forces). An entry that depends on none of
        them, directly or through earlier entries, is *parameter-only*.
    prefix
        Name stem of the entry symbols (``x0``, ``x1``, ...).
    """

    def __init__(self, varying: Iterable[sp.Symbol], prefix: str = "x") -> None:
        self.entries: list[tuple[TapeSymbol, sp.Expr]] = []
        self.prefix = prefix
        self._index: dict[sp.Expr, TapeSymbol] = {}
        self._position: dict[TapeSymbol, int] = {}
        self._deps: list[tuple[int, ...]] = []
        self._varying_inputs = frozenset(varying)
        self._varying: set[TapeSymbol] = set()
        self._expanded: dict[TapeSymbol, sp.Expr] = {}
        self._counts: dict[int, dict[str, int]] = {}  # entry position -> count_operations of it

    def __len__(self) -> int:
        return len(self.entries)

    def __call__(self, expr: sp.Expr | int | float) -> sp.Expr:
        """Record ``expr`` and return the symbol that stands for it.

        Numbers, symbols and negated symbols are returned as they are; an expression that
        is already on the tape (or whose negative is) returns the existing symbol.
        """
        expr = sp.sympify(expr)
        if expr.is_Atom:
            return expr
        if expr.is_Mul and len(expr.args) == 2 and expr.args[0] is sp.S.NegativeOne and expr.args[1].is_Atom:
            return expr
        hit = self._index.get(expr)
        if hit is not None:
            return hit
        neg = -expr
        hit = self._index.get(neg)
        if hit is not None:
            return -hit
        sym = TapeSymbol(f"{self.prefix}{len(self.entries)}")
        deps = tuple(sorted(self._position[s] for s in expr.free_symbols if isinstance(s, TapeSymbol)))
        self._position[sym] = len(self.entries)
        self._index[expr] = sym
        self.entries.append((sym, expr))
        self._deps.append(deps)
        if any(self.entries[d][0] in self._varying for d in deps) or (expr.free_symbols & self._varying_inputs):
            self._varying.add(sym)
        return sym

    def copy(self) -> "Tape":
        """An independent copy: what is recorded on it is not recorded here."""
        other = Tape(self._varying_inputs, self.prefix)
        other.entries, other._index, other._position = list(self.entries), dict(self._index), dict(self._position)
        other._deps, other._varying = list(self._deps), set(self._varying)
        other._expanded, other._counts = dict(self._expanded), dict(self._counts)
        return other

    def adopt(self, other: "Tape") -> None:
        """Take over what ``other``, a :meth:`copy` of this tape recorded on since, holds: what
        was tried on the copy and kept is then not recorded a second time."""
        n = len(self.entries)
        if len(other.entries) < n or (n and other.entries[n - 1] != self.entries[n - 1]):
            raise ValueError("adopt: the other tape is not a copy of this one")
        self.entries, self._index, self._position = other.entries, other._index, other._position
        self._deps, self._varying = other._deps, other._varying
        self._expanded, self._counts = other._expanded, other._counts

    def vector(self, exprs: Iterable[sp.Expr]) -> list[sp.Expr]:
        """Record each component of a vector."""
        return [self(e) for e in exprs]

    def definition(self, sym: sp.Symbol) -> sp.Expr:
        """The expression a tape symbol stands for (one level: in terms of earlier entries)."""
        return self.entries[self._position[sym]][1]

    def owns(self, sym: sp.Symbol) -> bool:
        """Whether ``sym`` is an entry of this tape."""
        return sym in self._position

    def position(self, sym: sp.Symbol) -> int:
        """The index of entry ``sym`` in :attr:`entries`."""
        return self._position[sym]

    def dependencies(self, i: int) -> tuple[int, ...]:
        """The positions of the entries that entry ``i`` reads directly."""
        return self._deps[i]

    def is_parameter_only(self, sym: sp.Symbol) -> bool:
        """Whether a tape symbol depends on the parameters only (not on q, qd, ...)."""
        return isinstance(sym, TapeSymbol) and sym not in self._varying

    def closure(self, exprs: Iterable[sp.Expr]) -> list[int]:
        """Positions of the entries that ``exprs`` need, in evaluation order."""
        wanted: set[int] = set()
        stack = [self._position[s] for e in exprs for s in sp.sympify(e).free_symbols if isinstance(s, TapeSymbol)]
        while stack:
            i = stack.pop()
            if i not in wanted:
                wanted.add(i)
                stack.extend(self._deps[i])
        return sorted(wanted)

    def operations(self, exprs: list[sp.Expr], prepared: bool = False) -> dict[str, int]:
        """Operation counts of evaluating ``exprs``: their tape closure and themselves.

        Besides ``adds``, ``muls`` and ``funcs`` the result holds ``parameter_ops``: the
        additions and multiplications of the parameter-only entries among them (work that a
        fixed-parameter build folds into constants). ``prepared``: those entries are computed
        elsewhere, once per change of the parameters, and left out of ``adds``, ``muls`` and
        ``funcs``.
        """
        order = self.closure(exprs)
        ops = count_operations(exprs)
        fixed = 0
        for i in order:  # each entry counted once per tape, however many functions need it
            counts = self._counts.get(i)
            if counts is None:
                counts = self._counts[i] = count_operations([self.entries[i][1]])
            varying = self.entries[i][0] in self._varying
            if varying or not prepared:
                for key in ("adds", "muls", "funcs"):
                    ops[key] += counts[key]
            if not varying:
                fixed += counts["adds"] + counts["muls"]
        ops["parameter_ops"] = fixed
        return ops

    def expand(self, expr: sp.Expr) -> sp.Expr:
        """The expression with every tape symbol replaced by what it stands for (memoized)."""
        expr = sp.sympify(expr)
        order = self.closure([expr])
        for i in order:
            sym, rhs = self.entries[i]
            if sym not in self._expanded:
                self._expanded[sym] = rhs.xreplace(self._expanded)
        return expr.xreplace(self._expanded)

    def expand_matrix(self, m: sp.Matrix) -> sp.Matrix:
        """:meth:`expand` applied to every entry of a matrix."""
        return m.applyfunc(self.expand)


@dataclass(frozen=True)
class KinematicFrame:
    """A frame's pose and Jacobian as tape expressions.

    Attributes
    ----------
    name
        The frame's name (a link's, or a force point's).
    rotation
        3 x 3: the frame's axes in the base frame (its columns).
    origin
        3 x 1: the frame's origin in the base frame.
    jacobian
        6 x n: the angular velocity (rows 0-2), then the velocity of the origin (rows 3-5), in
        base-frame components, per unit of each coordinate's velocity.
    """

    name: str
    rotation: sp.Matrix
    origin: sp.Matrix
    jacobian: sp.Matrix


class DeferredOutputs(dict):
    """Outputs of which some are recorded only when first read.

    ``record()`` returns the deferred outputs, all of them at once, recorded on the tape after
    everything else: so the tape's numbering does not depend on which of them was read first,
    and a caller that reads none of them (an FMU's forward dynamics and energy) does not pay
    for them. ``later`` holds further groups ``(names, record)``, each recorded when one of its
    names is first read, after the groups before it (the symplectic integrator's recursions,
    read after the first derivatives' tangents: those keep their numbers). ``in`` and iteration
    see the deferred names too.
    """

    def __init__(self, ready: dict, deferred: tuple[str, ...], record, later: tuple = ()) -> None:
        super().__init__(ready)
        self._groups = [(tuple(deferred), record), *((tuple(names), r) for names, r in later)]
        self._lock = threading.Lock()  # (threads generating C from one derivation read them at once)

    def _complete(self, key: str | None = None) -> None:
        """Record the groups up to the one holding ``key`` (all of them for ``None``)."""
        with self._lock:
            for k, (names, record) in enumerate(self._groups):
                if record is not None:
                    self.update(record())
                    self._groups[k] = (names, None)
                if key in names:
                    break

    def __missing__(self, key: str):
        if any(key in names for names, _ in self._groups):
            self._complete(key)
            if dict.__contains__(self, key):
                return dict.__getitem__(self, key)
        raise KeyError(key)

    def __contains__(self, key: object) -> bool:
        return dict.__contains__(self, key) or any(key in names and record is not None
                                                   for names, record in self._groups)

    def get(self, key, default=None):
        return self[key] if key in self else default

    def __iter__(self):
        self._complete()
        return dict.__iter__(self)

    def keys(self):
        self._complete()
        return dict.keys(self)

    def items(self):
        self._complete()
        return dict.items(self)

    def values(self):
        self._complete()
        return dict.values(self)


class Program:
    """A tape and the results of a derivation as expressions of its entries.

    Attributes
    ----------
    tape
        The recorded intermediates.
    outputs
        Result name mapped to a matrix of tape expressions: ``M``, ``S``, ``c``, ``g``
        (n x n, n x 1), ``tau`` (``M qdd + c + g``, Newton-Euler), ``cg`` (``c + g``),
        ``Q_ext`` (``J^T F``), ``T`` and ``U`` (1 x 1).
    qdd
        The acceleration symbols ``tau`` uses.
    inputs
        The external force and moment symbols ``Q_ext`` uses.
    frames
        Each kinematic frame's pose and Jacobian (:class:`KinematicFrame`; none for a free
        Lagrangian model).
    velocity
        A frame's name to the velocity of its origin (3 expressions, the frames' components),
        recorded on the tape when called, from the recursions' link velocities; ``None`` for a
        free Lagrangian model.
    """

    def __init__(self, tape: Tape, outputs: dict[str, sp.Matrix], qdd: tuple, inputs: tuple,
                 frames: tuple[KinematicFrame, ...] = (),
                 velocity: Callable[[str], list[sp.Expr]] | None = None) -> None:
        self.tape, self.outputs, self.qdd, self.inputs = tape, outputs, qdd, inputs
        self.frames, self.velocity = frames, velocity

    def expanded(self, name: str) -> sp.Matrix:
        """An output as a plain SymPy matrix in q, qd, qdd, the parameters and the inputs."""
        return self.tape.expand_matrix(self.outputs[name])

    def free_symbols(self, name: str) -> set[sp.Symbol]:
        """The model symbols (not tape symbols) an output depends on."""
        out = self.outputs[name]
        found = {s for e in out for s in e.free_symbols if not isinstance(s, TapeSymbol)}
        for i in self.tape.closure(list(out)):
            found |= {s for s in self.tape.entries[i][1].free_symbols if not isinstance(s, TapeSymbol)}
        return found
