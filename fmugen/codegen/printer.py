"""The C99 printer of tape entries and results: SymPy expressions to C text.

Input: SymPy expressions over tape symbols, coordinates and parameters, each argument
symbol's C slot (``q[2]``, ``p[0]``) and the :class:`~fmugen.codegen.config.CConfig`. Output: C
expressions and ``const <real>`` declarations in that precision.
"""
from __future__ import annotations

import weakref

import sympy as sp
from sympy.codegen.ast import float32, real
from sympy.printing.c import C99CodePrinter

from ..derive.tape import TapeSymbol
from ..errors import DerivationError
from .config import CConfig
from .prepared import Prepared


#: Each tape's printed entries, per (config, argument slots): every function, and every
#: generate() call on the same derivation, prints a shared entry once.
_PRINTED: "weakref.WeakKeyDictionary[object, dict[tuple, dict[int, str]]]" = weakref.WeakKeyDictionary()


class CPrinter(C99CodePrinter):
    """C99 printer that maps each symbol to its array slot and writes small powers as products.

    In float precision SymPy's own type machinery does the rest: ``real`` is aliased to
    ``float32``, so literals get the suffix below and libm functions their ``f`` names.
    Constants such as pi, E and sqrt(2) are written as decimal literals in either precision:
    SymPy's ``M_PI``, ``M_SQRT2``, ... are POSIX macros that ``<math.h>`` does not define under
    ``-std=c99``.
    """

    type_literal_suffixes = {**C99CodePrinter.type_literal_suffixes, float32: "f"}

    def __init__(self, slots: dict[sp.Symbol, str], config: CConfig = CConfig(),
                 prepared: Prepared | None = None) -> None:
        # terms in SymPy's canonical order; no math macros (M_PI, M_SQRT2, ... are not C99)
        settings: dict = {"strict": True, "order": "none", "math_macros": {}}
        if config.precision == "float":
            settings["type_aliases"] = {real: float32}
        super().__init__(settings)
        self.config = config
        self._slots = slots
        self.prepared = prepared
        self._key = (config, prepared is not None, tuple(sorted((str(k), v) for k, v in slots.items())))
        self._tape: object = None
        self._lines: dict[int, str] = {}

    def entry(self, tape, i: int) -> str:
        """The C declaration of tape entry ``i`` (printed once per tape and argument slots,
        reused by every function and printer)."""
        if tape is not self._tape:
            self._tape = tape
            self._lines = _PRINTED.setdefault(tape, {}).setdefault(self._key, {})
        line = self._lines.get(i)
        if line is None:
            sym, rhs = tape.entries[i]
            line = self._lines[i] = f"const {self.config.real} {sym} = {self.doprint(rhs)};"
        elif self.prepared is not None:
            self.prepared.note(tape.entries[i][1])  # printed before: record what it reads all the same
        return line

    def skips(self, tape, i: int) -> bool:
        """Whether entry ``i`` is read from the prepared parameters instead of computed here."""
        return self.prepared is not None and tape.is_parameter_only(tape.entries[i][0])

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        if isinstance(expr, TapeSymbol):
            member = self.prepared.member(expr) if self.prepared is not None else None
            return member or expr.name
        try:
            return self._slots[expr]
        except KeyError:
            raise DerivationError(f"symbol {expr} has no C argument") from None

    def _print_NumberSymbol(self, expr: sp.NumberSymbol) -> str:
        """pi, E, EulerGamma, ...: a literal of the target type's precision (17 digits for
        double, 9 and the f suffix for float), through the Float printer like any literal."""
        return self._print_Float(sp.Float(expr.evalf(30), 30))

    _print_Pi = _print_Exp1 = _print_EulerGamma = _print_Catalan = _print_NumberSymbol
    _print_GoldenRatio = _print_TribonacciConstant = _print_NumberSymbol

    def _print_sin(self, expr: sp.sin) -> str:
        """double: ``fmugen_sin`` of fmugen_linalg.h (inline, no call; libm's float ``sinf``)."""
        if self.config.precision == "double":
            return f"fmugen_sin({self._print(expr.args[0])})"
        return super()._print_sin(expr)

    def _print_cos(self, expr: sp.cos) -> str:
        """double: ``fmugen_cos`` of fmugen_linalg.h (it shares its reduction with ``fmugen_sin``)."""
        if self.config.precision == "double":
            return f"fmugen_cos({self._print(expr.args[0])})"
        return super()._print_cos(expr)

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        """``(c1 ? e1 : (c2 ? e2 : ...))`` on one line (the last condition must be True)."""
        if expr.args[-1].cond != sp.true:
            raise DerivationError(f"a Piecewise without a default branch has no C value: {expr}")
        text = self._print(expr.args[-1].expr)
        for e, c in reversed(expr.args[:-1]):
            text = f"(({self._print(c)}) ? ({self._print(e)}) : ({text}))"
        return text

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.base, expr.exp
        one = f"1.0{self.config.suffix}"
        if exp.is_Integer and 1 < abs(int(exp)) <= 4:
            b = self.parenthesize(base, 50)  # tighter than any binary operator
            prod = "*".join([b] * abs(int(exp)))
            return f"({prod})" if exp > 0 else f"({one}/({prod}))"
        if exp == -1:
            return f"({one}/{self.parenthesize(base, 50)})"
        return super()._print_Pow(expr)
