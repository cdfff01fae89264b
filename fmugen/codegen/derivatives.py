"""The generated derivative functions: exact Jacobians of inverse and forward dynamics, and the
energy gradients, as C.

Input: :class:`~fmugen.derive.Dynamics` and its :func:`~fmugen.derive.derivatives.jacobians`.
Output: :class:`~fmugen.codegen.functions.Function` records for
``<name>_inverse_dynamics_derivatives``, ``<name>_forward_dynamics_derivatives`` and
``<name>_energy_derivatives``.

Forward dynamics follows from inverse dynamics at the accelerations it produces:
``tau(q, qd, qdd(q, qd, u)) = u`` gives ``dqdd/dx = -M^-1 dtau/dx`` (x = q, qd) and
``dqdd/du = M^-1 [I, J^T]`` (the generalized forces, then the external force components). The
function factors M once (Cholesky, unrolled up to ``CConfig.unrolled_max`` coordinates, above by
loops on M's tree pattern: :mod:`~fmugen.codegen.solve`), substitutes for qdd and then once per
column.
"""
from __future__ import annotations

import sympy as sp

from ..derive import Dynamics
from ..derive.derivatives import energy_gradients, forward_dynamics_rhs, jacobians, lagrangian_derivatives
from .config import CConfig
from .functions import ARG, Function, declarations, entry_lines, parameter_argument, printer_slots
from .prepared import Prepared
from .printer import CPrinter
from .solve import (add_ops, solve_lines, substitute_lines, tree_factor_lines, tree_parents, tree_solve_lines,
                    tree_store_lines)


def derivative_functions(dyn: Dynamics, config: CConfig = CConfig(),
                         prepared: Prepared | None = None) -> list[Function]:
    """The derivative functions of a derived model, in the order the header declares them
    (reading the prepared parameters ``w`` when ``prepared``)."""
    n, nf = dyn.nv, len(dyn.inputs)
    nu = n + nf
    tape = dyn.program.tape
    J = jacobians(dyn, config.configuration_derivatives)
    nd = J.dtau_dq.cols  # columns in q: n, or a floating base's NQ entries of q
    # a floating base's doc says in which coordinates q's derivatives are
    space = "" if not dyn.floating_base else (
        "; in q: the tangent space (the base's displacement in its own frame, then the joints), as Pinocchio's"
        if nd == n else f"; in q: its {nd} entries (the configuration's), d/dq of a vector {n} x {nd}")
    params = dyn.parameters
    slots = printer_slots(dyn, prepared)
    fext = {w: f"fext[{j}]" for j, w in enumerate(dyn.inputs)}
    printer = CPrinter({**slots, **fext}, config, prepared)
    fd_printer = CPrinter(slots, config, prepared)  # forces are u[n + j] in forward dynamics
    hoisted = prepared is not None
    cells = [(k, i) for k in range(n) for i in range(n)]
    real = config.real

    def make(name, doc, args, outs, body, ops, local=()):
        args = parameter_argument(args, prepared)
        pointers = tuple(a for a in args if a not in ("p", ARG) or params)
        unused = tuple(a for a in args if a not in pointers)
        return Function(name, doc, declarations(f"{dyn.name}_real", args, outs), pointers, tuple(body), ops,
                        unused, (), tuple(local), hoisted)

    def function(name, doc, args, outs, picked, body_pr):
        ops = tape.operations([e for _, e in picked], hoisted)
        body = entry_lines(tape, tape.closure([e for _, e in picked]), body_pr, [e for _, e in picked], ops)
        body += [f"{lhs} = {body_pr.doprint(e)};" for lhs, e in picked]
        return make(name, doc, args, outs, body, ops)

    def wanted(name: str) -> bool:  # (the FMU asks only for what its runtime calls)
        return not config.functions or name in config.functions

    # inverse dynamics derivatives
    id_picked = [(f"dtau_dq[{k * nd + i}]", J.dtau_dq[k, i]) for k in range(n) for i in range(nd)]
    id_picked += [(f"dtau_dqd[{k * n + i}]", J.dtau_dqd[k, i]) for k, i in cells]
    inverse = function(
        "inverse_dynamics_derivatives",
        "d tau / d q and d tau / d qd of the inverse dynamics at fixed qdd"
        + (" and fext" if nf else "") + " (friction included), n x n row-major: row k, column i is"
        " d tau_k / d x_i" + space,
        ("p", "q", "qd", "qdd", *(("fext",) if nf else ()), "dtau_dq", "dtau_dqd"),
        ("dtau_dq", "dtau_dqd"), id_picked, printer) if wanted("inverse_dynamics_derivatives") else None

    # forward dynamics derivatives: M and the right-hand side first, factor and solve for qdd
    # (unrolled, see solve.py), then the tangents at qdd, each column solved as it is computed
    forward = None
    if wanted("forward_dynamics_derivatives"):
        out = dyn.program.outputs
        rhs = forward_dynamics_rhs(dyn)
        M = out["M"]
        first = [M[r, s] for r in range(n) for s in range(r, n)] + list(rhs)
        first_order = tape.closure(first)
        # d rhs / d x at fixed qdd: -d tau / d x, and the contact forces' J^T f (zero without contacts)
        d_q, d_qd = J.dQc_dq - J.dtau_dq, J.dQc_dqd - J.dtau_dqd
        tangents = [d_q[k, i] for k in range(n) for i in range(nd)] + [d_qd[k, i] for k, i in cells]
        tape_ops = tape.operations(first + tangents + list(J.dQe_dF), hoisted)
        body = entry_lines(tape, first_order, fd_printer, first, tape_ops)
        outputs = (
            ("dqdd_dq", nd, lambda c: lambda k: d_q[k, c]),
            ("dqdd_dqd", n, lambda c: lambda k: d_qd[k, c]),
            ("dqdd_du", nu, lambda c: (lambda k: 1 if k == c else 0) if c < n else (lambda k: J.dQe_dF[k, c - n])),
        )
        seen = set(first_order)
        later = [i for i in tape.closure(tangents + list(J.dQe_dF)) if i not in seen]
        local = [f"{real} qdd[{n}];"]
        if n <= config.unrolled_max:
            lines, solve_ops = solve_lines(n, lambda i, j: fd_printer.doprint(M[j, i]),
                                           lambda i: fd_printer.doprint(rhs[i]), lambda i: f"qdd[{i}]", config)
            body += lines + ["(void)qdd; /* not every model's tangents depend on the accelerations */"]
            body.append("/* the tangents of inverse dynamics at these accelerations */")
            body += entry_lines(tape, later, fd_printer, tangents + list(J.dQe_dF), tape_ops)

            def column(name, cols, c, value):
                """Solve for column c of the n x cols row-major output ``name`` (value(k): its entry
                in row k before the solve, a SymPy expression)."""
                def rhs_c(k):
                    e = sp.sympify(value(k))
                    return None if e == 0 else fd_printer.doprint(e)
                return substitute_lines(n, rhs_c, lambda k: f"{name}[{k * cols + c}]", config)

            for name, cols, value in outputs:
                for c in range(cols):
                    lines, ops = column(name, cols, c, value(c))
                    body += lines
                    solve_ops = add_ops(solve_ops, ops)
        else:  # the loops of fmugen_linalg.h on M's tree pattern: code O(n^2), not O(n^3) (solve.py)
            parent = tree_parents(M)
            local.append(f"{real} L[{n * n}];")
            body += tree_store_lines(parent, lambda i, j: fd_printer.doprint(M[i, j]))
            body += [f"qdd[{i}] = {fd_printer.doprint(rhs[i])};" for i in range(n)]
            lines, solve_ops = tree_factor_lines(parent, config)
            more, ops = tree_solve_lines(parent, "qdd", 1, config)
            body += lines + more
            solve_ops = add_ops(solve_ops, ops)
            body.append("/* the tangents of inverse dynamics at these accelerations */")
            body += entry_lines(tape, later, fd_printer, tangents + list(J.dQe_dF), tape_ops)

            def printed(e) -> str:
                e = sp.sympify(e)
                return config.literal(float(e)) if e.is_number else fd_printer.doprint(e)

            for name, cols, value in outputs:
                body += [f"{name}[{k * cols + c}] = {printed(value(c)(k))};" for k in range(n) for c in range(cols)]
                more, ops = tree_solve_lines(parent, name, cols, config)
                body += more
                solve_ops = add_ops(solve_ops, ops)
        fd_ops = add_ops(tape_ops, solve_ops)
        forward = make(
            "forward_dynamics_derivatives",
            "d qdd / d q, d qdd / d qd (n x n) and d qdd / d u (n x " + str(nu) + ") of the forward dynamics"
            + (f", u holding the {n} generalized forces and then the {nf} external force components" if nf else "")
            + ", row-major; d qdd / d x = -M^-1 d tau / d x at qdd = forward dynamics"
            + (" plus M^-1 d (J^T f) / d x of the contact forces" if dyn.model.contacts else "") + ", d qdd / d u = M^-1"
            + (" [I, J^T]" if nf else "") + (" (the op count includes the unrolled Cholesky solves)"
                                              if n <= config.unrolled_max else
                                              " (the op count includes the tree-sparse Cholesky solves' loops)") + space,
            ("p", "q", "qd", "u", "dqdd_dq", "dqdd_dqd", "dqdd_du"), ("dqdd_dq", "dqdd_dqd", "dqdd_du"),
            body, fd_ops, tuple(local))

    T_q, T_qd, U_q = energy_gradients(dyn, J)
    energy_picked = [(f"dT_dq[{i}]", T_q[i]) for i in range(nd)]
    energy_picked += [(f"dT_dqd[{i}]", T_qd[i]) for i in range(n)]
    energy_picked += [(f"dU_dq[{i}]", U_q[i]) for i in range(nd)]
    energy = function(
        "energy_derivatives",
        "gradients of the kinetic energy in q and qd (dT/dqd = M qd) and of the potential energy in q (= g)" + space,
        ("p", "q", "qd", "dT_dq", "dT_dqd", "dU_dq"), ("dT_dq", "dT_dqd", "dU_dq"), energy_picked,
        printer) if wanted("energy_derivatives") else None
    # (neither a floating base's nor with contacts: the symplectic integrator's phi has no contact forces)
    if not config.lagrangian_derivatives or not wanted("lagrangian_derivatives") or dyn.floating_base \
            or dyn.model.contacts:
        return [f for f in (inverse, forward, energy) if f is not None]
    L = lagrangian_derivatives(dyn)
    lagrangian_picked = [(f"phi[{k}]", L.phi[k]) for k in range(n)]
    lagrangian_picked += [(f"dphi_dq[{k * n + i}]", L.dphi_dq[k, i]) for k, i in cells]
    lagrangian_picked += [(f"dphi_dqd[{k * n + i}]", L.dphi_dqd[k, i]) for k, i in cells]
    lagrangian_picked += [(f"dmom_dq[{k * n + i}]", L.dmom_dq[k, i]) for k, i in cells]
    lagrangian = function(
        "lagrangian_derivatives",
        "phi = dL/dq + Q (friction" + (" and J^T fext" if nf else "") + "; u excluded), its Jacobians in q and"
        " qd, and d (M qd) / d q, n x n row-major: the Newton step of a variational integrator",
        ("p", "q", "qd", *(("fext",) if nf else ()), "phi", "dphi_dq", "dphi_dqd", "dmom_dq"),
        ("phi", "dphi_dq", "dphi_dqd", "dmom_dq"), lagrangian_picked, printer)
    return [f for f in (inverse, forward, energy, lagrangian) if f is not None]


__all__ = ["derivative_functions"]
