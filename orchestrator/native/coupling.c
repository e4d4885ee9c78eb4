/* The master's coupling loop in C (orchestrator/coupling.py builds, loads and feeds it).
 *
 * Why: with both FMUs native, most of the master's step was ctypes' cost per C call (~0.9 us each, six
 * transfers and two doSteps a step), not the work. This runs a segment of communication steps n0..n1
 * with no Python in between, making exactly the calls orchestrator/master.py Stepper.step makes, in the
 * same order, and recording as run_instances does:
 *   Gauss-Seidel: controller copies + sets, doStep, gets; plant copies + sets, doStep, gets.
 *   Jacobi:       both copies + sets, controller doStep, plant doStep, both gets.
 * then the output block into row n + 1 of the records. t_n = n * h (never t += h). The element copies
 * convert as ctypes' `to[j] = frm[i]` does (within Real, Integer, Boolean; coupling.py sends no other).
 * A status above Warning stops the segment and says which call failed; a Warning is ignored, as the
 * Python loop ignores it. Times: the clock read where Stepper.step reads perf_counter (CLOCK_MONOTONIC).
 * Plain C99 and the FMI calling conventions, no FMI headers: the function pointers come from Python. */

#define _POSIX_C_SOURCE 199309L   /* clock_gettime under -std=c99 */

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

enum { F64, F32, BOOL8, I8, U8, I16, U16, I32, U32, I64, U64 };   /* coupling.py's _FLOAT, _BOOL, _INTEGER */
enum { CALL_SET, CALL_DO_STEP, CALL_GET };                      /* coupling.py's _CALL_KINDS */
#define WARNING 1                                               /* fmi2Warning = fmi3Warning */

typedef struct {            /* one Get or Set of one FMI type: Transfer's call */
    void *function;
    void *component;
    const void *vrs;
    size_t n;
    void *values;
} transfer_call;

typedef struct {            /* _Side.write_inputs' to[j] = frm[i] */
    void *to;
    const void *from;
    int32_t to_kind, from_kind;
} element_copy;

typedef struct {            /* one FMU: _Side and its FmuInstance */
    int32_t fmi3;
    int32_t n_copies, n_sets, n_gets;
    void *do_step;
    void *component;
    const element_copy *copies;
    const transfer_call *sets;
    const transfer_call *gets;
    double busy;            /* s inside doStep, accumulated (_Side.busy) */
    double time;            /* FmuInstance.time as do_step leaves it */
} side;

typedef struct {
    side ctrl, plant;
    int32_t jacobi;
    double h;
    double budget;          /* s of wall time: the segment returns after the step that passes it */
    const void *block;      /* the output block (_Outputs) */
    size_t row_bytes;
    unsigned char *records; /* (steps + 1) rows of row_bytes */
    double io;              /* s in the copies, gets and sets, accumulated (Stepper.io_time) */
    int64_t failed_step;    /* on failure: the step, the side (0 controller, 1 plant), the call, its status */
    int32_t failed_side, failed_call, failed_index, failed_status;
} coupling;

typedef int (*fmi2_transfer)(void *, const void *, size_t, void *);
typedef int (*fmi3_transfer)(void *, const void *, size_t, void *, size_t);
typedef int (*fmi2_do_step)(void *, double, double, int);
typedef int (*fmi3_do_step)(void *, double, double, bool, bool *, bool *, bool *, double *);

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int is_float(int kind) { return kind == F64 || kind == F32; }

/* An integer (or Boolean) value as ctypes reads it into a Python int, as 64 bits (two's complement). */
static uint64_t read_integer(const void *p, int kind)
{
    switch (kind) {
    case BOOL8: return *(const unsigned char *)p != 0;
    case I8: return (uint64_t)(int64_t)*(const int8_t *)p;
    case U8: return *(const uint8_t *)p;
    case I16: return (uint64_t)(int64_t)*(const int16_t *)p;
    case U16: return *(const uint16_t *)p;
    case I32: return (uint64_t)(int64_t)*(const int32_t *)p;
    case U32: return *(const uint32_t *)p;
    case I64: return (uint64_t)*(const int64_t *)p;
    default: return *(const uint64_t *)p;
    }
}

/* ctypes stores a Python int into an integer field masked to its width, and a Boolean as its truth. */
static void write_integer(void *p, int kind, uint64_t v)
{
    switch (kind) {
    case BOOL8: *(bool *)p = v != 0; break;
    case I8: case U8: { uint8_t x = (uint8_t)v; memcpy(p, &x, 1); break; }
    case I16: case U16: { uint16_t x = (uint16_t)v; memcpy(p, &x, 2); break; }
    case I32: case U32: { uint32_t x = (uint32_t)v; memcpy(p, &x, 4); break; }
    default: memcpy(p, &v, 8); break;
    }
}

static void copy_element(const element_copy *c)
{
    if (is_float(c->from_kind)) {   /* Real to Real: through a Python float, a double */
        double v = c->from_kind == F64 ? *(const double *)c->from : (double)*(const float *)c->from;
        if (c->to_kind == F64)
            *(double *)c->to = v;
        else
            *(float *)c->to = (float)v;
    } else {
        write_integer(c->to, c->to_kind, read_integer(c->from, c->from_kind));
    }
}

/* The element copies of one _Side.write_inputs (exported: the tests compare it with ctypes' assignment). */
void coupling_copy(const element_copy *copies, int32_t n)
{
    for (int32_t k = 0; k < n; k++)
        copy_element(&copies[k]);
}

static int transfer(int fmi3, const transfer_call *call)
{
    if (fmi3)   /* nValues = nValueReferences: scalars */
        return ((fmi3_transfer)call->function)(call->component, call->vrs, call->n, call->values, call->n);
    return ((fmi2_transfer)call->function)(call->component, call->vrs, call->n, call->values);
}

static int fail(coupling *c, int64_t n, const side *s, int call, int index, int status)
{
    c->failed_step = n;
    c->failed_side = s == &c->plant;
    c->failed_call = call;
    c->failed_index = index;
    c->failed_status = status;
    return -1;
}

/* _Side.write_inputs: the copies, then one Set per type. 0, or -1 with the failure noted. */
static int write_inputs(coupling *c, side *s, int64_t n)
{
    coupling_copy(s->copies, s->n_copies);
    for (int32_t k = 0; k < s->n_sets; k++) {
        int status = transfer(s->fmi3, &s->sets[k]);
        if (status > WARNING)
            return fail(c, n, s, CALL_SET, k, status);
    }
    return 0;
}

static int read_outputs(coupling *c, side *s, int64_t n)
{
    for (int32_t k = 0; k < s->n_gets; k++) {
        int status = transfer(s->fmi3, &s->gets[k]);
        if (status > WARNING)
            return fail(c, n, s, CALL_GET, k, status);
    }
    return 0;
}

/* FmuInstance.do_step: the instance's time becomes t + h, or t when the step fails. */
static int do_step(coupling *c, side *s, int64_t n, double t)
{
    int status;
    if (s->fmi3) {
        bool event = false, terminate = false, early = false;   /* no event mode, no early return */
        double last = 0.0;
        status = ((fmi3_do_step)s->do_step)(s->component, t, c->h, true, &event, &terminate, &early, &last);
    } else {
        status = ((fmi2_do_step)s->do_step)(s->component, t, c->h, 1);
    }
    if (status > WARNING) {
        s->time = t;
        return fail(c, n, s, CALL_DO_STEP, 0, status);
    }
    s->time = t + c->h;
    return 0;
}

/* Steps n0 .. n1 - 1, fewer if the budget of wall time runs out first (at least one). Returns the
 * communication points reached (the next n), or -1 on a failed call (failed_* say which). */
int64_t coupling_run(coupling *c, int64_t n0, int64_t n1)
{
    side *ctrl = &c->ctrl, *plant = &c->plant;
    double start = now();
    for (int64_t n = n0; n < n1; n++) {
        double t = (double)n * c->h, t0, t1, t2, t3, t5;
        if (!c->jacobi) {
            double t4;
            t0 = now();
            if (write_inputs(c, ctrl, n)) return -1;      /* the plant's outputs at t */
            t1 = now();
            if (do_step(c, ctrl, n, t)) return -1;
            t2 = now();
            if (read_outputs(c, ctrl, n)) return -1;
            if (write_inputs(c, plant, n)) return -1;     /* the orders computed from the sample at t */
            t3 = now();
            if (do_step(c, plant, n, t)) return -1;
            t4 = now();
            if (read_outputs(c, plant, n)) return -1;
            t5 = now();
            ctrl->busy += t2 - t1;
            plant->busy += t4 - t3;
            c->io += (t1 - t0) + (t3 - t2) + (t5 - t4);
        } else {
            t0 = now();
            if (write_inputs(c, ctrl, n)) return -1;      /* both from the values at t */
            if (write_inputs(c, plant, n)) return -1;
            t1 = now();
            if (do_step(c, ctrl, n, t)) return -1;
            t2 = now();
            if (do_step(c, plant, n, t)) return -1;
            t3 = now();
            if (read_outputs(c, ctrl, n)) return -1;
            if (read_outputs(c, plant, n)) return -1;
            t5 = now();
            ctrl->busy += t2 - t1;
            plant->busy += t3 - t2;
            c->io += (t1 - t0) + (t5 - t3);
        }
        memcpy(c->records + (size_t)(n + 1) * c->row_bytes, c->block, c->row_bytes);
        if (t5 - start >= c->budget)
            return n + 1;
    }
    return n1;
}
