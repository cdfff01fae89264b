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
    int mask = 0;
    if (settable & FMUGEN_SET_INIT) {
        mask |= ST_INSTANTIATED | ST_INIT_MODE;
    }
    if (settable & FMUGEN_SET_EVENT) {
        mask |= ST_STEP | ST_EVENT_MODE;
    }
    if (settable & FMUGEN_SET_CONTINUOUS) {
        mask |= ST_CT_MODE;
    }
    return mask;
}

static int is_output_slot(unsigned int vr)
{
    return vr == (unsigned int)FMUGEN_SLOT_KINETIC || vr == (unsigned int)FMUGEN_SLOT_POTENTIAL ||
           vr == (unsigned int)FMUGEN_SLOT_ENERGY;
}

/* FMI 3's independent variable: time, read-only, with the value reference after the table's
 * (an FMI 2 FMU does not declare it). */
static int is_time(const fmugen_instance *inst, unsigned int vr)
{
    return inst->fmi_version >= 3 && vr == (unsigned int)FMUGEN_VR_TIME;
}

static int is_derivative_slot(unsigned int vr)
{
    return vr >= (unsigned int)FMUGEN_SLOT_DER && vr < (unsigned int)(FMUGEN_SLOT_DER + NX);
}

fmugen_status fmugen_get_reals(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, double value[])
{
    size_t i;
    int need_outputs = 0, need_derivatives = 0;

    if (!fmugen_args_ok(inst, func, vr, nvr, value)) {
        fmugen_trace_reals(inst, func, vr, nvr, NULL);
        return ERR;
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (unsigned int)FMUGEN_NREAL && !is_time(inst, vr[i])) {
            fmugen_trace_reals(inst, func, vr, nvr, NULL);
            fmugen_log_error(inst, ERR, "%s: unknown value reference %u", func, vr[i]);
            return ERR;
        }
        need_outputs |= is_output_slot(vr[i]);
        need_derivatives |= is_derivative_slot(vr[i]);
    }
    /* Calculated values follow the current state whenever they are read. */
    if (need_outputs && fmugen_compute_outputs(inst) > FMUGEN_STATUS_WARNING) {
        return ERR;
    }
    if (need_derivatives) {
        double dx[NX];
        if (fmugen_compute_derivatives(inst, dx) > FMUGEN_STATUS_WARNING) {
            return ERR;
        }
        memcpy(&inst->r[FMUGEN_SLOT_DER], dx, sizeof dx);
    }
    for (i = 0; i < nvr; i++) {
        value[i] = is_time(inst, vr[i]) ? inst->time : inst->r[vr[i]];
    }
    fmugen_trace_reals(inst, func, vr, nvr, value);
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_set_reals(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, const double value[])
{
    size_t i;

    if (!fmugen_args_ok(inst, func, vr, nvr, value)) {
        return ERR;
    }
    /* Validate everything first so a failing call changes nothing. */
    for (i = 0; i < nvr; i++) {
        const fmugen_real_variable *var;
        double v = value[i];

        if (is_time(inst, vr[i])) {
            fmugen_log_error(inst, ERR, "%s: time is the independent variable and cannot be set",
                             func);
            return ERR;
        }
        if (vr[i] >= (unsigned int)FMUGEN_NREAL) {
            fmugen_log_error(inst, ERR, "%s: unknown value reference %u", func, vr[i]);
            return ERR;
        }
        var = &FMUGEN_REALS[vr[i]];
        if (var->role == FMUGEN_ROLE_OUTPUT || var->role == FMUGEN_ROLE_DERIVATIVE) {
            fmugen_log_error(inst, ERR, "%s: %s is calculated and cannot be set", func,
                             var->name);
            return ERR;
        }
        if ((settable_states(var->settable) & inst->state) == 0) {
            fmugen_log_error(inst, ERR, "%s: %s cannot be set in state %s%s", func, var->name,
                             fmugen_state_name(inst, inst->state),
                             (var->role == FMUGEN_ROLE_STATE && inst->state == ST_CT_MODE)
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
        if (!fmugen_in_range(fmugen_solver_range((int)vr[i]), v)) {
            fmugen_log_error(inst, ERR, "%s: %s must be in " FMUGEN_RANGE_FMT " (got %g)", func,
                             var->name, FMUGEN_RANGE_ARGS(fmugen_solver_range((int)vr[i])), v);
            return ERR;
        }
    }
    for (i = 0; i < nvr; i++) {
        inst->r[vr[i]] = value[i];
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (unsigned int)FMUGEN_SLOT_P && vr[i] < (unsigned int)(FMUGEN_SLOT_P + FMUGEN_NP)) {
            fmugen_prepare_parameters(inst);
            break;
        }
    }
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_get_enum(fmugen_instance *inst, const char *func, unsigned int vr,
                              long long *value)
{
    if (vr != (unsigned int)FMUGEN_VR_INTEGRATOR) {
        fmugen_log_error(inst, ERR, "%s: unknown value reference %u", func, vr);
        return ERR;
    }
    *value = inst->integrator;
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_set_enum(fmugen_instance *inst, const char *func, unsigned int vr,
                              long long value, int apply)
{
    if (apply) {
        inst->integrator = (int)value;
        return FMUGEN_STATUS_OK;
    }
    if (vr != (unsigned int)FMUGEN_VR_INTEGRATOR) {
        fmugen_log_error(inst, ERR, "%s: unknown value reference %u", func, vr);
        return ERR;
    }
    if ((settable_states(FMUGEN_SETTABLE_INTEGRATOR) & inst->state) == 0) {
        fmugen_log_error(inst, ERR, "%s: solver.integrator cannot be set in state %s", func,
                         fmugen_state_name(inst, inst->state));
        return ERR;
    }
    if (!fmugen_integrator_known(value)) {
        fmugen_log_error(inst, ERR, "%s: solver.integrator must be " FMUGEN_INTEGRATOR_CHOICES
                         ", got %lld" FMUGEN_INTEGRATORS_LEFT_OUT, func, value);
        return ERR;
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

fmugen_status fmugen_check_event_indicators(fmugen_instance *inst, const char *func, size_t ni)
{
    if (ni != 0) {
        fmugen_log_error(inst, ERR, "%s: ni=%lu but the FMU has no event indicators", func,
                         (unsigned long)ni);
        return ERR;
    }
    return FMUGEN_STATUS_OK;
}
