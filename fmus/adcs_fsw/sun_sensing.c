/* sun_sensing.c: sun vector and eclipse from the six coarse-sun-sensor currents (Carrara et al.,
   CONASAT, sec. 3.3).

   Each sensor k with outward unit normal n_k (body axes) gives a normalised current
   I_k = max(0, n_k . s) (cosine law, 1 at normal incidence), s the unit sun vector. Over the
   lit sensors (I_k > 0) this is linear, N_lit s = I_lit, and s is its least-squares solution,
   normalised (Carrara et al., eq. 22 normalises the same way):

       s = (N_lit^T N_lit)^-1 N_lit^T I_lit / |...|.

   For the cube arrangement (+x, -x, +y, -y, +z, -z) at most one sensor of each opposite pair
   is lit, and a pair with neither lit has n . s <= 0 for both normals, i.e. a zero sun
   component along that axis. The least-squares solution is then exact and reduces to

       s = (I1 - I2, I3 - I4, I5 - I6) / |...|,

   valid with any number of lit faces. For other arrangements the lit normals must span three
   dimensions (det(N_lit^T N_lit) >= 1e-6, 1 for three orthogonal unit normals); otherwise the
   vector is invalid. Eclipse: the sum of the currents is below `min_current` (albedo is not
   modelled). */
#include <math.h>

#include "rotation.h"
#include "state.h"

#define MIN_GRAM_DET 1e-6

static const double CUBE_NORMALS[18] = {1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0,
                                   0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0};

/* the normals are the cube's (compared by value, so -0.0 counts as 0.0) */
int fsw_css_is_cube(const double normals[18])
{
    for (int i = 0; i < 18; i++)
        if (normals[i] != CUBE_NORMALS[i]) return 0;
    return 1;
}

/* the six currents summed left to right */
static double total(const double c[6])
{
    return c[0] + c[1] + c[2] + c[3] + c[4] + c[5];
}

int fsw_eclipse(const double css[6], double min_current)
{
    return total(css) < min_current;
}

/* the normal-equation solution over the lit sensors; 0 when they span fewer than 3 axes */
static int least_squares(const double css[6], const double normals[18], double s[3])
{
    double g[9] = {0.0}, r[3] = {0.0, 0.0, 0.0}, inv[9];
    for (int k = 0; k < 6; k++) {
        const double c = css[k], *nk = normals + 3 * k;
        if (!(c > 0.0)) continue;
        for (int i = 0; i < 3; i++) {
            r[i] += nk[i] * c;
            for (int j = 0; j < 3; j++) g[3 * i + j] += nk[i] * nk[j];
        }
    }
    const double a = g[0], b = g[1], c = g[2], d = g[3], e = g[4], f = g[5], gg = g[6], h = g[7], i = g[8];
    const double det = a * (e * i - f * h) - b * (d * i - f * gg) + c * (d * h - e * gg);
    if (det < MIN_GRAM_DET) return 0;
    rot_inv3(g, inv);   /* det >= 1e-6: the determinant rot_inv3 divides by, the same expression */
    rot_mv(inv, r, s);
    return 1;
}

/* s_B (unit, body axes) from the currents; returns 1, or 0 with s = 0 when invalid */
int fsw_sun_vector(const double css[6], const double normals[18], double min_current, double s[3])
{
    double v[3];
    s[0] = s[1] = s[2] = 0.0;
    if (total(css) < min_current) return 0;
    if (fsw_css_is_cube(normals)) {
        v[0] = (css[0] > 0.0 ? css[0] : 0.0) - (css[1] > 0.0 ? css[1] : 0.0);
        v[1] = (css[2] > 0.0 ? css[2] : 0.0) - (css[3] > 0.0 ? css[3] : 0.0);
        v[2] = (css[4] > 0.0 ? css[4] : 0.0) - (css[5] > 0.0 ? css[5] : 0.0);
    } else if (!least_squares(css, normals, v)) {
        return 0;
    }
    const double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n == 0.0) return 0;
    s[0] = v[0] / n;
    s[1] = v[1] / n;
    s[2] = v[2] / n;
    return 1;
}

/* the noise-free currents of a unit sun s (body axes): the cosine law, c_k = max(0, n_k . s) */
void fsw_css_expected(const double s[3], const double normals[18], double c[6])
{
    for (int k = 0; k < 6; k++) {
        const double x = rot_dot(normals + 3 * k, s);
        c[k] = x > 0.0 ? x : 0.0;
    }
}

/* The covariance S (3x3, body axes) of the error of the unit sun vector s of fsw_sun_vector, for
   a relative current noise sigma_tau (Carrara et al., eq. 21: I_j = c_j (1 + tau_j)), to first
   order: the raw vector v of fsw_sun_vector changes by dv = sum_lit I_j tau_j n_j (the cube)
   or G (I_j tau_j)_lit with G = (N_lit^T N_lit)^-1 N_lit^T (least squares), so
       cov(dv) = sigma_tau^2 M (cube),  sigma_tau^2 G0 M G0 (least squares),
       M = sum_lit I_j^2 n_j n_j^T,  G0 = (N_lit^T N_lit)^-1,
   and s = v / |v| moves by (I - s s^T) dv / |v|: S = P cov(dv) P / |v|^2, P = I - s s^T.
   Returns 1, or 0 (S = 0) where fsw_sun_vector gives no vector. */
int fsw_sun_covariance(const double css[6], const double normals[18], double min_current, double sigma_tau,
                       double S[9])
{
    double s[3], M[9] = {0.0}, g[9] = {0.0}, C[9], T[9], P[9];
    for (int i = 0; i < 9; i++) S[i] = 0.0;
    if (!fsw_sun_vector(css, normals, min_current, s)) return 0;
    const int cube = fsw_css_is_cube(normals);
    double v[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < 6; k++) {
        const double c = css[k], *nk = normals + 3 * k;
        if (!(c > 0.0)) continue;
        for (int i = 0; i < 3; i++) {
            v[i] += nk[i] * c;
            for (int j = 0; j < 3; j++) {
                M[3 * i + j] += c * c * nk[i] * nk[j];
                g[3 * i + j] += nk[i] * nk[j];
            }
        }
    }
    if (cube) {
        for (int i = 0; i < 9; i++) C[i] = M[i];
    } else {
        double gi[9], r[3];
        rot_inv3(g, gi);   /* fsw_sun_vector checked det(N_lit^T N_lit) >= 1e-6 */
        rot_mv(gi, v, r);
        for (int i = 0; i < 3; i++) v[i] = r[i];
        rot_mm(gi, M, T);
        rot_mm(T, gi, C);
    }
    const double n2 = rot_dot(v, v), f = sigma_tau * sigma_tau / n2;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) P[3 * i + j] = (i == j ? 1.0 : 0.0) - s[i] * s[j];
    rot_mm(P, C, T);
    rot_mm(T, P, C);
    for (int i = 0; i < 9; i++) S[i] = f * C[i];
    return 1;
}
