"""The report as one self-contained HTML file: tables, an inline SVG of the tree, MathML.

Input: :class:`~fmugen.document.equations.Equations` and the verification rows. Output: the HTML
text (``templates/report.html.j2``); nothing in it is fetched (no script, font or image from
anywhere: its Content-Security-Policy says so to the browser too).
"""
from __future__ import annotations

from html import escape

from .equations import FULL_OPS, Equations
from .typeset import equation_mathml
from .verify import STATES, Check

#: Pixels between the tree's nodes, across and down.
_DX, _DY = 120, 56


def tree_svg(tree: tuple[tuple[str, int], ...], base: str = "base") -> str:
    """The kinematic tree as an inline SVG: the base on top, one ``g.node.link`` per link (its
    name as text and ``data-link``), an edge from each link to its parent."""
    children: dict[int, list[int]] = {}
    for k, (_, parent) in enumerate(tree):
        children.setdefault(parent, []).append(k)
    x: dict[int, float] = {}
    depth: dict[int, int] = {-1: 0}
    leaves = 0

    def place(k: int) -> None:  # leaves left to right, a parent above the middle of its children
        nonlocal leaves
        kids = children.get(k, [])
        for c in kids:
            depth[c] = depth[k] + 1
            place(c)
        if kids:
            x[k] = (x[kids[0]] + x[kids[-1]]) / 2
        else:
            x[k], leaves = leaves, leaves + 1

    place(-1)
    width, height = max(leaves, 1) * _DX, (max(depth.values()) + 1) * _DY

    def at(k: int) -> tuple[float, float]:
        return x[k] * _DX + _DX / 2, depth[k] * _DY + _DY / 2

    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" class="tree" width="{width:.0f}" height="{height:.0f}" '
             f'viewBox="0 0 {width:.0f} {height:.0f}" role="img" aria-label="kinematic tree">']
    for k, (_, parent) in enumerate(tree):
        (x1, y1), (x2, y2) = at(parent), at(k)
        parts.append(f'<line class="edge" x1="{x1:.1f}" y1="{y1:.1f}" x2="{x2:.1f}" y2="{y2:.1f}" stroke="#888"/>')
    nodes = [(-1, base, "node base")] + [(k, name, "node link") for k, (name, _) in enumerate(tree)]
    for k, name, css in nodes:
        cx, cy = at(k)
        label = escape(name)
        parts.append(f'<g class="{css}" data-link="{label}"><circle cx="{cx:.1f}" cy="{cy:.1f}" r="6" '
                     f'fill="{"#555" if k < 0 else "#36c"}"/><text x="{cx:.1f}" y="{cy + 18:.1f}" '
                     f'text-anchor="middle">{label}</text></g>')
    parts.append("</svg>")
    return "\n".join(parts)


def _check_row(c: Check) -> dict[str, str]:
    return {"name": c.name, "worst": c.shown_worst, "result": c.result, "css": c.result.lower(), "detail": c.detail}


def report_html(eq: Equations, checks: tuple[Check, ...], note: str = "") -> str:
    """The HTML text of a report; ``note``, if any, is a paragraph after the tree (what this copy
    leaves out)."""
    from ..resources import render

    blocks, shown = [], set()
    for b in eq.blocks:
        # each intermediate once, under the first result that reads it (they are shared)
        new = [(symbol, rhs) for symbol, rhs in b.intermediates if symbol not in shown]
        shown.update(symbol for symbol, _ in new)
        blocks.append({
            "title": b.title, "name": b.entries[0].name if b.entries else "", "full": "true" if b.full else "false",
            "equations": [equation_mathml(e.name, e.indices, e.rhs, tape=not b.full) for e in b.entries],
            "intermediates": [equation_mathml("", (), rhs, symbol, tape=True) for symbol, rhs in new],
            "note": b.note,
        })
    base = [equation_mathml(name, (), expr) for name, expr in eq.base] if eq.base else []
    rule = (f"A result is shown in full when it costs at most {FULL_OPS} operations, else entry by entry in the "
            "named intermediates x of the generated code.")
    return render("report.html.j2", title=f"{eq.name}: equations of motion", description=eq.description,
                  source=eq.source, rule=rule, parameters=eq.parameters, coordinates=eq.coordinates,
                  links=eq.links, tree=tree_svg(eq.tree), blocks=blocks, base=base, operations=eq.operations,
                  checks=[_check_row(c) for c in checks], states=STATES, note=note,
                  dimensions=eq.dimensions)
