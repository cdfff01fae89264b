"""Does an implicit solver gain from the FMU's exact Jacobian? CVODE's BDF (the solver FMPy ships
and uses for model exchange) on the Panda FMU, with its own difference-quotient Jacobian and with
the Jacobian from ``fmi2GetDirectionalDerivative``.

Usage: ``python bench/importer_jacobian.py [model] [--runs 3] [--stop 1]`` (default: panda).

FMPy's ``simulate_fmu(..., solver="CVode")`` creates CVODE (BDF, dense linear solver) without a
Jacobian function, so CVODE approximates ∂ẋ/∂x by difference quotients, one right-hand side
evaluation per state per Jacobian. Nothing in FMPy calls the FMU's directional derivatives. This
script drives the same CVODE library (FMPy's SUNDIALS build, through FMPy's ctypes bindings) on
one FMI 2.0 model-exchange instance twice, with the same settings as FMPy's ``simulate_fmu``
(BDF, dense, rtol, atol = rtol × nominal) except for the Jacobian: once with CVODE's difference
quotients, once with ``CVodeSetJacFn`` filling the matrix column by column from
``fmi2GetDirectionalDerivative`` (der(x) with respect to each state). It reports CVODE's counters
(steps, right-hand sides for the integration, right-hand sides spent on difference quotients,
Jacobian evaluations, Newton iterations and convergence failures), the wall time (median of
``--runs``, the two variants alternating) and the final state's difference from a tight dopri5
reference (the FMU's own co-simulation at rtol 1e-12), and writes the table to bench/RESULTS.md.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from ctypes import CFUNCTYPE, POINTER, byref, c_double, c_int, c_long, c_void_p
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import models  # noqa: E402
import results  # noqa: E402

#: The Panda-like start of bench/fmu.py: elbow bent, falling under gravity from rest.
START = {"q[2]": -0.3, "q[4]": -2.2, "q[6]": 2.0, "q[7]": 0.8}


class Problem:
    """One FMI 2.0 model-exchange instance in continuous-time mode, as CVODE's right-hand side."""

    def __init__(self, path: Path) -> None:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model

        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.derivatives = [d.variable.valueReference for d in self.md.derivatives]
        self.states = [d.variable.derivative.valueReference for d in self.md.derivatives]
        self.n = len(self.derivatives)
        self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName="cvode")
        self.fmu.instantiate()
        self.rhs_calls = 0

    def start(self) -> np.ndarray:
        f = self.fmu
        f.reset()
        f.setupExperiment(startTime=0.0)
        f.setReal([self.vr[k] for k in START], list(START.values()))
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.newDiscreteStates()
        f.enterContinuousTimeMode()
        x = np.zeros(self.n)
        f.getContinuousStates(x.ctypes.data_as(POINTER(c_double)), self.n)
        return x

    def rhs(self, t: float, x, dx) -> None:
        self.rhs_calls += 1
        self.fmu.setTime(t)
        self.fmu.setContinuousStates(x, self.n)
        self.fmu.getDerivatives(dx, self.n)

    def jacobian_column(self, k: int) -> list[float]:
        return self.fmu.getDirectionalDerivative(self.derivatives, [self.states[k]], [1.0])


def cvode(problem: Problem, stop: float, rtol: float, exact: bool) -> dict:
    """Integrate to ``stop`` with CVODE's BDF; returns its counters, the wall time and x(stop)."""
    from fmpy.sundials.cvode import (CV_BDF, CV_NORMAL, CVode, CVodeCreate, CVodeFree, CVodeInit,
                                     CVodeSetMaxNumSteps, CVodeSVtolerances, CVRhsFn)
    from fmpy.sundials.cvode_ls import CVodeSetLinearSolver
    from fmpy.sundials.libraries import sundials_core, sundials_cvode, sundials_sunmatrixdense
    from fmpy.sundials.nvector_serial import N_VDestroy_Serial, N_VNew_Serial, NV_DATA_S
    from fmpy.sundials.sundials_context import SUNContext_Create
    from fmpy.sundials.sundials_types import SUN_COMM_NULL, SUNContext
    from fmpy.sundials.sunlinsol_dense import SUNLinSol_Dense
    from fmpy.sundials.sundials_matrix import SUNMatrix
    from fmpy.sundials.sundials_nvector import N_Vector
    from fmpy.sundials.sunmatrix_dense import SUNDenseMatrix

    # not bound by FMPy: bind them from its libraries
    column = sundials_sunmatrixdense.SUNDenseMatrix_Column
    column.argtypes, column.restype = [SUNMatrix, c_long], POINTER(c_double)
    context_free = sundials_core.SUNContext_Free
    context_free.argtypes, context_free.restype = [POINTER(c_void_p)], c_int

    n = problem.n
    x0 = problem.start()
    ctx = SUNContext()
    SUNContext_Create(SUN_COMM_NULL, byref(ctx))
    y, abstol = N_VNew_Serial(n, ctx), N_VNew_Serial(n, ctx)
    np.ctypeslib.as_array(NV_DATA_S(y), (n,))[:] = x0
    np.ctypeslib.as_array(NV_DATA_S(abstol), (n,))[:] = rtol  # nominals are 1, as FMPy does
    mem = CVodeCreate(CV_BDF, ctx)

    def f(t, yv, ydot, user_data):
        problem.rhs(t, NV_DATA_S(yv), NV_DATA_S(ydot))
        return 0

    def jac(t, yv, fy, J, user_data, tmp1, tmp2, tmp3):
        problem.fmu.setTime(t)
        problem.fmu.setContinuousStates(NV_DATA_S(yv), n)
        for k in range(n):
            np.ctypeslib.as_array(column(J, k), (n,))[:] = problem.jacobian_column(k)
        return 0

    f_ = CVRhsFn(f)
    jac_type = CFUNCTYPE(c_int, c_double, N_Vector, N_Vector, SUNMatrix, c_void_p, N_Vector, N_Vector, N_Vector)
    jac_ = jac_type(jac)
    CVodeInit(mem, f_, 0.0, y)
    CVodeSVtolerances(mem, rtol, abstol)
    A = SUNDenseMatrix(n, n, ctx)
    LS = SUNLinSol_Dense(y, A, ctx)
    CVodeSetLinearSolver(mem, LS, A)
    CVodeSetMaxNumSteps(mem, 100000)
    if exact:
        set_jac = sundials_cvode.CVodeSetJacFn
        set_jac.argtypes, set_jac.restype = [c_void_p, jac_type], c_int
        if set_jac(mem, jac_) != 0:
            raise SystemExit("CVodeSetJacFn failed")
    problem.rhs_calls = 0
    tret = c_double(0.0)
    t0 = time.perf_counter()
    flag = CVode(mem, stop, y, byref(tret), CV_NORMAL)
    wall = time.perf_counter() - t0
    if flag < 0:
        raise SystemExit(f"CVODE failed with flag {flag}")
    counters = {}
    for name in ("NumSteps", "NumRhsEvals", "NumLinRhsEvals", "NumJacEvals", "NumNonlinSolvIters",
                 "NumNonlinSolvConvFails", "NumErrTestFails"):
        fn = getattr(sundials_cvode, "CVodeGet" + name)
        fn.argtypes, fn.restype = [c_void_p, POINTER(c_long)], c_int
        value = c_long(0)
        fn(mem, byref(value))
        counters[name] = value.value
    x = np.array(np.ctypeslib.as_array(NV_DATA_S(y), (n,)))
    N_VDestroy_Serial(y)
    N_VDestroy_Serial(abstol)
    mem_ref = c_void_p(mem)
    CVodeFree(byref(mem_ref))
    context_free(byref(ctx))
    return {**counters, "calls": problem.rhs_calls, "wall": wall, "x": x}


def reference(path: Path, stop: float, names: list[str]) -> np.ndarray:
    """x(stop) by the FMU's own dopri5 at rtol 1e-12 (co-simulation, one communication step)."""
    from fmpy import simulate_fmu

    r = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=stop, output_interval=stop,
                     start_values={**START, "solver.rtol": 1e-12, "solver.atol": 1e-14}, output=names)
    return np.array([r[k][-1] for k in names])


def main(argv: list[str] | None = None) -> int:
    import fmugen

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", nargs="?", default="panda")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--stop", type=float, default=1.0)
    args = parser.parse_args(argv)
    model = models.load(args.model)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = fmugen.build_fmu(model, Path(tmp) / f"{model.name}.fmu")
        problem = Problem(path)
        names = [next(v.name for v in problem.md.modelVariables if v.valueReference == vr) for vr in problem.states]
        ref = reference(path, args.stop, names)
        for rtol in (1e-6, 1e-8, 1e-10):
            runs: dict[bool, list[dict]] = {False: [], True: []}
            for _ in range(args.runs):
                for exact in (False, True):
                    runs[exact].append(cvode(problem, args.stop, rtol, exact))
            for exact in (False, True):
                r = runs[exact][-1]
                err = float(np.max(np.abs(r["x"] - ref)))
                rows.append([rtol, "FMU Jacobian (fmi2GetDirectionalDerivative)" if exact else "difference quotients",
                             r["NumSteps"], r["NumRhsEvals"], r["NumLinRhsEvals"], r["NumRhsEvals"] + r["NumLinRhsEvals"],
                             r["NumJacEvals"], r["NumNonlinSolvIters"], r["NumNonlinSolvConvFails"],
                             f"{statistics.median(x['wall'] for x in runs[exact]) * 1e3:.1f}", f"{err:.1e}"])
    body = (f"## CVODE with and without the FMU's Jacobian (bench/importer_jacobian.py)\n\n{results.machine()}\n\n"
            f"{model.name}, FMI 2.0 model exchange, {args.stop:g} s from {START} at rest, no inputs; CVODE BDF with the "
            "dense linear solver from FMPy's SUNDIALS build, settings as FMPy's `simulate_fmu` (atol = rtol, nominals 1). "
            "FMPy itself never passes a Jacobian to CVODE (its `CVodeSolver` sets no `CVodeSetJacFn`), so its runs are the "
            "difference-quotient rows. `rhs` = fmi2GetDerivatives calls for the integration, `dq rhs` = those CVODE spent "
            "on difference quotients, `total` their sum; `jac` = Jacobian evaluations (with the FMU's Jacobian each is "
            f"{problem.n} directional-derivative calls, one per state). Wall time median of {args.runs} alternating runs, "
            "through FMPy's Python callbacks (so it weighs calls, not the C alone). Error = max |x(stop) − reference|, "
            "the reference the FMU's dopri5 at rtol 1e-12.\n\n"
            + results.table(["rtol", "Jacobian", "steps", "rhs", "dq rhs", "total rhs", "jac", "Newton iters",
                             "Newton fails", "wall ms", "error"], rows))
    print(body)
    results.write_section("importer_jacobian", body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
