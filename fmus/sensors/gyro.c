/* gyro.c: the three-axis rate gyro, Carrara et al. (CONASAT) eqs. 6 and 24 (w~ = w + b + v)
   extended with the usual MEMS errors.

       w~_k = Q( sat( M w_BI_B(t_k) + b_k + sigma_w n_k ) ),   n_k ~ N(0, I3)
       sigma_w^2 = sigma_v^2 + N^2 / T            (white noise per sample + angle random walk)
       b_k = b_0 + sum_{j<k} K sqrt(T) m_j,   m_j ~ N(0, I3)     (rate random walk of the bias)

   b_0 = `gyro_bias_deg_h` (Carrara et al.: 50 deg/h per axis), sigma_v = `gyro_noise_deg_h`
   (Carrara et al.: 5 deg/h), N = `gyro_arw` (rad/sqrt(s)), K = `gyro_rrw` (rad/s/sqrt(s)),
   T = `gyro_period`. The ARW density N is the white rate noise of a gyro that averages the rate over
   T, hence N / sqrt(T) per sample. M = diag(1 + s) C_SB(delta) (sensor_errors.c), sat clips each
   axis to +-`gyro_range` (the analogue value, before the ADC), Q rounds to `gyro_quantum`. Body
   axes; the errors act in the sensor axes, which are the body axes by default. n_k is row k of
   noise stream NOISE_GYRO_WHITE, m_j row j of NOISE_GYRO_RRW (noise.c). */
#include <math.h>

#include "rotation.h"
#include "sensors.h"

int sens_gyro_init(Gyro *g, const ModelData *d, double period, Report *r)
{
    double sigma_v, arw, rrw;
    if (sens_non_negative(r, d, V_gyro_noise_deg_h, &sigma_v) || sens_non_negative(r, d, V_gyro_arw, &arw)
        || sens_non_negative(r, d, V_gyro_rrw, &rrw))
        return 1;
    sigma_v = sigma_v * DEG_H;
    g->sigma = sqrt(sigma_v * sigma_v + arw * arw / period);
    rot_scale(DEG_H, d->v + V_gyro_bias_deg_h, g->bias0);
    if (sens_positive(r, d, V_gyro_range, &g->range) || sens_non_negative(r, d, V_gyro_quantum, &g->quantum))
        return 1;
    for (int i = 0; i < 3; i++) g->fault_bias[i] = d->v[V_gyro_fault_bias + i];
    if (sens_measurement_matrix(r, d, V_gyro_scale_factor, V_gyro_misalignment, &g->has_matrix, g->M)) return 1;
    /* K = 0: the walk would add exact zeros, so it is left out (the same values) */
    g->has_walk = rrw > 0.0;
    g->walk_sigma = rrw * sqrt(period);
    g->walk_n = 0;
    for (int i = 0; i < 3; i++) g->walk_b[i] = g->bias0[i];
    return 0;
}

/* b_k: the walk summed on, one sample after the other, from where it was (k never decreases) */
static void walk_to(Gyro *g, uint32_t seed, int64_t k)
{
    for (; g->walk_n < k; g->walk_n++) {
        double m[3];
        sens_noise_rows(seed, NOISE_GYRO_RRW, g->walk_n, 1, 3, m);
        for (int i = 0; i < 3; i++) g->walk_b[i] = g->walk_b[i] + m[i] * g->walk_sigma;
    }
}

void sens_gyro_measure(Gyro *g, uint32_t seed, int64_t k, int code, const double w_BI_B[3])
{
    double w[3] = {w_BI_B[0], w_BI_B[1], w_BI_B[2]};
    if (g->has_matrix) rot_mv(g->M, w_BI_B, w);
    double b[3] = {g->bias0[0], g->bias0[1], g->bias0[2]};
    if (g->has_walk) {
        walk_to(g, seed, k);
        for (int i = 0; i < 3; i++) b[i] = g->walk_b[i];
    }
    if (code == FAULT_BIAS_JUMP) rot_add(b, g->fault_bias, b);
    const double s = code == FAULT_NOISE_INCREASE ? g->sigma * g->noise_factor : g->sigma;
    double n[3];
    sens_noise_rows(seed, NOISE_GYRO_WHITE, k, 1, 3, n);
    for (int i = 0; i < 3; i++) g->out[i] = sens_quantise(sens_clip(w[i] + b[i] + s * n[i], g->range), g->quantum);
}
