"""The report as a LaTeX document (for a thesis or a paper): the same content as the HTML.

Input: :class:`~fmugen.document.equations.Equations` and the verification rows. Output: a
standalone ``article`` (amsmath and geometry) with the tables and every equation in an
``equation*`` of its own, so that a long one can be broken by hand where the paper needs it.
"""
from __future__ import annotations

from .equations import Equations
from .typeset import equation_latex
from .verify import Check

_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
            "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}


def text(s: str) -> str:
    """``s`` as LaTeX text (its special characters escaped)."""
    return "".join(_SPECIAL.get(ch, ch) for ch in s)


def _table(header: tuple[str, ...], rows) -> list[str]:
    lines = [r"\begin{tabular}{" + "l" * len(header) + "}", " & ".join(header) + r" \\ \hline"]
    lines += [" & ".join(text(str(c)) for c in row) + r" \\" for row in rows]
    return lines + [r"\end{tabular}", ""]


def report_latex(eq: Equations, checks: tuple[Check, ...]) -> str:
    """The LaTeX text of a report."""
    out = [r"\documentclass{article}", r"\usepackage[utf8]{inputenc}", r"\usepackage{amsmath}",
           r"\usepackage[margin=2cm]{geometry}", r"\begin{document}",
           rf"\section*{{{text(eq.name)}: equations of motion}}", text(eq.description), "",
           r"\subsection*{Parameters}", *_table(("name", "value", "unit", "description"), eq.parameters),
           r"\subsection*{Coordinates}", *([text(eq.dimensions), ""] if eq.dimensions else []), *_table(("name", "kind", "joints", "limits", "start"), eq.coordinates),
           r"\subsection*{Joints}", *_table(("link", "joint", "parent", "coordinate"), eq.links)]
    shown: set = set()
    for b in eq.blocks:
        out.append(rf"\subsection*{{{text(b.title.replace('q̇', 'qd'))}}}")
        if b.note:
            out += [text(b.note), ""]
        out += [rf"\begin{{equation*}}{equation_latex(e.name, e.indices, e.rhs)}\end{{equation*}}" for e in b.entries]
        new = [(s, rhs) for s, rhs in b.intermediates if s not in shown]  # each once, as in the HTML
        shown.update(s for s, _ in new)
        if new:
            out.append(r"\paragraph{Intermediates, in evaluation order}")
            out += [rf"\begin{{equation*}}{equation_latex('', (), rhs, s)}\end{{equation*}}" for s, rhs in new]
    if eq.base:
        out.append(r"\subsection*{Base parameters}")
        out += [rf"\begin{{equation*}}{equation_latex(n, (), e)}\end{{equation*}}" for n, e in eq.base]
    out += [r"\subsection*{Operation counts of the C functions}",
            *_table(("function", "additions", "multiplications", "function calls"), eq.operations),
            r"\subsection*{Verification}",
            *_table(("check", "worst", "result", "measured as"),
                    [(c.name, c.shown_worst, c.result, c.detail) for c in checks]),
            r"\end{document}", ""]
    return "\n".join(out)
