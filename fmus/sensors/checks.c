/* checks.c: the parameter checks every sensor uses. Each names the FMI variable, its value and
   the valid range (model.h's parameter_error), worded as the reference's checks.py; the
   wrapper has already refused non-finite Reals. */
#include <math.h>

#include "rotation.h"
#include "sensors.h"

/* *x = the scalar parameter v, which must be > 0 */
int sens_positive(Report *r, const ModelData *d, int v, double *x)
{
    *x = d->v[v];
    if (!(*x > 0.0)) return parameter_error(r, d, v, "> 0");
    return 0;
}

/* *x = the scalar parameter v, which must be >= 0 */
int sens_non_negative(Report *r, const ModelData *d, int v, double *x)
{
    *x = d->v[v];
    if (!(*x >= 0.0)) return parameter_error(r, d, v, ">= 0");
    return 0;
}

/* a unit vector within UNIT_TOL: | |n| - 1 | <= 1e-6 */
int sens_unit_norm_ok(const double n[3])
{
    return !(fabs(rot_norm(n) - 1.0) > UNIT_TOL);
}
