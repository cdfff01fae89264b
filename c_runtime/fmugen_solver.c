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
    if (inst->integrator == FMUGEN_INTEGRATOR_DOPRI5) {
        rc = fmugen_dopri5(fmugen_rhs, inst, NX, 0.0, t1 - t0, x, inst->r[FMUGEN_SLOT_RTOL],
                           inst->r[FMUGEN_SLOT_ATOL], inst->r[FMUGEN_SLOT_MAX_STEP],
                           FMUGEN_MAX_STEPS_PER_CALL, &h_carry, inst->work, &st);
    } else if (inst->integrator == FMUGEN_INTEGRATOR_RK4) {
        rc = fmugen_rk4(fmugen_rhs, inst, NX, 0.0, t1 - t0, x, inst->r[FMUGEN_SLOT_MAX_STEP],
                        FMUGEN_MAX_STEPS_PER_CALL, inst->work, &st);
#if FMUGEN_SYMPLECTIC
    } else if (inst->integrator == FMUGEN_INTEGRATOR_SYMPLECTIC) {
        rc = fmugen_symplectic(inst, 0.0, t1 - t0, x, inst->r[FMUGEN_SLOT_MAX_STEP],
                               FMUGEN_MAX_STEPS_PER_CALL, inst->symplectic_work, &st);
#endif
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
