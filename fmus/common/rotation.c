/* rotation.c: quaternions, direction-cosine matrices and Euler angles (rotation.h has the
   convention: scalar-last quaternions, C(q) of Carrara et al. (CONASAT), eq. 3, Euler sequence ijk
   as C = R_k(t3) R_j(t2) R_i(t1)).

   Products are grouped left to right, written out, and compiled without contraction
   (-ffp-contract=off): the same bits on every platform whose libm agrees. Every result goes
   through locals first, so an output may be the same array as an input. */
#include <math.h>

#include "rotation.h"

/* ---------------------------------------------------------------- 3-vectors, 3x3 matrices */

double rot_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void rot_cross(const double a[3], const double b[3], double out[3])
{
    const double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

double rot_norm(const double a[3])
{
    return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

double rot_clamp(double x, double limit)
{
    x = x < limit ? x : limit;
    return x > -limit ? x : -limit;
}

void rot_unit(const double a[3], double out[3])
{
    const double n = rot_norm(a);
    out[0] = a[0] / n;
    out[1] = a[1] / n;
    out[2] = a[2] / n;
}

void rot_scale(double k, const double a[3], double out[3])
{
    out[0] = k * a[0];
    out[1] = k * a[1];
    out[2] = k * a[2];
}

void rot_add(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] + b[0];
    out[1] = a[1] + b[1];
    out[2] = a[2] + b[2];
}

void rot_sub(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] - b[0];
    out[1] = a[1] - b[1];
    out[2] = a[2] - b[2];
}

void rot_mv(const double m[9], const double v[3], double out[3])
{
    const double x = v[0], y = v[1], z = v[2];
    out[0] = m[0] * x + m[1] * y + m[2] * z;
    out[1] = m[3] * x + m[4] * y + m[5] * z;
    out[2] = m[6] * x + m[7] * y + m[8] * z;
}

void rot_mtv(const double m[9], const double v[3], double out[3])
{
    const double x = v[0], y = v[1], z = v[2];
    out[0] = m[0] * x + m[3] * y + m[6] * z;
    out[1] = m[1] * x + m[4] * y + m[7] * z;
    out[2] = m[2] * x + m[5] * y + m[8] * z;
}

void rot_mm(const double a[9], const double b[9], double out[9])
{
    double c[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    for (int k = 0; k < 9; k++) out[k] = c[k];
}

void rot_transpose(const double m[9], double out[9])
{
    double c[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) c[3 * i + j] = m[3 * j + i];
    for (int k = 0; k < 9; k++) out[k] = c[k];
}

double rot_det3(const double m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6])
           + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

int rot_inv3(const double m[9], double out[9])
{
    const double a = m[0], b = m[1], c = m[2], d = m[3], e = m[4], f = m[5], g = m[6], h = m[7], i = m[8];
    const double co[9] = {e * i - f * h, -(d * i - f * g), d * h - e * g,
                          -(b * i - c * h), a * i - c * g, -(a * h - b * g),
                          b * f - c * e, -(a * f - c * d), a * e - b * d};
    const double det = a * co[0] + b * co[1] + c * co[2];
    if (det == 0.0) return 1;
    for (int r = 0; r < 3; r++)
        for (int s = 0; s < 3; s++) out[3 * r + s] = co[3 * s + r] / det;
    return 0;
}

void rot_frame_from_rows(const double x[3], const double y[3], const double z[3], double out[9])
{
    double c[9];
    for (int k = 0; k < 3; k++) {
        c[k] = x[k];
        c[3 + k] = y[k];
        c[6 + k] = z[k];
    }
    for (int k = 0; k < 9; k++) out[k] = c[k];
}

/* ---------------------------------------------------------------- quaternions */

double rot_qnorm(const double q[4])
{
    return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

void rot_qnormalize(const double q[4], double out[4])
{
    const double n = rot_qnorm(q);
    for (int k = 0; k < 4; k++) out[k] = q[k] / n;
}

void rot_qconj(const double q[4], double out[4])
{
    out[0] = -q[0];
    out[1] = -q[1];
    out[2] = -q[2];
    out[3] = q[3];
}

void rot_qmul(const double q[4], const double p[4], double out[4])
{
    const double q1 = q[0], q2 = q[1], q3 = q[2], q4 = q[3];
    const double p1 = p[0], p2 = p[1], p3 = p[2], p4 = p[3];
    out[0] = q4 * p1 + p4 * q1 - (q2 * p3 - q3 * p2);
    out[1] = q4 * p2 + p4 * q2 - (q3 * p1 - q1 * p3);
    out[2] = q4 * p3 + p4 * q3 - (q1 * p2 - q2 * p1);
    out[3] = q4 * p4 - (q1 * p1 + q2 * p2 + q3 * p3);
}

void rot_qpositive(const double q[4], double out[4])
{
    const double s = q[3] >= 0.0 ? 1.0 : -1.0;   /* q or its exact negation */
    for (int k = 0; k < 4; k++) out[k] = s > 0.0 ? q[k] : -q[k];
}

void rot_dcm(const double q[4], double out[9])
{
    const double e1 = q[0], e2 = q[1], e3 = q[2], n = q[3];
    out[0] = n * n + e1 * e1 - e2 * e2 - e3 * e3;
    out[1] = 2.0 * (e1 * e2 + n * e3);
    out[2] = 2.0 * (e1 * e3 - n * e2);
    out[3] = 2.0 * (e1 * e2 - n * e3);
    out[4] = n * n - e1 * e1 + e2 * e2 - e3 * e3;
    out[5] = 2.0 * (e2 * e3 + n * e1);
    out[6] = 2.0 * (e1 * e3 + n * e2);
    out[7] = 2.0 * (e2 * e3 - n * e1);
    out[8] = n * n - e1 * e1 - e2 * e2 + e3 * e3;
}

void rot_rotate(const double q[4], const double v[3], double out[3])
{
    const double e1 = q[0], e2 = q[1], e3 = q[2], n = q[3], x = v[0], y = v[1], z = v[2];
    out[0] = (n * n + e1 * e1 - e2 * e2 - e3 * e3) * x + 2.0 * (e1 * e2 + n * e3) * y
             + 2.0 * (e1 * e3 - n * e2) * z;
    out[1] = 2.0 * (e1 * e2 - n * e3) * x + (n * n - e1 * e1 + e2 * e2 - e3 * e3) * y
             + 2.0 * (e2 * e3 + n * e1) * z;
    out[2] = 2.0 * (e1 * e3 + n * e2) * x + 2.0 * (e2 * e3 - n * e1) * y
             + (n * n - e1 * e1 - e2 * e2 + e3 * e3) * z;
}

/* max(0.0, x) as Python's max: x only when it is greater (so a NaN gives 0.0) */
static double nonneg(double x)
{
    return x > 0.0 ? x : 0.0;
}

void rot_quat_from_dcm(const double c[9], double out[4])
{
    const double c00 = c[0], c01 = c[1], c02 = c[2], c10 = c[3], c11 = c[4], c12 = c[5];
    const double c20 = c[6], c21 = c[7], c22 = c[8];
    const double tr = c00 + c11 + c22;
    /* the largest of c00, c11, c22, tr (the first of equal ones) picks the component solved for */
    double big = c00, q1, q2, q3, q4, f;
    int k = 0;
    if (c11 > big) { k = 1; big = c11; }
    if (c22 > big) { k = 2; big = c22; }
    if (tr > big) k = 3;
    if (k == 3) {
        q4 = 0.5 * sqrt(nonneg(1.0 + tr));
        f = 0.25 / q4;
        q1 = (c12 - c21) * f; q2 = (c20 - c02) * f; q3 = (c01 - c10) * f;
    } else if (k == 0) {
        q1 = 0.5 * sqrt(nonneg(1.0 + 2.0 * c00 - tr));
        f = 0.25 / q1;
        q2 = (c01 + c10) * f; q3 = (c02 + c20) * f; q4 = (c12 - c21) * f;
    } else if (k == 1) {
        q2 = 0.5 * sqrt(nonneg(1.0 + 2.0 * c11 - tr));
        f = 0.25 / q2;
        q1 = (c01 + c10) * f; q3 = (c12 + c21) * f; q4 = (c20 - c02) * f;
    } else {
        q3 = 0.5 * sqrt(nonneg(1.0 + 2.0 * c22 - tr));
        f = 0.25 / q3;
        q1 = (c02 + c20) * f; q2 = (c12 + c21) * f; q4 = (c01 - c10) * f;
    }
    const double q[4] = {q1, q2, q3, q4};
    rot_qnormalize(q, out);
    rot_qpositive(out, out);
}

void rot_quat_from_axis_angle(const double axis[3], double angle, double out[4])
{
    const double s = sin(0.5 * angle);
    double a[3];
    rot_unit(axis, a);
    out[0] = a[0] * s;
    out[1] = a[1] * s;
    out[2] = a[2] * s;
    out[3] = cos(0.5 * angle);
}

double rot_rotation_angle(const double q[4])
{
    const double v = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    return 2.0 * atan2(v, fabs(q[3]));
}

void rot_qdot(const double q[4], const double w[3], double out[4])
{
    const double e1 = q[0], e2 = q[1], e3 = q[2], n = q[3], wx = w[0], wy = w[1], wz = w[2];
    out[0] = 0.5 * (wz * e2 - wy * e3 + wx * n);
    out[1] = 0.5 * (-wz * e1 + wx * e3 + wy * n);
    out[2] = 0.5 * (wy * e1 - wx * e2 + wz * n);
    out[3] = -0.5 * (wx * e1 + wy * e2 + wz * e3);
}

/* ---------------------------------------------------------------- Euler angles */

int rot_elementary(int axis, double angle, double out[9])
{
    const double c = cos(angle), s = sin(angle);
    if (axis == 1) {
        const double m[9] = {1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c};
        for (int k = 0; k < 9; k++) out[k] = m[k];
    } else if (axis == 2) {
        const double m[9] = {c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c};
        for (int k = 0; k < 9; k++) out[k] = m[k];
    } else if (axis == 3) {
        const double m[9] = {c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0};
        for (int k = 0; k < 9; k++) out[k] = m[k];
    } else {
        return 1;
    }
    return 0;
}

static const int EULER_SEQUENCES[12] = {123, 132, 213, 231, 312, 321, 121, 131, 212, 232, 313, 323};

int rot_euler_valid(int seq)
{
    for (int k = 0; k < 12; k++)
        if (seq == EULER_SEQUENCES[k]) return 1;
    return 0;
}

int rot_dcm_from_euler(int seq, const double t[3], double c[9])
{
    if (!rot_euler_valid(seq)) return 1;
    double ri[9], rj[9], rk[9];
    rot_elementary(seq / 100, t[0], ri);
    rot_elementary((seq / 10) % 10, t[1], rj);
    rot_elementary(seq % 10, t[2], rk);
    rot_mm(rj, ri, rj);
    rot_mm(rk, rj, c);
    return 0;
}

int rot_euler_from_dcm(int seq, const double c[9], double t[3])
{
    if (!rot_euler_valid(seq)) return 1;
    /* a, b the first two axes (0-based); kk the third axis (Tait-Bryan) or the one not in the
       sequence (proper); sgn +1 for a cyclic order */
    const int i = seq / 100, j = (seq / 10) % 10, k = seq % 10, a = i - 1, b = j - 1;
    const int kk = i != k ? k - 1 : 3 - a - b;
    const double sgn = (b - a + 3) % 3 == 1 ? 1.0 : -1.0;
#define C(r, s) c[3 * (r) + (s)]
    /* sqrt(x^2 + y^2) rather than hypot: the Python's choice, bit for bit */
    double t1, t2, t3;
    if (i != k) {  /* Tait-Bryan, e.g. 1-2-3 */
        const double x = C(kk, b), y = C(kk, kk), c2 = sqrt(x * x + y * y);
        t2 = atan2(sgn * C(kk, a), c2);   /* atan2 keeps t2 exact next to the singularity */
        if (c2 > 1e-15) {
            t1 = atan2(-sgn * C(kk, b), C(kk, kk));
            t3 = atan2(-sgn * C(b, a), C(a, a));
        } else {  /* gimbal lock: only t1 +- t3 is defined; all of it in t1 */
            t3 = 0.0;
            t1 = atan2(sgn * C(b, kk), C(b, b));
        }
    } else {  /* proper, e.g. 1-2-1 or 3-1-3: o = kk is the axis not in the sequence */
        const int o = kk;
        const double x = C(a, b), y = C(a, o), s2 = sqrt(x * x + y * y);
        t2 = atan2(s2, C(a, a));
        if (s2 > 1e-15) {
            t1 = atan2(C(a, b), -sgn * C(a, o));
            t3 = atan2(C(b, a), sgn * C(o, a));
        } else {
            t3 = 0.0;
            t1 = atan2(sgn * C(b, o), C(b, b));
        }
    }
#undef C
    t[0] = t1;
    t[1] = t2;
    t[2] = t3;
    return 0;
}

int rot_quat_from_euler(int seq, const double t[3], double q[4])
{
    double c[9];
    if (rot_dcm_from_euler(seq, t, c)) return 1;
    rot_quat_from_dcm(c, q);
    return 0;
}

int rot_euler_from_quat(int seq, const double q[4], double t[3])
{
    double c[9];
    if (!rot_euler_valid(seq)) return 1;
    rot_dcm(q, c);
    return rot_euler_from_dcm(seq, c, t);
}
