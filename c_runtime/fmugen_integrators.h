/* fmugen_integrators.h - generic explicit ODE integrators for y' = f(t, y) with
 * y of size n: adaptive Dormand-Prince 5(4) (FSAL, mixed rtol/atol error norm,
 * step size carried between calls) and classic fixed-step RK4. The caller
 * provides the right-hand side callback and all workspace; nothing is
 * allocated and there is no global state, so independent integrations may run
 * in one process. Both integrators are all-or-nothing: on failure y is restored
 * to its input value and the stats record says what went wrong and where. */
#ifndef FMUGEN_INTEGRATORS_H
#define FMUGEN_INTEGRATORS_H

/* Right-hand side: write dydt = f(t, y). Return 0 on success, any nonzero
 * value on failure (it is reported back in stats.rhs_status). */
typedef int (*fmugen_rhs_fn)(void *ctx, double t, const double *y, double *dydt);

/* Workspace sizes, in doubles, for a state of size n. */
#define FMUGEN_DOPRI5_WORK_SIZE(n) (9 * (n))
#define FMUGEN_RK4_WORK_SIZE(n) (6 * (n))
/* Enough for either integrator. */
#define FMUGEN_INTEGRATOR_WORK_SIZE(n) FMUGEN_DOPRI5_WORK_SIZE(n)

/* Return codes. */
#define FMUGEN_INTEG_OK 0
#define FMUGEN_INTEG_ERR_ARG (-1)            /* invalid argument */
#define FMUGEN_INTEG_ERR_RHS (-2)            /* rhs returned nonzero (see rhs_status) */
#define FMUGEN_INTEG_ERR_NONFINITE (-3)      /* NaN/Inf in y or dydt (see bad_index) */
#define FMUGEN_INTEG_ERR_STEP_UNDERFLOW (-4) /* step size became too small */
#define FMUGEN_INTEG_ERR_MAX_STEPS (-5)      /* step budget exhausted */
#define FMUGEN_INTEG_ERR_EVENTS (-7)         /* too many stop events (fmugen_solver.c) */

typedef struct {
    long accepted;   /* accepted steps */
    long rejected;   /* rejected steps (always 0 for RK4) */
    long rhs_evals;  /* right-hand side evaluations */
    double h_min;    /* smallest / largest accepted step size (0 if none) */
    double h_max;
    /* Failure diagnostics, meaningful only after a nonzero return. */
    double t_fail;         /* time at which the failure was detected */
    double h_fail;         /* step size being attempted */
    int bad_index;         /* component with a non-finite value, -1 if none */
    double bad_value;      /* that value (NaN or +-Inf) */
    int bad_in_derivative; /* 1: dydt[bad_index] was non-finite, 0: y[bad_index] */
    int rhs_status;        /* nonzero value returned by the rhs, 0 if none */
} fmugen_integ_stats;

/* Dormand-Prince 5(4) from t0 to t1 (t1 >= t0; t1 == t0 is a no-op), ending
 * exactly at t1. Error control: RMS over i of err_i / (atol + rtol *
 * max(|y_i|, |ynew_i|)) <= 1, with rtol > 0 or atol > 0 (both >= 0).
 * h_max > 0 limits the step size (h_max <= 0 or infinite: no limit).
 * max_steps > 0 limits accepted + rejected steps.
 * *h: in, step size proposed by the previous call (0: choose automatically);
 * out, proposed step size for a following call (unchanged on failure).
 * work: FMUGEN_DOPRI5_WORK_SIZE(n) doubles. stats: required. */
int fmugen_dopri5(fmugen_rhs_fn f, void *ctx, int n, double t0, double t1, double *y,
                  double rtol, double atol, double h_max, long max_steps, double *h,
                  double *work, fmugen_integ_stats *stats);

/* Classic RK4 from t0 to t1 with N = ceil(H / max_step) equal substeps
 * (H = t1 - t0; a ratio within 1e-9 relative of an integer is rounded down to
 * it, so a substep may exceed max_step by that much). Fails with
 * FMUGEN_INTEG_ERR_MAX_STEPS if N > max_steps.
 * work: FMUGEN_RK4_WORK_SIZE(n) doubles. stats: required. */
int fmugen_rk4(fmugen_rhs_fn f, void *ctx, int n, double t0, double t1, double *y,
               double max_step, long max_steps, double *work, fmugen_integ_stats *stats);

/* Short English description of a return code (static string). */
const char *fmugen_integ_strerror(int code);

#endif /* FMUGEN_INTEGRATORS_H */
