/* The wrapper's test model (tests/support/fmi_model/interface.py): x(t + h) = x(t) + h gain (u + offset). */
#include <math.h>
#include <string.h>

#include "model.h"

static void outputs(ModelData *d)
{
    for (int i = 0; i < 3; i++) d->v[V_x + i] = d->m.x[i];
    d->v[V_count] = (double)d->m.count;
    d->v[V_over] = d->m.over;
}

int model_init(ModelData *d, double t0, Report *r)
{
    (void)t0;
    if (!(d->v[V_gain] > 0.0)) return parameter_error(r, d, V_gain, "> 0 (1/s)");
    const double *K = d->v + V_K;
    int identity = K[0] == 1.0 && K[1] == 0.0 && K[2] == 0.0 && K[3] == 1.0;
    int zero = K[0] == 0.0 && K[1] == 0.0 && K[2] == 0.0 && K[3] == 0.0;
    if (!identity && !zero) return parameter_error(r, d, V_K, "the identity or zero");
    if (d->s[S_label][0] == 0) return parameter_error(r, d, V_label, "a non-empty text");
    memset(&d->m, 0, sizeof d->m);
    outputs(d);
    return 0;
}

int model_step(ModelData *d, double t, double h, Report *r)
{
    (void)t;
    const double *u = d->v + V_u;
    if (fabs(u[0]) > 1e6) return input_error(r, d, V_u, "within +-1e6 on each axis");
    if (d->v[V_bump] < 0.0) return input_error(r, d, V_bump, ">= 0");
    if (d->v[V_enabled] != 0.0 && d->v[V_hold] == 0.0)
        for (int i = 0; i < 3; i++) d->m.x[i] += h * d->v[V_gain] * (u[i] + d->v[V_offset + i]);
    d->m.count += 1 + (long)d->v[V_bump];
    int over = 0;
    for (int i = 0; i < 3; i++) over |= fabs(d->m.x[i]) > d->v[V_limit];
    if (over && !d->m.over) model_event(r, "x exceeds the limit %g at t = %g s", d->v[V_limit], t + h);
    d->m.over = over;
    outputs(d);
    return 0;
}
