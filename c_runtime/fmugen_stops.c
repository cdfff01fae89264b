/* fmugen_stops.c - joint stops and effort clips, for either FMI version and
 * interface (docs/fmu.md, "Joint stops"). The generated config lists the stops
 * (FMUGEN_STOPS: coordinate, limits, impact or penalty, output slots) and the
 * clips (FMUGEN_CLIPS); a model without either compiles this file to nothing
 * and calls the generated forward dynamics directly (fmugen_model.c).
 *
 * The dynamics with stops (fmugen_stop_dynamics): the inputs clipped to their
 * effort limits; each penalty stop adds the force d (k + c d') beyond its limit
 * (depth d, Hunt-Crossley: continuous at contact, never pulling); each impact
 * stop that rests (its mode, the Real stop_mode[k]: -1 at lower, 1 at upper)
 * constrains its acceleration to 0. The columns M^-1 e_j of the constrained
 * joints come from the generated forward dynamics itself, which is affine in
 * the generalized force: M^-1 e_j = FD(x, u + e_j) - FD(x, u) (no factor of M,
 * any base). With W those columns and A = J W (J the constrained rows, A
 * symmetric positive definite), the constraint forces are tau = -A^-1 J qdd.
 *
 * Events (fmugen_stops_update, at an event of model exchange and at a root of
 * co-simulation): a free joint at or beyond a limit is put on it; moving into
 * it, the velocities jump by the impulsive law of the whole tree,
 * dv = W_C A_C^-1 (target - J_C v), the set C the resting joints (target 0)
 * and the hitting one (target -e v_k); energy never grows for e in [0, 1].
 * A rebound slower than stops.v_min (the Zeno guard, as Reference-FMUs'
 * BouncingBall V_MIN) rests instead (target 0), and a joint at a limit at rest
 * rests if its free acceleration points into the stop. A resting joint leaves
 * when its constraint force would pull (tau <= 0 at lower, >= 0 at upper).
 *
 * Event indicators, two per impact stop (lower, upper): q - lower and
 * upper - q while free, the pushing force (tau at lower, -tau at upper) while
 * resting there, so that a resting joint's indicator is not 0 but falls
 * through 0 at release. */
#include <math.h>
#include <string.h>

#include "fmugen_core.h"
#include "fmugen_linalg.h"

#if FMUGEN_HAS_LIMITS

#define ERR FMUGEN_STATUS_ERROR

static double parameter(const fmugen_instance *inst, int slot)
{
    return slot >= 0 ? inst->r[slot] : 0.0;
}

#if FMUGEN_N_STOPS
static int mode_of(const fmugen_instance *inst, int j)
{
    int slot = FMUGEN_STOPS[j].slot_mode;
    return slot < 0 ? 0 : (inst->r[slot] < -0.5 ? -1 : (inst->r[slot] > 0.5 ? 1 : 0));
}

static void set_mode(fmugen_instance *inst, int j, int mode)
{
    if (FMUGEN_STOPS[j].slot_mode >= 0) {
        inst->r[FMUGEN_STOPS[j].slot_mode] = (double)mode;
    }
}

/* W[., c] = M^-1 e_{v[c]} for the n coordinates v[] (columns of NV entries, W is NV x n). */
static int inverse_mass_columns(const fmugen_instance *inst, const double *x, const double *u,
                                const double *qdd, const int *v, int n, double *W)
{
    double ue[FMUGEN_NU];
    int c, i, rc;
    for (c = 0; c < n; c++) {
        memcpy(ue, u, sizeof ue);
        ue[v[c]] += 1.0;
        rc = FMUGEN_FORWARD_DYNAMICS(&inst->prepared, x, x + NQ, ue, W + c * NV);
        if (rc != FMUGEN_OK) {
            return rc;
        }
        for (i = 0; i < NV; i++) {
            W[c * NV + i] -= qdd[i];
        }
    }
    return FMUGEN_OK;
}

/* Solve (J_C W) mu = b for the n coordinates v[] (A symmetric positive definite). */
static int solve_constrained(const double *W, const int *v, int n, double *b)
{
    double A[FMUGEN_N_STOPS * FMUGEN_N_STOPS];
    int r, c;
    for (r = 0; r < n; r++) {
        for (c = 0; c < n; c++) {
            /* symmetric in exact arithmetic: average the two halves */
            A[r * n + c] = 0.5 * (W[c * NV + v[r]] + W[r * NV + v[c]]);
        }
    }
    return fmugen_cholesky_solve(A, b, n);
}
#endif

/* The inputs as applied: clipped to the effort limits, plus the penalty forces. */
static void applied_inputs(const fmugen_instance *inst, const double *x, double *u,
                           double *torque)
{
    int j;
    memcpy(u, &inst->r[FMUGEN_SLOT_INPUT], FMUGEN_NU * sizeof(double));
#if FMUGEN_N_CLIPS
    for (j = 0; j < FMUGEN_N_CLIPS; j++) {
        double e = FMUGEN_CLIPS[j].effort, *uj = &u[FMUGEN_CLIPS[j].u];
        *uj = *uj > e ? e : (*uj < -e ? -e : *uj);
    }
#endif
#if FMUGEN_N_STOPS
    for (j = 0; j < FMUGEN_N_STOPS; j++) {
        const fmugen_stop *s = &FMUGEN_STOPS[j];
        double q = x[s->q], qd = x[NQ + s->v], f = 0.0;
        if (s->mode == FMUGEN_STOP_PENALTY) {
            double k = parameter(inst, FMUGEN_SLOT_STOP_STIFFNESS);
            double c = parameter(inst, FMUGEN_SLOT_STOP_DAMPING);
            if (q < s->lower) {
                double d = s->lower - q;
                f = d * (k - c * qd);
                f = f > 0.0 ? f : 0.0;
            } else if (q > s->upper) {
                double d = q - s->upper;
                f = -d * (k + c * qd);
                f = f < 0.0 ? f : 0.0;
            }
            u[s->v] += f;
        }
        if (torque != NULL) {
            torque[j] = f;
        }
    }
#else
    (void)x;
    (void)torque;
    (void)j;
#endif
}

int fmugen_stop_dynamics(const fmugen_instance *inst, const double *x, double *qdd,
                         double *torque)
{
    double u[FMUGEN_NU];
    int rc;
#if FMUGEN_N_STOPS
    double W[FMUGEN_N_STOPS * NV], lambda[FMUGEN_N_STOPS];
    int v[FMUGEN_N_STOPS], which[FMUGEN_N_STOPS], n = 0, j, i;
#endif

    applied_inputs(inst, x, u, torque);
    rc = FMUGEN_FORWARD_DYNAMICS(&inst->prepared, x, x + NQ, u, qdd);
#if FMUGEN_N_STOPS
    if (rc != FMUGEN_OK) {
        return rc;
    }
    for (j = 0; j < FMUGEN_N_STOPS; j++) {
        if (mode_of(inst, j) != 0) {
            which[n] = j;
            v[n++] = FMUGEN_STOPS[j].v;
        }
    }
    if (n == 0) {
        return FMUGEN_OK;
    }
    rc = inverse_mass_columns(inst, x, u, qdd, v, n, W);
    if (rc != FMUGEN_OK) {
        return rc;
    }
    for (j = 0; j < n; j++) {
        lambda[j] = qdd[v[j]];
    }
    if (solve_constrained(W, v, n, lambda) != 0) {
        return FMUGEN_ERR_NOT_PD;
    }
    for (j = 0; j < n; j++) {
        for (i = 0; i < NV; i++) {
            qdd[i] -= W[j * NV + i] * lambda[j];
        }
        if (torque != NULL) {
            torque[which[j]] = -lambda[j];
        }
    }
    for (j = 0; j < n; j++) {
        qdd[v[j]] = 0.0; /* exactly: the joint stays where it rests */
    }
#endif
    return rc;
}

#if FMUGEN_N_STOPS
/* The pushing force of a resting stop j (positive while it holds). */
static double pushing(const fmugen_instance *inst, int j, const double *torque)
{
    return mode_of(inst, j) < 0 ? torque[j] : -torque[j];
}
#endif

int fmugen_event_indicators(const fmugen_instance *inst, const double *x, double *z)
{
#if FMUGEN_N_STOPS
    double qdd[NV], torque[FMUGEN_N_STOPS];
    int j, k = 0, rc = fmugen_stop_dynamics(inst, x, qdd, torque);
    if (rc != FMUGEN_OK) {
        return rc;
    }
    for (j = 0; j < FMUGEN_N_STOPS; j++) {
        const fmugen_stop *s = &FMUGEN_STOPS[j];
        int mode = mode_of(inst, j);
        if (s->mode != FMUGEN_STOP_IMPACT) {
            continue;
        }
        z[k++] = mode < 0 ? pushing(inst, j, torque) : x[s->q] - s->lower;
        z[k++] = mode > 0 ? pushing(inst, j, torque) : s->upper - x[s->q];
    }
#else
    (void)inst;
    (void)x;
    (void)z;
#endif
    return FMUGEN_OK;
}

#if FMUGEN_N_STOPS
/* A joint released at a limit (its stop's force fell through 0) may find its acceleration into
 * the stop again at round-off level, computed without its constraint: it rests again only if
 * pressed in by more than this, relative to the accelerations (else release and rest would
 * alternate; a joint that does drift in meets the stop as an impact). */
static double rest_threshold(const double *qdd)
{
    double largest = 1.0;
    int i;
    for (i = 0; i < NV; i++) {
        largest = fabs(qdd[i]) > largest ? fabs(qdd[i]) : largest;
    }
    return 1e-9 * largest;
}
#endif

int fmugen_stops_update(fmugen_instance *inst, double *x, int *changed)
{
#if FMUGEN_N_STOPS
    double u[FMUGEN_NU], qdd[NV], torque[FMUGEN_N_STOPS], W[FMUGEN_N_STOPS * NV],
        b[FMUGEN_N_STOPS];
    int v[FMUGEN_N_STOPS], iteration, j, c, i, rc;
    double e = parameter(inst, FMUGEN_SLOT_STOP_RESTITUTION);
    double v_min = parameter(inst, FMUGEN_SLOT_STOP_V_MIN);

    /* Each pass settles the first joint, by index, that is out of place: a resting one the stop
     * would pull (it leaves), a free one at a limit moving into it (the impact) or at rest and
     * pressed into it (it rests). For the resting set this is Murty's least-index principal
     * pivoting on a symmetric positive definite matrix, which ends; the cap is a guard. */
    for (iteration = 0; iteration < 16 * FMUGEN_N_STOPS + 8; iteration++) {
        int acted = 0;
        rc = fmugen_stop_dynamics(inst, x, qdd, torque);
        if (rc != FMUGEN_OK) {
            return rc;
        }
        for (j = 0; j < FMUGEN_N_STOPS && !acted; j++) {
            const fmugen_stop *s = &FMUGEN_STOPS[j];
            double *q = &x[s->q], *qd = &x[NQ + s->v];
            int side = *q <= s->lower ? -1 : (*q >= s->upper ? 1 : 0), n = 0;
            if (mode_of(inst, j) != 0) {
                if (!(pushing(inst, j, torque) > 0.0)) {
                    set_mode(inst, j, 0); /* the stop would pull: the joint leaves it */
                    *changed |= 2;
                    acted = 1;
                }
                continue;
            }
            if (s->mode != FMUGEN_STOP_IMPACT || side == 0) {
                continue;
            }
            if (*q != (side < 0 ? s->lower : s->upper)) {
                *q = side < 0 ? s->lower : s->upper; /* on the limit, never beyond */
                *changed |= 1;
            }
            if (side * *qd > 0.0) {
                double rebound = -e * *qd;
                int rests = !(fabs(rebound) >= v_min);
                /* the impulsive law on the resting joints and this one */
                for (c = 0; c < FMUGEN_N_STOPS; c++) {
                    if (mode_of(inst, c) != 0) {
                        v[n] = FMUGEN_STOPS[c].v;
                        b[n++] = -x[NQ + FMUGEN_STOPS[c].v];
                    }
                }
                v[n] = s->v;
                b[n++] = (rests ? 0.0 : rebound) - *qd;
                applied_inputs(inst, x, u, NULL);
                rc = FMUGEN_FORWARD_DYNAMICS(&inst->prepared, x, x + NQ, u, qdd);
                if (rc == FMUGEN_OK) {
                    rc = inverse_mass_columns(inst, x, u, qdd, v, n, W);
                }
                if (rc != FMUGEN_OK) {
                    return rc;
                }
                if (solve_constrained(W, v, n, b) != 0) {
                    return FMUGEN_ERR_NOT_PD;
                }
                for (c = 0; c < n; c++) {
                    for (i = 0; i < NV; i++) {
                        x[NQ + i] += W[c * NV + i] * b[c];
                    }
                }
                for (c = 0; c < n - 1; c++) {
                    x[NQ + v[c]] = 0.0; /* exactly, as the law makes them */
                }
                *qd = rests ? 0.0 : rebound;
                if (rests) {
                    set_mode(inst, j, side);
                }
                *changed |= 3;
                acted = 1;
            } else if (*qd == 0.0 && side * qdd[s->v] > rest_threshold(qdd)) {
                set_mode(inst, j, side); /* at rest on the limit, pressed into it */
                *changed |= 2;
                acted = 1;
            }
        }
        if (!acted) {
            return FMUGEN_OK;
        }
    }
    return FMUGEN_ERR_CYCLE;
#else
    (void)inst;
    (void)x;
    (void)changed;
    return FMUGEN_OK;
#endif
}

fmugen_status fmugen_compute_limit_outputs(fmugen_instance *inst)
{
    double qdd[NV];
    const double *x = &inst->r[FMUGEN_SLOT_Q];
    int j, rc;
#if FMUGEN_N_STOPS
    double torque[FMUGEN_N_STOPS], z[2 * FMUGEN_N_STOPS];
    int k = 0;
#else
    double *torque = NULL;
#endif
    rc = fmugen_stop_dynamics(inst, x, qdd, torque);
#if FMUGEN_N_STOPS
    if (rc == FMUGEN_OK) {
        rc = fmugen_event_indicators(inst, x, z);
    }
#endif
    if (rc != FMUGEN_OK) {
        fmugen_log_dynamics_failure(inst, rc, inst->time);
        return ERR;
    }
#if FMUGEN_N_STOPS
    for (j = 0; j < FMUGEN_N_STOPS; j++) {
        const fmugen_stop *s = &FMUGEN_STOPS[j];
        inst->r[s->slot_torque] = torque[j];
        if (s->mode == FMUGEN_STOP_IMPACT) {
            inst->r[s->slot_lower] = z[k++];
            inst->r[s->slot_upper] = z[k++];
        }
    }
#endif
#if FMUGEN_N_CLIPS
    for (j = 0; j < FMUGEN_N_CLIPS; j++) {
        const fmugen_clip *c = &FMUGEN_CLIPS[j];
        double e = c->effort, uj = inst->r[FMUGEN_SLOT_INPUT + c->u];
        inst->r[c->slot] = uj > e ? e : (uj < -e ? -e : uj);
    }
#endif
    (void)j;
    return FMUGEN_STATUS_OK;
}

#endif /* FMUGEN_HAS_LIMITS */
