/* fmugen_jacobian.c - partial derivatives of the FMU's unknowns with respect
 * to its knowns at the instance's current state and inputs, for
 * fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative and
 * fmi3GetAdjointDerivative. Unknowns: der(q[k]) (= qd[k]; a floating base's
 * from the generated configuration_rate_derivatives and the stabilising term
 * of fmugen_model.c), der(qd[k]) (exact, from the generated
 * forward_dynamics_derivatives), the outputs q, qd (identity) and T, U, E
 * (from the generated energy_derivatives), all in the NQ entries of q (the
 * states; a floating base's generated C is made so). Knowns: the
 * states q, qd and the inputs (u and the external force components); the
 * parameters are no knowns at run time. Any other value reference is an error
 * with a message. Nothing is allocated: the Jacobian blocks live on the stack.
 * An FMU built without exact derivatives (FMUGEN_DERIVATIVES 0: the generated
 * derivative functions are not there) has only the stand-in at the end,
 * which refuses every call with a message. The blocks are kept in the instance
 * with the states, inputs and parameter generation they were computed at, so
 * that an importer's n seeds at one state (a Jacobian by columns) compute
 * them once. Interface in fmugen_core.h. */
#include <math.h>
#include <string.h>

#include "fmugen_core.h"

#define ERR FMUGEN_STATUS_ERROR

#if FMUGEN_DERIVATIVES

static int is_known(fmugen_slot s)
{
    return s.kind == FMUGEN_KIND_STATE || s.kind == FMUGEN_KIND_INPUT;
}

static int is_unknown(fmugen_slot s)
{
    return s.kind == FMUGEN_KIND_STATE || s.kind == FMUGEN_KIND_DERIVATIVE ||
           s.kind == FMUGEN_KIND_ENERGY;
}

/* Check every reference; log the first bad one. */
static int references_ok(const fmugen_instance *inst, const char *func,
                         const unsigned int unknown[], size_t nu, const unsigned int known[],
                         size_t nk)
{
    size_t i;
    if ((nu > 0 && unknown == NULL) || (nk > 0 && known == NULL)) {
        fmugen_log_error(inst, ERR, "%s: NULL value reference array", func);
        return 0;
    }
    for (i = 0; i < nu; i++) {
        if (!is_unknown(fmugen_slot_of(inst, unknown[i]))) {
            fmugen_log_error(inst, ERR,
                             "%s: value reference %u (%s) is not an unknown with a derivative "
                             "(der(q), der(qd), q, qd, T, U, E)",
                             func, unknown[i], fmugen_vr_name(inst, unknown[i]));
            return 0;
        }
    }
    for (i = 0; i < nk; i++) {
        if (!is_known(fmugen_slot_of(inst, known[i]))) {
            fmugen_log_error(inst, ERR,
                             "%s: value reference %u (%s) is not a known (a state q, qd or an "
                             "input)",
                             func, known[i], fmugen_vr_name(inst, known[i]));
            return 0;
        }
    }
    return 1;
}

#ifdef FMUGEN_NV
/* d/dquat of fmugen_model.c's K (1 - |quat|^2) quat, added to the quaternion's rows of
 * d der(q) / d q: K (1 - |quat|^2) on the diagonal, less 2 K quat_i quat_j. */
static void add_stabilising_term(const double *q, double *dqdot_dq)
{
    const double *quat = q + FMUGEN_QUATERNION;
    double drift = FMUGEN_QUATERNION_GAIN *
                   (1.0 - (quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]));
    int i, j;
    for (i = 0; i < 4; i++) {
        double *row = dqdot_dq + (FMUGEN_QUATERNION + i) * NQ + FMUGEN_QUATERNION;
        for (j = 0; j < 4; j++) {
            row[j] += (i == j ? drift : 0.0) - 2.0 * FMUGEN_QUATERNION_GAIN * quat[i] * quat[j];
        }
    }
}
#endif

/* The blocks at the instance's states, inputs and parameters: the cached ones if
 * those are the same (bit for bit), else computed and kept. */
static fmugen_status current_blocks(fmugen_instance *inst, const fmugen_jacobian_blocks **out)
{
    fmugen_jacobian_cache *cache = &inst->jacobian;
    fmugen_jacobian_blocks *b = &cache->blocks;
    const fmugen_prepared *w = &inst->prepared;
    const double *q = &inst->r[FMUGEN_SLOT_Q];
    const double *qd = &inst->r[FMUGEN_SLOT_QD];
    const double *u = &inst->r[FMUGEN_SLOT_INPUT];
    int rc;

    *out = b;
    if (cache->valid && cache->parameters == inst->parameters_generation &&
        memcmp(cache->x_u, q, NQ * sizeof(double)) == 0 &&
        memcmp(cache->x_u + NQ, qd, NV * sizeof(double)) == 0 &&
        memcmp(cache->x_u + NX, u, FMUGEN_NU * sizeof(double)) == 0) {
        return FMUGEN_STATUS_OK;
    }
    cache->valid = 0;
    rc = FMUGEN_FORWARD_DYNAMICS_DERIVATIVES(w, q, qd, u, b->dqdd_dq, b->dqdd_dqd, b->dqdd_du);
    if (rc != FMUGEN_OK) {
        fmugen_log_dynamics_failure(inst, rc, inst->time);
        return ERR;
    }
    rc = FMUGEN_ENERGY_DERIVATIVES(w, q, qd, b->dT_dq, b->dT_dqd, b->dU_dq);
    if (rc != FMUGEN_OK) {
        fmugen_log_error(inst, ERR, "energy derivatives failed with code %d at t=%.9g", rc,
                         inst->time);
        return ERR;
    }
#ifdef FMUGEN_NV
    rc = FMUGEN_CONFIGURATION_RATE_DERIVATIVES(w, q, qd, b->dqdot_dq, b->dqdot_dqd);
    if (rc != FMUGEN_OK) {
        fmugen_log_error(inst, ERR, "configuration rate derivatives failed with code %d at t=%.9g", rc,
                         inst->time);
        return ERR;
    }
    add_stabilising_term(q, b->dqdot_dq);
#endif
    memcpy(cache->x_u, q, NQ * sizeof(double));
    memcpy(cache->x_u + NQ, qd, NV * sizeof(double));
    memcpy(cache->x_u + NX, u, FMUGEN_NU * sizeof(double));
    cache->parameters = inst->parameters_generation;
    cache->valid = 1;
    return FMUGEN_STATUS_OK;
}

/* d unknown / d known (both checked: unknown a state, a derivative or an
 * energy, known a state or an input). */
static double entry(const fmugen_jacobian_blocks *b, fmugen_slot unknown, fmugen_slot known)
{
    /* which known: index in q, in qd or in the inputs (the others -1) */
    int kq = -1, kqd = -1, ku = -1, k = unknown.index;
    if (known.kind == FMUGEN_KIND_STATE && known.index < NQ) {
        kq = known.index;
    } else if (known.kind == FMUGEN_KIND_STATE) {
        kqd = known.index - NQ;
    } else {
        ku = known.index;
    }
    if (unknown.kind == FMUGEN_KIND_STATE) { /* the states as outputs */
        return known.kind == FMUGEN_KIND_STATE && known.index == k ? 1.0 : 0.0;
    }
    if (unknown.kind == FMUGEN_KIND_DERIVATIVE && k < NQ) {
#ifdef FMUGEN_NV
        if (ku >= 0) {
            return 0.0;
        }
        return kq >= 0 ? b->dqdot_dq[k * NQ + kq] : b->dqdot_dqd[k * NV + kqd];
#else
        return kqd == k ? 1.0 : 0.0; /* der(q[k]) = qd[k] */
#endif
    }
    if (unknown.kind == FMUGEN_KIND_DERIVATIVE) {
        k -= NQ;
        if (kq >= 0) {
            return b->dqdd_dq[k * NQ + kq];
        }
        if (kqd >= 0) {
            return b->dqdd_dqd[k * NV + kqd];
        }
        return b->dqdd_du[k * FMUGEN_NU + ku];
    }
    if (ku >= 0) {
        return 0.0; /* T, U, E do not depend on the inputs */
    }
    switch (k) { /* energy index: T, U, E */
    case 0:
        return kq >= 0 ? b->dT_dq[kq] : b->dT_dqd[kqd];
    case 1:
        return kq >= 0 ? b->dU_dq[kq] : 0.0;
    default:
        return kq >= 0 ? b->dT_dq[kq] + b->dU_dq[kq] : b->dT_dqd[kqd];
    }
}

fmugen_status fmugen_partial_derivatives(fmugen_instance *inst, const char *func, int adjoint,
                                         const unsigned int unknown[], size_t nu,
                                         const unsigned int known[], size_t nk,
                                         const double seed[], double sensitivity[])
{
    const fmugen_jacobian_blocks *b;
    fmugen_status status;
    size_t i, j;
    size_t nseed = adjoint ? nu : nk, nsens = adjoint ? nk : nu;

    if (!references_ok(inst, func, unknown, nu, known, nk)) {
        return ERR;
    }
    if ((nseed > 0 && seed == NULL) || (nsens > 0 && sensitivity == NULL)) {
        fmugen_log_error(inst, ERR, "%s: NULL seed or sensitivity array", func);
        return ERR;
    }
    for (i = 0; i < nseed; i++) {
        if (!isfinite(seed[i])) {
            fmugen_log_error(inst, ERR, "%s: seed[%lu] is %s", func, (unsigned long)i,
                             fmugen_nonfinite_word(seed[i]));
            return ERR;
        }
    }
    status = current_blocks(inst, &b);
    if (status != FMUGEN_STATUS_OK) {
        return status;
    }
    for (i = 0; i < nsens; i++) {
        sensitivity[i] = 0.0;
    }
    for (i = 0; i < nu; i++) {
        fmugen_slot u = fmugen_slot_of(inst, unknown[i]);
        for (j = 0; j < nk; j++) {
            double d = entry(b, u, fmugen_slot_of(inst, known[j]));
            if (adjoint) {
                sensitivity[j] += seed[i] * d;
            } else {
                sensitivity[i] += d * seed[j];
            }
        }
    }
    for (i = 0; i < nsens; i++) {
        if (!isfinite(sensitivity[i])) {
            fmugen_log_error(inst, ERR, "%s: sensitivity[%lu] is %s at t=%.9g", func,
                             (unsigned long)i, fmugen_nonfinite_word(sensitivity[i]), inst->time);
            return ERR;
        }
    }
    return FMUGEN_STATUS_OK;
}

#else /* !FMUGEN_DERIVATIVES */

fmugen_status fmugen_partial_derivatives(fmugen_instance *inst, const char *func, int adjoint,
                                         const unsigned int unknown[], size_t nu,
                                         const unsigned int known[], size_t nk,
                                         const double seed[], double sensitivity[])
{
    (void)adjoint, (void)unknown, (void)nu, (void)known, (void)nk, (void)seed, (void)sensitivity;
    fmugen_log_error(inst, ERR,
                     "%s: this FMU was built without exact derivatives (rebuild with "
                     "--derivatives)",
                     func);
    return ERR;
}

#endif /* FMUGEN_DERIVATIVES */
