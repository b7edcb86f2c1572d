/* The master's loop in C (orchestration/engine/loop.py): the same sweep as Master.run in Python, over
   each instance's own FMI 2.0 functions (through fmpy's handle on the FMU's binary) or, for
   engine "inprocess", the model core's adcs_* functions of the same signatures. Between the
   calls it does only what the Python loop does: gather a consumer's inputs from the buses, copy
   the recorded columns into a row, time the calls.

   Per step n, at t = t0 + n h (Gauss-Seidel): every component but the last whose multiple m
   divides n steps by min(m, n_steps - n) h (its inputs set from the buses, doStep, its outputs
   read onto the buses); the row for t is taken (the record-only outputs read first); the last
   component steps. Jacobi: the row, then every component's inputs, every doStep, every output.
   The run stops at n_end, before a step whose row finds no room (LOOP_ROWS_FULL: the rows go to
   the recorder and the run goes on), or at the first call that returns more than fmi2Warning
   (LOOP_FAILED, with the component, the call and its status). */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <string.h>
#include <time.h>

#define EXPORT __attribute__((visibility("default")))
#define MAX_COMP 8
#define WARNING 1

typedef int (*xfer_fn)(void *c, const unsigned *vr, size_t n, void *values);
typedef int (*step4_fn)(void *c, double t, double h, int no_set_fmu_state_prior);
typedef int (*step3_fn)(void *c, double t, double h);

/* one get or set call: n values at ptr (a slice of a bus, or for a gathered set an array that
   idx fills from the bus first). call: the FMI name's index, for the error message */
typedef struct {
    xfer_fn fn;
    const unsigned *vr;
    int64_t n;
    void *ptr;
    const int64_t *idx;
    const void *bus;
    int64_t is_int, call;
} xfer_t;

typedef struct {
    void *c;
    step4_fn step4;              /* fmi2DoStep, or NULL */
    step3_fn step3;              /* adcs_do_step, when step4 is NULL */
    int64_t multiple;
    xfer_t *sets, *gets, *rec_gets;
    int64_t n_sets, n_gets, n_rec_gets;
    double step_s, exchange_s;   /* wall time in doStep, in get/set */
} comp_t;

typedef struct {
    comp_t comp[MAX_COMP];       /* in sweep order */
    int64_t n_comp, jacobi, n_steps;
    double t0, h;
    int64_t n;                   /* the next step */
    int64_t every, n_rec;        /* a row every `every` steps (0: none) of n_rec columns */
    const int64_t *rec_idx, *rec_is_int;
    const double *real_bus;
    const int32_t *int_bus;
    double *rows;
    int64_t *row_step, n_rows, max_rows;
    int64_t fail_comp, fail_call, fail_status;
    double clock;                /* when the last timed call ended */
} loop_t;

enum { LOOP_DONE = 0, LOOP_ROWS_FULL = 1, LOOP_FAILED = 2 };
enum { CALL_DO_STEP = 100 };

EXPORT int64_t loop_size(void) { return (int64_t)sizeof(loop_t); }
EXPORT int64_t comp_size(void) { return (int64_t)sizeof(comp_t); }
EXPORT int64_t xfer_size(void) { return (int64_t)sizeof(xfer_t); }
EXPORT int loop_run(loop_t *L, int64_t n_end);

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int fail(loop_t *L, int64_t k, int64_t call, int status)
{
    L->fail_comp = k;
    L->fail_call = call;
    L->fail_status = status;
    return LOOP_FAILED;
}

static int transfer(loop_t *L, int64_t k, xfer_t *x, int64_t n_x)
{
    comp_t *c = &L->comp[k];
    for (int64_t i = 0; i < n_x; i++, x++) {
        if (x->idx) {
            if (x->is_int)
                for (int64_t j = 0; j < x->n; j++) ((int32_t *)x->ptr)[j] = ((const int32_t *)x->bus)[x->idx[j]];
            else
                for (int64_t j = 0; j < x->n; j++) ((double *)x->ptr)[j] = ((const double *)x->bus)[x->idx[j]];
        }
        int s = x->fn(c->c, x->vr, (size_t)x->n, x->ptr);
        if (s > WARNING) return fail(L, k, x->call, s);
    }
    return LOOP_DONE;
}

/* The wall time since the last timed call ended: one clock reading per call, the loop's own
   few instructions between two calls counted with the second */
static double lap(loop_t *L)
{
    const double t = now(), d = t - L->clock;
    L->clock = t;
    return d;
}

static int exchange(loop_t *L, int64_t k, xfer_t *x, int64_t n_x)
{
    int rc = transfer(L, k, x, n_x);
    L->comp[k].exchange_s += lap(L);
    return rc;
}

static int do_step(loop_t *L, int64_t k, double t, double H)
{
    comp_t *c = &L->comp[k];
    int s = c->step4 ? c->step4(c->c, t, H, 1) : c->step3(c->c, t, H);
    c->step_s += lap(L);
    return s > WARNING ? fail(L, k, CALL_DO_STEP, s) : LOOP_DONE;
}

static int step(loop_t *L, int64_t k, double t, double H)
{
    comp_t *c = &L->comp[k];
    int rc = exchange(L, k, c->sets, c->n_sets);
    if (!rc) rc = do_step(L, k, t, H);
    if (!rc) rc = exchange(L, k, c->gets, c->n_gets);
    return rc;
}

static int record(loop_t *L, int64_t n)
{
    for (int64_t k = 0; k < L->n_comp; k++) {
        int rc = exchange(L, k, L->comp[k].rec_gets, L->comp[k].n_rec_gets);
        if (rc) return rc;
    }
    double *row = L->rows + L->n_rows * L->n_rec;
    for (int64_t j = 0; j < L->n_rec; j++)
        row[j] = L->rec_is_int[j] ? (double)L->int_bus[L->rec_idx[j]] : L->real_bus[L->rec_idx[j]];
    L->row_step[L->n_rows++] = n;
    return LOOP_DONE;
}

int loop_run(loop_t *L, int64_t n_end)
{
    const int64_t last = L->n_comp - 1;
    L->clock = now();
    for (; L->n < n_end; L->n++) {
        const int64_t n = L->n;
        const double t = L->t0 + (double)n * L->h;
        const int rows = L->every && n % L->every == 0;
        if (rows && L->n_rows == L->max_rows) return LOOP_ROWS_FULL;
        int rc = LOOP_DONE;
        if (L->jacobi) {
            if (rows) rc = record(L, n);
            for (int64_t k = 0; !rc && k <= last; k++) rc = exchange(L, k, L->comp[k].sets, L->comp[k].n_sets);
            for (int64_t k = 0; !rc && k <= last; k++) rc = do_step(L, k, t, L->h);
            for (int64_t k = 0; !rc && k <= last; k++) rc = exchange(L, k, L->comp[k].gets, L->comp[k].n_gets);
        } else {
            for (int64_t k = 0; !rc && k <= last; k++) {
                if (k == last && rows) rc = record(L, n);
                const int64_t m = L->comp[k].multiple;
                if (!rc && n % m == 0) rc = step(L, k, t, (double)(m < L->n_steps - n ? m : L->n_steps - n) * L->h);
            }
        }
        if (rc) return rc;
    }
    return LOOP_DONE;
}
