/* fmugen_runtime.h - the record types of the generated fmugen_model_config.h,
 * read by the hand-written runtime core (fmugen_core.h): the role of each Real
 * variable (the calculated roles are computed when read), the phases in which
 * it may be set (derived in Python from causality, variability and initial),
 * the description record of a Real variable, and the records of the log
 * categories and of the items of an Enumeration. The generated config
 * defines FMUGEN_REALS[FMUGEN_NREAL] (indexed by slot == value reference),
 * FMUGEN_LOG_CATEGORIES and FMUGEN_INTEGRATORS from fmugen's one variable
 * table, so that nothing written there is written again in C. */
#ifndef FMUGEN_RUNTIME_H
#define FMUGEN_RUNTIME_H

typedef enum {
    FMUGEN_ROLE_STATE,   /* q, qd: output, continuous, initial exact; set before init only */
    FMUGEN_ROLE_INPUT,   /* u: input, continuous; settable also between steps */
    FMUGEN_ROLE_TUNABLE, /* model parameter, tunable; settable also between steps */
    FMUGEN_ROLE_FIXED,   /* solver.* parameter, fixed; set before init only */
    FMUGEN_ROLE_OUTPUT,  /* T, U, E: calculated, never settable */
    FMUGEN_ROLE_DERIVATIVE /* der(q), der(qd): local, continuous, calculated; never
                            * settable, computed from the current state and inputs */
} fmugen_role;

/* When a variable may be set (bits; 0: never, it is calculated). */
#define FMUGEN_SET_INIT 1       /* Instantiated and InitializationMode (it has a start value) */
#define FMUGEN_SET_EVENT 2      /* also StepComplete / StepMode and EventMode (tunable, input) */
#define FMUGEN_SET_CONTINUOUS 4 /* also ContinuousTimeMode (continuous input) */

typedef struct {
    const char *name; /* FMU variable name, e.g. "qd[3]" */
    fmugen_role role;
    double start;
    int settable; /* FMUGEN_SET_* bits */
} fmugen_real_variable;

typedef struct {
    const char *name; /* as in <LogCategories> and fmi2SetDebugLogging */
    int mask;         /* bits 1 << FMUGEN_LOG_<kind> it switches */
    const char *description;
} fmugen_log_category;

typedef struct {
    const char *name; /* as in the <Item> of the Enumeration */
    int value;
    const char *description;
} fmugen_enum_item;

/* A joint stop (fmugen_stops.c): the stopped coordinate's index in q and in qd, its limits,
 * its mode and the slots of its outputs (-1: it has none; a penalty stop has no mode and no
 * event indicators). */
#define FMUGEN_STOP_IMPACT 1
#define FMUGEN_STOP_PENALTY 2
typedef struct {
    const char *joint;
    int q, v;
    double lower, upper;
    int mode;
    int slot_torque, slot_mode, slot_lower, slot_upper;
} fmugen_stop;

/* An effort clip: u[u] limited to [-effort, effort], the applied value in slot. */
typedef struct {
    int u;
    double effort;
    int slot;
} fmugen_clip;

/* An FMI 3 array (fmugen build --arrays): its value reference names the size Real slots from
 * first (its elements' own value references); settable: it may be set (an input). */
typedef struct {
    const char *name;
    unsigned int vr;
    int first, size;
    int settable;
} fmugen_array;

#endif /* FMUGEN_RUNTIME_H */
