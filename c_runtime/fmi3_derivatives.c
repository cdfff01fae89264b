/* fmi3_derivatives.c - fmi3GetDirectionalDerivative and
 * fmi3GetAdjointDerivative on the core's fmugen_partial_derivatives
 * (fmugen_jacobian.c): exact partial derivatives of der(q), der(qd) and the
 * outputs in the states and inputs, at the current state and inputs, for
 * model exchange and co-simulation. Shared macros in fmi3_glue.h. */
#include <stdlib.h>

#include "fmi3_glue.h"

/* Initialization, Event, Continuous-Time and Step Mode, Terminated (and
 * after an error, to inspect it). */
static const fmugen_rule RULE = {"fmi3", ST_EVALUABLE, FMUGEN_TYPE_ANY};

static fmi3Status partial(fmi3Instance instance, const char *name, int adjoint,
                          const fmi3ValueReference unknowns[], size_t nUnknowns,
                          const fmi3ValueReference knowns[], size_t nKnowns,
                          const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],
                          size_t nSensitivity)
{
    const unsigned int *u, *k;
    unsigned int *own_u = NULL, *own_k = NULL;
    size_t nu, nk, want_seed, want_sens;
    fmugen_status s = FMUGEN_STATUS_ERROR;
    FMI3_BEGIN(name, RULE, "%s(nUnknowns=%lu, nKnowns=%lu)", name, (unsigned long)nUnknowns,
               (unsigned long)nKnowns);
    /* an array (fmugen build --arrays) stands for its elements, each one entry of seed and
     * sensitivity */
    if (fmi3_expand(inst, func, unknowns, nUnknowns, &u, &own_u, &nu) &&
        fmi3_expand(inst, func, knowns, nKnowns, &k, &own_k, &nk)) {
        want_seed = adjoint ? nu : nk;
        want_sens = adjoint ? nk : nu;
        if (nSeed != want_seed || nSensitivity != want_sens) {
            fmugen_log_error(inst, FMUGEN_STATUS_ERROR,
                             "%s: nSeed must be %lu and nSensitivity %lu (got %lu and %lu)", func,
                             (unsigned long)want_seed, (unsigned long)want_sens,
                             (unsigned long)nSeed, (unsigned long)nSensitivity);
        } else {
            s = fmugen_partial_derivatives(inst, func, adjoint, u, nu, k, nk, seed, sensitivity);
        }
    }
    free(own_u);
    free(own_k);
    return fmi3_status(s);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    return partial(instance, "fmi3GetDirectionalDerivative", 0, unknowns, nUnknowns, knowns,
                   nKnowns, seed, nSeed, sensitivity, nSensitivity);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    return partial(instance, "fmi3GetAdjointDerivative", 1, unknowns, nUnknowns, knowns,
                   nKnowns, seed, nSeed, sensitivity, nSensitivity);
}
