/* rotation_kernel.h: what of fmus/common/rotation.py more than one compiled kernel needs, the
   same operations in the same order as the Python (fmus/common/kernels.py: the same bits). */
#ifndef ADCS_ROTATION_KERNEL_H
#define ADCS_ROTATION_KERNEL_H

#include <math.h>

/* rotation.quat_from_dcm: Shepperd's method, c row-major; normalised, with a scalar part >= 0 */
static inline void quat_from_dcm(const double *c, double *q)
{
    double c00 = c[0], c01 = c[1], c02 = c[2], c10 = c[3], c11 = c[4], c12 = c[5];
    double c20 = c[6], c21 = c[7], c22 = c[8];
    double tr = c00 + c11 + c22, big = c00, q1, q2, q3, q4, f, x;
    int k = 0;
    if (c11 > big) { k = 1; big = c11; }
    if (c22 > big) { k = 2; big = c22; }
    if (tr > big) k = 3;
    if (k == 3) {
        x = 1.0 + tr;
        q4 = 0.5 * sqrt(x > 0.0 ? x : 0.0);          /* max(0.0, x) */
        f = 0.25 / q4;
        q1 = (c12 - c21) * f; q2 = (c20 - c02) * f; q3 = (c01 - c10) * f;
    } else if (k == 0) {
        x = 1.0 + 2.0 * c00 - tr;
        q1 = 0.5 * sqrt(x > 0.0 ? x : 0.0);
        f = 0.25 / q1;
        q2 = (c01 + c10) * f; q3 = (c02 + c20) * f; q4 = (c12 - c21) * f;
    } else if (k == 1) {
        x = 1.0 + 2.0 * c11 - tr;
        q2 = 0.5 * sqrt(x > 0.0 ? x : 0.0);
        f = 0.25 / q2;
        q1 = (c01 + c10) * f; q3 = (c12 + c21) * f; q4 = (c20 - c02) * f;
    } else {
        x = 1.0 + 2.0 * c22 - tr;
        q3 = 0.5 * sqrt(x > 0.0 ? x : 0.0);
        f = 0.25 / q3;
        q1 = (c02 + c20) * f; q2 = (c12 + c21) * f; q4 = (c01 - c10) * f;
    }
    double n = sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
    q1 = q1 / n; q2 = q2 / n; q3 = q3 / n; q4 = q4 / n;
    if (q4 >= 0.0) {
        q[0] = q1; q[1] = q2; q[2] = q3; q[3] = q4;
    } else {
        q[0] = -q1; q[1] = -q2; q[2] = -q3; q[3] = -q4;
    }
}

/* rotation.clamp: max(-limit, min(limit, x)), signed zeros as the Python's */
static inline double clamp(double x, double limit)
{
    x = x < limit ? x : limit;
    return x > -limit ? x : -limit;
}

/* rotation.euler_from_dcm(123, c): the 1-2-3 angles of c (row-major) */
static inline void euler123_from_dcm(const double *c, double *t)
{
    double x = c[7], y = c[8], c2 = sqrt(x * x + y * y);
    t[1] = atan2(c[6], c2);
    if (c2 > 1e-15) { t[0] = atan2(-c[7], c[8]); t[2] = atan2(-c[3], c[0]); }
    else { t[2] = 0.0; t[0] = atan2(c[5], c[4]); }
}

/* rotation.euler_from_dcm(121, c): the 1-2-1 angles of c (row-major) */
static inline void euler121_from_dcm(const double *c, double *t)
{
    double x = c[1], y = c[2], s2 = sqrt(x * x + y * y);
    t[1] = atan2(s2, c[0]);
    if (s2 > 1e-15) { t[0] = atan2(c[1], -c[2]); t[2] = atan2(c[3], c[6]); }
    else { t[2] = 0.0; t[0] = atan2(c[5], c[4]); }
}

#endif
