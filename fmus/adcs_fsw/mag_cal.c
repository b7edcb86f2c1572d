/* mag_cal.c: attitude-independent magnetometer-bias estimation, TWOSTEP (Alonso & Shuster,
   J. Astronaut. Sci. 50(4), 2002), kept sequential by its sufficient statistics, with a
   Gaussian prior on the bias.

   Measurement (body axes): B_k = C H_k + b + eps_k, H_k the onboard model field (any frame:
   only |H_k| enters), b the constant bias, eps_k the noise. Since |B_k - b - eps_k| = |H_k|,

       z_k = |B_k|^2 - |H_k|^2 = 2 B_k . b - |b|^2 + v_k,   v_k = 2 (C H_k) . eps_k + |eps_k|^2,

   with mean mu = 3 sigma_m^2 and variance sigma_k^2 = 4 |H_k|^2 sigma_e^2 + 6 sigma_m^4 for
   isotropic eps of sigma_m per axis (|eps|^2 / sigma_m^2 is chi-square with 3 dof).
   sigma_e^2 = sigma_m^2 + sigma_c^2 adds the onboard model's error as an equivalent white noise
   (the caller's). With y_k = z_k - mu and the weights w_k = 1 / sigma_k^2, the cost

       J(b) = sum_k w_k (y_k - 2 B_k . b + |b|^2)^2 + |b|^2 / sigma_0^2

   (prior b ~ N(0, sigma_0^2 I)) depends on the data only through the sums
   S_w = sum w, S_y = sum w y, S_B = sum w B, S_yB = sum w y B, S_BB = sum w B B^T.

   Step 1, the centred estimate: the weighted means remove the |b|^2 term, leaving
   F~ b = 2 (S_yB - S_y S_B / S_w) with F~ = 4 (S_BB - S_B S_B^T / S_w) + I / sigma_0^2.
   Step 2, Gauss-Newton on the whole J from there: with r_k = y_k - 2 B_k . b + |b|^2,
       g = -2 (sum w r B - b sum w r) + b / sigma_0^2,
       sum w r B = S_yB - 2 S_BB b + |b|^2 S_B,   sum w r = S_y - 2 S_B . b + |b|^2 S_w,
       F = 4 (S_BB - S_B b^T - b S_B^T + S_w b b^T) + I / sigma_0^2,    b <- b - F^-1 g,
   until the step is below 1e-4 of its own standard deviation (step^T F step < 1e-8); the
   estimate's covariance is F^-1 (the Fisher information's inverse at the estimate). */
#include "rotation.h"
#include "state.h"

#define GN_MAX_ITER 10
#define GN_TOL 1e-8

void fsw_magcal_init(FswMagCal *c, double sigma_m, double sigma_c, double sigma_0)
{
    c->sw = c->sy = 0.0;
    for (int i = 0; i < 3; i++) c->sB[i] = c->syB[i] = c->b[i] = 0.0;
    for (int i = 0; i < 9; i++) c->sBB[i] = c->P[i] = 0.0;
    c->var_m = sigma_m * sigma_m;
    c->var_e = c->var_m + sigma_c * sigma_c;
    c->info0 = 1.0 / (sigma_0 * sigma_0);
    c->P[0] = c->P[4] = c->P[8] = sigma_0 * sigma_0;
    c->n = 0;
}

/* one sample: the measured field B (T, body axes) and the model's magnitude |H| (T) */
void fsw_magcal_add(FswMagCal *c, const double B[3], double H_norm)
{
    const double H2 = H_norm * H_norm;
    const double w = 1.0 / (4.0 * H2 * c->var_e + 6.0 * c->var_m * c->var_m);
    const double y = rot_dot(B, B) - H2 - 3.0 * c->var_m;
    c->sw += w;
    c->sy += w * y;
    for (int i = 0; i < 3; i++) {
        c->sB[i] += w * B[i];
        c->syB[i] += w * y * B[i];
        for (int j = 0; j < 3; j++) c->sBB[3 * i + j] += w * B[i] * B[j];
    }
    c->n++;
}

/* F = 4 (S_BB - S_B b^T - b S_B^T + S_w b b^T) + I / sigma_0^2 */
static void fisher(const FswMagCal *c, const double b[3], double F[9])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            F[3 * i + j] = 4.0 * (c->sBB[3 * i + j] - c->sB[i] * b[j] - b[i] * c->sB[j] + c->sw * b[i] * b[j])
                           + (i == j ? c->info0 : 0.0);
}

/* the estimate c->b and its covariance c->P from the sums; 1 when a normal matrix is singular
   (b, P unchanged), else 0 */
int fsw_magcal_solve(FswMagCal *c)
{
    if (c->n == 0) return 0;
    double F[9], Fi[9], rhs[3], b[3];
    for (int i = 0; i < 3; i++) {
        rhs[i] = 2.0 * (c->syB[i] - c->sy * c->sB[i] / c->sw);
        for (int j = 0; j < 3; j++)
            F[3 * i + j] = 4.0 * (c->sBB[3 * i + j] - c->sB[i] * c->sB[j] / c->sw) + (i == j ? c->info0 : 0.0);
    }
    if (rot_inv3(F, Fi)) return 1;
    rot_mv(Fi, rhs, b);                                  /* step 1: the centred estimate */
    for (int it = 0; it < GN_MAX_ITER; it++) {           /* step 2: Gauss-Newton */
        const double bb = rot_dot(b, b);
        const double sr = c->sy - 2.0 * rot_dot(c->sB, b) + bb * c->sw;
        double srB[3], g[3], step[3];
        rot_mv(c->sBB, b, srB);
        for (int i = 0; i < 3; i++) {
            srB[i] = c->syB[i] - 2.0 * srB[i] + bb * c->sB[i];
            g[i] = -2.0 * (srB[i] - b[i] * sr) + c->info0 * b[i];
        }
        fisher(c, b, F);
        if (rot_inv3(F, Fi)) return 1;
        rot_mv(Fi, g, step);
        for (int i = 0; i < 3; i++) b[i] -= step[i];
        if (rot_dot(step, g) < GN_TOL) break;            /* step^T F step = step . g */
    }
    fisher(c, b, F);
    if (rot_inv3(F, Fi)) return 1;
    for (int i = 0; i < 3; i++) c->b[i] = b[i];
    for (int i = 0; i < 9; i++) c->P[i] = Fi[i];
    return 0;
}
