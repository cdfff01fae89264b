/* fmugen_values.c - access to the variables of an instance, for either FMI
 * version: Reals by value reference (calculated values - T, U, E and the
 * derivatives - are computed from the current state when read; a variable may
 * be set only in the phases the generated table gives it, never to a
 * non-finite value, and a solver setting only within its limits), the
 * Enumeration solver.integrator, the types the model has no variables of,
 * and Model Exchange's time, continuous states x = [q, qd], their
 * derivatives, nominals and (no) event indicators. A failing call changes
 * nothing. Interface in fmugen_core.h. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "fmugen_core.h"

#define ERR FMUGEN_STATUS_ERROR

int fmugen_args_ok(const fmugen_instance *inst, const char *func, const void *vr, size_t nvr,
                   const void *value)
{
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        fmugen_log_error(inst, ERR, "%s: vr or value is NULL with nvr=%lu", func,
                         (unsigned long)nvr);
        return 0;
    }
    return 1;
}

/* States in which a variable with these FMUGEN_SET_* bits may be set. */
static int settable_states(int settable)
{
    return ((settable & FMUGEN_SET_INIT) ? ST_SET_INIT : 0) |
           ((settable & FMUGEN_SET_EVENT) ? ST_SET_EVENT : 0) |
           ((settable & FMUGEN_SET_CONTINUOUS) ? ST_SET_CONTINUOUS : 0);
}

fmugen_status fmugen_get_reals(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, double value[])
{
    size_t i;
    int need_outputs = 0, need_derivatives = 0, need_limits = 0;

    if (!fmugen_args_ok(inst, func, vr, nvr, value)) {
        fmugen_trace_reals(inst, func, vr, nvr, NULL);
        return ERR;
    }
    for (i = 0; i < nvr; i++) {
        fmugen_slot s = fmugen_slot_of(inst, vr[i]);
        if (!fmugen_is_real(s) && s.kind != FMUGEN_KIND_TIME) {
            fmugen_trace_reals(inst, func, vr, nvr, NULL);
            fmugen_log_error(inst, ERR, "%s: unknown value reference %u", func, vr[i]);
            return ERR;
        }
        need_outputs |= s.kind == FMUGEN_KIND_ENERGY;
        need_derivatives |= s.kind == FMUGEN_KIND_DERIVATIVE;
        need_limits |= s.kind == FMUGEN_KIND_LIMIT;
    }
#if FMUGEN_HAS_LIMITS
    if (need_limits && fmugen_compute_limit_outputs(inst) > FMUGEN_STATUS_WARNING) {
        fmugen_trace_reals(inst, func, vr, nvr, NULL);
        return ERR;
    }
#else
    (void)need_limits;
#endif
    /* Calculated values follow the current state whenever they are read. */
    if (need_outputs && fmugen_compute_outputs(inst) > FMUGEN_STATUS_WARNING) {
        fmugen_trace_reals(inst, func, vr, nvr, NULL);
        return ERR;
    }
    if (need_derivatives) {
        double dx[NX];
        if (fmugen_compute_derivatives(inst, dx) > FMUGEN_STATUS_WARNING) {
            fmugen_trace_reals(inst, func, vr, nvr, NULL);
            return ERR;
        }
        memcpy(&inst->r[FMUGEN_SLOT_DER], dx, sizeof dx);
    }
    for (i = 0; i < nvr; i++) {
        value[i] = fmugen_slot_of(inst, vr[i]).kind == FMUGEN_KIND_TIME ? inst->time : inst->r[vr[i]];
    }
    fmugen_trace_reals(inst, func, vr, nvr, value);
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_set_reals(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, const double value[])
{
    size_t i;
    int parameters = 0;

    fmugen_trace_reals(inst, func, vr, nvr, value);
    if (!fmugen_args_ok(inst, func, vr, nvr, value)) {
        return ERR;
    }
    /* Validate everything first so a failing call changes nothing. */
    for (i = 0; i < nvr; i++) {
        fmugen_slot s = fmugen_slot_of(inst, vr[i]);
        const fmugen_real_variable *var;
        double v = value[i];

        if (s.kind == FMUGEN_KIND_TIME) {
            fmugen_log_error(inst, ERR, "%s: " FMUGEN_TIME_VARIABLE " is the independent variable "
                             "and cannot be set", func);
            return ERR;
        }
        if (!fmugen_is_real(s)) {
            fmugen_log_error(inst, ERR, "%s: unknown value reference %u", func, vr[i]);
            return ERR;
        }
        var = &FMUGEN_REALS[vr[i]];
        if (fmugen_is_calculated(s)) {
            fmugen_log_error(inst, ERR, "%s: %s is calculated and cannot be set", func,
                             var->name);
            return ERR;
        }
        if ((settable_states(var->settable) & inst->state) == 0) {
            fmugen_log_error(inst, ERR, "%s: %s cannot be set in state %s%s", func, var->name,
                             fmugen_state_name(inst, inst->state),
                             (s.kind == FMUGEN_KIND_STATE && inst->state == ST_CT_MODE)
                                 ? (inst->fmi_version >= 3 ? " (use fmi3SetContinuousStates)"
                                                           : " (use fmi2SetContinuousStates)")
                                 : "");
            return ERR;
        }
        if (!isfinite(v)) {
            fmugen_log_error(inst, ERR, "%s is %s at t=%.9g", var->name,
                             fmugen_nonfinite_word(v), inst->time);
            return ERR;
        }
        if (!fmugen_in_range(fmugen_solver_range(s), v)) {
            fmugen_log_error(inst, ERR, "%s: %s must be in " FMUGEN_RANGE_FMT " (got %g)", func,
                             var->name, FMUGEN_RANGE_ARGS(fmugen_solver_range(s)), v);
            return ERR;
        }
        parameters |= s.kind == FMUGEN_KIND_PARAMETER;
    }
    for (i = 0; i < nvr; i++) {
        inst->r[vr[i]] = value[i];
    }
    if (parameters) {
        fmugen_prepare_parameters(inst);
    }
    return FMUGEN_STATUS_OK;
}

long long fmugen_int_at(const void *values, fmugen_int_type type, size_t i)
{
    return type == FMUGEN_INT64 ? (long long)((const int64_t *)values)[i]
                                : (long long)((const int *)values)[i];
}

/* The Enumeration's value reference, and (set) a state its phases allow. */
static int enum_ok(const fmugen_instance *inst, const char *func, unsigned int vr, int set)
{
    if (fmugen_slot_of(inst, vr).kind != FMUGEN_KIND_INTEGRATOR) {
        fmugen_log_error(inst, ERR, "%s: unknown value reference %u", func, vr);
        return 0;
    }
    if (set && (settable_states(FMUGEN_SETTABLE_INTEGRATOR) & inst->state) == 0) {
        fmugen_log_error(inst, ERR, "%s: " FMUGEN_INTEGRATOR_VARIABLE " cannot be set in state %s",
                         func, fmugen_state_name(inst, inst->state));
        return 0;
    }
    return 1;
}

fmugen_status fmugen_get_enums(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, void *values, fmugen_int_type type)
{
    size_t i;

    if (!fmugen_args_ok(inst, func, vr, nvr, values)) {
        fmugen_trace_enums(inst, func, vr, nvr, NULL, type);
        return ERR;
    }
    for (i = 0; i < nvr; i++) {
        if (!enum_ok(inst, func, vr[i], 0)) {
            fmugen_trace_enums(inst, func, vr, nvr, NULL, type);
            return ERR;
        }
    }
    for (i = 0; i < nvr; i++) {
        if (type == FMUGEN_INT64) {
            ((int64_t *)values)[i] = inst->integrator;
        } else {
            ((int *)values)[i] = inst->integrator;
        }
    }
    fmugen_trace_enums(inst, func, vr, nvr, values, type);
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_set_enums(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, const void *values, fmugen_int_type type)
{
    size_t i;
    int ok;

    fmugen_trace_enums(inst, func, vr, nvr, values, type);
    ok = fmugen_args_ok(inst, func, vr, nvr, values);
    for (i = 0; ok && i < nvr; i++) { /* check all, then change */
        ok = enum_ok(inst, func, vr[i], 1);
        if (ok && !fmugen_integrator_known(fmugen_int_at(values, type, i))) {
            fmugen_log_error(inst, ERR, "%s: " FMUGEN_INTEGRATOR_VARIABLE " must be "
                             FMUGEN_INTEGRATOR_CHOICES ", got %lld" FMUGEN_INTEGRATORS_LEFT_OUT,
                             func, fmugen_int_at(values, type, i));
            ok = 0;
        }
    }
    if (!ok) {
        return ERR;
    }
    for (i = 0; i < nvr; i++) {
        inst->integrator = (int)fmugen_int_at(values, type, i);
    }
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_no_variables(fmugen_instance *inst, const char *func, const char *type,
                                  const unsigned int vr[], size_t nvr, const void *value)
{
    if (!fmugen_args_ok(inst, func, vr, nvr, value)) {
        return ERR;
    }
    if (nvr > 0) {
        fmugen_log_error(inst, ERR,
                         "%s: unknown value reference %u (the FMU has no %s variables)", func,
                         vr[0], type);
        return ERR;
    }
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_set_time(fmugen_instance *inst, const char *func, double time)
{
    if (!isfinite(time)) {
        fmugen_log_error(inst, ERR, "%s: time is %s", func, fmugen_nonfinite_word(time));
        return ERR;
    }
    inst->time = time;
    return FMUGEN_STATUS_OK;
}

static int nx_ok(const fmugen_instance *inst, const char *func, const void *x, size_t nx)
{
    if (nx != (size_t)NX) {
        fmugen_log_error(inst, ERR, "%s: nx=%lu but the FMU has %d continuous states", func,
                         (unsigned long)nx, NX);
        return 0;
    }
    if (x == NULL) {
        fmugen_log_error(inst, ERR, "%s: the state array is NULL", func);
        return 0;
    }
    return 1;
}

fmugen_status fmugen_set_x(fmugen_instance *inst, const char *func, const double x[], size_t nx)
{
    size_t i;

    fmugen_trace_x(inst, func, "", x, nx);
    if (!nx_ok(inst, func, x, nx)) {
        return ERR;
    }
    for (i = 0; i < nx; i++) {
        if (!isfinite(x[i])) {
            fmugen_log_error(inst, ERR, "%s is %s at t=%.9g", fmugen_x_name((int)i),
                             fmugen_nonfinite_word(x[i]), inst->time);
            return ERR;
        }
    }
    memcpy(&inst->r[FMUGEN_SLOT_Q], x, nx * sizeof(double));
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_get_x(fmugen_instance *inst, const char *func, double x[], size_t nx)
{
    if (!nx_ok(inst, func, x, nx)) {
        fmugen_trace(inst, "%s(nx=%lu)", func, (unsigned long)nx);
        return ERR;
    }
    memcpy(x, &inst->r[FMUGEN_SLOT_Q], nx * sizeof(double));
    fmugen_trace_x(inst, func, "", x, nx);
    return FMUGEN_STATUS_OK;
}

/* A failure of the model equations puts the instance into the Error state. */
fmugen_status fmugen_get_dx(fmugen_instance *inst, const char *func, double dx[], size_t nx)
{
    double d[NX];

    if (!nx_ok(inst, func, dx, nx)) {
        fmugen_trace(inst, "%s(nx=%lu)", func, (unsigned long)nx);
        return ERR;
    }
    if (fmugen_compute_derivatives(inst, d) > FMUGEN_STATUS_WARNING) {
        fmugen_trace(inst, "%s(nx=%lu)", func, (unsigned long)nx);
        inst->state = ST_ERROR;
        return ERR;
    }
    memcpy(dx, d, sizeof d);
    fmugen_trace_x(inst, func, "der(", dx, nx);
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_get_nominals(fmugen_instance *inst, const char *func, double x[],
                                  size_t nx)
{
    size_t i;

    if (!nx_ok(inst, func, x, nx)) {
        return ERR;
    }
    for (i = 0; i < nx; i++) {
        x[i] = 1.0;
    }
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_get_event_indicators(fmugen_instance *inst, const char *func, double z[],
                                          size_t ni)
{
    if (ni != (size_t)FMUGEN_N_EVENT_INDICATORS) {
        fmugen_log_error(inst, ERR, "%s: ni=%lu but the FMU has %d event indicators", func,
                         (unsigned long)ni, FMUGEN_N_EVENT_INDICATORS);
        return ERR;
    }
#if FMUGEN_N_EVENT_INDICATORS
    if (z == NULL) {
        fmugen_log_error(inst, ERR, "%s: eventIndicators is NULL", func);
        return ERR;
    }
    {
        double zz[FMUGEN_N_EVENT_INDICATORS];
        int rc = fmugen_event_indicators(inst, &inst->r[FMUGEN_SLOT_Q], zz);
        if (rc != FMUGEN_OK) {
            fmugen_log_dynamics_failure(inst, rc, inst->time);
            return ERR;
        }
        memcpy(z, zz, sizeof zz);
    }
#else
    (void)z;
#endif
    return FMUGEN_STATUS_OK;
}
