"""The prepared parameters: the work that depends on the parameters only, done once per change.

Input: the tapes of a derived model, the parameters' C slots and the
:class:`~fmugen.codegen.config.CConfig`. Output: :class:`Prepared`, which the printers of every
generated function consult, and afterwards the text of ``<name>_prepare`` (a
:class:`~fmugen.codegen.functions.Function`) and the members of the ``<name>_prepared`` struct.

Every tape entry that depends on the parameters alone (a link's inertia carried into its joint
frame, products of masses and lengths, the regrouped parameters) is the same at every call
while the parameters stay. The generated functions therefore read such entries from a struct
``<name>_prepared`` that ``<name>_prepare(p, &w)`` fills from ``p``: the parameters themselves
(``w.p``), then each parameter-only entry that a function reads (a member named like the
entry). Entries that only feed other parameter-only entries stay local to ``<name>_prepare``.
The struct's members are known once every function has been printed: a printer records each
entry it reads from ``w``.
"""
from __future__ import annotations

import sympy as sp

from ..derive.tape import Tape, TapeSymbol

#: The name of the prepared-parameters argument of every ``*_prepared`` function.
ARG = "w"


class Prepared:
    """The parameter-only entries that the generated functions read from ``w``.

    Parameters
    ----------
    tapes
        The tapes whose entries the functions print (the derivation's; the regressor's).
    """

    def __init__(self, tapes: list[Tape]) -> None:
        self.tapes = [t for t in tapes if t is not None]
        self._read: dict[TapeSymbol, Tape] = {}

    def add_tape(self, tape: Tape) -> None:
        """Also read the parameter-only entries of ``tape`` from ``w``."""
        if all(t is not tape for t in self.tapes):
            self.tapes.append(tape)

    def tape_of(self, sym: sp.Symbol) -> Tape | None:
        """The tape on which ``sym`` is a parameter-only entry, or ``None``."""
        if not isinstance(sym, TapeSymbol):
            return None
        for tape in self.tapes:
            if tape.owns(sym) and tape.is_parameter_only(sym):
                return tape
        return None

    def member(self, sym: TapeSymbol) -> str | None:
        """``w->name`` for a parameter-only entry (recorded as read), else ``None``."""
        tape = self.tape_of(sym)
        if tape is None:
            return None
        self._read.setdefault(sym, tape)
        return f"{ARG}->{sym.name}"

    def note(self, expr: sp.Expr) -> None:
        """Record the parameter-only entries that ``expr`` reads."""
        for sym in sp.sympify(expr).free_symbols:
            self.member(sym)

    def members(self) -> list[tuple[Tape, TapeSymbol]]:
        """The recorded entries: per tape (in the order given), in tape order."""
        out = []
        for tape in self.tapes:
            mine = [s for s, t in self._read.items() if t is tape]
            out += [(tape, s) for s in sorted(mine, key=tape.position)]
        return out


def parameter_slots(slots: dict[sp.Symbol, str]) -> dict[sp.Symbol, str]:
    """The argument slots with each parameter ``p[j]`` read as ``w->p[j]``."""
    return {s: f"{ARG}->{v}" if v.startswith("p[") else v for s, v in slots.items()}


__all__ = ["ARG", "Prepared", "parameter_slots"]
