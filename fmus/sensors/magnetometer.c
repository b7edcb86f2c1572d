/* magnetometer.c: the three-axis magnetometer, Carrara et al. (CONASAT) eq. 23
   (m = B + b_m + v_m) extended with scale factor, misalignment, quantisation and the
   magnetorquers' interference.

       m_k = Q( M B_B(t_k) + K m_cmd_B(t_k) + b_m + sigma_m n_k ),   n_k ~ N(0, I3)

   b_m = `mag_bias_nT` (Carrara et al.: (400, -300, 200) nT), sigma_m = `mag_noise_nT`
   (Carrara et al.: 100 nT),
   K = `mag_mtq_coupling` (T per A.m2, rows in sensor axes; default zero), M = diag(1 + s)
   C_SB(delta) (sensor_errors.c), Q rounds to `mag_quantum` (T). Body axes (the sensor axes by
   default); m_cmd_B is the flight software's last dipole command. n_k is row k of noise stream
   NOISE_MAG (noise.c). */
#include "rotation.h"
#include "sensors.h"

int sens_mag_init(Magnetometer *m, const ModelData *d, Report *r)
{
    if (sens_non_negative(r, d, V_mag_noise_nT, &m->sigma)) return 1;
    m->sigma = m->sigma * NT;
    rot_scale(NT, d->v + V_mag_bias_nT, m->bias);
    if (sens_non_negative(r, d, V_mag_quantum, &m->quantum)) return 1;
    for (int i = 0; i < 3; i++) m->fault_bias[i] = d->v[V_mag_fault_bias + i];
    if (sens_measurement_matrix(r, d, V_mag_scale_factor, V_mag_misalignment, &m->has_matrix, m->M)) return 1;
    m->has_coupling = 0;
    for (int i = 0; i < 9; i++) {
        m->K[i] = d->v[V_mag_mtq_coupling + i];
        if (m->K[i] != 0.0) m->has_coupling = 1;
    }
    return 0;
}

void sens_mag_measure(Magnetometer *m, uint32_t seed, int64_t k, int code, const double B_B[3],
                      const double m_cmd_B[3])
{
    double x[3] = {B_B[0], B_B[1], B_B[2]};
    if (m->has_matrix) rot_mv(m->M, B_B, x);
    if (m->has_coupling) {
        double c[3];
        rot_mv(m->K, m_cmd_B, c);
        rot_add(x, c, x);
    }
    double b[3] = {m->bias[0], m->bias[1], m->bias[2]};
    if (code == FAULT_BIAS_JUMP) rot_add(b, m->fault_bias, b);
    const double s = code == FAULT_NOISE_INCREASE ? m->sigma * m->noise_factor : m->sigma;
    double n[3];
    sens_noise_rows(seed, NOISE_MAG, k, 1, 3, n);
    for (int i = 0; i < 3; i++) m->out[i] = sens_quantise(x[i] + b[i] + s * n[i], m->quantum);
}
