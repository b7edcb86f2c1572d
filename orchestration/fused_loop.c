/* The in-process engine's loop in C (orchestration/fused.py): the master's Gauss-Seidel sweep
   over the models' compiled steps, with no Python between them.

   Each component is a compiled step `int step(ctx, t, h, in, out)` (plant_fused_step,
   sens_fused_step, fsw_step): its input scalars in[] and output scalars out[] in its
   interface's order, as doubles. Per step n, at t = t0 + n h, in the master's order: for each
   component of the sweep, its linked inputs are copied from their producers' outputs, then
   it steps; the recorded row is taken before the last component steps (master.py). A step
   that returns non-zero stops the run with the component's code (fused.py resolves it in
   Python and calls again: the step resumes where it stopped), and so do non-finite inputs
   (the Python step raises the FMU's own error) and non-finite outputs. */
#include <math.h>
#include <stdint.h>

#define EXPORT __attribute__((visibility("default")))
#define MAX_COMP 8

typedef int (*step_fn)(void *ctx, double t, double h, const double *in, double *out);

typedef struct {
    step_fn step;
    void *ctx;
    double *in, *out;
    int64_t n_in, n_out, n_links;
    const int64_t *link_dst;          /* input index of each link */
    const double *const *link_src;    /* the producer's output scalar of each link */
} comp_t;

typedef struct {
    comp_t comp[MAX_COMP];            /* in sweep order */
    int64_t n_comp;
    double t0, h;
    int64_t n, pos;                   /* next step, and the place in its sweep (see fused_run) */
    int64_t every, n_rec;             /* a row every `every` steps (0: none) of n_rec scalars */
    const double *const *rec_src;
    double *rows;                     /* row-major, max_rows of them */
    int64_t *row_step;                /* each row's step n */
    int64_t n_rows, max_rows;
    int64_t rc;                       /* the code of the component the run stopped on */
} loop_t;

enum { RUN_DONE = 0, RUN_COMPONENT = 1, RUN_BAD_INPUT = 2, RUN_BAD_OUTPUT = 3, RUN_ROWS_FULL = 4 };

EXPORT int64_t fused_loop_size(void) { return (int64_t)sizeof(loop_t); }
EXPORT int64_t fused_comp_size(void) { return (int64_t)sizeof(comp_t); }
EXPORT int fused_run(loop_t *L, int64_t n_end);

static int all_finite(const double *x, int64_t n) {
    for (int64_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* Steps up to n_end. The sweep's places: pos 0 .. n_comp - 2 the components before the last,
   pos n_comp - 1 the row, pos n_comp the last component. Returns RUN_DONE at n_end, or stops
   at the component at `pos`: RUN_COMPONENT (its step's code in rc), RUN_BAD_INPUT (before its
   step), RUN_BAD_OUTPUT (after it); RUN_ROWS_FULL before a row that has no room. */
int fused_run(loop_t *L, int64_t n_end) {
    const int64_t last = L->n_comp;
    while (L->n < n_end) {
        const int64_t n = L->n;
        const double t = L->t0 + (double)n * L->h;
        for (; L->pos <= last; L->pos++) {
            if (L->pos == last - 1) {
                if (L->every && n % L->every == 0) {
                    if (L->n_rows == L->max_rows) return RUN_ROWS_FULL;
                    double *row = L->rows + L->n_rows * L->n_rec;
                    for (int64_t k = 0; k < L->n_rec; k++) row[k] = *L->rec_src[k];
                    L->row_step[L->n_rows++] = n;
                }
                continue;
            }
            comp_t *c = &L->comp[L->pos < last - 1 ? L->pos : last - 1];
            for (int64_t k = 0; k < c->n_links; k++) c->in[c->link_dst[k]] = *c->link_src[k];
            if (!all_finite(c->in, c->n_in)) return RUN_BAD_INPUT;
            const int rc = c->step(c->ctx, t, L->h, c->in, c->out);
            if (rc) {
                L->rc = rc;
                return RUN_COMPONENT;
            }
            if (!all_finite(c->out, c->n_out)) return RUN_BAD_OUTPUT;
        }
        L->pos = 0;
        L->n = n + 1;
    }
    return RUN_DONE;
}

/* The step of a component without a compiled one: every step is handed to Python, which
   runs the FMU adapter's own doStep (fused.py). */
EXPORT int fused_python_step(void *ctx, double t, double h, const double *in, double *out);

int fused_python_step(void *ctx, double t, double h, const double *in, double *out) {
    (void)ctx, (void)t, (void)h, (void)in, (void)out;
    return 1;
}
