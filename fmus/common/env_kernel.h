/* env_kernel.h: the environment models of fmus/common in C, for the kernels that need them at
   full speed (plant_kernel.c's environment grid, field_kernel.c, and the onboard software's).

   Each function is the twin of the Python one named above it: the same operations in the same
   order (Python's left-to-right grouping written out where it matters), compiled as ISO C11
   with -ffp-contract=off against the libm that Python's math module calls, so the same bits
   (fmus/common/kernels.py; tests/test_field_kernel.py compares them with ==). Where the Python
   would raise (a date outside the field model's range), the C returns non-zero instead and the
   caller hands the work back to the Python, which raises its own error. */
#ifndef ADCS_ENV_KERNEL_H
#define ADCS_ENV_KERNEL_H

#include <math.h>
#include <stdint.h>

#define ENV_PI 3.141592653589793          /* math.pi (ISO C's math.h has no M_PI) */
#define ENV_MU_EARTH 3.986004418e14       /* orbit.MU_EARTH */
#define ENV_R_EARTH 6378137.0             /* orbit.R_EARTH */
#define ENV_J2 1.0826261738522e-3         /* orbit.J2 */
#define ENV_OMEGA_EARTH 7.292115e-5       /* orbit.OMEGA_EARTH */
#define ENV_AU 149597870700.0             /* sun.AU */
#define ENV_R_SUN 695700000.0             /* sun.R_SUN */
#define ENV_JD_J2000 2451545.0            /* timescales.JD_J2000 ... */
#define ENV_DAYS_PER_CENTURY 36525.0
#define ENV_SECONDS_PER_DAY 86400.0
#define ENV_TT_MINUS_UTC 69.184
#define ENV_ARCSEC (ENV_PI / (180.0 * 3600.0))  /* frames.ARCSEC */
#define ENV_DEG (ENV_PI / 180.0)                /* sun._DEG */
#define ENV_REF_RADIUS 6371200.0          /* geomagnetic.REF_RADIUS */
#define ENV_YEAR_MIN 1900.0               /* geomagnetic.YEAR_MIN, YEAR_MAX */
#define ENV_YEAR_MAX 2035.0
#define ENV_MAX_DEGREE 13                 /* geomagnetic.MAX_DEGREE */
/* harmonics V_pk (or W_pk), p = 0 .. degree + 1: (degree + 2)(degree + 3) / 2 */
#define ENV_MAX_HARMONICS ((ENV_MAX_DEGREE + 2) * (ENV_MAX_DEGREE + 3) / 2)
/* |jd| beyond this is far outside the field's years, and int64 holds its day numbers */
#define ENV_JD_LIMIT 1e12

/* ------------------------------------------------------------ orbit.py */

/* orbit.gravity_accel */
static inline void env_gravity_accel(const double *r, int j2_on, double *a)
{
    const double x = r[0], y = r[1], z = r[2];
    const double r2 = x * x + y * y + z * z, rn = sqrt(r2), k = -ENV_MU_EARTH / (r2 * rn);
    if (!j2_on) {
        a[0] = k * x; a[1] = k * y; a[2] = k * z;
        return;
    }
    const double z2 = 5.0 * z * z / r2;
    const double kj = 1.5 * ENV_J2 * ENV_R_EARTH * ENV_R_EARTH / r2 * k;
    a[0] = k * x + kj * (1.0 - z2) * x;
    a[1] = k * y + kj * (1.0 - z2) * y;
    a[2] = k * z + kj * (3.0 - z2) * z;
}

/* ------------------------------------------------------------ timescales.py */

/* Python's // and % on integers round towards -infinity, C's towards zero */
static inline int64_t env_floordiv(int64_t a, int64_t b)
{
    const int64_t q = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

static inline int64_t env_floormod(int64_t a, int64_t b)
{
    const int64_t r = a % b;
    return (r != 0 && ((r < 0) != (b < 0))) ? r + b : r;
}

/* timescales._jd_midnight */
static inline double env_jd_midnight(int64_t year, int64_t month, int64_t day)
{
    const int64_t a = env_floordiv(14 - month, 12);
    const int64_t y = year + 4800 - a;
    const int64_t m = month + 12 * a - 3;
    const int64_t jdn = day + env_floordiv(153 * m + 2, 5) + 365 * y + env_floordiv(y, 4)
                        - env_floordiv(y, 100) + env_floordiv(y, 400) - 32045;
    return (double)jdn - 0.5;
}

/* timescales.calendar_year, for |jd| < ENV_JD_LIMIT */
static inline int64_t env_calendar_year(double jd)
{
    const int64_t j = (int64_t)floor(jd + 0.5);
    const int64_t f = j + 1401 + env_floordiv(env_floordiv(4 * j + 274277, 146097) * 3, 4) - 38;
    const int64_t e = 4 * f + 3;
    const int64_t h = 5 * env_floordiv(env_floormod(e, 1461), 4) + 2;
    const int64_t month = env_floormod(env_floordiv(h, 153) + 2, 12) + 1;
    return env_floordiv(e, 1461) - 4716 + env_floordiv(12 + 2 - month, 12);
}

/* timescales.decimal_year, for |jd| < ENV_JD_LIMIT */
static inline double env_decimal_year(double jd)
{
    const int64_t year = env_calendar_year(jd);
    const double start = env_jd_midnight(year, 1, 1);
    return (double)year + (jd - start) / (env_jd_midnight(year + 1, 1, 1) - start);
}

/* timescales.centuries_tt */
static inline double env_centuries_tt(double jd_utc)
{
    return (jd_utc + ENV_TT_MINUS_UTC / ENV_SECONDS_PER_DAY - ENV_JD_J2000) / ENV_DAYS_PER_CENTURY;
}

/* Python's float x % y: fmod, moved to the divisor's sign (a zero takes the divisor's sign) */
static inline double env_py_mod(double x, double y)
{
    double mod = fmod(x, y);
    if (mod != 0.0) {
        if ((y < 0.0) != (mod < 0.0)) mod += y;
    } else {
        mod = copysign(0.0, y);
    }
    return mod;
}

/* timescales.gmst */
static inline double env_gmst(double jd_ut1)
{
    const double d = jd_ut1 - ENV_JD_J2000;
    const double t = d / ENV_DAYS_PER_CENTURY;
    const double seconds = (67310.54841 + ENV_SECONDS_PER_DAY * (d - floor(d)))
                           + (8640184.812866 + (0.093104 - 6.2e-6 * t) * t) * t;
    return env_py_mod(seconds, ENV_SECONDS_PER_DAY) * (2.0 * ENV_PI / ENV_SECONDS_PER_DAY);
}

/* ------------------------------------------------------------ frames.py */

/* frames.precession_angles: (zeta, theta, z) */
static inline void env_precession_angles(double jd_utc, double *a)
{
    const double t = env_centuries_tt(jd_utc);
    a[0] = ((0.017998 * t + 0.30188) * t + 2306.2181) * t * ENV_ARCSEC;
    a[1] = ((-0.041833 * t - 0.42665) * t + 2004.3109) * t * ENV_ARCSEC;
    a[2] = ((0.018203 * t + 1.09468) * t + 2306.2181) * t * ENV_ARCSEC;
}

/* frames._r3_r2_r3: R3(a3) R2(a2) R3(a1), row-major */
static inline void env_r3_r2_r3(double a1, double a2, double a3, double *c)
{
    const double c1 = cos(a1), s1 = sin(a1), c2 = cos(a2), s2 = sin(a2), c3 = cos(a3), s3 = sin(a3);
    c[0] = c3 * c2 * c1 - s3 * s1; c[1] = c3 * c2 * s1 + s3 * c1; c[2] = -c3 * s2;
    c[3] = -s3 * c2 * c1 - c3 * s1; c[4] = -s3 * c2 * s1 + c3 * c1; c[5] = s3 * s2;
    c[6] = s2 * c1; c[7] = s2 * s1; c[8] = c2;
}

/* frames.mod_from_j2000: C_MI */
static inline void env_mod_from_j2000(double jd_utc, double *c)
{
    double p[3];
    env_precession_angles(jd_utc, p);
    env_r3_r2_r3(-p[0], p[1], -p[2], c);
}

/* frames.eci_to_ecef: C_EI */
static inline void env_eci_to_ecef(double jd_utc, double *c)
{
    double p[3];
    env_precession_angles(jd_utc, p);
    env_r3_r2_r3(-p[0], p[1], env_gmst(jd_utc) - p[2], c);
}

/* c v and c^T v, c row-major */
static inline void env_rotate(const double *c, const double *v, double *out)
{
    const double x = v[0], y = v[1], z = v[2];
    out[0] = c[0] * x + c[1] * y + c[2] * z;
    out[1] = c[3] * x + c[4] * y + c[5] * z;
    out[2] = c[6] * x + c[7] * y + c[8] * z;
}

static inline void env_rotate_back(const double *c, const double *v, double *out)
{
    const double x = v[0], y = v[1], z = v[2];
    out[0] = c[0] * x + c[3] * y + c[6] * z;
    out[1] = c[1] * x + c[4] * y + c[7] * z;
    out[2] = c[2] * x + c[5] * y + c[8] * z;
}

/* ------------------------------------------------------------ sun.py */

/* sun._sun_mod */
static inline void env_sun_mod(double jd_utc, double *out)
{
    const double n = jd_utc + ENV_TT_MINUS_UTC / ENV_SECONDS_PER_DAY - ENV_JD_J2000;
    const double g = (357.528 + 0.9856003 * n) * ENV_DEG;
    const double lam = (280.460 + 0.9856474 * n) * ENV_DEG + (1.915 * sin(g) + 0.020 * sin(2.0 * g)) * ENV_DEG;
    const double eps = (23.439 - 0.0000004 * n) * ENV_DEG;
    const double dist = (1.00014 - 0.01671 * cos(g) - 0.00014 * cos(2.0 * g)) * ENV_AU;
    const double sl = sin(lam);
    out[0] = dist * cos(lam);
    out[1] = dist * cos(eps) * sl;
    out[2] = dist * sin(eps) * sl;
}

/* sun.sun_position_I (m) */
static inline void env_sun_position_I(double jd_utc, double *out)
{
    double c[9], s[3];
    env_mod_from_j2000(jd_utc, c);
    env_sun_mod(jd_utc, s);
    env_rotate_back(c, s, out);
}

/* sun.sun_direction_I */
static inline void env_sun_direction_I(double jd_utc, double *out)
{
    double s[3];
    env_sun_position_I(jd_utc, s);
    const double n = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    out[0] = s[0] / n; out[1] = s[1] / n; out[2] = s[2] / n;
}

/* ------------------------------------------------------------ atmosphere.py */

/* atmosphere.TABLE: (h0 km, rho0 kg/m3, H km) */
static const double env_atmosphere[][3] = {
    {0.0, 1.225, 7.249}, {25.0, 3.899e-2, 6.349}, {30.0, 1.774e-2, 6.682},
    {40.0, 3.972e-3, 7.554}, {50.0, 1.057e-3, 8.382}, {60.0, 3.206e-4, 7.714},
    {70.0, 8.770e-5, 6.549}, {80.0, 1.905e-5, 5.799}, {90.0, 3.396e-6, 5.382},
    {100.0, 5.297e-7, 5.877}, {110.0, 9.661e-8, 7.263}, {120.0, 2.438e-8, 9.473},
    {130.0, 8.484e-9, 12.636}, {140.0, 3.845e-9, 16.149}, {150.0, 2.070e-9, 22.523},
    {180.0, 5.464e-10, 29.740}, {200.0, 2.789e-10, 37.105}, {250.0, 7.248e-11, 45.546},
    {300.0, 2.418e-11, 53.628}, {350.0, 9.518e-12, 53.298}, {400.0, 3.725e-12, 58.515},
    {450.0, 1.585e-12, 60.828}, {500.0, 6.967e-13, 63.822}, {600.0, 1.454e-13, 71.835},
    {700.0, 3.614e-14, 88.667}, {800.0, 1.170e-14, 124.64}, {900.0, 5.245e-15, 181.05},
    {1000.0, 3.019e-15, 268.00},
};
#define ENV_N_ATMOSPHERE ((int)(sizeof(env_atmosphere) / sizeof(env_atmosphere[0])))

/* atmosphere.density (kg/m^3) at a geodetic altitude (m); the band by bisect.bisect_right, so
   that a NaN altitude falls in the last band as there */
static inline double env_density(double altitude_m)
{
    const double h = altitude_m * 1e-3;
    int lo = 0, hi = ENV_N_ATMOSPHERE;
    while (lo < hi) {
        const int mid = (lo + hi) / 2;
        if (h < env_atmosphere[mid][0]) hi = mid;
        else lo = mid + 1;
    }
    const double *row = env_atmosphere[lo > 0 ? lo - 1 : 0];
    return row[1] * exp(-(h - row[0]) / row[2]);
}

/* ------------------------------------------------------------ geomagnetic.py */

/* What FieldModel (IGRF kind) hands over once: pointers into numpy arrays it keeps alive
   (geomagnetic.field_tables, the ctypes twin of this struct). */
typedef struct {
    const double *factors;  /* the column recursion factors, FieldModel._columns flattened */
    const double *weights;  /* per table segment k, the 6 x 2L weight matrix, row-major */
    const double *epochs;   /* geomagnetic.EPOCHS */
    int32_t degree, n_epochs;
} env_field_tables;

/* The harmonics V_pk then W_pk (L each, L = (degree + 2)(degree + 3) / 2) of the Earth-fixed
   position by their column recursions, in FieldModel.field_ecef's order. f: per order
   m = 0 .. degree + 1, the diagonal factor (2m - 1), then for n = m + 1 .. degree + 1 the pair
   ((2n - 1)/(n - m), (n + m - 1)/(n - m)). */
static inline void env_field_vw(int degree, const double *f, const double *r, double *out)
{
    const int n1 = degree + 1, L = (n1 + 1) * (n1 + 2) / 2;
    const double x = r[0], y = r[1], z = r[2];
    const double r2 = x * x + y * y + z * z, k = ENV_REF_RADIUS / r2;
    const double xa = x * k, ya = y * k, za = z * k, a2 = ENV_REF_RADIUS * k;
    double vd = ENV_REF_RADIUS / sqrt(r2), wd = 0.0;  /* V_00, W_00 */
    int i = 0;
    for (int m = 0; m <= n1; m++) {
        const double c_mm = *f++;
        if (m) {
            const double v = c_mm * (xa * vd - ya * wd), w = c_mm * (xa * wd + ya * vd);
            vd = v;
            wd = w;
        }
        out[i] = vd;
        out[L + i] = wd;
        i++;
        double v1 = vd, w1 = wd, v2 = 0.0, w2 = 0.0;
        for (int n = m + 1; n <= n1; n++) {
            const double f1 = f[0] * za, f2 = f[1] * a2;
            f += 2;
            const double v = f1 * v1 - f2 * v2, w = f1 * w1 - f2 * w2;
            v2 = v1; v1 = v;
            w2 = w1; w1 = w;
            out[i] = v1;
            out[L + i] = w1;
            i++;
        }
    }
}

/* geomagnetic._segment: the table segment k of a decimal year, -1 outside the accepted range
   (where the Python raises ValueError; a NaN is outside too) */
static inline int env_field_segment(const env_field_tables *t, double year)
{
    if (!(ENV_YEAR_MIN <= year && year <= ENV_YEAR_MAX)) return -1;
    int k = 0;
    while (k + 2 < t->n_epochs && year >= t->epochs[k + 1]) k++;
    return k;
}

/* FieldModel.field_ecef (IGRF): B (T) in the Earth-fixed frame; returns 1 (B unset) when the
   year is outside the model's range. The weighted sum goes row by row, left to right, from
   the first product (FieldModel._weighted: numpy's cumsum, sequential by definition). */
static inline int env_field_ecef(const env_field_tables *t, const double *r_ecef, double year, double *B)
{
    const int k = env_field_segment(t, year);
    if (k < 0) return 1;
    const int n1 = t->degree + 1, n = (n1 + 1) * (n1 + 2);  /* 2L columns */
    double vw[2 * ENV_MAX_HARMONICS], s[6];
    env_field_vw(t->degree, t->factors, r_ecef, vw);
    const double *row = t->weights + (int64_t)k * 6 * n;
    for (int i = 0; i < 6; i++, row += n) {
        double acc = row[0] * vw[0];
        for (int j = 1; j < n; j++) acc = acc + row[j] * vw[j];
        s[i] = acc;
    }
    const double dt = year - t->epochs[k];
    B[0] = s[0] + dt * s[3]; B[1] = s[1] + dt * s[4]; B[2] = s[2] + dt * s[5];
    return 0;
}

/* FieldModel.field_I (IGRF): B (T) in the inertial frame at r_I (m), UTC Julian date; returns
   1 (B unset) when the date is outside the model's range. */
static inline int env_field_I(const env_field_tables *t, const double *r_I, double jd_utc, double *B)
{
    if (!(fabs(jd_utc) < ENV_JD_LIMIT)) return 1;
    double c[9], r_e[3], b[3];
    env_eci_to_ecef(jd_utc, c);
    env_rotate(c, r_I, r_e);
    if (env_field_ecef(t, r_e, env_decimal_year(jd_utc), b)) return 1;
    env_rotate_back(c, b, B);
    return 0;
}

#endif
