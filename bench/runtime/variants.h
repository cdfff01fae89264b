/* The generated functions of each variant, as tables (bench/runtime/run.py writes glue.c). */
#ifndef FMUGEN_BENCH_VARIANTS_H
#define FMUGEN_BENCH_VARIANTS_H

#ifdef __cplusplus
extern "C" {
#endif

/* fmugen's generated functions: symbolic or fixed parameters. Each takes the prepared parameters
   w (the model's <name>_prepared, nw doubles: p first), filled in place by prepare(w) from p =
   w[0..np) once per change of p, and calls the model's <name>_<function>_prepared. */
typedef struct {
    const char *name;
    int np;
    int nw;
    void (*defaults)(double *);
    void (*prepare)(double *);
    int (*M)(const double *, const double *, double *);
    int (*S)(const double *, const double *, const double *, double *);
    int (*g)(const double *, const double *, double *);
    int (*ID)(const double *, const double *, const double *, const double *, double *);
    int (*FD)(const double *, const double *, const double *, const double *, double *);
    int (*friction)(const double *, const double *, const double *, double *);
    /* derivatives (n x n row-major; dqdd_du n x nu) and the regressors (n x nY, n x nYb row-major) */
    int (*IDd)(const double *, const double *, const double *, const double *, double *, double *);
    int (*FDd)(const double *, const double *, const double *, const double *, double *, double *, double *);
    int (*Y)(const double *, const double *, const double *, const double *, double *);
    int (*Yb)(const double *, const double *, const double *, const double *, double *);
    int nu, nY, nYb;
    /* per column of Pinocchio's joint torque regressor (10 per body: m, mc, I about the joint
       frame, Pinocchio's order), the column of fmugen's Y that multiplies the same parameter */
    const int *pin_columns;
    /* the columns of Y that the base regressor holds */
    const int *base_columns;
    /* the positions in p of the friction parameters (zeroed to compare with Pinocchio) */
    const int *friction_parameters;
    int n_friction;
} Variant;

/* CasADi's calling convention (CodeGenerator, casadi_int = long long) */
typedef int (*CasadiEval)(const double **, double **, long long *, double *, int);
typedef int (*CasadiWork)(long long *, long long *, long long *, long long *);

/* Pinocchio's algorithms generated through CasADi (casadi_gen.cpp): M, S, g, ID, FD */
typedef struct {
    const char *name;
    CasadiEval eval[5];
    CasadiWork work[5];
} CasadiVariant;

extern const Variant VARIANTS[];
extern const int N_VARIANTS;
extern const CasadiVariant CASADI_VARIANTS[];
extern const int N_CASADI_VARIANTS;

#ifdef __cplusplus
}
#endif

#endif
