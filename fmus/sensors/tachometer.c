/* tachometer.c: the wheel tachometers, w~_j,k = Q( w_wheel_j(t_k) + sigma n_k[j] ), n_k ~ N(0, I4),
   for all MAX_WHEELS channels (an unused channel reads noise about zero). sigma = `tach_noise`,
   Q rounds to `tach_quantum`, n_k is row k of noise stream NOISE_TACH (noise.c); the bias-jump
   fault adds `tach_fault_bias` to every channel. */
#include "sensors.h"

int sens_tach_init(Tachometers *t, const ModelData *d, Report *r)
{
    if (sens_non_negative(r, d, V_tach_noise, &t->sigma) || sens_non_negative(r, d, V_tach_quantum, &t->quantum))
        return 1;
    t->fault_bias = d->v[V_tach_fault_bias];
    return 0;
}

void sens_tach_measure(Tachometers *t, uint32_t seed, int64_t k, int code, const double w_wheel[MAX_WHEELS])
{
    const double s = code == FAULT_NOISE_INCREASE ? t->sigma * t->noise_factor : t->sigma;
    const double b = code == FAULT_BIAS_JUMP ? t->fault_bias : 0.0;
    double n[MAX_WHEELS];
    sens_noise_rows(seed, NOISE_TACH, k, 1, MAX_WHEELS, n);
    for (int j = 0; j < MAX_WHEELS; j++) t->out[j] = sens_quantise(w_wheel[j] + s * n[j] + b, t->quantum);
}
