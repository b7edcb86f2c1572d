/* pyfloat.h: the operations of Python's floats and ints that ISO C spells differently, for the
   C that gives the bits of the reference Python models (the models were first written in
   Python; the C reproduces their results exactly, see the top README).

   Python's // and % on integers round towards -infinity, C's towards zero; its float % takes
   the divisor's sign; x ** 2 is libm's pow, which a C compiler would turn into x * x (not
   always the same bits: glibc's pow is not correctly rounded); round() rounds halves to even;
   math.hypot is CPython's own algorithm, not libm's (which differs on ~0.1 % of pairs). */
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

/* math.hypot(a, b) of CPython 3.11 (the project's Python), its vector_norm for two numbers:
   coordinates scaled by a power of two and split (Veltkamp, 2^27 + 1) so that their squares are
   sums of exact parts, three compensated sums, the square root, one differential correction;
   a subnormal largest coordinate divides by it instead, with one compensated sum. */
static inline double py_hypot(double a, double b)
{
    const double T27 = 134217729.0, v[2] = {fabs(a), fabs(b)};
    double max = 0.0;
    for (int i = 0; i < 2; i++)
        if (v[i] > max) max = v[i];
    if (isinf(v[0]) || isinf(v[1])) return INFINITY;
    if (isnan(v[0]) || isnan(v[1])) return NAN;
    if (max == 0.0) return max;
    int max_e;
    frexp(max, &max_e);
    double csum = 1.0, frac1 = 0.0, frac2 = 0.0, frac3 = 0.0, old, t, hi, lo, x;
    if (max_e >= -1023) {
        const double scale = ldexp(1.0, -max_e);
        for (int i = 0; i < 2; i++) {
            x = v[i] * scale;                       /* lossless scaling */
            t = x * T27;
            hi = t - (t - x);
            lo = x - hi;
            x = hi * hi;
            old = csum; csum += x; frac1 += (old - csum) + x;
            x = 2.0 * hi * lo;
            old = csum; csum += x; frac2 += (old - csum) + x;
            frac3 += lo * lo;
        }
        double h = sqrt(csum - 1.0 + (frac1 + frac2 + frac3));
        t = h * T27;
        hi = t - (t - h);
        lo = h - hi;
        x = -hi * hi;
        old = csum; csum += x; frac1 += (old - csum) + x;
        x = -2.0 * hi * lo;
        old = csum; csum += x; frac2 += (old - csum) + x;
        x = -lo * lo;
        old = csum; csum += x; frac3 += (old - csum) + x;
        x = csum - 1.0 + (frac1 + frac2 + frac3);
        return (h + x / (2.0 * h)) / scale;
    }
    for (int i = 0; i < 2; i++) {
        x = v[i] / max;
        x = x * x;
        old = csum; csum += x; frac1 += (old - csum) + x;
    }
    return max * sqrt(csum - 1.0 + frac1);
}

#endif
