/* fmugen_instance.c - life cycle and state machine of an instance, for either
 * FMI version: fmugen_allowed checks a call against the glue's rule (type,
 * then state) and logs a refusal; instantiate (checks of the callbacks, the
 * token and the generated table), free, setup, enter and exit
 * initialization (which evaluates the model once, so a bad model fails
 * there, not mid-run), terminate and reset. A failure of the model equations
 * puts the instance into ST_ERROR. Interface in fmugen_core.h. */
#include <math.h>
#include <string.h>

#include "fmugen_core.h"

fmugen_status fmugen_worse(fmugen_status a, fmugen_status b)
{
    return (int)b > (int)a ? b : a;
}

const char *fmugen_state_name(const fmugen_instance *inst, int state)
{
    switch (state) {
    case ST_INSTANTIATED:
        return "Instantiated";
    case ST_INIT_MODE:
        return "InitializationMode";
    case ST_STEP:
        return inst->fmi_version >= 3 ? "StepMode" : "StepComplete";
    case ST_EVENT_MODE:
        return "EventMode";
    case ST_CT_MODE:
        return "ContinuousTimeMode";
    case ST_TERMINATED:
        return "Terminated";
    case ST_ERROR:
        return "Error";
    default:
        return "unknown";
    }
}

const char *fmugen_type_name(fmugen_type type)
{
    return type == FMUGEN_MODEL_EXCHANGE ? "Model Exchange" : "Co-Simulation";
}

int fmugen_allowed(const fmugen_instance *inst, const char *func, const fmugen_rule *rule,
                   int traced)
{
    int type_ok = (rule->types & (1 << inst->type)) != 0;
    int state_ok = (inst->state & rule->states) != 0;

    if ((!type_ok || !state_ok) && !traced) {
        fmugen_trace(inst, "%s()", func); /* the core function that traces it is not reached */
    }
    if (!type_ok) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "%s is a %s function; this instance was instantiated for %s", func,
                         fmugen_type_name(inst->type == FMUGEN_MODEL_EXCHANGE
                                              ? FMUGEN_CO_SIMULATION
                                              : FMUGEN_MODEL_EXCHANGE),
                         fmugen_type_name(inst->type));
        return 0;
    }
    if (!state_ok) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s may not be called in state %s", func,
                         fmugen_state_name(inst, inst->state));
        return 0;
    }
    return 1;
}

void fmugen_enter_state(fmugen_instance *inst, int state)
{
    inst->state = state;
}

fmugen_instance *fmugen_instantiate(const fmugen_callbacks *cb, const char *func,
                                    const char *name, fmugen_type type, const char *token,
                                    const char *resource, fmugen_resource_kind kind,
                                    int logging_on, int fmi_version)
{
    fmugen_instance *inst;
    int bad_slot;

    if (cb->allocate == NULL || cb->release == NULL) {
        fmugen_log_raw(cb, name, FMUGEN_STATUS_ERROR,
                       "%s: allocateMemory and freeMemory callbacks are required", func);
        return NULL;
    }
    if (name == NULL) {
        fmugen_log_raw(cb, "", FMUGEN_STATUS_ERROR, "%s: instanceName is NULL", func);
        return NULL;
    }
    if (token == NULL || strcmp(token, FMUGEN_INSTANTIATION_TOKEN) != 0) {
        fmugen_log_raw(cb, name, FMUGEN_STATUS_ERROR,
                       "%s: %s \"%.100s\" does not match the FMU's " FMUGEN_INSTANTIATION_TOKEN,
                       func, fmi_version >= 3 ? "instantiationToken" : "GUID",
                       token != NULL ? token : "(NULL)");
        return NULL;
    }
    bad_slot = fmugen_check_config();
    if (bad_slot >= 0) {
        fmugen_log_raw(cb, name, FMUGEN_STATUS_ERROR,
                       "%s: internal error: the generated variable table is inconsistent "
                       "with the slot layout at value reference %d",
                       func, bad_slot);
        return NULL;
    }

    inst = (fmugen_instance *)cb->allocate(1, sizeof(fmugen_instance));
    if (inst == NULL) {
        fmugen_log_raw(cb, name, FMUGEN_STATUS_ERROR, "%s: out of memory", func);
        return NULL;
    }
    memset(inst, 0, sizeof *inst);
    inst->name = fmugen_copy_string(cb, name);
    if (inst->name == NULL) {
        fmugen_log_raw(cb, name, FMUGEN_STATUS_ERROR, "%s: out of memory", func);
        cb->release(inst);
        return NULL;
    }
    inst->cb = *cb;
    inst->type = type;
    inst->fmi_version = fmi_version;
    inst->log_mask = fmugen_initial_log_mask(logging_on);
    if (kind == FMUGEN_RESOURCE_URI) {
        inst->resource_dir = fmugen_decode_uri(cb, name, func, resource);
    } else {
        inst->resource_dir = fmugen_copy_string(cb, resource);
    }
    fmugen_set_start_values(inst);
    inst->state = ST_INSTANTIATED;
    return inst;
}

void fmugen_free_instance(fmugen_instance *inst)
{
    void (*release)(void *);

    release = inst->cb.release;
    if (inst->resource_dir != NULL) {
        release(inst->resource_dir);
    }
    release(inst->name);
    inst->name = NULL;
    inst->state = 0;
    release(inst);
}

fmugen_status fmugen_setup_experiment(fmugen_instance *inst, const char *func,
                                      int tolerance_defined, double tolerance,
                                      double start_time, int stop_time_defined,
                                      double stop_time)
{
    const fmugen_range *rtol;

    if (!isfinite(start_time)) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s: startTime is %s", func,
                         fmugen_nonfinite_word(start_time));
        return FMUGEN_STATUS_ERROR;
    }
    if (stop_time_defined && (!isfinite(stop_time) || stop_time < start_time)) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "%s: stopTime %g is not finite or before startTime %g", func, stop_time,
                         start_time);
        return FMUGEN_STATUS_ERROR;
    }
    rtol = fmugen_solver_range(fmugen_slot_of(inst, FMUGEN_SLOT_RTOL));
    if (tolerance_defined && !fmugen_in_range(rtol, tolerance)) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "%s: tolerance %g is defined but not a valid relative tolerance: it "
                         "sets %s, which must be in " FMUGEN_RANGE_FMT,
                         func, tolerance, FMUGEN_REALS[FMUGEN_SLOT_RTOL].name,
                         FMUGEN_RANGE_ARGS(rtol));
        return FMUGEN_STATUS_ERROR;
    }
    if (tolerance_defined) {
        inst->r[FMUGEN_SLOT_RTOL] = tolerance;
    }
    inst->time = start_time;
    inst->stop_defined = stop_time_defined ? 1 : 0;
    inst->stop_time = stop_time_defined ? stop_time : 0.0;
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_enter_initialization(fmugen_instance *inst)
{
    inst->state = ST_INIT_MODE;
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_exit_initialization(fmugen_instance *inst)
{
    double dx[NX];
    int i;
    fmugen_status status;

    for (i = 0; i < FMUGEN_NREAL; i++) {
        if (!isfinite(inst->r[i])) {
            fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s is %s at t=%.9g",
                             FMUGEN_REALS[i].name, fmugen_nonfinite_word(inst->r[i]),
                             inst->time);
            inst->state = ST_ERROR;
            return FMUGEN_STATUS_ERROR;
        }
    }
    status = fmugen_check_solver_settings(inst);
    if (status > FMUGEN_STATUS_WARNING) {
        inst->state = ST_ERROR;
        return status;
    }
    if (FMUGEN_N_STOPS > 0) { /* a joint that starts on a limit, pressed into it, rests */
        int x_changed;
        status = fmugen_worse(status, fmugen_handle_events(inst, &x_changed));
    }
    if (status <= FMUGEN_STATUS_WARNING) {
        status = fmugen_worse(status, fmugen_compute_derivatives(inst, dx));
    }
    if (status <= FMUGEN_STATUS_WARNING) {
        status = fmugen_worse(status, fmugen_compute_outputs(inst));
    }
    if (status > FMUGEN_STATUS_WARNING) {
        inst->state = ST_ERROR;
        return status;
    }
    inst->h_carry = 0.0;
    if (inst->type == FMUGEN_MODEL_EXCHANGE || inst->event_mode_used) {
        inst->state = ST_EVENT_MODE;
    } else {
        inst->state = ST_STEP;
    }
    return status;
}

fmugen_status fmugen_terminate(fmugen_instance *inst)
{
    inst->state = ST_TERMINATED;
    return FMUGEN_STATUS_OK;
}

fmugen_status fmugen_reset(fmugen_instance *inst)
{
    fmugen_set_start_values(inst);
    inst->state = ST_INSTANTIATED;
    return FMUGEN_STATUS_OK;
}
