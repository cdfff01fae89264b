/* fmugen_core.h - the internal interface of fmugen's version-neutral runtime
 * core, shared by the core files and the thin FMI glue (fmi2_glue.c,
 * fmi3_glue.c). The core knows no FMI header: it has its own ordered status,
 * its own logger callback and instance types; the glue maps them to the
 * standard's and translates each fmi2* / fmi3* call into calls of this
 * interface. Who holds what:
 *   fmugen_log.c       logging, call traces, debug-logging categories
 *   fmugen_uri.c       resource location: file: URI -> folder path
 *   fmugen_instance.c  life cycle and the state machine (allowed states per
 *                      function, from the glue's rule table)
 *   fmugen_slots.c     what a value reference is (the slot-kind rule) and the
 *                      check of the generated table against it
 *   fmugen_model.c     evaluation of the generated model: start values,
 *                      derivatives, energies
 *   fmugen_values.c    get/set of variables and of the continuous states
 *   fmugen_fmustate.c  FMU state: save, restore, (de)serialize, validate
 *   fmugen_solver.c    one communication step: checks, integrator choice,
 *                      bounded work, all-or-nothing commit, failure reports;
 *                      the solver settings' limits (integrators in
 *                      fmugen_integrators.c)
 * Model-specific facts (variables, roles, settable states, log categories,
 * integrator items) come from the generated fmugen_model_config.h. */
#ifndef FMUGEN_CORE_H
#define FMUGEN_CORE_H

#include <stddef.h>

#include "fmugen_integrators.h"
#include "fmugen_model_config.h"

#define NQ FMUGEN_NQ
/* A floating base's config defines FMUGEN_NV (qd has NV entries, q's quaternion starts at
 * FMUGEN_QUATERNION); a fixed base's q and qd have NQ each. */
#ifdef FMUGEN_NV
#define NV FMUGEN_NV
#else
#define NV FMUGEN_NQ
#endif
#define NX (NQ + NV) /* continuous states x = [q, qd] */
#ifdef FMUGEN_NV
/* The gain (1/s) of the term that keeps a floating base's quaternion unit in model exchange
 * (docs/fmu.md, "A floating base"): quat' = 1/2 quat (x) (omega, 0) + K (1 - |quat|^2) quat.
 * The kinematics alone keep |quat| constant, so the importer's integrator lets it drift by its
 * local errors; the term vanishes on the unit sphere and pulls the norm back at the rate 2 K
 * (time constant 50 ms), which bounds the drift near the integrator's tolerance with no event.
 * K h stays far below 1 for a step h that follows the robot's motion (0.01 at the default
 * solver.max_step), so the term adds no stiffness. */
#define FMUGEN_QUATERNION_GAIN 10.0
#endif
/* The symplectic integrator needs the exact derivatives and a fixed base (its Newton step is in
 * q and dq/dt = qd; a floating base's config leaves the item out of solver.integrator). */
#if FMUGEN_DERIVATIVES && !defined(FMUGEN_NV)
#define FMUGEN_SYMPLECTIC 1
#else
#define FMUGEN_SYMPLECTIC 0
#endif
/* Stages of the symplectic integrator's Gauss-Legendre collocation (2: order
 * 4, 3: order 6) and its workspace in doubles: the s n x s n Newton Jacobian
 * and four n x n stage matrices (fmugen_symplectic.c). */
#ifndef FMUGEN_GL_STAGES
#define FMUGEN_GL_STAGES 2
#endif
#define FMUGEN_SYMPLECTIC_WORK_SIZE                                                           \
    ((FMUGEN_GL_STAGES * NQ) * (FMUGEN_GL_STAGES * NQ) + 4 * NQ * NQ)

#if defined(__GNUC__)
#if defined(__MINGW32__)
#define FMUGEN_PRINTF(f, a) __attribute__((format(gnu_printf, f, a)))
#else
#define FMUGEN_PRINTF(f, a) __attribute__((format(printf, f, a)))
#endif
#else
#define FMUGEN_PRINTF(f, a)
#endif

/* ---- Status: ordered, the worst one wins ---- */
typedef enum {
    FMUGEN_STATUS_OK,
    FMUGEN_STATUS_WARNING,
    FMUGEN_STATUS_DISCARD,
    FMUGEN_STATUS_ERROR,
    FMUGEN_STATUS_FATAL
} fmugen_status;

fmugen_status fmugen_worse(fmugen_status a, fmugen_status b);

/* The glue's integer arrays: FMI 2's fmi2Integer (int), FMI 3's fmi3Int64
 * (int64_t); fmugen_int_at reads the i-th (fmugen_values.c). */
typedef enum { FMUGEN_INT, FMUGEN_INT64 } fmugen_int_type;
long long fmugen_int_at(const void *values, fmugen_int_type type, size_t i);

/* ---- Instance type (values are those stored in FMU state blobs) ---- */
typedef enum { FMUGEN_MODEL_EXCHANGE = 0, FMUGEN_CO_SIMULATION = 1 } fmugen_type;

#define FMUGEN_TYPE_ME (1 << FMUGEN_MODEL_EXCHANGE)
#define FMUGEN_TYPE_CS (1 << FMUGEN_CO_SIMULATION)
#define FMUGEN_TYPE_ANY (FMUGEN_TYPE_ME | FMUGEN_TYPE_CS)

/* ---- Instance states, as bits so that allowed-state sets are masks ----
 * ST_STEP is FMI 2's StepComplete and FMI 3's StepMode (CS only);
 * ST_CT_MODE is ME only; ST_EVENT_MODE is ME, and CS in FMI 3 when the
 * importer asked for event mode. ST_ERROR: after a failed model evaluation. */
enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT_MODE = 1 << 1,
    ST_STEP = 1 << 2,
    ST_EVENT_MODE = 1 << 3,
    ST_CT_MODE = 1 << 4,
    ST_TERMINATED = 1 << 5,
    ST_ERROR = 1 << 6
};
#define ST_ANY                                                                                  \
    (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP | ST_EVENT_MODE | ST_CT_MODE | ST_TERMINATED |  \
     ST_ERROR)
/* after initialization, before termination */
#define ST_RUNNING (ST_STEP | ST_EVENT_MODE | ST_CT_MODE)
/* from initialization on, also after termination or an error (to inspect it):
 * where the model's equations can be evaluated (derivatives, Jacobians) */
#define ST_EVALUABLE (ST_INIT_MODE | ST_RUNNING | ST_TERMINATED | ST_ERROR)
/* the states of each phase in which a variable may be set (its FMUGEN_SET_* bits,
 * fmugen_runtime.h): before and during initialization; between steps and in
 * Event Mode; in Continuous-Time Mode */
#define ST_SET_INIT (ST_INSTANTIATED | ST_INIT_MODE)
#define ST_SET_EVENT (ST_STEP | ST_EVENT_MODE)
#define ST_SET_CONTINUOUS ST_CT_MODE
/* where a setter may be called at all: of Reals (some inputs are continuous),
 * of the other types (none is continuous); the variable's phases decide further */
#define ST_SET_REAL (ST_SET_INIT | ST_SET_EVENT | ST_SET_CONTINUOUS)
#define ST_SET_OTHER (ST_SET_INIT | ST_SET_EVENT)

/* ---- Callbacks: the glue's translation into the importer's logger ---- */
typedef void (*fmugen_function)(void);
typedef struct fmugen_callbacks fmugen_callbacks;
/* message is plain text (not a format); category is a name of the config's
 * FMUGEN_LOG_CATEGORIES. */
typedef void (*fmugen_logger)(const fmugen_callbacks *cb, const char *instance_name,
                              fmugen_status status, const char *category, const char *message);
struct fmugen_callbacks {
    fmugen_logger log;               /* NULL: nothing is logged */
    fmugen_function importer_logger; /* the importer's logger, for log (cast back by the glue) */
    void *environment;               /* the importer's environment pointer */
    void *(*allocate)(size_t nobj, size_t size); /* zeroed memory, like calloc */
    void (*release)(void *obj);
};

#if FMUGEN_DERIVATIVES
/* The Jacobian blocks at one state, inputs and parameters (fmugen_jacobian.c): every
 * directional or adjoint derivative there is a product with them. Derivatives in q are in
 * its NQ entries (a floating base's too: they are the states); row-major. */
typedef struct {
    double dqdd_dq[NV * NQ];
    double dqdd_dqd[NV * NV];
    double dqdd_du[NV * FMUGEN_NU];
    double dT_dq[NQ];
    double dT_dqd[NV];
    double dU_dq[NQ];
#ifdef FMUGEN_NV
    double dqdot_dq[NQ * NQ]; /* der(q) = configuration rate, its stabilising term included */
    double dqdot_dqd[NQ * NV];
#endif
} fmugen_jacobian_blocks;

typedef struct {
    fmugen_jacobian_blocks blocks;
    double x_u[NX + FMUGEN_NU];     /* the states and inputs they were computed at */
    unsigned long parameters;       /* and the parameters' generation */
    int valid;
} fmugen_jacobian_cache;
#endif

/* ---- The instance ---- */
typedef struct {
    fmugen_callbacks cb;
    char *name;         /* copy of instanceName */
    char *resource_dir; /* resource folder, or NULL */
    fmugen_type type;
    int fmi_version;     /* 2 or 3: how states are named in messages */
    int event_mode_used; /* FMI 3 CS: exit initialization into EventMode */
    int state;
    int log_mask;           /* bits 1 << FMUGEN_LOG_* that are logged */
    double r[FMUGEN_NREAL]; /* all Real variables, indexed by slot == value reference */
    fmugen_prepared prepared; /* the parameters r[FMUGEN_SLOT_P..] prepared for the model's functions */
    unsigned long parameters_generation; /* counts the preparations (a change of the parameters) */
    int integrator;         /* one of the config's FMUGEN_INTEGRATOR_* values */
    double time;
    int stop_defined;
    double stop_time;
    double h_carry; /* dopri5 step size carried between steps (0: choose) */
    double work[FMUGEN_INTEGRATOR_WORK_SIZE(NX)];
#if FMUGEN_SYMPLECTIC
    double symplectic_work[FMUGEN_SYMPLECTIC_WORK_SIZE]; /* scratch of fmugen_symplectic */
#endif
#if FMUGEN_DERIVATIVES
    fmugen_jacobian_cache jacobian; /* the last Jacobian blocks, reused while nothing changed */
#endif
} fmugen_instance;

/* ---- State machine (fmugen_instance.c) ----
 * A glue file has one table of rules, indexed by its function ids: the
 * function's name, the states it may be called in and the instance types it
 * belongs to. fmugen_allowed checks type, then state, and logs a refusal
 * under the name func (traced as "func()" first unless traced). */
typedef struct {
    const char *name;
    int states;
    int types;
} fmugen_rule;

int fmugen_allowed(const fmugen_instance *inst, const char *func, const fmugen_rule *rule,
                   int traced);
const char *fmugen_state_name(const fmugen_instance *inst, int state);
const char *fmugen_type_name(fmugen_type type);

/* ---- The entry of every FMI function with an instance, in both glues ----
 * The instance from the glue's HANDLE (NULL: return FAIL, the glue's error
 * status), the call trace, then type and state against RULE (refused:
 * logged, return FAIL); declares inst and func (= NAME). Each glue defines
 * its BEGIN and ENTER on these two, which differ only in who traces:
 *   FMUGEN_BEGIN(..., format, ...)  the glue traces the call with its arguments;
 *   FMUGEN_ENTER(...)               the core function the glue calls next traces
 *                                   it with its values (fmugen_get_reals,
 *                                   fmugen_set_reals, fmugen_get_enums,
 *                                   fmugen_set_enums, fmugen_get_x, fmugen_set_x,
 *                                   fmugen_get_dx), on every path; a call refused
 *                                   here is traced as "name()".
 * Either way every call is traced once (category logCalls). */
#define FMUGEN_ENTRY_(HANDLE, NAME, RULE, FAIL, TRACED, TRACE)                                  \
    fmugen_instance *inst = (fmugen_instance *)(HANDLE);                                       \
    const char *func = (NAME);                                                                 \
    if (inst == NULL) {                                                                        \
        return FAIL;                                                                           \
    }                                                                                          \
    TRACE;                                                                                     \
    if (!fmugen_allowed(inst, func, &(RULE), TRACED)) {                                        \
        return FAIL;                                                                           \
    }
#define FMUGEN_BEGIN(HANDLE, NAME, RULE, FAIL, ...)                                             \
    FMUGEN_ENTRY_(HANDLE, NAME, RULE, FAIL, 1, fmugen_trace(inst, __VA_ARGS__))
#define FMUGEN_ENTER(HANDLE, NAME, RULE, FAIL) FMUGEN_ENTRY_(HANDLE, NAME, RULE, FAIL, 0, (void)0)

typedef enum { FMUGEN_RESOURCE_URI, FMUGEN_RESOURCE_PATH } fmugen_resource_kind;

/* Validates (callbacks, name, token, generated table), allocates and sets the
 * start values; logs through cb and returns NULL on failure. */
fmugen_instance *fmugen_instantiate(const fmugen_callbacks *cb, const char *func,
                                    const char *name, fmugen_type type, const char *token,
                                    const char *resource, fmugen_resource_kind kind,
                                    int logging_on, int fmi_version);
void fmugen_free_instance(fmugen_instance *inst);
fmugen_status fmugen_setup_experiment(fmugen_instance *inst, const char *func,
                                      int tolerance_defined, double tolerance,
                                      double start_time, int stop_time_defined,
                                      double stop_time);
fmugen_status fmugen_enter_initialization(fmugen_instance *inst);
fmugen_status fmugen_exit_initialization(fmugen_instance *inst);
fmugen_status fmugen_terminate(fmugen_instance *inst);
fmugen_status fmugen_reset(fmugen_instance *inst);
void fmugen_enter_state(fmugen_instance *inst, int state);

/* ---- Logging (fmugen_log.c) ---- */
/* Before an instance exists: always logged. */
void fmugen_log_raw(const fmugen_callbacks *cb, const char *instance_name, fmugen_status status,
                    const char *fmt, ...) FMUGEN_PRINTF(4, 5);
/* Warnings, discards and errors, each under its category. */
void fmugen_log_error(const fmugen_instance *inst, fmugen_status status, const char *fmt, ...)
    FMUGEN_PRINTF(3, 4);
/* Solver statistics (category FMUGEN_LOG_SOLVER). */
void fmugen_log_solver(const fmugen_instance *inst, const char *fmt, ...) FMUGEN_PRINTF(2, 3);
/* Call trace (category FMUGEN_LOG_CALLS). */
#define FMUGEN_TRACING(inst) (((inst)->log_mask & (1 << FMUGEN_LOG_CALLS)) != 0)
void fmugen_trace(const fmugen_instance *inst, const char *fmt, ...) FMUGEN_PRINTF(2, 3);
/* "func(nvr=n): name=value, ..." (value may be NULL: names only). */
void fmugen_trace_reals(const fmugen_instance *inst, const char *func, const unsigned int vr[],
                        size_t nvr, const double value[]);
/* The same for the glue's integers (values may be NULL: names only). */
void fmugen_trace_enums(const fmugen_instance *inst, const char *func, const unsigned int vr[],
                        size_t nvr, const void *values, fmugen_int_type type);
/* "func(nx=n): <prefix>name<)>=value, ..." for a state-sized array. */
void fmugen_trace_x(const fmugen_instance *inst, const char *func, const char *prefix,
                    const double x[], size_t nx);
/* Log mask at instantiation: statuses always, the rest if logging_on. */
int fmugen_initial_log_mask(int logging_on);
fmugen_status fmugen_set_debug_logging(fmugen_instance *inst, const char *func, int logging_on,
                                       size_t n, const char *const categories[]);

/* ---- Resource location (fmugen_uri.c) ---- */
char *fmugen_decode_uri(const fmugen_callbacks *cb, const char *instance_name, const char *func,
                        const char *uri);
char *fmugen_copy_string(const fmugen_callbacks *cb, const char *s);

/* ---- What a value reference is (fmugen_slots.c) ----
 * The one rule, from the generated slot layout (FMUGEN_SLOT_*, FMUGEN_NQ,
 * FMUGEN_NU, FMUGEN_NP, FMUGEN_VR_*), that the core asks instead of testing
 * ranges: the kind of a value reference and its index within that kind. The
 * kinds of the Reals match the roles of the generated table one to one
 * (fmugen_check_config checks that they do). */
typedef enum {
    FMUGEN_KIND_NONE,       /* no variable of this FMU */
    FMUGEN_KIND_STATE,      /* x[index] of x = [q, qd]             (FMUGEN_ROLE_STATE) */
    FMUGEN_KIND_INPUT,      /* u[index + 1], then the force components (FMUGEN_ROLE_INPUT) */
    FMUGEN_KIND_PARAMETER,  /* model parameter index                (FMUGEN_ROLE_TUNABLE) */
    FMUGEN_KIND_ENERGY,     /* T, U, E: index 0, 1, 2; a floating base's outputs from 3 (FMUGEN_ROLE_OUTPUT) */
    FMUGEN_KIND_DERIVATIVE, /* der(x[index])                        (FMUGEN_ROLE_DERIVATIVE) */
    FMUGEN_KIND_LIMIT,      /* stop_*, u_applied: the stops' and clips' outputs (FMUGEN_ROLE_OUTPUT) */
    FMUGEN_KIND_SOLVER,     /* solver.rtol, .atol, .max_step: 0, 1, 2 (FMUGEN_ROLE_FIXED) */
    FMUGEN_KIND_INTEGRATOR, /* the Enumeration solver.integrator */
    FMUGEN_KIND_TIME,       /* FMI 3's independent variable (an FMI 2 FMU has none) */
    FMUGEN_N_KINDS
} fmugen_kind;

typedef struct {
    fmugen_kind kind;
    int index;
} fmugen_slot;

fmugen_slot fmugen_slot_of(const fmugen_instance *inst, unsigned int vr);
/* A Real: a slot of the instance's array r (FMUGEN_KIND_STATE .. _SOLVER). */
int fmugen_is_real(fmugen_slot s);
/* A Real computed when read (T, U, E and the derivatives): never set. */
int fmugen_is_calculated(fmugen_slot s);
/* The variable's name for messages ("(none)" if there is none). */
const char *fmugen_vr_name(const fmugen_instance *inst, unsigned int vr);
int fmugen_check_config(void); /* first slot inconsistent with the table, or -1 */

/* ---- Model evaluation (fmugen_model.c) ---- */
const char *fmugen_nonfinite_word(double x);
const char *fmugen_x_name(int i); /* name of component i of x = [q, qd] */
void fmugen_set_start_values(fmugen_instance *inst);
/* Prepare the parameters for the model's functions: after every change of r[FMUGEN_SLOT_P..]. */
void fmugen_prepare_parameters(fmugen_instance *inst);
int fmugen_integrator_known(long long value);
const char *fmugen_integrator_name(int value);
void fmugen_log_dynamics_failure(const fmugen_instance *inst, int code, double t);
fmugen_status fmugen_compute_outputs(fmugen_instance *inst);
/* ---- A floating base's outputs (fmugen_model.c): from the current q, qd, p into their slots
 * (unchanged on failure); a fixed base has none (OK). ---- */
fmugen_status fmugen_compute_base_outputs(fmugen_instance *inst);
/* T, U, E of the state x = [q, qd] at time t (for messages) into out[0..2],
 * without touching the instance; logs and returns an error if not finite. */
fmugen_status fmugen_outputs_at(const fmugen_instance *inst, const double x[], double t,
                                double out[3]);
fmugen_status fmugen_compute_derivatives(const fmugen_instance *inst, double *dx);
int fmugen_rhs(void *ctx, double t, const double *y, double *dydt);
/* A floating base's quaternion in x = [q, qd] scaled to unit norm (after every co-simulation
 * step); 0 if it is zero or not finite. A fixed base's x is left alone (1). */
int fmugen_normalise_configuration(double *x);

/* ---- Joint stops and effort clips (fmugen_stops.c) ----
 * A config without them defines none of FMUGEN_N_STOPS, FMUGEN_N_CLIPS,
 * FMUGEN_N_EVENT_INDICATORS: they are 0 here and the file is empty. The modes of
 * the impact stops are the Reals stop_mode[k] (so FMU states carry them). */
#ifndef FMUGEN_N_STOPS
#define FMUGEN_N_STOPS 0
#define FMUGEN_N_CLIPS 0
#define FMUGEN_N_EVENT_INDICATORS 0
#define FMUGEN_SLOT_LIMITS 0
#define FMUGEN_N_LIMIT_OUTPUTS 0
#endif
#define FMUGEN_HAS_LIMITS (FMUGEN_N_STOPS + FMUGEN_N_CLIPS > 0)
#define FMUGEN_ERR_CYCLE (-100) /* fmugen_stops_update found no settled modes */
/* At most this many events (impacts, rests, releases) in one doStep. */
#define FMUGEN_MAX_EVENTS_PER_STEP 10000
/* Root finding in doStep: the event time to this many seconds (or 60 iterations). */
#define FMUGEN_EVENT_TIME_TOL 1e-12
#if FMUGEN_HAS_LIMITS
/* qdd[NV] of x with the instance's inputs (clipped), parameters and modes; torque[j] (NULL:
 * not wanted) each stop's force. Returns the generated code's status. */
int fmugen_stop_dynamics(const fmugen_instance *inst, const double *x, double *qdd,
                         double *torque);
/* The FMUGEN_N_EVENT_INDICATORS indicators of x into z. */
int fmugen_event_indicators(const fmugen_instance *inst, const double *x, double *z);
/* Impacts, rests and releases at x (the modes in the instance): x and the modes updated;
 * *changed |= 1 if x changed, 2 if a mode did. */
int fmugen_stops_update(fmugen_instance *inst, double *x, int *changed);
/* stop_torque, the indicators and u_applied of the current state into their slots. */
fmugen_status fmugen_compute_limit_outputs(fmugen_instance *inst);
#endif

/* ---- Values (fmugen_values.c) ---- */
int fmugen_args_ok(const fmugen_instance *inst, const char *func, const void *vr, size_t nvr,
                   const void *value);
fmugen_status fmugen_get_reals(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, double value[]);
fmugen_status fmugen_set_reals(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, const double value[]);
/* Enumerations (solver.integrator) as the glue's integers (fmugen_int_type);
 * set checks all, then changes. */
fmugen_status fmugen_get_enums(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, void *values, fmugen_int_type type);
fmugen_status fmugen_set_enums(fmugen_instance *inst, const char *func, const unsigned int vr[],
                               size_t nvr, const void *values, fmugen_int_type type);
/* A type the FMU has no variables of: any value reference is unknown. */
fmugen_status fmugen_no_variables(fmugen_instance *inst, const char *func, const char *type,
                                  const unsigned int vr[], size_t nvr, const void *value);
fmugen_status fmugen_set_time(fmugen_instance *inst, const char *func, double time);
fmugen_status fmugen_set_x(fmugen_instance *inst, const char *func, const double x[], size_t nx);
fmugen_status fmugen_get_x(fmugen_instance *inst, const char *func, double x[], size_t nx);
fmugen_status fmugen_get_dx(fmugen_instance *inst, const char *func, double dx[], size_t nx);
fmugen_status fmugen_get_nominals(fmugen_instance *inst, const char *func, double x[],
                                  size_t nx);
/* The event indicators (fmugen_stops.c) of the current state; ni must be their number. */
fmugen_status fmugen_get_event_indicators(fmugen_instance *inst, const char *func, double z[],
                                          size_t ni);
/* At an event (model exchange's NewDiscreteStates / UpdateDiscreteStates, the end of
 * initialization): impacts, rests and releases; *x_changed whether the states jumped. */
fmugen_status fmugen_handle_events(fmugen_instance *inst, int *x_changed);

/* ---- FMU state (fmugen_fmustate.c) ---- */
size_t fmugen_fmustate_size(void);
fmugen_status fmugen_get_fmustate(fmugen_instance *inst, const char *func, void **state);
fmugen_status fmugen_set_fmustate(fmugen_instance *inst, const char *func, const void *state);
fmugen_status fmugen_free_fmustate(fmugen_instance *inst, const char *func, void **state);
fmugen_status fmugen_serialized_size(fmugen_instance *inst, const char *func, const void *state,
                                     size_t *size);
fmugen_status fmugen_serialize(fmugen_instance *inst, const char *func, const void *state,
                               unsigned char *out, size_t size);
fmugen_status fmugen_deserialize(fmugen_instance *inst, const char *func,
                                 const unsigned char *in, size_t size, void **state);

/* ---- Co-simulation step (fmugen_solver.c) ----
 * Limits, checked wherever a value enters (fmi2SetReal / fmi3SetFloat64, the
 * tolerance of fmi2SetupExperiment / fmi3EnterInitializationMode, a state
 * blob, the end of initialization) and documented in docs/fmu.md:
 *   solver.rtol      in [FMUGEN_RTOL_MIN, FMUGEN_RTOL_MAX]
 *   solver.atol      in [FMUGEN_ATOL_MIN, FMUGEN_ATOL_MAX]
 *   solver.max_step  in [FMUGEN_MAX_STEP_MIN, FMUGEN_MAX_STEP_MAX] s
 * (the bounds come from the variable table, in the generated config header,
 * and are the variables' min and max in modelDescription.xml).
 * Work of one doStep: a communication step may be at most
 * FMUGEN_MAX_STEP_RATIO times solver.max_step, and the integrator takes at
 * most FMUGEN_MAX_STEPS_PER_CALL internal steps (dopri5: accepted plus
 * rejected; rk4: substeps); beyond, the step fails with a logged error. A step
 * that the time's resolution at t distorts by more than
 * FMUGEN_STEP_RESOLUTION relative (t + h == t in particular) is an error. */
#define FMUGEN_MAX_STEP_RATIO 100000.0
#ifndef FMUGEN_MAX_STEPS_PER_CALL /* (the fuzz targets' builds lower it, for speed) */
#define FMUGEN_MAX_STEPS_PER_CALL 200000L
#endif
#define FMUGEN_STEP_RESOLUTION 1e-3

/* The allowed values of a solver setting (NULL for any other slot: no range);
 * fmugen_in_range(NULL, v) is true. Messages print a range with
 * FMUGEN_RANGE_FMT and FMUGEN_RANGE_ARGS. */
typedef struct {
    double lo, hi;
    const char *unit;
} fmugen_range;
const fmugen_range *fmugen_solver_range(fmugen_slot s);
int fmugen_in_range(const fmugen_range *range, double v);
#define FMUGEN_RANGE_FMT "[%g, %g]%s"
#define FMUGEN_RANGE_ARGS(r) (r)->lo, (r)->hi, (r)->unit
fmugen_status fmugen_check_solver_settings(const fmugen_instance *inst);
/* One step: all or nothing. On any failure the time, the state, the outputs
 * and the carried dopri5 step size stay those of the last communication
 * point. */
fmugen_status fmugen_do_step(fmugen_instance *inst, const char *func, double t, double h);

/* ---- Symplectic integrator (fmugen_symplectic.c) ----
 * Gauss-Legendre collocation on (q, p = M qd): fixed steps of at most
 * max_step over [t0, t1] of x = [q, qd] with the instance's parameters and
 * held inputs; all-or-nothing like the others. work:
 * FMUGEN_SYMPLECTIC_WORK_SIZE doubles (the instance's symplectic_work). */
#define FMUGEN_SYMPLECTIC_ERR_NEWTON (-6) /* Newton's method did not converge */
int fmugen_symplectic(const fmugen_instance *inst, double t0, double t1, double *x,
                      double max_step, long max_steps, double *work, fmugen_integ_stats *st);

/* ---- Partial derivatives (fmugen_jacobian.c) ----
 * Directional (adjoint = 0: sensitivity[nu] = J seed[nk]) or adjoint
 * (adjoint = 1: sensitivity[nk] = J^T seed[nu]) derivatives of the unknowns
 * (der(q), der(qd), q, qd, T, U, E) in the knowns (q, qd, inputs). */
fmugen_status fmugen_partial_derivatives(fmugen_instance *inst, const char *func, int adjoint,
                                         const unsigned int unknown[], size_t nu,
                                         const unsigned int known[], size_t nk,
                                         const double seed[], double sensitivity[]);

#endif /* FMUGEN_CORE_H */
