/* gnss.c: the GNSS receiver, position and velocity fixes with white noise, inertial axes.

       r~_k = r_I(t_k) + sigma_r n_k[0:3],   v~_k = v_I(t_k) + sigma_v n_k[3:6],   n_k ~ N(0, I6)

   sigma_r = `gnss_pos_noise` (10 m), sigma_v = `gnss_vel_noise` (0.1 m/s) per axis, n_k row k
   of noise stream NOISE_GNSS (noise.c). While `gnss_outage` is true at a fix instant there is no
   fix: `gnss_valid` is false and the last fix is held (sensors.c). Faults do not touch the flag
   (a faulty receiver still claims a fix); the bias-jump fault adds `gnss_fault_bias` to each
   position axis, not to the velocity. */
#include "sensors.h"

int sens_gnss_init(Gnss *g, const ModelData *d, Report *r)
{
    if (sens_non_negative(r, d, V_gnss_pos_noise, &g->sigma_r) || sens_non_negative(r, d, V_gnss_vel_noise, &g->sigma_v))
        return 1;
    g->fault_bias = d->v[V_gnss_fault_bias];
    g->valid = 0;
    return 0;
}

void sens_gnss_measure(Gnss *g, uint32_t seed, int64_t k, int code, const double r_I[3], const double v_I[3])
{
    const double f = code == FAULT_NOISE_INCREASE ? g->noise_factor : 1.0;
    const double sr = g->sigma_r * f, sv = g->sigma_v * f;
    const double b = code == FAULT_BIAS_JUMP ? g->fault_bias : 0.0;
    double n[6];
    sens_noise_rows(seed, NOISE_GNSS, k, 1, 6, n);
    for (int i = 0; i < 3; i++) {
        g->r[i] = r_I[i] + sr * n[i] + b;
        g->v[i] = v_I[i] + sv * n[3 + i];
    }
}
