/* fmugen_symplectic.c - the integrator of solver.integrator = symplectic:
 * Gauss-Legendre collocation with s = FMUGEN_GL_STAGES = 2 stages (order 4;
 * -DFMUGEN_GL_STAGES=3 builds order 6, e.g. with CC="cc -DFMUGEN_GL_STAGES=3")
 * on the canonical (q, p = M(q) qd),
 *     dq/dt = qd,  dp/dt = phi(q, qd) + u,  phi = dL/dq + Q,
 * with the inputs held over the step and the friction and external forces Q
 * entering dp/dt as forces (Lagrange-d'Alembert). The unknowns of a step of
 * size h from (q0, p0) are the stage velocities V_j, j = 1..s: with
 *     Q_i = q0 + h sum_j a_ij V_j,  F_j = phi(Q_j, V_j) + u,
 * it solves the s n equations
 *     R_i(V) = M(Q_i) V_i - p0 - h sum_j a_ij F_j = 0,
 * then q1 = q0 + h sum_j b_j V_j and p1 = p0 + h sum_j b_j F_j, evaluated as
 * p1 = p0 + sum_i d_i (M(Q_i) V_i - p0) with d = b^T A^-1 (no further phi).
 * This is the s-stage Gauss-Legendre Runge-Kutta method on (q, p) with its
 * stage momenta P_i = M(Q_i) V_i written through the stage velocities: it is
 * symplectic and symmetric (a conservative model's energy error stays bounded
 * instead of drifting) and of order 2s. The state stays x = [q, qd]; p =
 * M(q) qd at the start of the doStep, qd = M(q)^-1 p at its end; q and p
 * are summed with compensation over the steps of a doStep.
 * Why 2 stages by default (bench/symplectic.py, the passive Panda over
 * 1,000 s at 1 ms): its energy error is within the 1e-6 of max T asked for,
 * the last 100 s no worse than the first, in less time than the 3-stage
 * method. The 3-stage build is far more accurate, and at twice the step
 * cheaper than 2 stages; its per-window maxima swing with the motion's fast
 * phases without a trend. Figures: bench/RESULTS.md, symplectic.
 *
 * Newton's method with the exact Jacobian
 *     dR_i/dV_k = d_ik M_i + h a_ik (C_i - B_k) - h^2 sum_j a_ij a_jk A_j
 * (M_j, A_j = dphi/dq, B_j = dphi/dqd, C_j = d(M v)/dq at (Q_j, V_j), from the
 * generated <name>_lagrangian_derivatives), solved by LU with partial
 * pivoting (the Jacobian is not symmetric). It stops when the correction, or
 * its bound theta / (1 - theta) |dV| under the observed contraction theta, is
 * below FMUGEN_NEWTON_RTOL (1 + |V|). First guess: the velocity polynomial of
 * the previous step extrapolated, or, in the first step of a doStep, V_j =
 * qd0 + c_j h qdd0 (qdd0 from the forward dynamics). Nothing is carried
 * between doSteps, so a step depends only on the FMU state.
 *
 * Fixed step: the doStep is cut into ceil(H / solver.max_step) equal steps.
 * No dynamic memory: the s n x s n Jacobian and the n x n stage matrices are
 * the instance's symplectic workspace (FMUGEN_SYMPLECTIC_WORK_SIZE doubles,
 * allocated with the instance), so the stack holds only O(s n) doubles for
 * any model size. Without the generated derivative functions
 * (FMUGEN_DERIVATIVES 0) or on a floating base (FMUGEN_SYMPLECTIC 0) the file
 * is empty: the Enumeration leaves the integrator out. Interface in
 * fmugen_core.h. */
#include <math.h>
#include <string.h>

#include "fmugen_core.h"

#if FMUGEN_SYMPLECTIC

#define FMUGEN_NEWTON_MAX_ITER 50
#define FMUGEN_NEWTON_RTOL 1e-12
#define GS FMUGEN_GL_STAGES
#define GN (FMUGEN_GL_STAGES * NQ)

/* The Butcher tableau (c, A, b), d = b^T A^-1 and the extrapolation weights
 * E[j][k] = l_k(1 + c_j) of the Lagrange basis l_k on the nodes c, to 20
 * digits (from the closed forms with sqrt(3) and sqrt(15)). */
#if FMUGEN_GL_STAGES == 2
static const double GL_C[2] = {0.21132486540518711775, 0.78867513459481288225};
static const double GL_A[2][2] = {{0.25, -0.038675134594812882255},
                                  {0.53867513459481288225, 0.25}};
static const double GL_B[2] = {0.5, 0.5};
static const double GL_D[2] = {-1.7320508075688772935, 1.7320508075688772935};
static const double GL_E[2][2] = {{-0.73205080756887729353, 1.7320508075688772935},
                                  {-1.7320508075688772935, 2.7320508075688772935}};
#elif FMUGEN_GL_STAGES == 3
static const double GL_C[3] = {0.11270166537925831148, 0.5, 0.88729833462074168852};
static const double GL_A[3][3] = {
    {0.13888888888888888889, -0.035976667524938903456, 0.0097894440153083260496},
    {0.30026319498086459244, 0.22222222222222222222, -0.02248541720308681466},
    {0.26798833376246945173, 0.4804211119693833479, 0.13888888888888888889}};
static const double GL_B[3] = {0.27777777777777777778, 0.44444444444444444444,
                               0.27777777777777777778};
static const double GL_D[3] = {1.6666666666666666667, -1.3333333333333333333,
                               1.6666666666666666667};
static const double GL_E[3][3] = {
    {0.46034998712591644815, -1.5026888717234441531, 2.0423388845975277049},
    {2.0423388845975277049, -5.6666666666666666667, 4.6243277820691389617},
    {4.6243277820691389617, -11.83064446160988918, 8.2063166795407502185}};
#else
#error "FMUGEN_GL_STAGES must be 2 or 3"
#endif

/* LU with partial pivoting of the n x n row-major A in place, then the
 * solution of A x = b in b. Returns 0, or -1 for a (numerically) singular A. */
static int lu_solve(double *A, double *b, int n)
{
    int i, j, k, piv;
    for (k = 0; k < n; k++) {
        double best = fabs(A[k * n + k]);
        piv = k;
        for (i = k + 1; i < n; i++) {
            if (fabs(A[i * n + k]) > best) {
                best = fabs(A[i * n + k]);
                piv = i;
            }
        }
        if (!(best > 0.0) || !isfinite(best)) {
            return -1;
        }
        if (piv != k) {
            double t;
            for (j = 0; j < n; j++) {
                t = A[k * n + j];
                A[k * n + j] = A[piv * n + j];
                A[piv * n + j] = t;
            }
            t = b[k];
            b[k] = b[piv];
            b[piv] = t;
        }
        for (i = k + 1; i < n; i++) {
            double f = A[i * n + k] / A[k * n + k];
            A[i * n + k] = f;
            for (j = k + 1; j < n; j++) {
                A[i * n + j] -= f * A[k * n + j];
            }
            b[i] -= f * b[k];
        }
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (j = i + 1; j < n; j++) {
            s -= A[i * n + j] * b[j];
        }
        b[i] = s / A[i * n + i];
    }
    return 0;
}

static double max_abs(const double *x, int n)
{
    double m = 0.0;
    int i;
    for (i = 0; i < n; i++) {
        m = fabs(x[i]) > m ? fabs(x[i]) : m;
    }
    return m;
}

static void mat_vec(const double *A, const double *x, double *y, int n)
{
    int i, j;
    for (i = 0; i < n; i++) {
        double s = 0.0;
        for (j = 0; j < n; j++) {
            s += A[i * n + j] * x[j];
        }
        y[i] = s;
    }
}

/* Q_i = q0 + h sum_j a_ij V_j for the stage i. */
static void stage_position(const double *q0, const double *V, double h, int i, double *Qi)
{
    int j, m;
    for (m = 0; m < NQ; m++) {
        double s = 0.0;
        for (j = 0; j < GS; j++) {
            s += GL_A[i][j] * V[j * NQ + m];
        }
        Qi[m] = q0[m] + h * s;
    }
}

/* Adds stage j's terms to the s n x s n Jacobian J: d_jk M_j + h a_jk C_j in
 * block row j, -h a_ij B_j in block column j, -h^2 a_ij a_jk A_j everywhere. */
static void add_stage_jacobian(double *J, int j, double h, const double *M, const double *A,
                               const double *B, const double *C)
{
    int i, k, r, c;
    for (i = 0; i < GS; i++) {
        for (k = 0; k < GS; k++) {
            double wa = -h * h * GL_A[i][j] * GL_A[j][k];
            double wc = i == j ? h * GL_A[j][k] : 0.0;
            double wb = k == j ? -h * GL_A[i][j] : 0.0;
            double wm = i == j && k == j ? 1.0 : 0.0;
            for (r = 0; r < NQ; r++) {
                double *row = &J[(i * NQ + r) * GN + k * NQ];
                for (c = 0; c < NQ; c++) {
                    int e = r * NQ + c;
                    row[c] += wa * A[e] + wc * C[e] + wb * B[e] + wm * M[e];
                }
            }
        }
    }
}

/* One step from (q0, p0); V in: the guess, out: the stage velocities; dp
 * out: p1 - p0. work: FMUGEN_SYMPLECTIC_WORK_SIZE doubles. */
static int collocation_step(const fmugen_instance *inst, const double *q0, const double *p0,
                            double h, double *V, double *dp, double *work, fmugen_integ_stats *st)
{
    const fmugen_prepared *w = &inst->prepared;
    const double *u = &inst->r[FMUGEN_SLOT_INPUT];
    double *J = work, *M = J + GN * GN, *A = M + NQ * NQ, *B = A + NQ * NQ, *C = B + NQ * NQ;
    double Qi[NQ], phi[NQ], MV[GN], F[GN], R[GN];
    double dv, dv_prev = 0.0, theta, scale;
    int i, j, m, it, rc;

    for (it = 0; it < FMUGEN_NEWTON_MAX_ITER; it++) {
        memset(J, 0, GN * GN * sizeof(double));
        for (j = 0; j < GS; j++) {
            stage_position(q0, V, h, j, Qi);
            rc = FMUGEN_MASS_MATRIX(w, Qi, M);
            if (rc == FMUGEN_OK) {
                rc = FMUGEN_LAGRANGIAN_DERIVATIVES(w, Qi, &V[j * NQ], u, phi, A, B, C);
            }
            st->rhs_evals++;
            if (rc != FMUGEN_OK) {
                st->rhs_status = rc;
                return FMUGEN_INTEG_ERR_RHS;
            }
            mat_vec(M, &V[j * NQ], &MV[j * NQ], NQ);
            for (m = 0; m < NQ; m++) {
                F[j * NQ + m] = phi[m] + u[m];
            }
            add_stage_jacobian(J, j, h, M, A, B, C);
        }
        for (i = 0; i < GS; i++) {
            for (m = 0; m < NQ; m++) {
                double s = 0.0;
                for (j = 0; j < GS; j++) {
                    s += GL_A[i][j] * F[j * NQ + m];
                }
                R[i * NQ + m] = -(MV[i * NQ + m] - p0[m] - h * s);
            }
        }
        if (lu_solve(J, R, GN) != 0) {
            return FMUGEN_SYMPLECTIC_ERR_NEWTON;
        }
        for (i = 0; i < GN; i++) {
            V[i] += R[i];
            if (!isfinite(V[i])) {
                st->bad_index = NQ + i % NQ;
                st->bad_value = V[i];
                return FMUGEN_INTEG_ERR_NONFINITE;
            }
        }
        dv = max_abs(R, GN);
        scale = FMUGEN_NEWTON_RTOL * (1.0 + max_abs(V, GN));
        theta = it > 0 && dv_prev > 0.0 ? dv / dv_prev : 1.0;
        if (dv <= scale || (theta < 0.5 && theta / (1.0 - theta) * dv <= scale)) {
            /* converged (quadratically: V is exact to rounding);
             * p1 - p0 = sum_i d_i (M(Q_i) V_i - p0) */
            memset(dp, 0, NQ * sizeof(double));
            for (i = 0; i < GS; i++) {
                stage_position(q0, V, h, i, Qi);
                rc = FMUGEN_MASS_MATRIX(w, Qi, M);
                if (rc != FMUGEN_OK) {
                    st->rhs_status = rc;
                    return FMUGEN_INTEG_ERR_RHS;
                }
                mat_vec(M, &V[i * NQ], phi, NQ);
                for (m = 0; m < NQ; m++) {
                    dp[m] += GL_D[i] * (phi[m] - p0[m]);
                }
            }
            return FMUGEN_INTEG_OK;
        }
        dv_prev = dv;
    }
    return FMUGEN_SYMPLECTIC_ERR_NEWTON;
}

/* x += inc by compensated (Kahan) summation, err carrying what x lost: the
 * rounding of a million small increments does not accumulate. */
static void add_compensated(double *x, double *err, double inc)
{
    double y = inc - *err;
    double t = *x + y;
    *err = (t - *x) - y;
    *x = t;
}

/* The first guess of the first step: V_j = qd0 + c_j h qdd0. */
static int first_guess(const fmugen_instance *inst, const double *q, const double *qd, double h,
                       double *V, fmugen_integ_stats *st)
{
    double qdd[NQ];
    int j, m, rc;
    rc = FMUGEN_FORWARD_DYNAMICS(&inst->prepared, q, qd, &inst->r[FMUGEN_SLOT_INPUT], qdd);
    st->rhs_evals++;
    if (rc != FMUGEN_OK) {
        st->rhs_status = rc;
        return FMUGEN_INTEG_ERR_RHS;
    }
    for (j = 0; j < GS; j++) {
        for (m = 0; m < NQ; m++) {
            V[j * NQ + m] = qd[m] + GL_C[j] * h * qdd[m];
        }
    }
    return FMUGEN_INTEG_OK;
}

int fmugen_symplectic(const fmugen_instance *inst, double t0, double t1, double *x,
                      double max_step, long max_steps, double *work, fmugen_integ_stats *st)
{
    const fmugen_prepared *w = &inst->prepared;
    double x_in[NX], q[NQ], mom[NQ], dp[NQ], q_err[NQ], p_err[NQ], V[GN], W[GN];
    double *M = work + GN * GN;
    double H = t1 - t0, ratio, h, t;
    long N, s;
    int i, j, k, m, rc;

    memset(st, 0, sizeof(*st));
    st->bad_index = -1;
    if (!(H > 0.0) || !(max_step > 0.0) || work == NULL) {
        return FMUGEN_INTEG_ERR_ARG;
    }
    ratio = H / max_step;
    N = (long)ceil(ratio);
    if (N > 1 && fabs(ratio - (double)(N - 1)) <= 1e-9 * ratio) {
        N -= 1;
    }
    if (N < 1) {
        N = 1;
    }
    h = H / (double)N;
    if (!(ratio <= (double)max_steps)) {
        st->t_fail = t0;
        st->h_fail = max_step;
        return FMUGEN_INTEG_ERR_MAX_STEPS;
    }
    memcpy(x_in, x, sizeof(x_in));
    memcpy(q, x, sizeof(q));
    memset(q_err, 0, sizeof(q_err));
    memset(p_err, 0, sizeof(p_err));
    rc = FMUGEN_MASS_MATRIX(w, q, M);
    if (rc != FMUGEN_OK) {
        st->rhs_status = rc;
        st->t_fail = t0;
        return FMUGEN_INTEG_ERR_RHS;
    }
    mat_vec(M, x + NQ, mom, NQ); /* p0 = M(q0) qd0 */
    rc = first_guess(inst, q, x + NQ, h, V, st);
    if (rc != FMUGEN_INTEG_OK) {
        st->t_fail = t0;
        return rc;
    }
    for (s = 0; s < N; s++) {
        t = t0 + (double)s * h;
        rc = collocation_step(inst, q, mom, h, V, dp, work, st);
        if (rc != FMUGEN_INTEG_OK) {
            st->t_fail = t;
            st->h_fail = h;
            memcpy(x, x_in, sizeof(x_in));
            return rc;
        }
        for (m = 0; m < NQ; m++) {
            double dq = 0.0;
            for (j = 0; j < GS; j++) {
                dq += GL_B[j] * V[j * NQ + m];
            }
            add_compensated(&q[m], &q_err[m], h * dq);
            add_compensated(&mom[m], &p_err[m], dp[m]);
        }
        /* the next step's guess: the velocity polynomial through (c_k, V_k) at 1 + c_j */
        for (j = 0; j < GS; j++) {
            for (m = 0; m < NQ; m++) {
                double v = 0.0;
                for (k = 0; k < GS; k++) {
                    v += GL_E[j][k] * V[k * NQ + m];
                }
                W[j * NQ + m] = v;
            }
        }
        memcpy(V, W, sizeof(V));
        st->accepted++;
    }
    /* qd1 = M(q1)^-1 p1 */
    rc = FMUGEN_MASS_MATRIX(w, q, M);
    if (rc != FMUGEN_OK || lu_solve(M, mom, NQ) != 0) {
        st->rhs_status = rc != FMUGEN_OK ? rc : FMUGEN_ERR_NOT_PD;
        st->t_fail = t1;
        memcpy(x, x_in, sizeof(x_in));
        return FMUGEN_INTEG_ERR_RHS;
    }
    for (i = 0; i < NQ; i++) {
        if (!isfinite(q[i]) || !isfinite(mom[i])) {
            st->bad_index = !isfinite(q[i]) ? i : NQ + i;
            st->bad_value = !isfinite(q[i]) ? q[i] : mom[i];
            st->t_fail = t1;
            memcpy(x, x_in, sizeof(x_in));
            return FMUGEN_INTEG_ERR_NONFINITE;
        }
    }
    memcpy(x, q, sizeof(q));
    memcpy(x + NQ, mom, sizeof(mom));
    st->h_min = st->h_max = h;
    return FMUGEN_INTEG_OK;
}

#endif /* FMUGEN_SYMPLECTIC */
