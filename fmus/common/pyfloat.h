/* pyfloat.h: the operations of Python's floats and ints that ISO C spells differently, for the
   C that gives the bits of the reference Python models (the models were first written in
   Python; the C reproduces their results exactly, see the top README).

   Python's // and % on integers round towards -infinity, C's towards zero; its float % takes
   the divisor's sign; x ** 2 is libm's pow, which a C compiler would turn into x * x (not
   always the same bits: glibc's pow is not correctly rounded); round() rounds halves to even;
   math.hypot is CPython's own algorithm, not libm's. */
#ifndef ADCS_PYFLOAT_H
#define ADCS_PYFLOAT_H

#include <math.h>
#include <stdint.h>

/* a // b, a % b of Python ints (b != 0) */
static inline int64_t py_floordiv(int64_t a, int64_t b)
{
    const int64_t q = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

static inline int64_t py_floormod(int64_t a, int64_t b)
{
    const int64_t r = a % b;
    return (r != 0 && ((r < 0) != (b < 0))) ? r + b : r;
}

/* x % y of Python floats: fmod, moved to the divisor's sign (a zero takes the divisor's sign) */
static inline double py_mod(double x, double y)
{
    double mod = fmod(x, y);
    if (mod != 0.0) {
        if ((y < 0.0) != (mod < 0.0)) mod += y;
    } else {
        mod = copysign(0.0, y);
    }
    return mod;
}

/* x ** y: libm's pow, called with an exponent the compiler cannot see, so that it is not
   rewritten (pow(x, 2.0) would become x * x) */
static inline double py_pow(double x, double y)
{
    volatile double e = y;
    return pow(x, e);
}

/* round(x) as a whole number: halves to even (CPython's float.__round__) */
static inline double py_round(double x)
{
    double r = round(x);
    if (fabs(x - r) == 0.5) r = 2.0 * round(x / 2.0);
    return r;
}

/* math.hypot(a, b): CPython's vector_norm, the sum of squares in double-length arithmetic
   (exact products by Veltkamp-Dekker splitting), its square root and one correction step */
static inline double py_hypot_scaled(double x, double y, double max)
{
    int max_e;
    frexp(max, &max_e);
    if (max_e < -1023) {  /* subnormals: make them normal first */
        const double tiny = 2.2250738585072014e-308;   /* DBL_MIN */
        return tiny * py_hypot_scaled(x / tiny, y / tiny, max / tiny);
    }
    const double scale = ldexp(1.0, -max_e), vec[2] = {x, y};
    double csum = 1.0, frac1 = 0.0, frac2 = 0.0, h = 0.0;
    for (int k = 0; k < 3; k++) {
        /* k < 2: the squares of the scaled coordinates; k = 2: -h^2, the correction */
        const double p = k < 2 ? vec[k] * scale : -h, q = k < 2 ? p : h;
        const double sp = 134217729.0 * p, sq = 134217729.0 * q;   /* 2^27 + 1 */
        const double p1 = sp - (sp - p), p2 = p - p1, q1 = sq - (sq - q), q2 = q - q1;
        const double hi = p * q, lo = ((p1 * q1 - hi) + p1 * q2 + p2 * q1) + p2 * q2;
        const double s = csum + hi, s_lo = (csum - s) + hi;
        csum = s;
        frac1 += lo;
        frac2 += s_lo;
        if (k == 1) h = sqrt(csum - 1.0 + (frac1 + frac2));
    }
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h);
    return h / scale;
}

static inline double py_hypot(double a, double b)
{
    const double x = fabs(a), y = fabs(b);
    if (isinf(x) || isinf(y)) return INFINITY;
    if (isnan(x) || isnan(y)) return NAN;
    const double max = x > y ? x : y;
    if (max == 0.0) return max;
    return py_hypot_scaled(x, y, max);
}

#endif
