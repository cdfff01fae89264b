/* fmugen_slots.c - what a value reference is, for either FMI version: the
 * one slot-kind rule of the core (fmugen_slot_of: kind and index, read from
 * the generated slot layout, so the C restates no range the Python table
 * already knows), the names of value references for messages, and the check
 * that the generated table fits the layout: compile-time where the macros
 * alone decide, at instantiation (fmugen_check_config) where the roles of the
 * table's rows must match the kinds of their slots, each kind filled exactly.
 * Interface in fmugen_core.h. */
#include "fmugen_core.h"

#ifndef FMUGEN_SLOT_DER
#error "fmugen_model_config.h must define FMUGEN_SLOT_DER (NQ + NV derivative slots)"
#endif
#ifndef FMUGEN_NU
#error "fmugen_model_config.h must define FMUGEN_NU (number of inputs)"
#endif

/* ---- Compile-time checks of the generated layout ---- */
#define FMUGEN_CHECK(name, cond) typedef char fmugen_check_##name[(cond) ? 1 : -1]
FMUGEN_CHECK(nq_positive, FMUGEN_NQ > 0);
FMUGEN_CHECK(np_nonnegative, FMUGEN_NP >= 0);
/* x = [q, qd] is integrated in place, so qd must follow q. */
FMUGEN_CHECK(qd_follows_q, FMUGEN_SLOT_QD == FMUGEN_SLOT_Q + FMUGEN_NQ);
/* the inputs: NV generalized forces, then the external force components (FMUGEN_NU in all) */
FMUGEN_CHECK(nu_covers_u, FMUGEN_NU >= NV);
#ifdef FMUGEN_NV
/* a floating base: 7 + n entries of q, 6 + n of qd, the quaternion inside q (no symplectic
 * integrator: FMUGEN_SYMPLECTIC) */
FMUGEN_CHECK(floating_sizes, FMUGEN_NQ == FMUGEN_NV + 1 && FMUGEN_QUATERNION >= 0 &&
                                 FMUGEN_QUATERNION + 4 <= FMUGEN_NQ);
/* its outputs (fmugen_model.c): one block after E, each group inside it */
FMUGEN_CHECK(base_outputs_after_energy, FMUGEN_SLOT_BASE_POSITION == FMUGEN_SLOT_ENERGY + 1);
FMUGEN_CHECK(base_outputs_groups,
             FMUGEN_SLOT_BASE_QUATERNION == FMUGEN_SLOT_BASE_POSITION + 3 &&
                 FMUGEN_SLOT_BASE_RPY == FMUGEN_SLOT_BASE_QUATERNION + 4 &&
                 FMUGEN_SLOT_BASE_VELOCITY == FMUGEN_SLOT_BASE_RPY + 3 &&
                 FMUGEN_SLOT_BASE_ANGULAR_VELOCITY == FMUGEN_SLOT_BASE_VELOCITY + 3 &&
                 FMUGEN_SLOT_COM == FMUGEN_SLOT_BASE_ANGULAR_VELOCITY + 3 &&
                 FMUGEN_SLOT_MOMENTUM == FMUGEN_SLOT_COM + 3 &&
                 FMUGEN_SLOT_ANGULAR_MOMENTUM == FMUGEN_SLOT_MOMENTUM + 3 &&
                 FMUGEN_N_BASE_OUTPUTS == FMUGEN_SLOT_ANGULAR_MOMENTUM + 3 - FMUGEN_SLOT_BASE_POSITION);
#endif
/* the non-Real variables come after the Reals */
FMUGEN_CHECK(integrator_after_reals, FMUGEN_VR_INTEGRATOR >= FMUGEN_NREAL);
FMUGEN_CHECK(time_after_reals, FMUGEN_VR_TIME >= FMUGEN_NREAL && FMUGEN_VR_TIME != FMUGEN_VR_INTEGRATOR);
/* the log categories the core writes under */
FMUGEN_CHECK(log_kinds, FMUGEN_LOG_WARNING >= 0 && FMUGEN_LOG_DISCARD >= 0 &&
                            FMUGEN_LOG_ERROR >= 0 && FMUGEN_LOG_SOLVER >= 0 &&
                            FMUGEN_LOG_CALLS >= 0);
/* (the ranges' overlaps and the roles of all slots are checked by fmugen_check_config) */

/* A block of the layout: count slots of one kind from first on. */
typedef struct {
    fmugen_kind kind;
    long first, count;
} block;

/* The Reals' blocks, in the order fmugen_slot_of tries them; the solver
 * settings' order is their index (that of fmugen_solver_range). */
static const block BLOCKS[] = {
    {FMUGEN_KIND_STATE, FMUGEN_SLOT_Q, NX},
    {FMUGEN_KIND_INPUT, FMUGEN_SLOT_INPUT, FMUGEN_NU},
    {FMUGEN_KIND_PARAMETER, FMUGEN_SLOT_P, FMUGEN_NP},
    {FMUGEN_KIND_ENERGY, FMUGEN_SLOT_KINETIC, 1},
    {FMUGEN_KIND_ENERGY, FMUGEN_SLOT_POTENTIAL, 1},
    {FMUGEN_KIND_ENERGY, FMUGEN_SLOT_ENERGY, 1},
#ifdef FMUGEN_NV
    {FMUGEN_KIND_ENERGY, FMUGEN_SLOT_BASE_POSITION, FMUGEN_N_BASE_OUTPUTS},
#endif
#ifdef FMUGEN_NCONTACTS
    {FMUGEN_KIND_ENERGY, FMUGEN_SLOT_CONTACT, 4 * FMUGEN_NCONTACTS}, /* computed with T, U, E */
#endif
    {FMUGEN_KIND_DERIVATIVE, FMUGEN_SLOT_DER, NX},
    {FMUGEN_KIND_LIMIT, FMUGEN_SLOT_LIMITS, FMUGEN_N_LIMIT_OUTPUTS},
    {FMUGEN_KIND_SOLVER, FMUGEN_SLOT_RTOL, 1},
    {FMUGEN_KIND_SOLVER, FMUGEN_SLOT_ATOL, 1},
    {FMUGEN_KIND_SOLVER, FMUGEN_SLOT_MAX_STEP, 1},
};
#define N_BLOCKS ((int)(sizeof BLOCKS / sizeof BLOCKS[0]))

/* The slot of vr by the layout alone (time whatever the FMI version). The
 * index of a kind of several blocks counts on across them. */
static fmugen_slot classify(unsigned int vr)
{
    fmugen_slot s = {FMUGEN_KIND_NONE, 0};
    int b, k;

    if (vr < (unsigned int)FMUGEN_NREAL) {
        for (b = 0; b < N_BLOCKS; b++) {
            long offset = (long)vr - BLOCKS[b].first;
            if (offset >= 0 && offset < BLOCKS[b].count) {
                s.kind = BLOCKS[b].kind;
                s.index = (int)offset;
                for (k = 0; k < b; k++) {
                    s.index += BLOCKS[k].kind == s.kind ? (int)BLOCKS[k].count : 0;
                }
                return s;
            }
        }
    } else if (vr == (unsigned int)FMUGEN_VR_INTEGRATOR) {
        s.kind = FMUGEN_KIND_INTEGRATOR;
    } else if (vr == (unsigned int)FMUGEN_VR_TIME) {
        s.kind = FMUGEN_KIND_TIME;
    }
    return s;
}

fmugen_slot fmugen_slot_of(const fmugen_instance *inst, unsigned int vr)
{
    fmugen_slot s = classify(vr);
    if (s.kind == FMUGEN_KIND_TIME && inst->fmi_version < 3) {
        s.kind = FMUGEN_KIND_NONE; /* FMI 2 has no independent variable in the table */
    }
    return s;
}

int fmugen_is_real(fmugen_slot s)
{
    return s.kind >= FMUGEN_KIND_STATE && s.kind <= FMUGEN_KIND_SOLVER;
}

int fmugen_is_calculated(fmugen_slot s)
{
    return s.kind == FMUGEN_KIND_ENERGY || s.kind == FMUGEN_KIND_DERIVATIVE ||
           s.kind == FMUGEN_KIND_LIMIT;
}

const char *fmugen_vr_name(const fmugen_instance *inst, unsigned int vr)
{
    fmugen_slot s = fmugen_slot_of(inst, vr);
    if (fmugen_is_real(s)) {
        return FMUGEN_REALS[vr].name;
    }
    if (s.kind == FMUGEN_KIND_INTEGRATOR) {
        return FMUGEN_INTEGRATOR_VARIABLE;
    }
    return s.kind == FMUGEN_KIND_TIME ? FMUGEN_TIME_VARIABLE : "(none)";
}

/* The role the generated table must give a Real of each kind. */
static int role_of(fmugen_kind kind)
{
    switch (kind) {
    case FMUGEN_KIND_STATE:
        return FMUGEN_ROLE_STATE;
    case FMUGEN_KIND_INPUT:
        return FMUGEN_ROLE_INPUT;
    case FMUGEN_KIND_PARAMETER:
        return FMUGEN_ROLE_TUNABLE;
    case FMUGEN_KIND_ENERGY:
    case FMUGEN_KIND_LIMIT:
        return FMUGEN_ROLE_OUTPUT;
    case FMUGEN_KIND_DERIVATIVE:
        return FMUGEN_ROLE_DERIVATIVE;
    case FMUGEN_KIND_SOLVER:
        return FMUGEN_ROLE_FIXED;
    default:
        return -1;
    }
}

/* A generator bug must not become a wrong simulation: every Real slot of a
 * kind whose role the table gives it (calculated ones never settable), each
 * kind with as many slots as its blocks have (a slot in two blocks leaves the
 * later one short), the Enumeration after the Reals with a known default. */
int fmugen_check_config(void)
{
    int count[FMUGEN_N_KINDS] = {0}, expected[FMUGEN_N_KINDS] = {0};
    int i, b;
    fmugen_slot s;

    for (b = 0; b < N_BLOCKS; b++) {
        expected[BLOCKS[b].kind] += (int)BLOCKS[b].count;
    }
    for (i = 0; i < FMUGEN_NREAL; i++) {
        s = classify((unsigned int)i);
        if (!fmugen_is_real(s) || FMUGEN_REALS[i].name == NULL ||
            (int)FMUGEN_REALS[i].role != role_of(s.kind) ||
            (fmugen_is_calculated(s) && FMUGEN_REALS[i].settable != 0)) {
            return i;
        }
        count[s.kind]++;
    }
    for (b = 0; b < N_BLOCKS; b++) {
        if (count[BLOCKS[b].kind] != expected[BLOCKS[b].kind]) {
            return (int)BLOCKS[b].first;
        }
    }
    return fmugen_integrator_known(FMUGEN_DEFAULT_INTEGRATOR) ? -1 : FMUGEN_VR_INTEGRATOR;
}
