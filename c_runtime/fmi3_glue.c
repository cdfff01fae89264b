/* fmi3_glue.c - the FMI 3.0 API (all functions of fmi3Functions.h; model
 * exchange and co-simulation in one binary, no scheduled execution) on
 * fmugen's version-neutral core (fmugen_core.h). It only translates: the
 * standard's types, statuses and logger to the core's and back, one rule per
 * function (name, allowed states, instance types) in RULES, and BEGIN / ENTER
 * (fmi3_glue.h, on the core's FMUGEN_BEGIN / FMUGEN_ENTER) and END for the
 * entry check of every function. Variables keep their FMI 2 names and value
 * references: Reals are Float64, the Enumeration solver.integrator is
 * accessed with fmi3GetInt64 / fmi3SetInt64 (as the standard has it for
 * enumerations). The model has no events: co-simulation may use Event Mode
 * (eventModeUsed), where fmi3UpdateDiscreteStates reports none; what it lacks
 * besides (other variable types, clocks, structural parameters, ...) is
 * answered by fmi3_absent.c. FMI 3 has no memory callbacks: calloc / free are
 * used for the instance and FMU states. FMI 3 has no asynchronous steps and
 * so no CancelStep; fmi3DoStep never returns early and never calls the
 * intermediateUpdate callback. What this amounts to in modelDescription.xml is
 * fmugen/fmu/capabilities.py's table. Compiled against the standard's headers
 * as they are, exported under plain names (no FMI3_FUNCTION_PREFIX). */
#include <stdlib.h>
#include <string.h>

#include "fmi3_glue.h"

typedef enum {
    F_SetDebugLogging, F_EnterInitializationMode, F_ExitInitializationMode, F_EnterEventMode,
    F_Terminate, F_Reset, F_GetFloat64, F_SetFloat64, F_GetInt64, F_SetInt64, F_GetFMUState,
    F_SetFMUState, F_FreeFMUState, F_SerializedFMUStateSize, F_SerializeFMUState, F_DeserializeFMUState, F_UpdateDiscreteStates,
    F_EnterContinuousTimeMode, F_CompletedIntegratorStep, F_SetTime, F_SetContinuousStates,
    F_GetContinuousStateDerivatives, F_GetEventIndicators, F_GetContinuousStates,
    F_GetNominalsOfContinuousStates, F_GetNumberOfEventIndicators,
    F_GetNumberOfContinuousStates, F_EnterStepMode, F_DoStep, F_COUNT
} fmi3_function;

#define ANY FMUGEN_TYPE_ANY
#define ME FMUGEN_TYPE_ME
#define CS FMUGEN_TYPE_CS

/* The FMI 3.0 state machines (no Configuration, Reconfiguration, Clock
 * Activation or Intermediate Update Mode: the FMU has no structural
 * parameters, clocks or intermediate variables). As in FMI 2, getters are
 * accepted in every state and fmi3Terminate also in Error. The functions
 * for what the model lacks are in fmi3_absent.c. */
static const fmugen_rule RULES[F_COUNT] = {
    [F_SetDebugLogging] = {"fmi3SetDebugLogging", ST_ANY, ANY},
    [F_EnterInitializationMode] = {"fmi3EnterInitializationMode", ST_INSTANTIATED, ANY},
    [F_ExitInitializationMode] = {"fmi3ExitInitializationMode", ST_INIT_MODE, ANY},
    [F_EnterEventMode] = {"fmi3EnterEventMode", ST_CT_MODE | ST_STEP, ANY},
    [F_Terminate] = {"fmi3Terminate", ST_RUNNING | ST_ERROR, ANY},
    [F_Reset] = {"fmi3Reset", ST_ANY, ANY},
    [F_GetFloat64] = {"fmi3GetFloat64", ST_ANY, ANY},
    [F_SetFloat64] = {"fmi3SetFloat64", ST_SET_REAL, ANY},
    [F_GetInt64] = {"fmi3GetInt64", ST_ANY, ANY},
    [F_SetInt64] = {"fmi3SetInt64", ST_SET_OTHER, ANY},
    [F_GetFMUState] = {"fmi3GetFMUState", ST_ANY, ANY},
    [F_SetFMUState] = {"fmi3SetFMUState", ST_ANY, ANY},
    [F_FreeFMUState] = {"fmi3FreeFMUState", ST_ANY, ANY},
    [F_SerializedFMUStateSize] = {"fmi3SerializedFMUStateSize", ST_ANY, ANY},
    [F_SerializeFMUState] = {"fmi3SerializeFMUState", ST_ANY, ANY},
    [F_DeserializeFMUState] = {"fmi3DeserializeFMUState", ST_ANY, ANY},
    [F_UpdateDiscreteStates] = {"fmi3UpdateDiscreteStates", ST_EVENT_MODE, ANY},
    [F_EnterContinuousTimeMode] = {"fmi3EnterContinuousTimeMode", ST_EVENT_MODE, ME},
    [F_CompletedIntegratorStep] = {"fmi3CompletedIntegratorStep", ST_CT_MODE, ME},
    [F_SetTime] = {"fmi3SetTime", ST_EVENT_MODE | ST_CT_MODE, ME},
    [F_SetContinuousStates] = {"fmi3SetContinuousStates", ST_CT_MODE, ME},
    [F_GetContinuousStateDerivatives] = {"fmi3GetContinuousStateDerivatives", ST_EVALUABLE, ME},
    [F_GetEventIndicators] = {"fmi3GetEventIndicators", ST_EVALUABLE, ME},
    [F_GetContinuousStates] = {"fmi3GetContinuousStates", ST_EVALUABLE, ME},
    [F_GetNominalsOfContinuousStates] = {"fmi3GetNominalsOfContinuousStates", ST_ANY, ME},
    [F_GetNumberOfEventIndicators] = {"fmi3GetNumberOfEventIndicators", ST_ANY, ANY},
    [F_GetNumberOfContinuousStates] = {"fmi3GetNumberOfContinuousStates", ST_ANY, ANY},
    [F_EnterStepMode] = {"fmi3EnterStepMode", ST_EVENT_MODE, CS},
    [F_DoStep] = {"fmi3DoStep", ST_STEP, CS},
};

#define BEGIN(F, ...) FMI3_BEGIN(RULES[F].name, RULES[F], __VA_ARGS__)
#define ENTER(F) FMI3_ENTER(RULES[F].name, RULES[F])
#define END(status) return fmi3_status(status)
#define FAIL FMI3_FAIL

fmi3Status fmi3_status(fmugen_status s)
{
    switch (s) {
    case FMUGEN_STATUS_OK:
        return fmi3OK;
    case FMUGEN_STATUS_WARNING:
        return fmi3Warning;
    case FMUGEN_STATUS_DISCARD:
        return fmi3Discard;
    case FMUGEN_STATUS_ERROR:
        return fmi3Error;
    default:
        return fmi3Fatal;
    }
}

/* FMI 3 messages are plain text, and the logger gets no instance name. */
static void fmi3_log(const fmugen_callbacks *cb, const char *instance_name, fmugen_status status,
                     const char *category, const char *message)
{
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)cb->importer_logger;
    (void)instance_name;
    if (logger != NULL) {
        logger(cb->environment, fmi3_status(status), category, message);
    }
}

static void *fmi3_allocate(size_t nobj, size_t size)
{
    return calloc(nobj, size);
}

static void fmi3_release(void *obj)
{
    free(obj);
}

static fmugen_callbacks callbacks(fmi3InstanceEnvironment env, fmi3LogMessageCallback logger)
{
    fmugen_callbacks cb;
    cb.log = fmi3_log;
    cb.importer_logger = (fmugen_function)logger;
    cb.environment = env;
    cb.allocate = fmi3_allocate;
    cb.release = fmi3_release;
    return cb;
}

/* Scalars only: one value per value reference. Checked after ENTER, before
 * the core function that would trace the call: a refusal traces it here. */
static int scalars(fmugen_instance *inst, const char *func, size_t nvr, size_t nValues)
{
    if (nValues != nvr) {
        fmugen_trace(inst, "%s(nValueReferences=%lu, nValues=%lu)", func, (unsigned long)nvr,
                     (unsigned long)nValues);
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "%s: nValues=%lu but nValueReferences=%lu (the FMU has scalar "
                         "variables only)",
                         func, (unsigned long)nValues, (unsigned long)nvr);
        return 0;
    }
    return 1;
}

#ifdef FMUGEN_N_ARRAYS
/* The array of value reference vr, or NULL. */
static const fmugen_array *array_of(unsigned int vr)
{
    int j;
    for (j = 0; j < FMUGEN_N_ARRAYS; j++) {
        if (FMUGEN_ARRAYS[j].vr == vr) {
            return &FMUGEN_ARRAYS[j];
        }
    }
    return NULL;
}
#endif

int fmi3_expand(fmugen_instance *inst, const char *func, const fmi3ValueReference vr[], size_t nvr,
                const unsigned int **refs, unsigned int **owned, size_t *n)
{
    *refs = VR(vr);
    *owned = NULL;
    *n = nvr;
#ifdef FMUGEN_N_ARRAYS
    {
        size_t i, k = 0;
        int j, any = 0;
        for (i = 0; vr != NULL && i < nvr; i++) {
            const fmugen_array *a = array_of(vr[i]);
            any |= a != NULL;
            *n += a != NULL ? (size_t)a->size - 1 : 0;
        }
        if (!any) {
            return 1;
        }
        *owned = (unsigned int *)calloc(*n, sizeof **owned);
        if (*owned == NULL) {
            fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s: out of memory", func);
            return 0;
        }
        for (i = 0; i < nvr; i++) {
            const fmugen_array *a = array_of(vr[i]);
            for (j = 0; j < (a != NULL ? a->size : 1); j++) {
                (*owned)[k++] = a != NULL ? (unsigned int)(a->first + j) : vr[i];
            }
        }
        *refs = *owned;
    }
#else
    (void)inst, (void)func;
#endif
    return 1;
}

/* The scalar value references of a Float64 call (fmi3_expand), nValues of them, or 0 after
 * logging why the call is refused: nValues must count every element of an array (as FMI 3.0's
 * fmi3GetFloat64 and fmi3SetFloat64 have it), and a set may not name a calculated array (the
 * core checks every element before it writes one: a failing call changes nothing). */
static int float64_refs(fmugen_instance *inst, const char *func, const fmi3ValueReference vr[],
                        size_t nvr, size_t nValues, int set, const unsigned int **refs,
                        unsigned int **owned)
{
    size_t n;
#ifdef FMUGEN_N_ARRAYS
    size_t i;
    for (i = 0; set && vr != NULL && i < nvr; i++) {
        const fmugen_array *a = array_of(vr[i]);
        if (a != NULL && !a->settable) {
            fmugen_trace(inst, "%s(nValueReferences=%lu, nValues=%lu)", func, (unsigned long)nvr,
                         (unsigned long)nValues);
            fmugen_log_error(inst, FMUGEN_STATUS_ERROR, "%s: %s is calculated and cannot be set",
                             func, a->name);
            return 0;
        }
    }
    if (!fmi3_expand(inst, func, vr, nvr, refs, owned, &n)) {
        return 0;
    }
    if (nValues != n) {
        free(*owned);
        *owned = NULL;
        fmugen_trace(inst, "%s(nValueReferences=%lu, nValues=%lu)", func, (unsigned long)nvr,
                     (unsigned long)nValues);
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                         "%s: nValues=%lu but the value references have %lu values (an array "
                         "counts each element)",
                         func, (unsigned long)nValues, (unsigned long)n);
        return 0;
    }
    return 1;
#else
    (void)set;
    return fmi3_expand(inst, func, vr, nvr, refs, owned, &n) && scalars(inst, func, nvr, nValues);
#endif
}

/* ---- Common functions ---- */

const char *fmi3GetVersion(void)
{
    return fmi3Version;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    BEGIN(F_SetDebugLogging, "fmi3SetDebugLogging(loggingOn=%d, nCategories=%lu)",
          (int)loggingOn, (unsigned long)nCategories);
    END(fmugen_set_debug_logging(inst, func, loggingOn, nCategories, categories));
}

static fmugen_instance *instantiate(const char *func, fmugen_type type,
                                    fmi3String instanceName, fmi3String instantiationToken,
                                    fmi3String resourcePath, fmi3Boolean loggingOn,
                                    fmi3InstanceEnvironment env, fmi3LogMessageCallback logger)
{
    fmugen_callbacks cb = callbacks(env, logger);
    fmugen_instance *inst =
        fmugen_instantiate(&cb, func, instanceName, type, instantiationToken, resourcePath,
                           FMUGEN_RESOURCE_PATH, loggingOn, 3);
    if (inst != NULL) {
        fmugen_trace(inst,
                     "%s(instanceName=\"%.200s\", resourcePath=\"%.300s\", loggingOn=%d)", func,
                     instanceName, resourcePath != NULL ? resourcePath : "(NULL)",
                     (int)loggingOn);
    }
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)visible;
    return instantiate("fmi3InstantiateModelExchange", FMUGEN_MODEL_EXCHANGE, instanceName,
                       instantiationToken, resourcePath, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    const char *func = "fmi3InstantiateCoSimulation";
    fmugen_instance *inst;

    (void)visible, (void)earlyReturnAllowed, (void)intermediateUpdate; /* never returns early */
    if (nRequiredIntermediateVariables > 0) {
        fmugen_callbacks cb = callbacks(instanceEnvironment, logMessage);
        fmugen_log_raw(&cb, instanceName, FMUGEN_STATUS_ERROR,
                       "%s: the FMU has no intermediate variables (value reference %u "
                       "requested)",
                       func,
                       requiredIntermediateVariables != NULL ? requiredIntermediateVariables[0]
                                                             : 0u);
        return NULL;
    }
    inst = instantiate(func, FMUGEN_CO_SIMULATION, instanceName, instantiationToken,
                       resourcePath, loggingOn, instanceEnvironment, logMessage);
    if (inst != NULL) {
        inst->event_mode_used = eventModeUsed ? 1 : 0;
    }
    return inst;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    fmugen_callbacks cb = callbacks(instanceEnvironment, logMessage);
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    fmugen_log_raw(&cb, instanceName, FMUGEN_STATUS_ERROR,
                   "fmi3InstantiateScheduledExecution: the FMU supports Model Exchange and "
                   "Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    fmugen_instance *inst = (fmugen_instance *)instance;
    if (inst != NULL) {
        fmugen_trace(inst, "fmi3FreeInstance()");
        fmugen_free_instance(inst);
    }
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    fmugen_status s;
    BEGIN(F_EnterInitializationMode,
          "fmi3EnterInitializationMode(toleranceDefined=%d, tolerance=%.17g, startTime=%.17g, "
          "stopTimeDefined=%d, stopTime=%.17g)",
          (int)toleranceDefined, tolerance, startTime, (int)stopTimeDefined, stopTime);
    s = fmugen_setup_experiment(inst, func, toleranceDefined, tolerance, startTime,
                                stopTimeDefined, stopTime);
    if (s > FMUGEN_STATUS_WARNING) {
        END(s);
    }
    END(fmugen_worse(s, fmugen_enter_initialization(inst)));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    BEGIN(F_ExitInitializationMode, "fmi3ExitInitializationMode()");
    END(fmugen_exit_initialization(inst));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    BEGIN(F_EnterEventMode, "fmi3EnterEventMode()");
    if (inst->type == FMUGEN_CO_SIMULATION && !inst->event_mode_used) {
        FAIL("%s: the instance was created with eventModeUsed = false", func);
    }
    fmugen_enter_state(inst, ST_EVENT_MODE);
    END(FMUGEN_STATUS_OK);
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    BEGIN(F_Terminate, "fmi3Terminate()");
    END(fmugen_terminate(inst));
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    BEGIN(F_Reset, "fmi3Reset()");
    END(fmugen_reset(inst));
}

/* ---- Getting and setting variable values ---- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    const unsigned int *refs;
    unsigned int *owned;
    fmugen_status s;
    ENTER(F_GetFloat64);
    if (!float64_refs(inst, func, valueReferences, nValueReferences, nValues, 0, &refs, &owned)) {
        return fmi3Error;
    }
    s = fmugen_get_reals(inst, func, refs, owned != NULL ? nValues : nValueReferences, values);
    free(owned);
    END(s);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    const unsigned int *refs;
    unsigned int *owned;
    fmugen_status s;
    ENTER(F_SetFloat64);
    if (!float64_refs(inst, func, valueReferences, nValueReferences, nValues, 1, &refs, &owned)) {
        return fmi3Error;
    }
    s = fmugen_set_reals(inst, func, refs, owned != NULL ? nValues : nValueReferences, values);
    free(owned);
    END(s);
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int64 values[], size_t nValues)
{
    ENTER(F_GetInt64);
    if (!scalars(inst, func, nValueReferences, nValues)) {
        return fmi3Error;
    }
    END(fmugen_get_enums(inst, func, VR(valueReferences), nValueReferences, values, FMUGEN_INT64));
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int64 values[], size_t nValues)
{
    ENTER(F_SetInt64);
    if (!scalars(inst, func, nValueReferences, nValues)) {
        return fmi3Error;
    }
    END(fmugen_set_enums(inst, func, VR(valueReferences), nValueReferences, values, FMUGEN_INT64));
}

/* ---- FMU state ---- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    BEGIN(F_GetFMUState, "fmi3GetFMUState(*FMUState=%s) at t=%.17g in state %s",
          (FMUState != NULL && *FMUState != NULL) ? "existing" : "NULL", inst->time,
          fmugen_state_name(inst, inst->state));
    END(fmugen_get_fmustate(inst, func, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    BEGIN(F_SetFMUState, "fmi3SetFMUState() in state %s", fmugen_state_name(inst, inst->state));
    END(fmugen_set_fmustate(inst, func, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    BEGIN(F_FreeFMUState, "fmi3FreeFMUState(%s)",
          FMUState == NULL ? "NULL" : (*FMUState == NULL ? "*NULL" : "state"));
    END(fmugen_free_fmustate(inst, func, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    BEGIN(F_SerializedFMUStateSize, "fmi3SerializedFMUStateSize()");
    END(fmugen_serialized_size(inst, func, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    BEGIN(F_SerializeFMUState, "fmi3SerializeFMUState(size=%lu)", (unsigned long)size);
    END(fmugen_serialize(inst, func, FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    BEGIN(F_DeserializeFMUState, "fmi3DeserializeFMUState(size=%lu, *FMUState=%s)",
          (unsigned long)size, (FMUState != NULL && *FMUState != NULL) ? "existing" : "NULL");
    END(fmugen_deserialize(inst, func, serializedState, size, FMUState));
}

/* ---- Events (the stops', none without them) ---- */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    BEGIN(F_UpdateDiscreteStates, "fmi3UpdateDiscreteStates()");
    if (discreteStatesNeedUpdate == NULL || terminateSimulation == NULL ||
        nominalsOfContinuousStatesChanged == NULL || valuesOfContinuousStatesChanged == NULL ||
        nextEventTimeDefined == NULL || nextEventTime == NULL) {
        FAIL("%s: an output argument is NULL", func);
    }
    {
        int x_changed = 0;
        fmugen_status status = fmugen_handle_events(inst, &x_changed);
        *discreteStatesNeedUpdate = fmi3False;
        *terminateSimulation = fmi3False;
        *nominalsOfContinuousStatesChanged = fmi3False;
        *valuesOfContinuousStatesChanged = x_changed ? fmi3True : fmi3False;
        *nextEventTimeDefined = fmi3False;
        *nextEventTime = 0.0;
        END(status);
    }
}

/* ---- Model exchange ---- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    BEGIN(F_EnterContinuousTimeMode, "fmi3EnterContinuousTimeMode()");
    fmugen_enter_state(inst, ST_CT_MODE);
    END(FMUGEN_STATUS_OK);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    BEGIN(F_CompletedIntegratorStep, "fmi3CompletedIntegratorStep() at t=%.17g", inst->time);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        FAIL("%s: enterEventMode or terminateSimulation is NULL", func);
    }
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    END(FMUGEN_STATUS_OK);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    BEGIN(F_SetTime, "fmi3SetTime(time=%.17g)", time);
    END(fmugen_set_time(inst, func, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    ENTER(F_SetContinuousStates);
    END(fmugen_set_x(inst, func, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    ENTER(F_GetContinuousStateDerivatives);
    END(fmugen_get_dx(inst, func, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    BEGIN(F_GetEventIndicators, "fmi3GetEventIndicators(n=%lu)", (unsigned long)nEventIndicators);
    END(fmugen_get_event_indicators(inst, func, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    ENTER(F_GetContinuousStates);
    END(fmugen_get_x(inst, func, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    BEGIN(F_GetNominalsOfContinuousStates,
          "fmi3GetNominalsOfContinuousStates(nContinuousStates=%lu)",
          (unsigned long)nContinuousStates);
    END(fmugen_get_nominals(inst, func, nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    BEGIN(F_GetNumberOfEventIndicators, "fmi3GetNumberOfEventIndicators()");
    if (nEventIndicators == NULL) {
        FAIL("%s: nEventIndicators is NULL", func);
    }
    *nEventIndicators = FMUGEN_N_EVENT_INDICATORS;
    END(FMUGEN_STATUS_OK);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    BEGIN(F_GetNumberOfContinuousStates, "fmi3GetNumberOfContinuousStates()");
    if (nContinuousStates == NULL) {
        FAIL("%s: nContinuousStates is NULL", func);
    }
    *nContinuousStates = (size_t)NX;
    END(FMUGEN_STATUS_OK);
}

/* ---- Co-simulation ---- */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    BEGIN(F_EnterStepMode, "fmi3EnterStepMode()");
    fmugen_enter_state(inst, ST_STEP);
    END(FMUGEN_STATUS_OK);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    fmugen_status s;
    BEGIN(F_DoStep,
          "fmi3DoStep(currentCommunicationPoint=%.17g, communicationStepSize=%.17g, "
          "noSetFMUStatePriorToCurrentPoint=%d)",
          currentCommunicationPoint, communicationStepSize,
          (int)noSetFMUStatePriorToCurrentPoint);
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL ||
        lastSuccessfulTime == NULL) {
        FAIL("%s: an output argument is NULL", func);
    }
    s = fmugen_do_step(inst, func, currentCommunicationPoint, communicationStepSize);
    /* no events, no early return; on failure the instance stays where it was */
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = inst->time;
    END(s);
}
