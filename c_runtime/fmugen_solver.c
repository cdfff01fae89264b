/* fmugen_solver.c - one co-simulation step of an instance, for either FMI
 * version: fmugen_do_step checks the communication point (with a relative
 * tolerance), the stop time, the time's resolution at t and the work the step
 * needs (limits in fmugen_core.h), integrates a copy of x = [q, qd] with the
 * inputs held over the step by the integrator of solver.integrator
 * (fmugen_integrators.c: Dormand-Prince 5(4) or RK4, both with a budget of
 * internal steps), evaluates T, U, E of the result, and only then commits
 * time, state, outputs and the carried dopri5 step size: a failure, reported
 * by name and time, leaves the instance at the step's start (in ST_ERROR if
 * the integration or the outputs failed). Also the solver settings' limits
 * and their check at the end of initialization. Interface in fmugen_core.h. */
#include <math.h>
#include <string.h>

#include "fmugen_core.h"

#define ERR FMUGEN_STATUS_ERROR

/* Relative tolerance for matching communication points / stop time. */
#define FMUGEN_TIME_RTOL 1e-9

const fmugen_range *fmugen_solver_range(fmugen_slot s)
{
    /* by the settings' index: solver.rtol, solver.atol, solver.max_step */
    static const fmugen_range ranges[3] = {{FMUGEN_RTOL_MIN, FMUGEN_RTOL_MAX, ""},
                                           {FMUGEN_ATOL_MIN, FMUGEN_ATOL_MAX, ""},
                                           {FMUGEN_MAX_STEP_MIN, FMUGEN_MAX_STEP_MAX, " s"}};
    return s.kind == FMUGEN_KIND_SOLVER && s.index >= 0 && s.index < 3 ? &ranges[s.index] : NULL;
}

int fmugen_in_range(const fmugen_range *range, double v)
{
    return range == NULL || (v >= range->lo && v <= range->hi);
}

fmugen_status fmugen_check_solver_settings(const fmugen_instance *inst)
{
    int i;
    for (i = 0; i < FMUGEN_NREAL; i++) {
        const fmugen_range *range = fmugen_solver_range(fmugen_slot_of(inst, (unsigned int)i));
        if (!fmugen_in_range(range, inst->r[i])) {
            fmugen_log_error(inst, ERR, "%s must be in " FMUGEN_RANGE_FMT " (is %g)",
                             FMUGEN_REALS[i].name, FMUGEN_RANGE_ARGS(range), inst->r[i]);
            return ERR;
        }
    }
    if (!fmugen_integrator_known(inst->integrator)) {
        fmugen_log_error(inst, ERR, FMUGEN_INTEGRATOR_VARIABLE " must be " FMUGEN_INTEGRATOR_CHOICES
                         ", is %d" FMUGEN_INTEGRATORS_LEFT_OUT, inst->integrator);
        return ERR;
    }
    return FMUGEN_STATUS_OK;
}

/* st's times are step-local: t0 is the step's start. */
static void log_integration_failure(const fmugen_instance *inst, int rc,
                                    const fmugen_integ_stats *st, const char *method, double t0)
{
    double t_fail = t0 + st->t_fail;

    switch (rc) {
    case FMUGEN_INTEG_ERR_NONFINITE:
        fmugen_log_error(inst, ERR, st->bad_in_derivative ? "der(%s) is %s at t=%.9g"
                                                          : "%s is %s at t=%.9g",
                         fmugen_x_name(st->bad_index), fmugen_nonfinite_word(st->bad_value),
                         t_fail);
        break;
    case FMUGEN_INTEG_ERR_RHS:
        fmugen_log_dynamics_failure(inst, st->rhs_status, t_fail);
        break;
    case FMUGEN_INTEG_ERR_STEP_UNDERFLOW:
        fmugen_log_error(inst, ERR,
                         "%s: step size underflow (h=%.3g) at t=%.9g; the system may be stiff "
                         "or singular, or solver.rtol/atol too small",
                         method, st->h_fail, t_fail);
        break;
    case FMUGEN_INTEG_ERR_MAX_STEPS:
        fmugen_log_error(inst, ERR,
                         "%s: the budget of %ld internal steps per doStep is exhausted at "
                         "t=%.9g (%ld accepted, %ld rejected); the system may be stiff or "
                         "singular, or solver.rtol/atol too tight: use shorter communication "
                         "steps or looser tolerances",
                         method, FMUGEN_MAX_STEPS_PER_CALL, t_fail, st->accepted,
                         st->rejected);
        break;
    case FMUGEN_SYMPLECTIC_ERR_NEWTON:
        fmugen_log_error(inst, ERR,
                         "%s: Newton's method did not converge at t=%.9g (h=%.3g): reduce "
                         "solver.max_step",
                         method, t_fail, st->h_fail);
        break;
    default:
        fmugen_log_error(inst, ERR, "%s failed: %s (code %d)", method,
                         fmugen_integ_strerror(rc), rc);
        break;
    }
}

static double time_tolerance(double t)
{
    return FMUGEN_TIME_RTOL * (fabs(t) > 1.0 ? fabs(t) : 1.0);
}

/* The checks before any work; logs and returns 0 if the step may not be
 * taken (the instance is unchanged and keeps its state). */
static int step_acceptable(const fmugen_instance *inst, const char *func, double t, double h,
                           double t1)
{
    double t0 = inst->time, advance = t1 - t0, max_step = inst->r[FMUGEN_SLOT_MAX_STEP];

    if (!(t1 > t0) || fabs(advance - h) > FMUGEN_STEP_RESOLUTION * h) {
        fmugen_log_error(inst, ERR,
                         "%s: communicationStepSize %.17g is below the time resolution at "
                         "t=%.17g: the time would advance by %.17g instead (more than %g "
                         "relative off)",
                         func, h, t, advance, FMUGEN_STEP_RESOLUTION);
        return 0;
    }
    if (inst->stop_defined && t1 > inst->stop_time + time_tolerance(inst->stop_time)) {
        fmugen_log_error(inst, ERR, "%s: step to t=%.17g goes past the stop time %.17g", func,
                         t1, inst->stop_time);
        return 0;
    }
    if (!(advance <= FMUGEN_MAX_STEP_RATIO * max_step)) {
        fmugen_log_error(inst, ERR,
                         "%s: communicationStepSize %.17g is longer than %g internal steps of "
                         "solver.max_step=%g (at most %g s per doStep): split the step or "
                         "raise solver.max_step",
                         func, h, FMUGEN_MAX_STEP_RATIO, max_step,
                         FMUGEN_MAX_STEP_RATIO * max_step);
        return 0;
    }
    return 1;
}

#if FMUGEN_N_EVENT_INDICATORS
/* x integrated over [0, h] of step-local time by solver.integrator (dopri5 or rk4), the
 * budget of internal steps shared by the whole doStep; the statistics added to *total. */
static int integrate_span(fmugen_instance *inst, double *x, double h, double *h_carry,
                          long *budget, fmugen_integ_stats *total, fmugen_integ_stats *st)
{
    int rc;
    if (*budget <= 0) {
        st->t_fail = 0.0;
        st->accepted = total->accepted;
        st->rejected = total->rejected;
        return FMUGEN_INTEG_ERR_MAX_STEPS;
    }
    if (inst->integrator == FMUGEN_INTEGRATOR_DOPRI5) {
        rc = fmugen_dopri5(fmugen_rhs, inst, NX, 0.0, h, x, inst->r[FMUGEN_SLOT_RTOL],
                           inst->r[FMUGEN_SLOT_ATOL], inst->r[FMUGEN_SLOT_MAX_STEP], *budget,
                           h_carry, inst->work, st);
    } else {
        rc = fmugen_rk4(fmugen_rhs, inst, NX, 0.0, h, x, inst->r[FMUGEN_SLOT_MAX_STEP], *budget,
                        inst->work, st);
    }
    *budget -= st->accepted + st->rejected;
    total->accepted += st->accepted;
    total->rejected += st->rejected;
    total->rhs_evals += st->rhs_evals;
    if (st->accepted > 0) {
        total->h_min = total->h_min > 0.0 && total->h_min < st->h_min ? total->h_min : st->h_min;
        total->h_max = total->h_max > st->h_max ? total->h_max : st->h_max;
    }
    return rc;
}

/* The smallest of the indicators in set[] at x (those that fall through 0 in a span). */
static int lowest_indicator(const fmugen_instance *inst, const double *x, const int *set, int n,
                            double *g)
{
    double z[FMUGEN_N_EVENT_INDICATORS];
    int i, rc = fmugen_event_indicators(inst, x, z);
    *g = z[set[0]];
    for (i = 1; i < n; i++) {
        *g = z[set[i]] < *g ? z[set[i]] : *g;
    }
    return rc;
}

/* The step with joint stops (fmugen_stops.c): spans of at most solver.max_step; where an event
 * indicator falls from >= 0 to < 0 over a span, the Illinois method (regula falsi that halves
 * the stale end) on the integration from the span's start finds the first time it does to
 * FMUGEN_EVENT_TIME_TOL, the state just past it gets the impact, rest or release, and the step
 * continues from there with a fresh step size. x and the modes (in the instance's r) are
 * advanced; the caller restores the modes on failure. */
static int integrate_with_events(fmugen_instance *inst, double *x, double H, double *h_carry,
                                 fmugen_integ_stats *total, long *events)
{
    double z0[FMUGEN_N_EVENT_INDICATORS], z1[FMUGEN_N_EVENT_INDICATORS];
    double x1[NX], xc[NX], xb[NX], s = 0.0, max_step = inst->r[FMUGEN_SLOT_MAX_STEP];
    long budget = FMUGEN_MAX_STEPS_PER_CALL;
    fmugen_integ_stats st;
    int set[FMUGEN_N_EVENT_INDICATORS], rc, i, n;

    memset(total, 0, sizeof *total);
    total->bad_index = -1;
    {
        /* the inputs or parameters may have changed since the last step: settle the stops first
         * (a resting joint that an input now pulls away leaves at the step's start) */
        int changed = 0;
        rc = fmugen_stops_update(inst, x, &changed);
        if (rc != FMUGEN_OK) {
            total->rhs_status = rc;
            return FMUGEN_INTEG_ERR_RHS;
        }
        *events += changed != 0;
        *h_carry = changed ? 0.0 : *h_carry;
    }
    rc = fmugen_event_indicators(inst, x, z0);
    while (rc == FMUGEN_OK && s < H) {
        double span = H - s < max_step ? H - s : max_step, hc = *h_carry;
        memcpy(x1, x, sizeof x1);
        rc = integrate_span(inst, x1, span, &hc, &budget, total, &st);
        if (rc == FMUGEN_INTEG_OK) {
            rc = fmugen_event_indicators(inst, x1, z1);
            rc = rc == FMUGEN_OK ? FMUGEN_INTEG_OK : FMUGEN_INTEG_ERR_RHS;
            st.rhs_status = rc == FMUGEN_INTEG_OK ? 0 : rc;
        }
        if (rc != FMUGEN_INTEG_OK) {
            st.t_fail += s;
            *total = st;
            return rc;
        }
        for (i = 0, n = 0; i < FMUGEN_N_EVENT_INDICATORS; i++) {
            if (z0[i] >= 0.0 && z1[i] < 0.0) {
                set[n++] = i;
            }
        }
        if (n == 0) {
            memcpy(x, x1, sizeof x1);
            memcpy(z0, z1, sizeof z0);
            *h_carry = hc;
            s = span == H - s ? H : s + span;
            continue;
        }
        {
            double a = 0.0, b = span, ga, gb, gc, c;
            int it, side = 0, changed = 0;
            (void)lowest_indicator(inst, x, set, n, &ga);
            (void)lowest_indicator(inst, x1, set, n, &gb);
            memcpy(xb, x1, sizeof xb);
            for (it = 0; it < 60 && b - a > FMUGEN_EVENT_TIME_TOL; it++) {
                double h0 = 0.0;
                c = gb != ga ? b - gb * (b - a) / (gb - ga) : 0.5 * (a + b);
                if (!(c > a && c < b)) {
                    c = 0.5 * (a + b);
                }
                memcpy(xc, x, sizeof xc);
                rc = integrate_span(inst, xc, c, &h0, &budget, total, &st);
                if (rc == FMUGEN_INTEG_OK) {
                    rc = lowest_indicator(inst, xc, set, n, &gc) == FMUGEN_OK ? FMUGEN_INTEG_OK
                                                                             : FMUGEN_INTEG_ERR_RHS;
                }
                if (rc != FMUGEN_INTEG_OK) {
                    st.t_fail += s;
                    *total = st;
                    return rc;
                }
                if (gc < 0.0) {
                    b = c;
                    gb = gc;
                    memcpy(xb, xc, sizeof xb);
                    ga = side == -1 ? 0.5 * ga : ga;
                    side = -1;
                } else {
                    a = c;
                    ga = gc;
                    gb = side == 1 ? 0.5 * gb : gb;
                    side = 1;
                }
            }
            rc = fmugen_stops_update(inst, xb, &changed);
            if (rc != FMUGEN_OK) {
                st.t_fail = s + b;
                st.rhs_status = rc;
                *total = st;
                return FMUGEN_INTEG_ERR_RHS;
            }
            memcpy(x, xb, sizeof xb);
            s += b;
            *h_carry = 0.0; /* the motion is not smooth across the event */
            if (++*events > FMUGEN_MAX_EVENTS_PER_STEP) {
                return FMUGEN_INTEG_ERR_EVENTS;
            }
            rc = fmugen_event_indicators(inst, x, z0);
        }
    }
    if (rc != FMUGEN_OK && rc != FMUGEN_INTEG_OK) {
        total->rhs_status = rc;
        total->t_fail = s;
        return FMUGEN_INTEG_ERR_RHS;
    }
    return FMUGEN_INTEG_OK;
}
#endif

fmugen_status fmugen_do_step(fmugen_instance *inst, const char *func, double t, double h)
{
    fmugen_integ_stats st;
    double t0, t1, x[NX], out[3], h_carry;
    const char *method;
    int rc;

    if (!isfinite(t) || !isfinite(h)) {
        fmugen_log_error(inst, ERR,
                         "%s: currentCommunicationPoint (%g) and communicationStepSize (%g) "
                         "must be finite",
                         func, t, h);
        return ERR;
    }
    if (h < 0.0) {
        fmugen_log_error(inst, ERR, "%s: communicationStepSize must be >= 0 (got %g)", func, h);
        return ERR;
    }
    if (fabs(t - inst->time) > time_tolerance(inst->time)) {
        fmugen_log_error(inst, ERR,
                         "%s: currentCommunicationPoint %.17g does not match the FMU time "
                         "%.17g",
                         func, t, inst->time);
        return ERR;
    }
    if (h == 0.0) {
        return FMUGEN_STATUS_OK;
    }
    t0 = inst->time;
    t1 = t + h;
    if (!step_acceptable(inst, func, t, h, t1)) {
        return ERR;
    }

    /* Integrate a copy: the instance changes only once the step has succeeded.
     * The model is autonomous and the inputs are held, so the integrators run
     * in step-local time [0, t1 - t0]: the resolution of t limits only the
     * communication points, never the internal steps. */
    memcpy(x, &inst->r[FMUGEN_SLOT_Q], sizeof x);
    h_carry = inst->h_carry;
    method = fmugen_integrator_name(inst->integrator);
#if FMUGEN_N_EVENT_INDICATORS
    if (inst->integrator == FMUGEN_INTEGRATOR_DOPRI5 || inst->integrator == FMUGEN_INTEGRATOR_RK4) {
        double modes[FMUGEN_NREAL];
        long events = 0;
        memcpy(modes, inst->r, sizeof modes);
        rc = integrate_with_events(inst, x, t1 - t0, &h_carry, &st, &events);
        if (rc != FMUGEN_INTEG_OK) {
            memcpy(inst->r, modes, sizeof modes); /* the modes of the step's start */
        } else if (events > 0) {
            fmugen_log_solver(inst, "%ld stop events in t=%.9g..%.9g", events, t0, t1);
        }
        if (rc == FMUGEN_INTEG_ERR_EVENTS) {
            fmugen_log_error(inst, ERR, "%s: more than %d stop events in one step from t=%.9g: "
                             "use shorter communication steps", func,
                             FMUGEN_MAX_EVENTS_PER_STEP, t0);
            inst->state = ST_ERROR;
            return ERR;
        }
    } else if (inst->integrator == FMUGEN_INTEGRATOR_DOPRI5) {
#else
    if (inst->integrator == FMUGEN_INTEGRATOR_DOPRI5) {
#endif
        rc = fmugen_dopri5(fmugen_rhs, inst, NX, 0.0, t1 - t0, x, inst->r[FMUGEN_SLOT_RTOL],
                           inst->r[FMUGEN_SLOT_ATOL], inst->r[FMUGEN_SLOT_MAX_STEP],
                           FMUGEN_MAX_STEPS_PER_CALL, &h_carry, inst->work, &st);
    } else if (inst->integrator == FMUGEN_INTEGRATOR_RK4) {
        rc = fmugen_rk4(fmugen_rhs, inst, NX, 0.0, t1 - t0, x, inst->r[FMUGEN_SLOT_MAX_STEP],
                        FMUGEN_MAX_STEPS_PER_CALL, inst->work, &st);
#if FMUGEN_SYMPLECTIC && !FMUGEN_HAS_LIMITS
    } else if (inst->integrator == FMUGEN_INTEGRATOR_SYMPLECTIC) {
        rc = fmugen_symplectic(inst, 0.0, t1 - t0, x, inst->r[FMUGEN_SLOT_MAX_STEP],
                               FMUGEN_MAX_STEPS_PER_CALL, inst->symplectic_work, &st);
#endif
    } else if (FMUGEN_HAS_LIMITS) {
        fmugen_log_error(inst, ERR, "%s: " FMUGEN_INTEGRATOR_VARIABLE " %d (%s) does not handle the "
                         "joint stops or effort clips: use dopri5 or rk4", func, inst->integrator,
                         method ? method : "?");
        return ERR;
    } else {
        fmugen_log_error(inst, ERR, "%s: invalid " FMUGEN_INTEGRATOR_VARIABLE " %d", func, inst->integrator);
        inst->state = ST_ERROR;
        return ERR;
    }
    if (rc != FMUGEN_INTEG_OK) {
        log_integration_failure(inst, rc, &st, method, t0);
        inst->state = ST_ERROR;
        return ERR;
    }
    if (!fmugen_normalise_configuration(x)) {
        fmugen_log_error(inst, ERR, "%s: the base's quaternion is zero or not finite at t=%.9g",
                         func, t1);
        inst->state = ST_ERROR;
        return ERR;
    }
    if (fmugen_outputs_at(inst, x, t1, out) > FMUGEN_STATUS_WARNING) {
        inst->state = ST_ERROR;
        return ERR;
    }

    /* Commit. */
    memcpy(&inst->r[FMUGEN_SLOT_Q], x, sizeof x);
    inst->h_carry = h_carry;
    inst->time = t1;
    inst->r[FMUGEN_SLOT_KINETIC] = out[0];
    inst->r[FMUGEN_SLOT_POTENTIAL] = out[1];
    inst->r[FMUGEN_SLOT_ENERGY] = out[2];
    fmugen_log_solver(inst,
                      "%s t=%.9g..%.9g: %ld accepted, %ld rejected steps, %ld rhs evaluations, "
                      "h in [%.3g, %.3g]",
                      method, t0, t1, st.accepted, st.rejected, st.rhs_evals, st.h_min,
                      st.h_max);
    return FMUGEN_STATUS_OK;
}
