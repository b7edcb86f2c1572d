/* attitude.c: single-frame attitude from vector pairs, TRIAD and QUEST (Carrara et al., CONASAT,
   sec. 3.3 and eq. 26).

   b_i are unit vectors measured in body axes B, r_i the same directions computed in a
   reference frame R (inertial from the onboard models, or the orbit frame); the attitude C_BR
   maps b_i = C_BR r_i for noise-free data.

   TRIAD (Shuster & Oh 1981). Each pair (v1, v2) defines an orthonormal triad S,
   s1 = v1, s2 = (v1 x v2)/|v1 x v2|, s3 = s1 x s2, and the matrix C_S,F whose rows are s1, s2,
   s3 in the frame F of the vectors. With C_SB from the body pair and C_SR from the reference
   pair,

       C_BR = C_SB^T C_SR                       (Carrara et al., eq. 26: C_bo = C_BSb^T C_BSi C_io)

   The first pair is reproduced exactly (C_BR r1 = b1): give it the more accurate vector.

   QUEST (Shuster & Oh 1981). Wahba's problem, maximise sum w_i b_i . C r_i, becomes the
   largest eigenvalue of Davenport's 4x4 matrix (scalar-last quaternion q = (e, eta)):

       B = sum w_i b_i r_i^T,  S = B + B^T,  sigma = tr B,  z = sum w_i b_i x r_i,
       K = [[S - sigma I, z], [z^T, sigma]],   K q = lambda_max q.

   lambda_max is the root of Shuster's characteristic equation
       lambda^4 - (a + b) lambda^2 - c lambda + (a b + c sigma - d) = 0,
       a = sigma^2 - kappa, b = sigma^2 + z.z, c = det S + z.S z, d = z.S^2 z, kappa = tr adj S,
   found by Newton-Raphson from lambda_0 = sum w_i (exact for noise-free data). The
   eigenvector is a column of adj(lambda I - K) = prod_(j != max)(lambda - lambda_j) q q^T:
   column 4 is Shuster's classic (x, gamma) = ((alpha I + beta S + S^2) z,
   det((lambda + sigma) I - S)) formula, which vanishes at 180 deg. We take the column with the
   largest diagonal entry (proportional to q_k^2), which is exactly Shuster's method of
   sequential rotations (re-solving in a reference frame rotated by 180 deg about axis k)
   written without re-solving: well conditioned at every attitude, 180 deg included. Two
   Rayleigh-quotient refinements of lambda (lambda = q^T K q, then the column again) remove
   the Newton root's rounding error, which matters for nearly parallel vectors (small
   eigenvalue gap).

   Every function returns 1, or 0 where the vectors do not determine an attitude (a zero
   vector, parallel vectors, a double lambda_max, weights without a positive sum). */
#include <math.h>

#include "rotation.h"
#include "state.h"

#define MIN_CROSS 1e-9        /* |v1 x v2| below this: the directions give no attitude */
#define NEWTON_MAX_ITER 30
#define RAYLEIGH_STEPS 2
#define MIN_ADJ 1e-13         /* relative largest adjugate diagonal of a double lambda_max */

static int unit(const double v[3], double u[3])
{
    const double n = rot_norm(v);
    if (!(n > 0.0)) return 0;
    u[0] = v[0] / n;
    u[1] = v[1] / n;
    u[2] = v[2] / n;
    return 1;
}

/* C_S,F: rows s1 = v1/|v1|, s2 = unit(v1 x v2), s3 = s1 x s2 (components in v's frame F) */
int fsw_triad_frame(const double v1[3], const double v2[3], double s[9])
{
    double u[3];
    if (!unit(v1, u)) return 0;
    const double x1 = u[0], y1 = u[1], z1 = u[2], x2 = v2[0], y2 = v2[1], z2 = v2[2];
    double cx = y1 * z2 - z1 * y2, cy = z1 * x2 - x1 * z2, cz = x1 * y2 - y1 * x2;   /* s1 x v2 */
    const double n = sqrt(cx * cx + cy * cy + cz * cz);
    if (n < MIN_CROSS * sqrt(x2 * x2 + y2 * y2 + z2 * z2)) return 0;
    cx = cx / n;
    cy = cy / n;
    cz = cz / n;
    s[0] = x1; s[1] = y1; s[2] = z1;
    s[3] = cx; s[4] = cy; s[5] = cz;
    s[6] = y1 * cz - z1 * cy; s[7] = z1 * cx - x1 * cz; s[8] = x1 * cy - y1 * cx;
    return 1;
}

/* C_BR with b_i = C_BR r_i; the pair (b1, r1) is reproduced exactly (the trusted one) */
int fsw_triad(const double b1[3], const double b2[3], const double r1[3], const double r2[3], double c[9])
{
    double sb[9], sr[9], t[9];
    if (!fsw_triad_frame(b1, b2, sb) || !fsw_triad_frame(r1, r2, sr)) return 0;
    rot_transpose(sb, t);
    rot_mm(t, sr, c);   /* C_SB^T C_SR */
    return 1;
}

/* Davenport's K as (S, z, sigma): K = [[S - sigma I, z], [z^T, sigma]] */
static int davenport_k(int n, const double *b, const double *r, const double *w, double s[9], double z[3],
                       double *sigma)
{
    double s00 = 0.0, s01 = 0.0, s02 = 0.0, s10 = 0.0, s11 = 0.0, s12 = 0.0, s20 = 0.0, s21 = 0.0, s22 = 0.0;
    double z0 = 0.0, z1 = 0.0, z2 = 0.0, bu[3], ru[3];
    for (int i = 0; i < n; i++) {
        if (!unit(b + 3 * i, bu) || !unit(r + 3 * i, ru)) return 0;
        const double b0 = bu[0], b1 = bu[1], b2 = bu[2], r0 = ru[0], r1 = ru[1], r2 = ru[2], wi = w[i];
        s00 += wi * b0 * r0; s01 += wi * b0 * r1; s02 += wi * b0 * r2;
        s10 += wi * b1 * r0; s11 += wi * b1 * r1; s12 += wi * b1 * r2;
        s20 += wi * b2 * r0; s21 += wi * b2 * r1; s22 += wi * b2 * r2;
        z0 += wi * (b1 * r2 - b2 * r1); z1 += wi * (b2 * r0 - b0 * r2); z2 += wi * (b0 * r1 - b1 * r0);
    }
    *sigma = s00 + s11 + s22;
    s[0] = 2.0 * s00; s[1] = s01 + s10; s[2] = s02 + s20;
    s[3] = s01 + s10; s[4] = 2.0 * s11; s[5] = s12 + s21;
    s[6] = s02 + s20; s[7] = s12 + s21; s[8] = 2.0 * s22;
    z[0] = z0; z[1] = z1; z[2] = z2;
    return 1;
}

/* Newton-Raphson on Shuster's characteristic equation, from lam (= the sum of the weights) */
static double lambda_max(const double s[9], const double z[3], double sigma, double lam)
{
    const double adj_trace = s[4] * s[8] - s[5] * s[7] + s[0] * s[8] - s[2] * s[6] + s[0] * s[4] - s[1] * s[3];
    double sz[3];
    rot_mv(s, z, sz);
    const double a = sigma * sigma - adj_trace;
    const double b = sigma * sigma + rot_dot(z, z);
    const double c = rot_det3(s) + rot_dot(z, sz);
    const double d = rot_dot(sz, sz);
    const double e = a * b + c * sigma - d;
    for (int i = 0; i < NEWTON_MAX_ITER; i++) {
        const double l2 = lam * lam;
        const double f = (l2 - (a + b)) * l2 - c * lam + e;
        const double df = 4.0 * l2 * lam - 2.0 * (a + b) * lam - c;
        if (df == 0.0) break;   /* a double root (degenerate geometry): eigvec rejects it */
        const double step = f / df;
        lam -= step;
        if (fabs(step) <= 1e-15 * fabs(lam)) break;
    }
    return lam;
}

/* Unit column of adj(lam I - K) with the largest diagonal entry (sequential rotations): the
   adjugate of the symmetric M = lam I - K by Laplace expansion over the 2x2 minors of rows
   (0, 1) and (2, 3); the column is then the matching row. 0 when lambda_max is (nearly)
   double: the largest diagonal d[k] = prod_(j != max)(lam - lam_j) q_k^2 is near zero when
   the vectors are (nearly) parallel or only one is given. */
static int eigvec(const double s[9], const double z[3], double sigma, double lam, double scale, double q[4])
{
    const double a00 = lam + sigma - s[0], a01 = -s[1], a02 = -s[2], a03 = -z[0];
    const double a11 = lam + sigma - s[4], a12 = -s[5], a13 = -z[1];
    const double a22 = lam + sigma - s[8], a23 = -z[2];
    const double a33 = lam - sigma;
    const double s0 = a00 * a11 - a01 * a01;
    const double s1 = a00 * a12 - a01 * a02;
    const double s2 = a00 * a13 - a01 * a03;
    const double s3 = a01 * a12 - a11 * a02;
    const double s4 = a01 * a13 - a11 * a03;
    const double s5 = a02 * a13 - a12 * a03;
    const double c0 = a02 * a13 - a03 * a12;
    const double c1 = a02 * a23 - a03 * a22;
    const double c2 = a02 * a33 - a03 * a23;
    const double c3 = a12 * a23 - a13 * a22;
    const double c4 = a12 * a33 - a13 * a23;
    const double c5 = a22 * a33 - a23 * a23;
    const double d[4] = {a11 * c5 - a12 * c4 + a13 * c3, a00 * c5 - a02 * c2 + a03 * c1,
                         a03 * s4 - a13 * s2 + a33 * s0, a02 * s3 - a12 * s1 + a22 * s0};
    int k = 0;
    for (int i = 1; i < 4; i++)
        if (d[i] > d[k]) k = i;
    if (!(d[k] > MIN_ADJ * scale * scale * scale)) return 0;
    double col[4];
    if (k == 0) {
        col[0] = d[0]; col[1] = -a01 * c5 + a02 * c4 - a03 * c3;
        col[2] = a13 * s5 - a23 * s4 + a33 * s3; col[3] = -a12 * s5 + a22 * s4 - a23 * s3;
    } else if (k == 1) {
        col[0] = -a01 * c5 + a12 * c2 - a13 * c1; col[1] = d[1];
        col[2] = -a03 * s5 + a23 * s2 - a33 * s1; col[3] = a02 * s5 - a22 * s2 + a23 * s1;
    } else if (k == 2) {
        col[0] = a01 * c4 - a11 * c2 + a13 * c0; col[1] = -a00 * c4 + a01 * c2 - a03 * c0;
        col[2] = d[2]; col[3] = -a02 * s4 + a12 * s2 - a23 * s0;
    } else {
        col[0] = -a01 * c3 + a11 * c1 - a12 * c0; col[1] = a00 * c3 - a01 * c1 + a02 * c0;
        col[2] = -a03 * s3 + a13 * s1 - a23 * s0; col[3] = d[3];
    }
    const double n = sqrt(col[0] * col[0] + col[1] * col[1] + col[2] * col[2] + col[3] * col[3]);
    q[0] = col[0] / n;
    q[1] = col[1] / n;
    q[2] = col[2] / n;
    q[3] = col[3] / n;
    return 1;
}

/* q^T K q */
static double rayleigh(const double s[9], const double z[3], double sigma, const double q[4])
{
    double se[3];
    rot_mv(s, q, se);
    return rot_dot(q, se) + sigma * (q[3] * q[3] - rot_dot(q, q)) + 2.0 * q[3] * rot_dot(z, q);
}

/* q_BR (scalar last, eta >= 0) minimising Wahba's loss sum w_i |b_i - C(q) r_i|^2 / 2 over the
   n >= 1 pairs (b_i, r_i) (b, r: n 3-vectors one after the other) */
int fsw_quest(int n, const double b[], const double r[], const double w[], double q[4])
{
    double s[9], z[3], sigma, e[4];
    if (n < 1 || !davenport_k(n, b, r, w, s, z, &sigma)) return 0;
    double w_sum = w[0];
    for (int i = 1; i < n; i++) w_sum += w[i];
    if (!(w_sum > 0.0)) return 0;
    const double lam = lambda_max(s, z, sigma, w_sum);
    if (!eigvec(s, z, sigma, lam, w_sum, e)) return 0;
    /* Rayleigh quotients: each squares the relative eigenvector error (lambda error / gap) */
    for (int i = 0; i < RAYLEIGH_STEPS; i++)
        if (!eigvec(s, z, sigma, rayleigh(s, z, sigma, e), w_sum, e)) return 0;
    rot_qpositive(e, q);
    return 1;
}
