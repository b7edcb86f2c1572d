/* star_tracker.c: the star tracker (fitted when `st_on`), the true attitude turned by a small
   random rotation.

       theta_k = sigma_c (n1 e1 + n2 e2) + sigma_a n3 e3,   (n1, n2, n3) = n_k ~ N(0, I3)
       q~_k = dq(theta_k) (x) q_BI(t_k),   dq(theta) = (sin(|theta|/2) theta/|theta|, cos(|theta|/2))

   e3 = `st_boresight_B`, (e1, e2, e3) a right-handed orthonormal body triad, sigma_c =
   `st_noise_cross_arcsec` (20"), sigma_a = `st_noise_about_arcsec` (200"), n_k row k of noise
   stream NOISE_ST (noise.c). Quaternions scalar last, (x) the product of fmus/common/rotation.h
   ordered like matrices, so C(q~) = C(dq) C(q_BI): the measured body frame is the true one
   turned by the rotation vector theta (body axes), and q~ (x) q_BI^-1 = dq. `st_valid` is true
   whenever the tracker is fitted (faults do not touch it). The bias-jump fault adds the
   rotation vector (b, b, b) body axes, b = `st_fault_bias`; the zero fault outputs the identity
   quaternion (zero rotation), so the output stays a unit quaternion. */
#include <math.h>

#include "rotation.h"
#include "sensors.h"

/* rows e1, e2, e3 of a right-handed orthonormal triad about the unit e3: e1 across e3 from the
   body axis least aligned with it (the first of equally aligned ones) */
void sens_boresight_triad(const double e3[3], double triad[9])
{
    int axis = 0;
    for (int i = 1; i < 3; i++)
        if (fabs(e3[i]) < fabs(e3[axis])) axis = i;
    const double a[3] = {axis == 0 ? 1.0 : 0.0, axis == 1 ? 1.0 : 0.0, axis == 2 ? 1.0 : 0.0};
    double c[3];
    rot_cross(e3, a, c);
    rot_unit(c, triad);
    rot_cross(e3, triad, triad + 3);
    for (int i = 0; i < 3; i++) triad[6 + i] = e3[i];
}

int sens_st_init(StarTracker *s, const ModelData *d, Report *r)
{
    s->on = d->v[V_st_on] != 0.0;
    const double *bs = d->v + V_st_boresight_B;
    if (!sens_unit_norm_ok(bs))
        return parameter_error(r, d, V_st_boresight_B, "a unit vector (| |n| - 1 | <= %g)", UNIT_TOL);
    double e3[3];
    rot_unit(bs, e3);
    sens_boresight_triad(e3, s->triad);
    if (sens_non_negative(r, d, V_st_noise_cross_arcsec, &s->sigma_cross)
        || sens_non_negative(r, d, V_st_noise_about_arcsec, &s->sigma_about))
        return 1;
    s->sigma_cross = s->sigma_cross * ARCSEC;
    s->sigma_about = s->sigma_about * ARCSEC;
    s->fault_bias = d->v[V_st_fault_bias];
    return 0;
}

void sens_st_measure(StarTracker *s, uint32_t seed, int64_t k, int code, const double q_BI[4])
{
    const double f = code == FAULT_NOISE_INCREASE ? s->noise_factor : 1.0;
    double n[3];
    sens_noise_rows(seed, NOISE_ST, k, 1, 3, n);
    const double a = s->sigma_cross * f * n[0], b = s->sigma_cross * f * n[1], c = s->sigma_about * f * n[2];
    const double *e1 = s->triad, *e2 = s->triad + 3, *e3 = s->triad + 6;
    double th[3];
    for (int i = 0; i < 3; i++) th[i] = a * e1[i] + b * e2[i] + c * e3[i];
    if (code == FAULT_BIAS_JUMP)
        for (int i = 0; i < 3; i++) th[i] = th[i] + s->fault_bias;
    const double angle = rot_norm(th);
    double dq[4] = {0.0, 0.0, 0.0, 1.0};
    if (angle > 0.0) rot_quat_from_axis_angle(th, angle, dq);
    rot_qmul(dq, q_BI, s->out);
}
