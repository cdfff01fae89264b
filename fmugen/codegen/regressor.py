"""The generated regressor functions: ``tau = Y pi`` and ``tau = Y_b pi_b`` as C.

Input: :class:`~fmugen.derive.Dynamics`, its :func:`~fmugen.derive.regressor.regressor` and
:func:`~fmugen.derive.base.base_columns`. Output: :class:`~fmugen.codegen.functions.Function` records
for ``<name>_regressor`` (n x P row-major) and ``<name>_base_regressor`` (n x r row-major), whose
column order is that of the standard and the base parameters (see the derive modules).
"""
from __future__ import annotations

from ..derive import Dynamics
from ..derive.base import base_columns
from ..derive.regressor import regressor
from .config import CConfig
from .functions import ARG, Function, declarations, entry_lines, parameter_argument, printer_slots
from .prepared import Prepared
from .printer import CPrinter


def regressor_functions(dyn: Dynamics, config: CConfig = CConfig(),
                        prepared: Prepared | None = None) -> list[Function]:
    """``regressor`` and ``base_regressor`` of a kinematic tree (none for a free Lagrangian;
    reading the prepared parameters ``w`` when ``prepared``, which then learns their tape)."""
    if dyn.model.lagrangian is not None or not (dyn.model.links or dyn.floating_base):
        return []
    reg = regressor(dyn)
    independent = base_columns(dyn)  # the structure only: the exact coefficients are not needed here
    tape = reg.tape
    n, P = reg.Y.shape
    r = len(independent)
    if prepared is not None:
        prepared.add_tape(tape)
    printer = CPrinter(printer_slots(dyn, prepared), config, prepared)
    params = dyn.parameters
    out = []
    for fn, cols, doc in (
        ("regressor", list(range(P)), f"regressor Y (n x {P} row-major) with tau = Y pi at fext = 0; pi the "
         "standard parameters (per link XX XY XZ YY YZ ZZ MX MY MZ M about its joint frame, "
         + ("the floating base's first, about the base frame, " if reg.floating_base else "")
         + "then the drives' Ia Fv Fc)"),
        ("base_regressor", list(independent), f"base regressor Y_b (n x {r} row-major) with tau = Y_b pi_b "
         "at fext = 0: the independent columns of the regressor"),
    ):
        picked = [(f"{fn[0].upper()}[{k * len(cols) + a}]", reg.Y[k, j]) for k in range(n) for a, j in enumerate(cols)]
        name = "Y" if fn == "regressor" else "Yb"
        picked = [(lhs.replace(lhs.split("[")[0], name, 1), e) for lhs, e in picked]
        ops = tape.operations([e for _, e in picked], prepared is not None)
        # in tape order: scheduled (fmugen.codegen.schedule) they ran slower, their many outputs
        # living to the end (bench/RESULTS.md, "The statement schedule")
        body = entry_lines(tape, tape.closure([e for _, e in picked]), printer)
        body += [f"{lhs} = {printer.doprint(e)};" for lhs, e in picked]
        args = parameter_argument(("p", "q", "qd", "qdd", name), prepared)
        pointers = tuple(a for a in args if a not in ("p", ARG) or params)
        unused = tuple(a for a in args if a not in pointers)
        out.append(Function(fn, doc, declarations(f"{dyn.name}_real", args, (name,)), pointers, tuple(body),
                            ops, unused,
                            prepared=prepared is not None))
    return out


__all__ = ["regressor_functions"]
