/* fmi2_glue.c - the FMI 2.0 API (all functions of fmi2Functions.h, model
 * exchange and co-simulation in one binary) on fmugen's version-neutral core
 * (fmugen_core.h). It only translates: the standard's types, statuses and
 * callbacks to the core's and back, one rule per function (name, allowed
 * states, instance types) in RULES, and BEGIN / ENTER (the core's
 * FMUGEN_BEGIN / FMUGEN_ENTER) and END for the entry check of every function.
 * The logger receives each message with '%' escaped, since FMI 2 importers
 * treat the message as a printf format. Compiled against the standard's
 * headers as they are; the functions are exported under their plain names
 * (no FMI2_FUNCTION_PREFIX: a shared library). */
#include <string.h>

#include "fmi2Functions.h"
#include "fmugen_core.h"

typedef enum {
    F_SetDebugLogging, F_SetupExperiment, F_EnterInitializationMode, F_ExitInitializationMode,
    F_Terminate, F_Reset, F_GetReal, F_GetInteger, F_GetBoolean, F_GetString, F_SetReal,
    F_SetInteger, F_SetBoolean, F_SetString, F_GetFMUstate, F_SetFMUstate, F_FreeFMUstate,
    F_SerializedFMUstateSize, F_SerializeFMUstate, F_DeSerializeFMUstate,
    F_GetDirectionalDerivative, F_SetRealInputDerivatives, F_GetRealOutputDerivatives,
    F_CancelStep, F_EnterEventMode, F_NewDiscreteStates, F_EnterContinuousTimeMode,
    F_CompletedIntegratorStep, F_SetTime, F_SetContinuousStates, F_GetDerivatives,
    F_GetEventIndicators, F_GetContinuousStates, F_GetNominalsOfContinuousStates, F_DoStep,
    F_GetStatus, F_GetRealStatus, F_GetIntegerStatus, F_GetBooleanStatus, F_GetStringStatus,
    F_COUNT
} fmi2_function;

#define ANY FMUGEN_TYPE_ANY
#define ME FMUGEN_TYPE_ME
#define CS FMUGEN_TYPE_CS
/* the status inquiries (co-simulation) */
#define ST_STATUS (ST_STEP | ST_TERMINATED | ST_ERROR)

/* The core reads fmi2Integer arrays as int. */
typedef char fmi2_integer_is_int[sizeof(fmi2Integer) == sizeof(int) ? 1 : -1];

/* The FMI 2.0 state machines. fmi2Get* are accepted in every state (in
 * Instantiated they give start values); fmi2Terminate also in Error, so that
 * importers may clean up uniformly. */
static const fmugen_rule RULES[F_COUNT] = {
    [F_SetDebugLogging] = {"fmi2SetDebugLogging", ST_ANY, ANY},
    [F_SetupExperiment] = {"fmi2SetupExperiment", ST_INSTANTIATED, ANY},
    [F_EnterInitializationMode] = {"fmi2EnterInitializationMode", ST_INSTANTIATED, ANY},
    [F_ExitInitializationMode] = {"fmi2ExitInitializationMode", ST_INIT_MODE, ANY},
    [F_Terminate] = {"fmi2Terminate", ST_RUNNING | ST_ERROR, ANY},
    [F_Reset] = {"fmi2Reset", ST_ANY, ANY},
    [F_GetReal] = {"fmi2GetReal", ST_ANY, ANY},
    [F_GetInteger] = {"fmi2GetInteger", ST_ANY, ANY},
    [F_GetBoolean] = {"fmi2GetBoolean", ST_ANY, ANY},
    [F_GetString] = {"fmi2GetString", ST_ANY, ANY},
    [F_SetReal] = {"fmi2SetReal", ST_SET_REAL, ANY},
    [F_SetInteger] = {"fmi2SetInteger", ST_SET_OTHER, ANY},
    [F_SetBoolean] = {"fmi2SetBoolean", ST_SET_OTHER, ANY},
    [F_SetString] = {"fmi2SetString", ST_SET_OTHER, ANY},
    [F_GetFMUstate] = {"fmi2GetFMUstate", ST_ANY, ANY},
    [F_SetFMUstate] = {"fmi2SetFMUstate", ST_ANY, ANY},
    [F_FreeFMUstate] = {"fmi2FreeFMUstate", ST_ANY, ANY},
    [F_SerializedFMUstateSize] = {"fmi2SerializedFMUstateSize", ST_ANY, ANY},
    [F_SerializeFMUstate] = {"fmi2SerializeFMUstate", ST_ANY, ANY},
    [F_DeSerializeFMUstate] = {"fmi2DeSerializeFMUstate", ST_ANY, ANY},
    [F_GetDirectionalDerivative] = {"fmi2GetDirectionalDerivative", ST_EVALUABLE, ANY},
    [F_SetRealInputDerivatives] = {"fmi2SetRealInputDerivatives", ST_ANY, ANY},
    [F_GetRealOutputDerivatives] = {"fmi2GetRealOutputDerivatives", ST_ANY, ANY},
    [F_CancelStep] = {"fmi2CancelStep", ST_ANY, ANY},
    [F_EnterEventMode] = {"fmi2EnterEventMode", ST_EVENT_MODE | ST_CT_MODE, ME},
    [F_NewDiscreteStates] = {"fmi2NewDiscreteStates", ST_EVENT_MODE, ME},
    [F_EnterContinuousTimeMode] = {"fmi2EnterContinuousTimeMode", ST_EVENT_MODE, ME},
    [F_CompletedIntegratorStep] = {"fmi2CompletedIntegratorStep", ST_CT_MODE, ME},
    [F_SetTime] = {"fmi2SetTime", ST_EVENT_MODE | ST_CT_MODE, ME},
    [F_SetContinuousStates] = {"fmi2SetContinuousStates", ST_CT_MODE, ME},
    [F_GetDerivatives] = {"fmi2GetDerivatives", ST_EVALUABLE, ME},
    [F_GetEventIndicators] = {"fmi2GetEventIndicators", ST_EVALUABLE, ME},
    [F_GetContinuousStates] = {"fmi2GetContinuousStates", ST_EVALUABLE, ME},
    [F_GetNominalsOfContinuousStates] = {"fmi2GetNominalsOfContinuousStates", ST_ANY, ME},
    [F_DoStep] = {"fmi2DoStep", ST_STEP, CS},
    [F_GetStatus] = {"fmi2GetStatus", ST_STATUS, CS},
    [F_GetRealStatus] = {"fmi2GetRealStatus", ST_STATUS, CS},
    [F_GetIntegerStatus] = {"fmi2GetIntegerStatus", ST_STATUS, CS},
    [F_GetBooleanStatus] = {"fmi2GetBooleanStatus", ST_STATUS, CS},
    [F_GetStringStatus] = {"fmi2GetStringStatus", ST_STATUS, CS},
};

/* The entry of every function with an instance (fmugen_core.h): BEGIN traces
 * the call here, ENTER leaves the trace to the core. */
#define BEGIN(F, ...) FMUGEN_BEGIN(c, RULES[F].name, RULES[F], fmi2Error, __VA_ARGS__)
#define ENTER(F) FMUGEN_ENTER(c, RULES[F].name, RULES[F], fmi2Error)
#define END(status) return to_fmi2(status)

static fmi2Status to_fmi2(fmugen_status s)
{
    switch (s) {
    case FMUGEN_STATUS_OK:
        return fmi2OK;
    case FMUGEN_STATUS_WARNING:
        return fmi2Warning;
    case FMUGEN_STATUS_DISCARD:
        return fmi2Discard;
    case FMUGEN_STATUS_ERROR:
        return fmi2Error;
    default:
        return fmi2Fatal;
    }
}

/* The logger treats message as a printf format: escape '%' in our text. */
static void escape_percent(const char *in, char *out, size_t out_size)
{
    size_t j = 0;
    for (; *in != '\0' && j + 2 < out_size; in++) {
        if (*in == '%') {
            out[j++] = '%';
        }
        out[j++] = *in;
    }
    out[j] = '\0';
}

static void fmi2_log(const fmugen_callbacks *cb, const char *instance_name, fmugen_status status,
                     const char *category, const char *message)
{
    char escaped[2048];
    fmi2CallbackLogger logger = (fmi2CallbackLogger)cb->importer_logger;

    if (logger == NULL) {
        return;
    }
    escape_percent(message, escaped, sizeof escaped);
    logger(cb->environment, instance_name, to_fmi2(status), category, escaped);
}

/* ---- Common functions ---- */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    BEGIN(F_SetDebugLogging, "fmi2SetDebugLogging(loggingOn=%d, nCategories=%lu)",
          (int)loggingOn, (unsigned long)nCategories);
    END(fmugen_set_debug_logging(inst, func, loggingOn != fmi2False, nCategories, categories));
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    fmugen_callbacks cb;
    fmugen_instance *inst;

    (void)visible;
    if (functions == NULL) {
        return NULL;
    }
    cb.log = fmi2_log;
    cb.importer_logger = (fmugen_function)functions->logger;
    cb.environment = functions->componentEnvironment;
    cb.allocate = functions->allocateMemory;
    cb.release = functions->freeMemory;
    if (instanceName != NULL && fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange &&
        functions->allocateMemory != NULL && functions->freeMemory != NULL) {
        fmugen_log_raw(&cb, instanceName, FMUGEN_STATUS_ERROR,
                       "fmi2Instantiate: fmuType must be fmi2ModelExchange (0) or "
                       "fmi2CoSimulation (1), is %d",
                       (int)fmuType);
        return NULL;
    }
    inst = fmugen_instantiate(&cb, "fmi2Instantiate", instanceName,
                              fmuType == fmi2ModelExchange ? FMUGEN_MODEL_EXCHANGE
                                                           : FMUGEN_CO_SIMULATION,
                              fmuGUID, fmuResourceLocation, FMUGEN_RESOURCE_URI,
                              loggingOn != fmi2False, 2);
    if (inst == NULL) {
        return NULL;
    }
    fmugen_trace(inst,
                 "fmi2Instantiate(instanceName=\"%.200s\", fmuType=%s, "
                 "fmuResourceLocation=\"%.300s\" -> folder \"%.300s\", loggingOn=%d)",
                 instanceName, fmugen_type_name(inst->type),
                 fmuResourceLocation != NULL ? fmuResourceLocation : "(NULL)",
                 inst->resource_dir != NULL ? inst->resource_dir : "(none)", (int)loggingOn);
    return (fmi2Component)inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    fmugen_instance *inst = (fmugen_instance *)c;

    if (inst == NULL) {
        return;
    }
    fmugen_trace(inst, "fmi2FreeInstance()");
    fmugen_free_instance(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    BEGIN(F_SetupExperiment,
          "fmi2SetupExperiment(toleranceDefined=%d, tolerance=%.17g, startTime=%.17g, "
          "stopTimeDefined=%d, stopTime=%.17g)",
          (int)toleranceDefined, tolerance, startTime, (int)stopTimeDefined, stopTime);
    END(fmugen_setup_experiment(inst, func, toleranceDefined != fmi2False, tolerance, startTime,
                                stopTimeDefined != fmi2False, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    BEGIN(F_EnterInitializationMode, "fmi2EnterInitializationMode()");
    END(fmugen_enter_initialization(inst));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    BEGIN(F_ExitInitializationMode, "fmi2ExitInitializationMode()");
    END(fmugen_exit_initialization(inst));
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    BEGIN(F_Terminate, "fmi2Terminate()");
    END(fmugen_terminate(inst));
}

fmi2Status fmi2Reset(fmi2Component c)
{
    BEGIN(F_Reset, "fmi2Reset()");
    END(fmugen_reset(inst));
}

/* ---- Getters and setters ---- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    ENTER(F_GetReal);
    END(fmugen_get_reals(inst, func, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    ENTER(F_GetInteger);
    END(fmugen_get_enums(inst, func, vr, nvr, value, FMUGEN_INT));
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    BEGIN(F_GetBoolean, "fmi2GetBoolean(nvr=%lu)", (unsigned long)nvr);
    END(fmugen_no_variables(inst, func, "Boolean", vr, nvr, value));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    BEGIN(F_GetString, "fmi2GetString(nvr=%lu)", (unsigned long)nvr);
    END(fmugen_no_variables(inst, func, "String", vr, nvr, value));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    ENTER(F_SetReal);
    END(fmugen_set_reals(inst, func, vr, nvr, value));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    ENTER(F_SetInteger);
    END(fmugen_set_enums(inst, func, vr, nvr, value, FMUGEN_INT));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    BEGIN(F_SetBoolean, "fmi2SetBoolean(nvr=%lu)", (unsigned long)nvr);
    END(fmugen_no_variables(inst, func, "Boolean", vr, nvr, value));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    BEGIN(F_SetString, "fmi2SetString(nvr=%lu)", (unsigned long)nvr);
    END(fmugen_no_variables(inst, func, "String", vr, nvr, value));
}

/* ---- FMU state ---- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    BEGIN(F_GetFMUstate, "fmi2GetFMUstate(*FMUstate=%s) at t=%.17g in state %s",
          (FMUstate != NULL && *FMUstate != NULL) ? "existing" : "NULL", inst->time,
          fmugen_state_name(inst, inst->state));
    END(fmugen_get_fmustate(inst, func, FMUstate));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    BEGIN(F_SetFMUstate, "fmi2SetFMUstate() in state %s", fmugen_state_name(inst, inst->state));
    END(fmugen_set_fmustate(inst, func, FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    BEGIN(F_FreeFMUstate, "fmi2FreeFMUstate(%s)",
          FMUstate == NULL ? "NULL" : (*FMUstate == NULL ? "*NULL" : "state"));
    END(fmugen_free_fmustate(inst, func, FMUstate));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    BEGIN(F_SerializedFMUstateSize, "fmi2SerializedFMUstateSize()");
    END(fmugen_serialized_size(inst, func, FMUstate, size));
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    BEGIN(F_SerializeFMUstate, "fmi2SerializeFMUstate(size=%lu)", (unsigned long)size);
    END(fmugen_serialize(inst, func, FMUstate, (unsigned char *)serializedState, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    BEGIN(F_DeSerializeFMUstate, "fmi2DeSerializeFMUstate(size=%lu, *FMUstate=%s)",
          (unsigned long)size, (FMUstate != NULL && *FMUstate != NULL) ? "existing" : "NULL");
    END(fmugen_deserialize(inst, func, (const unsigned char *)serializedState, size, FMUstate));
}

/* ---- Unsupported optional features ---- */

static fmi2Status not_supported(fmi2Component c, fmi2_function f, const char *why)
{
    BEGIN(f, "%s()", func);
    fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s is not supported%s", func, why);
    END(FMUGEN_STATUS_ERROR);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    BEGIN(F_GetDirectionalDerivative, "fmi2GetDirectionalDerivative(nUnknown=%lu, nKnown=%lu)",
          (unsigned long)nUnknown, (unsigned long)nKnown);
    END(fmugen_partial_derivatives(inst, func, 0, vUnknown_ref, nUnknown, vKnown_ref, nKnown,
                                   dvKnown, dvUnknown));
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return not_supported(c, F_SetRealInputDerivatives, " by this FMU");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return not_supported(c, F_GetRealOutputDerivatives, " by this FMU");
}

/* The standard allows fmi2CancelStep only while an asynchronous step runs
 * (after fmi2DoStep returned fmi2Pending). This FMU's fmi2DoStep is
 * synchronous (canRunAsynchronuously = false) and never returns fmi2Pending,
 * so there is never a step to cancel: the call is an error in every state. */
fmi2Status fmi2CancelStep(fmi2Component c)
{
    BEGIN(F_CancelStep, "fmi2CancelStep()");
    fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                     "%s: no step is in progress: fmi2DoStep is synchronous "
                     "(canRunAsynchronuously=false) and never returns fmi2Pending, so there is "
                     "nothing to cancel",
                     func);
    END(FMUGEN_STATUS_ERROR);
}

/* ---- Model exchange ---- */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    BEGIN(F_EnterEventMode, "fmi2EnterEventMode()");
    fmugen_enter_state(inst, ST_EVENT_MODE);
    END(FMUGEN_STATUS_OK);
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    BEGIN(F_NewDiscreteStates, "fmi2NewDiscreteStates()");
    if (eventInfo == NULL) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s: eventInfo is NULL", func);
        return fmi2Error;
    }
    {
        /* the stops' impacts, rests and releases (none without stops); no time events */
        int x_changed = 0;
        fmugen_status status = fmugen_handle_events(inst, &x_changed);
        eventInfo->newDiscreteStatesNeeded = fmi2False;
        eventInfo->terminateSimulation = fmi2False;
        eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
        eventInfo->valuesOfContinuousStatesChanged = x_changed ? fmi2True : fmi2False;
        eventInfo->nextEventTimeDefined = fmi2False;
        eventInfo->nextEventTime = 0.0;
        END(status);
    }
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    BEGIN(F_EnterContinuousTimeMode, "fmi2EnterContinuousTimeMode()");
    fmugen_enter_state(inst, ST_CT_MODE);
    END(FMUGEN_STATUS_OK);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    BEGIN(F_CompletedIntegratorStep, "fmi2CompletedIntegratorStep() at t=%.17g", inst->time);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "%s: enterEventMode or terminateSimulation is NULL", func);
        return fmi2Error;
    }
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    END(FMUGEN_STATUS_OK);
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    BEGIN(F_SetTime, "fmi2SetTime(time=%.17g)", time);
    END(fmugen_set_time(inst, func, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    ENTER(F_SetContinuousStates);
    END(fmugen_set_x(inst, func, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    ENTER(F_GetDerivatives);
    END(fmugen_get_dx(inst, func, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    BEGIN(F_GetEventIndicators, "fmi2GetEventIndicators(ni=%lu)", (unsigned long)ni);
    END(fmugen_get_event_indicators(inst, func, eventIndicators, ni));
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    ENTER(F_GetContinuousStates);
    END(fmugen_get_x(inst, func, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    BEGIN(F_GetNominalsOfContinuousStates, "fmi2GetNominalsOfContinuousStates(nx=%lu)",
          (unsigned long)nx);
    END(fmugen_get_nominals(inst, func, x_nominal, nx));
}

/* ---- Co-simulation ---- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    BEGIN(F_DoStep,
          "fmi2DoStep(currentCommunicationPoint=%.17g, communicationStepSize=%.17g, "
          "noSetFMUStatePriorToCurrentPoint=%d)",
          currentCommunicationPoint, communicationStepSize,
          (int)noSetFMUStatePriorToCurrentPoint);
    END(fmugen_do_step(inst, func, currentCommunicationPoint, communicationStepSize));
}

/* Status inquiry: only fmi2LastSuccessfulTime and fmi2Terminated are known. */
static fmi2Status status_inquiry(fmi2Component c, fmi2_function f, fmi2StatusKind s,
                                 const void *value)
{
    BEGIN(f, "%s()", func);
    if (value == NULL) {
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s: value is NULL", func);
        return fmi2Error;
    }
    if ((f == F_GetRealStatus && s == fmi2LastSuccessfulTime) ||
        (f == F_GetBooleanStatus && s == fmi2Terminated)) {
        return fmi2OK;
    }
    fmugen_log_error(inst, FMUGEN_STATUS_DISCARD, "%s: status kind %d is not available", func,
                     (int)s);
    END(FMUGEN_STATUS_DISCARD);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    return status_inquiry(c, F_GetStatus, s, value);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    fmi2Status status = status_inquiry(c, F_GetRealStatus, s, value);
    if (status == fmi2OK) {
        *value = ((fmugen_instance *)c)->time;
    }
    return status;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    return status_inquiry(c, F_GetIntegerStatus, s, value);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    fmi2Status status = status_inquiry(c, F_GetBooleanStatus, s, value);
    if (status == fmi2OK) {
        *value = fmi2False;
    }
    return status;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    return status_inquiry(c, F_GetStringStatus, s, value);
}
