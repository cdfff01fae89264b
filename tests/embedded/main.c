/* main.c - evaluates a model's generated dynamics on the target and reports through semihosting.
 *
 * harness_model.h (written by harness.py) includes the model's header and defines the model's
 * function names, the states (exact float values, as hex literals) and REPEAT. It prepares the
 * parameters once and calls the *_prepared functions, as a controller would. For each state
 * k this prints one line per result (with CORIOLIS, a floating base's, also "h", c + g), "<name> <k> <status> <hex of the result's bytes>", then
 * per function "count stack <name> <bytes of stack the call used, libm included>" and
 * "count <name> <timer ticks of REPEAT calls>", with the ticks of an empty loop
 * ("count empty") and of CALIBRATION and 2 CALIBRATION nop instructions ("count nop", "count
 * nop2"): under -icount the timer follows the instruction count, so these give instructions
 * per call. */
#include "harness_model.h"
#include "semihost.h"

#include <stddef.h>
#include <stdint.h>

#define TIMER_CTRL (*(volatile uint32_t *)0x40000000u) /* CMSDK APB timer 0 */
#define TIMER_VALUE (*(volatile uint32_t *)0x40000004u)
#define TIMER_RELOAD (*(volatile uint32_t *)0x40000008u)
#define CALIBRATION 1000 /* nop instructions of the calibration run */
#define STRING(x) #x
#define EXPAND_STRING(x) STRING(x)

static real p[NP + 1];
static PREPARED w; /* p prepared once (PREPARE), read by every call */
static real out[6 * NV > NV * NV ? 6 * NV : NV * NV];
#ifdef CORIOLIS
static real c[NV];
#endif
#if NFRAMES > 0
static real rotation[9];
#endif
static char line[64 + 2 * sizeof out];

static char *append(char *at, const char *text)
{
    while (*text) {
        *at++ = *text++;
    }
    return at;
}

static char *append_number(char *at, long value)
{
    char digits[16];
    int n = 0;
    unsigned long v = (unsigned long)(value < 0 ? -value : value);
    if (value < 0) {
        *at++ = '-';
    }
    do {
        digits[n++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v);
    while (n) {
        *at++ = digits[--n];
    }
    return at;
}

/* "<name> <k> <status> <hex bytes of data>\n" */
static void report(const char *name, int k, int status, const void *data, size_t size)
{
    static const char hex[] = "0123456789abcdef";
    const unsigned char *bytes = data;
    char *at = append(line, name);
    size_t i;
    *at++ = ' ';
    at = append_number(at, k);
    *at++ = ' ';
    at = append_number(at, status);
    *at++ = ' ';
    for (i = 0; i < size; ++i) {
        *at++ = hex[bytes[i] >> 4];
        *at++ = hex[bytes[i] & 15u];
    }
    *at++ = '\n';
    *at = '\0';
    semihost_write(line);
}

static void report_count(const char *name, uint32_t ticks)
{
    char *at = append(append(line, "count "), name);
    *at++ = ' ';
    at = append_number(at, (long)ticks);
    *at++ = '\n';
    *at = '\0';
    semihost_write(line);
}

/* The calibration: functions of their own, so that no literal pool has to reach across them
 * (the call costs the same in both and drops out of the difference). */
__attribute__((noinline)) static void nops(void)
{
    __asm__ volatile(".rept " EXPAND_STRING(CALIBRATION) "\n\tnop\n\t.endr");
}

__attribute__((noinline)) static void twice_the_nops(void)
{
    __asm__ volatile(".rept " EXPAND_STRING(CALIBRATION) "\n\tnop\n\t.endr\n\t"
                     ".rept " EXPAND_STRING(CALIBRATION) "\n\tnop\n\t.endr");
}

static uint32_t now(void)
{
    return TIMER_VALUE; /* counts down */
}

/* The stack a call takes, callees (libm) included: paint STACK_PAINT bytes below the caller's
 * stack pointer, make the call, find the deepest word it changed. */
#define STACK_PAINT 8192u
#define STACK_MARK 0x5AC4F00Du

static inline __attribute__((always_inline)) uint32_t *stack_pointer(void)
{
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

#define MEASURE_STACK(name, call)                                          \
    do {                                                                   \
        uint32_t *top_ = stack_pointer(), *w_;                             \
        for (w_ = top_ - STACK_PAINT / 4u; w_ < top_; ++w_) {              \
            *w_ = STACK_MARK;                                              \
        }                                                                  \
        call;                                                              \
        for (w_ = top_ - STACK_PAINT / 4u; w_ < top_ && *w_ == STACK_MARK; ++w_) { \
        }                                                                  \
        report_count("stack " name, (uint32_t)((top_ - w_) * 4));          \
    } while (0)

#define COUNT(name, call)                          \
    do {                                           \
        uint32_t start_ = now();                   \
        int r_;                                    \
        for (r_ = 0; r_ < REPEAT; ++r_) {          \
            call;                                  \
        }                                          \
        report_count(name, start_ - now());        \
    } while (0)

int main(void)
{
    int k;
#if NFRAMES > 0
    int f;
#endif
    uint32_t start;

    DEFAULT_PARAMETERS(p);
    (void)PREPARE(p, &w); /* cannot fail: p and w are this file's */
    for (k = 0; k < NCASES; ++k) {
        report("M", k, MASS_MATRIX(&w, Q[k], out), out, NV * NV * sizeof(real));
        report("g", k, GRAVITY(&w, Q[k], out), out, NV * sizeof(real));
#ifdef CORIOLIS
        {
            int i, status = CORIOLIS(&w, Q[k], QD[k], c);
            status = status ? status : GRAVITY(&w, Q[k], out);
            for (i = 0; i < NV; ++i) {
                out[i] += c[i];
            }
            report("h", k, status, out, NV * sizeof(real));
        }
#endif
        report("ID", k, INVERSE_DYNAMICS(&w, Q[k], QD[k], QDD[k], FEXT[k], out), out, NV * sizeof(real));
        report("FD", k, FORWARD_DYNAMICS(&w, Q[k], QD[k], U[k], out), out, NV * sizeof(real));
#if NFRAMES > 0
        for (f = 0; f < NFRAMES; ++f) {
            int status = FRAME_POSE(&w, Q[k], f, rotation, out);
            report("R", k * NFRAMES + f, status, rotation, sizeof rotation);
            report("x", k * NFRAMES + f, status, out, 3 * sizeof(real));
            report("J", k * NFRAMES + f, FRAME_JACOBIAN(&w, Q[k], f, out), out, 6 * NV * sizeof(real));
        }
#endif
    }

    TIMER_RELOAD = 0xFFFFFFFFu;
    TIMER_VALUE = 0xFFFFFFFFu;
    TIMER_CTRL = 1u; /* enable, PCLK */
    start = now();
    nops();
    report_count("nop", start - now());
    start = now();
    twice_the_nops();
    report_count("nop2", start - now());
    MEASURE_STACK("prepare", PREPARE(p, &w));
    MEASURE_STACK("M", MASS_MATRIX(&w, Q[0], out));
    MEASURE_STACK("g", GRAVITY(&w, Q[0], out));
    MEASURE_STACK("ID", INVERSE_DYNAMICS(&w, Q[0], QD[0], QDD[0], FEXT[0], out));
    MEASURE_STACK("FD", FORWARD_DYNAMICS(&w, Q[0], QD[0], U[0], out));
#if NFRAMES > 0
    MEASURE_STACK("pose", FRAME_POSE(&w, Q[0], NFRAMES - 1, rotation, out));
    MEASURE_STACK("jacobian", FRAME_JACOBIAN(&w, Q[0], NFRAMES - 1, out));
#endif
    COUNT("empty", __asm__ volatile(""));
    COUNT("prepare", PREPARE(p, &w));
    COUNT("M", MASS_MATRIX(&w, Q[0], out));
    COUNT("g", GRAVITY(&w, Q[0], out));
    COUNT("ID", INVERSE_DYNAMICS(&w, Q[0], QD[0], QDD[0], FEXT[0], out));
    COUNT("FD", FORWARD_DYNAMICS(&w, Q[0], QD[0], U[0], out));
#if NFRAMES > 0
    COUNT("pose", FRAME_POSE(&w, Q[0], NFRAMES - 1, rotation, out));
    COUNT("jacobian", FRAME_JACOBIAN(&w, Q[0], NFRAMES - 1, out));
#endif
    return 0;
}
