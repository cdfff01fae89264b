/* fmi3_glue.h - what the FMI 3.0 glue files (fmi3_glue.c, fmi3_absent.c,
 * fmi3_derivatives.c) share: the standard's header, the core's interface, the
 * status mapping fmi3_status and the entry macros FMI3_BEGIN / FMI3_ENTER on
 * the core's FMUGEN_BEGIN / FMUGEN_ENTER (fmugen_core.h: BEGIN traces the call
 * in the glue, ENTER leaves the trace to the core), given the function's name
 * so that several functions may share one rule. */
#ifndef FMI3_GLUE_H
#define FMI3_GLUE_H

#include "fmi3Functions.h"
#include "fmugen_core.h"

/* The core takes value references as unsigned int and Int64 arrays as int64_t. */
typedef char fmi3_vr_is_unsigned_int[sizeof(fmi3ValueReference) == sizeof(unsigned int) ? 1 : -1];
typedef char fmi3_int64_is_int64_t[sizeof(fmi3Int64) == sizeof(int64_t) ? 1 : -1];
#define VR(p) ((const unsigned int *)(p))

fmi3Status fmi3_status(fmugen_status s);

/* vr with FMI 3's arrays (fmugen build --arrays) expanded into their elements' slots, in order:
 * *refs, *n of them, is vr itself where none is an array (and without arrays), else *owned,
 * which the caller frees. 0 after logging a failed allocation. */
int fmi3_expand(fmugen_instance *inst, const char *func, const fmi3ValueReference vr[], size_t nvr,
                const unsigned int **refs, unsigned int **owned, size_t *n);

#define FMI3_BEGIN(NAME, RULE, ...) FMUGEN_BEGIN(instance, NAME, RULE, fmi3Error, __VA_ARGS__)
#define FMI3_ENTER(NAME, RULE) FMUGEN_ENTER(instance, NAME, RULE, fmi3Error)
#define FMI3_FAIL(...)                                                                          \
    do {                                                                                       \
        fmugen_log_error(inst, FMUGEN_STATUS_ERROR, __VA_ARGS__);                              \
        return fmi3Error;                                                                      \
    } while (0)

#endif /* FMI3_GLUE_H */
