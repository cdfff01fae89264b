"""The contact functions of the generated C: the ground's forces on the contact points and their depths.

Input: :class:`~fmugen.derive.Dynamics` of a model with contact points (the tape's
``contact_forces`` and ``contact_depth``, :mod:`fmugen.derive.contact`) and the
:class:`~fmugen.codegen.config.CConfig`. Output: the :class:`~fmugen.codegen.functions.Function`
``contact_forces`` and ``contact_penetration`` (none for a model without contacts).
"""
from __future__ import annotations

from ..derive import Dynamics
from .config import CConfig
from .functions import ARG, Function, declarations, entry_lines, parameter_argument, printer_slots
from .prepared import Prepared
from .printer import CPrinter


def contact_functions(dyn: Dynamics, config: CConfig = CConfig(), prepared: Prepared | None = None) -> list[Function]:
    """``contact_forces(p, q, qd, f)`` and ``contact_penetration(p, q, depth)``."""
    out = dyn.program.outputs
    if not dyn.model.contacts:
        return []
    tape, name = dyn.program.tape, dyn.name
    printer = CPrinter(printer_slots(dyn, prepared), config, prepared)
    npoints = len(dyn.model.contacts)
    specs = [
        ("contact_forces", f"the ground's force on each contact point, {npoints} x 3 row-major (N, world frame; "
         "the points in the order of the header's contact table)", ("p", "q", "qd", "f"), ("f",),
         [(f"f[{k}]", e) for k, e in enumerate(out["contact_forces"])]),
        ("contact_penetration", f"the penetration of each contact point's sphere into the ground, {npoints} values "
         "(m; negative above it)", ("p", "q", "depth"), ("depth",),
         [(f"depth[{k}]", e) for k, e in enumerate(out["contact_depth"])]),
    ]
    functions = []
    for fn, doc, args, outs, picked in specs:
        if config.functions and fn not in config.functions:
            continue
        exprs = [e for _, e in picked]
        ops = tape.operations(exprs, prepared is not None)
        body = entry_lines(tape, tape.closure(exprs), printer, exprs, ops)
        body += [f"{lhs} = {printer.doprint(e)};" for lhs, e in picked]
        args = parameter_argument(args, prepared)
        pointers = tuple(a for a in args if a not in ("p", ARG) or dyn.parameters)
        unused = tuple(a for a in args if a not in pointers)
        functions.append(Function(fn, doc, declarations(f"{name}_real", args, outs), pointers, tuple(body), ops,
                                  unused, prepared=prepared is not None))
    return functions
