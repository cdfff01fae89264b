/* fmugen_linalg.h - status codes shared by the generated dynamics code and the
 * hand-written runtime, sin and cos in double for the generated code, plus a small dense
 * solver for the symmetric positive definite mass matrix: in-place Cholesky-Banachiewicz factorisation followed by
 * forward and back substitution, in double (fmugen_cholesky_solve: factor, then substitute,
 * also separately for several right-hand sides) and in float (the same names with an f, for
 * single-precision FPUs: no double arithmetic at all), and the tree-sparse L^T L factorisation
 * and solve of many right-hand sides the large models' forward dynamics derivatives use
 * (fmugen_tree_factor, fmugen_tree_solve, with f for float).
 * The two are the same algorithm line by line, as libm's sqrt and sqrtf; keep them in
 * step (tests/test_precision.py compares them). Header-only (static inline), no dynamic
 * memory, no globals; it is copied next to the generated <name>_dynamics.c. */
#ifndef FMUGEN_LINALG_H
#define FMUGEN_LINALG_H

#include <math.h>
#include <stddef.h>

#define FMUGEN_OK 0
#define FMUGEN_ERR_NULL (-1)    /* a NULL pointer argument */
#define FMUGEN_ERR_NOT_PD (-2)  /* mass matrix not positive definite */
#define FMUGEN_ERR_ARG (-3)     /* invalid size or index argument (n <= 0, an unknown frame) */

/* GCC's loop vectorizer (-O3) turns the solver's short inner loops (n <= ~30) into vector code
 * with run-time alias and trip-count checks that cost more than they save (bench/RESULTS.md,
 * "No loop vectorisation in the Cholesky solver"). */
#if defined(__GNUC__) && !defined(__clang__)
#define FMUGEN_NO_LOOP_VECTORIZE __attribute__((optimize("no-tree-loop-vectorize")))
#else
#define FMUGEN_NO_LOOP_VECTORIZE
#endif

/* sin and cos in double without a call: x = k pi/2 + r, r in [-pi/4, pi/4], by Cody-Waite
 * reduction with fdlibm's 33-bit parts of pi/2 (exact products for |k| < 2^20), then fdlibm's
 * kernel for sin r (__kernel_sin, degree 13) and cos r = sqrt((1 - sin r)(1 + sin r)), which is
 * positive on that interval and, with 1 - sin^2 r >= 1/2 there, as accurate as the kernel for
 * cos r (degree 14) that it replaces, in 4 operations instead of 18; the quadrant k mod 4 picked
 * without a branch. At most 2.4 ulp from the exact value for |x| <= FMUGEN_TRIG_MAX (libm's sin
 * and cos beyond it, and for inf and NaN). The reduction is straight-line code, the same in
 * fmugen_sin and fmugen_cos, so a compiler computes it once for both of one angle; libm's
 * sincos costs more (bench/RESULTS.md, "sin and cos without a call"). Float code calls sinf and cosf. */
#define FMUGEN_TRIG_MAX 1e5

static inline int fmugen_trig_reduce(double x, double *v)
{
    static const double invpio2 = 6.36619772367581382433e-01, pio2_1 = 1.57079632673412561417e+00,
                        pio2_2 = 6.07710050630396597660e-11, pio2_2t = 2.02226624879595063154e-21,
                        toint = 6755399441055744.0; /* 1.5 * 2^52: adding it rounds to an integer */
    static const double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                        S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                        S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
    const double y = fabs(x) <= FMUGEN_TRIG_MAX ? x : 0.0; /* the caller uses libm otherwise */
    const double k = (y * invpio2 + toint) - toint;
    const double r = ((y - k * pio2_1) - k * pio2_2) - k * pio2_2t;
    const double z = r * r;

    v[0] = r + z * r * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    v[1] = sqrt((1.0 - v[0]) * (1.0 + v[0]));
    return (int)k;
}

/* sin(x) = +-sin r or +-cos r by the quadrant (see fmugen_trig_reduce). */
static inline double fmugen_sin(double x)
{
    double v[2];
    const int n = fmugen_trig_reduce(x, v);

    return fabs(x) <= FMUGEN_TRIG_MAX ? (double)(1 - (n & 2)) * v[n & 1] : sin(x);
}

/* cos(x) = sin(x + pi/2): the quadrant one further. */
static inline double fmugen_cos(double x)
{
    double v[2];
    const int n = fmugen_trig_reduce(x, v) + 1;

    return fabs(x) <= FMUGEN_TRIG_MAX ? (double)(1 - (n & 2)) * v[n & 1] : cos(x);
}

/* Factor a symmetric positive definite n*n row-major matrix A = L L^T in place (double).
 * Only the lower triangle (including the diagonal) of A is read; it is overwritten by the
 * Cholesky factor L; the strict upper triangle is left untouched. A pivot that is <= 0 or not
 * finite (this includes NaN entries anywhere in the lower triangle, which propagate into a
 * pivot) gives FMUGEN_ERR_NOT_PD. */
FMUGEN_NO_LOOP_VECTORIZE static inline int fmugen_cholesky_factor(double *A, int n)
{
    int i, j, k;

    if (A == NULL) {
        return FMUGEN_ERR_NULL;
    }
    if (n <= 0) {
        return FMUGEN_ERR_ARG;
    }
    /* Row by row: L[i][j] for j <= i. */
    for (i = 0; i < n; i++) {
        double *Li = A + (size_t)i * (size_t)n;
        for (j = 0; j <= i; j++) {
            const double *Lj = A + (size_t)j * (size_t)n;
            double s = Li[j];
            for (k = 0; k < j; k++) {
                s -= Li[k] * Lj[k];
            }
            if (i == j) {
                if (!(s > 0.0) || !isfinite(s)) {
                    return FMUGEN_ERR_NOT_PD;
                }
                Li[i] = sqrt(s);
            } else {
                Li[j] = s / Lj[j];
            }
        }
    }
    return FMUGEN_OK;
}

/* Overwrite b by the solution x of L L^T x = b, with L from fmugen_cholesky_factor: one
 * forward and one back substitution (as often as there are right-hand sides). */
FMUGEN_NO_LOOP_VECTORIZE static inline void fmugen_cholesky_substitute(const double *L, double *b, int n)
{
    int i, k;

    /* Forward substitution: L z = b. */
    for (i = 0; i < n; i++) {
        const double *Li = L + (size_t)i * (size_t)n;
        double s = b[i];
        for (k = 0; k < i; k++) {
            s -= Li[k] * b[k];
        }
        b[i] = s / Li[i];
    }
    /* Back substitution: L^T x = z (L^T[i][k] = L[k][i]). */
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (k = i + 1; k < n; k++) {
            s -= L[(size_t)k * (size_t)n + (size_t)i] * b[k];
        }
        b[i] = s / L[(size_t)i * (size_t)n + (size_t)i];
    }
}

/* Solve A x = b (double): fmugen_cholesky_factor, then fmugen_cholesky_substitute. A is
 * overwritten by L, b by x; after FMUGEN_ERR_NOT_PD b is unchanged and must not be used. */
static inline int fmugen_cholesky_solve(double *A, double *b, int n)
{
    int status;

    if (A == NULL || b == NULL) {
        return FMUGEN_ERR_NULL;
    }
    status = fmugen_cholesky_factor(A, n);
    if (status != FMUGEN_OK) {
        return status;
    }
    fmugen_cholesky_substitute(A, b, n);
    return FMUGEN_OK;
}

/* Factor a symmetric positive definite n*n row-major matrix A = L L^T in place (float).
 * Only the lower triangle (including the diagonal) of A is read; it is overwritten by the
 * Cholesky factor L; the strict upper triangle is left untouched. A pivot that is <= 0 or not
 * finite (this includes NaN entries anywhere in the lower triangle, which propagate into a
 * pivot) gives FMUGEN_ERR_NOT_PD. */
FMUGEN_NO_LOOP_VECTORIZE static inline int fmugen_cholesky_factorf(float *A, int n)
{
    int i, j, k;

    if (A == NULL) {
        return FMUGEN_ERR_NULL;
    }
    if (n <= 0) {
        return FMUGEN_ERR_ARG;
    }
    /* Row by row: L[i][j] for j <= i. */
    for (i = 0; i < n; i++) {
        float *Li = A + (size_t)i * (size_t)n;
        for (j = 0; j <= i; j++) {
            const float *Lj = A + (size_t)j * (size_t)n;
            float s = Li[j];
            for (k = 0; k < j; k++) {
                s -= Li[k] * Lj[k];
            }
            if (i == j) {
                if (!(s > 0.0f) || !isfinite(s)) {
                    return FMUGEN_ERR_NOT_PD;
                }
                Li[i] = sqrtf(s);
            } else {
                Li[j] = s / Lj[j];
            }
        }
    }
    return FMUGEN_OK;
}

/* Overwrite b by the solution x of L L^T x = b, with L from fmugen_cholesky_factorf: one
 * forward and one back substitution (as often as there are right-hand sides). */
FMUGEN_NO_LOOP_VECTORIZE static inline void fmugen_cholesky_substitutef(const float *L, float *b, int n)
{
    int i, k;

    /* Forward substitution: L z = b. */
    for (i = 0; i < n; i++) {
        const float *Li = L + (size_t)i * (size_t)n;
        float s = b[i];
        for (k = 0; k < i; k++) {
            s -= Li[k] * b[k];
        }
        b[i] = s / Li[i];
    }
    /* Back substitution: L^T x = z (L^T[i][k] = L[k][i]). */
    for (i = n - 1; i >= 0; i--) {
        float s = b[i];
        for (k = i + 1; k < n; k++) {
            s -= L[(size_t)k * (size_t)n + (size_t)i] * b[k];
        }
        b[i] = s / L[(size_t)i * (size_t)n + (size_t)i];
    }
}

/* Solve A x = b (float): fmugen_cholesky_factorf, then fmugen_cholesky_substitutef. A is
 * overwritten by L, b by x; after FMUGEN_ERR_NOT_PD b is unchanged and must not be used. */
static inline int fmugen_cholesky_solvef(float *A, float *b, int n)
{
    int status;

    if (A == NULL || b == NULL) {
        return FMUGEN_ERR_NULL;
    }
    status = fmugen_cholesky_factorf(A, n);
    if (status != FMUGEN_OK) {
        return status;
    }
    fmugen_cholesky_substitutef(A, b, n);
    return FMUGEN_OK;
}

/* Factor a symmetric positive definite n*n row-major matrix A = L^T L in place (double) when its
 * nonzeros below the diagonal lie on paths to the root of a tree: parent[k] < k is the parent
 * of row k (-1 for a root), A[k][j] for j < k is read only for the ancestors j of k. That is the
 * mass matrix of a kinematic tree (a leg's joints do not move the other leg); the factor has the
 * same pattern, no fill-in (Featherstone's LTL factorisation, RBDA 6.5), so it and each solve
 * cost O(n d) for a tree of depth d, O(n^2) and O(n^3) for a chain (parent[k] = k - 1, every
 * matrix). A pivot that is <= 0 or not finite gives FMUGEN_ERR_NOT_PD. */
FMUGEN_NO_LOOP_VECTORIZE static inline int fmugen_tree_factor(double *A, const int *parent, int n)
{
    int i, j, k;

    for (k = n - 1; k >= 0; k--) {
        double *Lk = A + (size_t)k * (size_t)n;
        const double d = Lk[k];
        if (!(d > 0.0) || !isfinite(d)) {
            return FMUGEN_ERR_NOT_PD;
        }
        Lk[k] = sqrt(d);
        for (i = parent[k]; i >= 0; i = parent[i]) {
            Lk[i] /= Lk[k];
        }
        for (i = parent[k]; i >= 0; i = parent[i]) {
            double *Ai = A + (size_t)i * (size_t)n;
            for (j = i; j >= 0; j = parent[j]) {
                Ai[j] -= Lk[i] * Lk[j];
            }
        }
    }
    return FMUGEN_OK;
}

/* Overwrite each of the cols columns of the row-major n*cols matrix B by the solution x of
 * L^T L x = b, with L from fmugen_tree_factor: L^T y = b from the last row up, then L x = y. */
FMUGEN_NO_LOOP_VECTORIZE static inline void fmugen_tree_solve(const double *L, const int *parent, int n,
                                                          double *B, int cols)
{
    int c, i, k;

    for (c = 0; c < cols; c++) {
        double *b = B + c;
        for (k = n - 1; k >= 0; k--) {
            const double *Lk = L + (size_t)k * (size_t)n;
            const double y = b[(size_t)k * (size_t)cols] / Lk[k];
            b[(size_t)k * (size_t)cols] = y;
            for (i = parent[k]; i >= 0; i = parent[i]) {
                b[(size_t)i * (size_t)cols] -= Lk[i] * y;
            }
        }
        for (k = 0; k < n; k++) {
            const double *Lk = L + (size_t)k * (size_t)n;
            double s = b[(size_t)k * (size_t)cols];
            for (i = parent[k]; i >= 0; i = parent[i]) {
                s -= Lk[i] * b[(size_t)i * (size_t)cols];
            }
            b[(size_t)k * (size_t)cols] = s / Lk[k];
        }
    }
}

/* Factor a symmetric positive definite n*n row-major matrix A = L^T L in place (float) when its
 * nonzeros below the diagonal lie on paths to the root of a tree: parent[k] < k is the parent
 * of row k (-1 for a root), A[k][j] for j < k is read only for the ancestors j of k. That is the
 * mass matrix of a kinematic tree (a leg's joints do not move the other leg); the factor has the
 * same pattern, no fill-in (Featherstone's LTL factorisation, RBDA 6.5), so it and each solve
 * cost O(n d) for a tree of depth d, O(n^2) and O(n^3) for a chain (parent[k] = k - 1, every
 * matrix). A pivot that is <= 0 or not finite gives FMUGEN_ERR_NOT_PD. */
FMUGEN_NO_LOOP_VECTORIZE static inline int fmugen_tree_factorf(float *A, const int *parent, int n)
{
    int i, j, k;

    for (k = n - 1; k >= 0; k--) {
        float *Lk = A + (size_t)k * (size_t)n;
        const float d = Lk[k];
        if (!(d > 0.0f) || !isfinite(d)) {
            return FMUGEN_ERR_NOT_PD;
        }
        Lk[k] = sqrtf(d);
        for (i = parent[k]; i >= 0; i = parent[i]) {
            Lk[i] /= Lk[k];
        }
        for (i = parent[k]; i >= 0; i = parent[i]) {
            float *Ai = A + (size_t)i * (size_t)n;
            for (j = i; j >= 0; j = parent[j]) {
                Ai[j] -= Lk[i] * Lk[j];
            }
        }
    }
    return FMUGEN_OK;
}

/* Overwrite each of the cols columns of the row-major n*cols matrix B by the solution x of
 * L^T L x = b, with L from fmugen_tree_factorf: L^T y = b from the last row up, then L x = y. */
FMUGEN_NO_LOOP_VECTORIZE static inline void fmugen_tree_solvef(const float *L, const int *parent, int n,
                                                          float *B, int cols)
{
    int c, i, k;

    for (c = 0; c < cols; c++) {
        float *b = B + c;
        for (k = n - 1; k >= 0; k--) {
            const float *Lk = L + (size_t)k * (size_t)n;
            const float y = b[(size_t)k * (size_t)cols] / Lk[k];
            b[(size_t)k * (size_t)cols] = y;
            for (i = parent[k]; i >= 0; i = parent[i]) {
                b[(size_t)i * (size_t)cols] -= Lk[i] * y;
            }
        }
        for (k = 0; k < n; k++) {
            const float *Lk = L + (size_t)k * (size_t)n;
            float s = b[(size_t)k * (size_t)cols];
            for (i = parent[k]; i >= 0; i = parent[i]) {
                s -= Lk[i] * b[(size_t)i * (size_t)cols];
            }
            b[(size_t)k * (size_t)cols] = s / Lk[k];
        }
    }
}

#endif /* FMUGEN_LINALG_H */
