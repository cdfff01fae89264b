"""Typesetting: SymPy expressions as presentation MathML and as LaTeX, in the report's symbols.

Input: SymPy expressions. Output: MathML fragments and ``<math>`` equations, LaTeX strings.
``q1`` is typeset q₁, ``qd1`` q̇₁, a tape intermediate ``x12`` x₁₂ and a parameter by SymPy's
rule for names (``m1`` m₁, ``Ixx_link2`` I with subscripts).
"""
from __future__ import annotations

import re
from functools import lru_cache

import sympy as sp
from sympy.printing.mathml import MathMLPresentationPrinter

_VELOCITY = re.compile(r"^qd(\d+)$")
_COORDINATE = re.compile(r"^q(\d+)$")


class _MathML(MathMLPresentationPrinter):
    """SymPy's presentation MathML with q̇ for the velocities."""

    def _print_Symbol(self, sym, style="plain"):
        hit = _VELOCITY.match(sym.name)
        if hit is None:
            return super()._print_Symbol(sym, style)
        sub = self.dom.createElement("msub")
        over = self.dom.createElement("mover")
        over.setAttribute("accent", "true")
        base, dot, index = self.dom.createElement("mi"), self.dom.createElement("mo"), self.dom.createElement("mn")
        base.appendChild(self.dom.createTextNode("q"))
        dot.appendChild(self.dom.createTextNode("\u02d9"))
        index.appendChild(self.dom.createTextNode(hit.group(1)))
        over.appendChild(base)
        over.appendChild(dot)
        sub.appendChild(over)
        sub.appendChild(index)
        return sub


def _lhs_mathml(name: str, indices: tuple[int, ...]) -> str:
    if not indices:
        return mathml(sp.Symbol(name))
    index = ("<mo>,</mo>" if max(indices) > 9 else "").join(f"<mn>{i}</mn>" for i in indices)
    return f"<msub><mi>{name}</mi><mrow>{index}</mrow></msub>"


def mathml(expr: sp.Expr) -> str:
    """``expr`` as a presentation MathML fragment (no ``<math>`` element)."""
    return _MathML({"mul_symbol": None}).doprint(sp.sympify(expr))


@lru_cache(maxsize=4096)
def _atom(expr: sp.Basic) -> str:
    return mathml(expr)


def _negative(e: sp.Basic) -> bool:
    first = e.args[0] if e.is_Mul else e
    return bool(first.is_Number and first.is_negative)


def _factor(e: sp.Basic) -> str:
    body = _tape_mathml(e)
    return f"<mrow><mo>(</mo>{body}<mo>)</mo></mrow>" if e.is_Add or _negative(e) else body


def _magnitude(e: sp.Basic) -> str:
    """``|e|``'s markup for a term whose sign the caller writes (``_negative(e)``)."""
    if e.is_Number:
        return _atom(-e if e.is_negative else e)
    if not e.is_Mul:
        return _tape_mathml(e)
    top, bottom = [], []
    for f in e.args:
        if f.is_Rational:
            p, q = abs(f.p), f.q
            if p != 1:
                top.append(f"<mn>{p}</mn>")
            if q != 1:
                bottom.append(f"<mn>{q}</mn>")
        elif f.is_Number:
            if f != -1:
                top.append(_atom(abs(f)))
        elif f.is_Pow and f.exp.is_Number and f.exp.is_negative:
            bottom.append(_power(f.base, -f.exp))
        else:
            top.append(_factor(f))
    num = "<mo>&InvisibleTimes;</mo>".join(top) or "<mn>1</mn>"
    num = f"<mrow>{num}</mrow>" if len(top) > 1 else num
    if not bottom:
        return num
    den = "<mo>&InvisibleTimes;</mo>".join(bottom)
    return f"<mfrac>{num}<mrow>{den}</mrow></mfrac>"


def _power(base: sp.Basic, exp: sp.Number) -> str:
    if exp == 1:
        return _factor(base)
    inner = _tape_mathml(base)
    inner = inner if base.is_Atom else f"<mrow><mo>(</mo>{inner}<mo>)</mo></mrow>"
    return f"<msup>{inner}{_atom(exp)}</msup>"


def _tape_mathml(e: sp.Basic) -> str:
    """MathML of a tape entry's expression, walked as SymPy stores it: the terms of a sum in
    SymPy's own (canonical, deterministic) order and without SymPy's printer, whose re-sorting
    and rebuilding of every product cost most of a large model's report (bench/RESULTS.md).
    What is not a sum, product, power, function or atom goes to SymPy's printer."""
    if e.is_Atom:
        return _atom(e)
    if e.is_Add:
        parts = []
        for k, t in enumerate(e.args):
            if _negative(t):
                parts.append(f"<mo>-</mo>{_magnitude(t)}")
            else:
                parts.append(("<mo>+</mo>" if k else "") + _magnitude(t))
        return "<mrow>" + "".join(parts) + "</mrow>"
    if e.is_Mul:
        return f"<mrow><mo>-</mo>{_magnitude(e)}</mrow>" if _negative(e) else _magnitude(e)
    if e.is_Pow and e.exp.is_Number:
        if e.exp == sp.S.Half:
            return f"<msqrt>{_tape_mathml(e.base)}</msqrt>"
        if e.exp.is_negative:
            return f"<mfrac><mn>1</mn>{_power(e.base, -e.exp)}</mfrac>"
        return _power(e.base, e.exp)
    if isinstance(e, sp.Function) and len(e.args) == 1:
        return (f"<mrow><mi>{type(e).__name__}</mi><mrow><mo>(</mo>{_tape_mathml(e.args[0])}<mo>)</mo></mrow>"
                "</mrow>")
    return mathml(e)


def equation_mathml(name: str, indices: tuple[int, ...], rhs: sp.Expr, symbol: sp.Symbol | None = None,
                    tape: bool = False) -> str:
    """``<math display="block">`` of ``name_indices = rhs`` (or ``symbol = rhs``); ``tape``: ``rhs``
    is a tape entry or an expression of them, typeset as stored (:func:`_tape_mathml`) rather than
    by SymPy's printer (which orders and groups the terms for reading)."""
    lhs = mathml(symbol) if symbol is not None else _lhs_mathml(name, indices)
    body = _tape_mathml(sp.sympify(rhs)) if tape else mathml(rhs)
    return f'<math display="block"><mrow>{lhs}<mo>=</mo>{body}</mrow></math>'


def _latex_names(expr: sp.Expr) -> dict[sp.Symbol, str]:
    names = {}
    for s in expr.free_symbols:
        if (hit := _VELOCITY.match(s.name)) is not None:
            names[s] = rf"\dot{{q}}_{{{hit.group(1)}}}"
        elif (hit := _COORDINATE.match(s.name)) is not None:
            names[s] = f"q_{{{hit.group(1)}}}"
    return names


def latex(expr: sp.Expr) -> str:
    """``expr`` as LaTeX (math mode)."""
    expr = sp.sympify(expr)
    return sp.latex(expr, symbol_names=_latex_names(expr))


def equation_latex(name: str, indices: tuple[int, ...], rhs: sp.Expr, symbol: sp.Symbol | None = None) -> str:
    """``name_{indices} = rhs`` in LaTeX."""
    joined = ("," if indices and max(indices) > 9 else "").join(map(str, indices))
    lhs = latex(symbol) if symbol is not None else name + (f"_{{{joined}}}" if indices else "")
    return f"{lhs} = {latex(rhs)}"
