/* sun_sensors.c: six coarse sun sensors (photocells), one per face, with the multiplicative
   noise of Carrara et al. (CONASAT) eq. 21 (s_i = u_i (1 + tau_i)) applied to each cell's current:

       c_j = n_j . s_B(t_k)                           (cosine of the sun's incidence angle)
       I_j = c_j a (1 + tau_j)   if c_j > 0 and c_j >= cos(fov),   else 0
       I_j = max(0, I_j)                               (a cell gives no negative current)

   n_j = row j of `css_normals_B` (unit, body axes; default +x, -x, +y, -y, +z, -z), a =
   `illumination` (1 sunlight, 0 umbra, the visible fraction of the solar disc in penumbra),
   fov = `css_fov_deg` (the half angle beyond which the housing shades the cell; above 90 deg
   the cosine law's own zero is the limit), tau_j = sigma_tau n_k[j] with n_k row k of noise
   stream NOISE_CSS, sigma_tau = `css_noise`. I_j = 1 means the full sun on the normal.
   Carrara et al. print sigma_tau as "0.5 deg/h", which is no unit for a relative noise: sigma_tau = 0.01 is
   used instead (README: it gives at most 0.47 deg RMS error in the sun vector of eq. 22, the
   paper's "0.5 deg"). Turning the currents into a sun vector (eq. 22) is the flight software's
   job. */
#include <math.h>

#include "sensors.h"

int sens_css_init(SunSensors *c, const ModelData *d, Report *r)
{
    for (int j = 0; j < N_CSS; j++) {
        const double *n = d->v + V_css_normals_B + 3 * j;
        if (!sens_unit_norm_ok(n)) {
            char x[3][NUM_TEXT];
            return model_error(r, "parameter css_normals_B[%d,:] = (%s, %s, %s) is invalid: valid range is a unit "
                               "vector (| |n| - 1 | <= %g)", j + 1, fmt_g9(x[0], n[0]), fmt_g9(x[1], n[1]),
                               fmt_g9(x[2], n[2]), UNIT_TOL);
        }
        for (int i = 0; i < 3; i++) c->normals[3 * j + i] = n[i];
    }
    if (sens_non_negative(r, d, V_css_noise, &c->sigma)) return 1;
    const double fov = d->v[V_css_fov_deg];
    if (!(0.0 < fov && fov <= 180.0)) return parameter_error(r, d, V_css_fov_deg, "(0, 180] deg");
    c->cos_fov = cos(fov * (ROT_PI / 180.0));   /* math.radians */
    c->fault_bias = d->v[V_css_fault_bias];
    return 0;
}

void sens_css_measure(SunSensors *c, uint32_t seed, int64_t k, int code, const double sun_B[3],
                      double illumination)
{
    const double s = code == FAULT_NOISE_INCREASE ? c->sigma * c->noise_factor : c->sigma;
    double n[N_CSS];
    sens_noise_rows(seed, NOISE_CSS, k, 1, N_CSS, n);
    for (int j = 0; j < N_CSS; j++) {
        const double *nj = c->normals + 3 * j;
        const double cj = nj[0] * sun_B[0] + nj[1] * sun_B[1] + nj[2] * sun_B[2];
        double i = (cj > 0.0 && cj >= c->cos_fov) ? cj * illumination * (1.0 + s * n[j]) : 0.0;
        if (code == FAULT_BIAS_JUMP) i = i + c->fault_bias;
        c->out[j] = i > 0.0 ? i : 0.0;
    }
}
