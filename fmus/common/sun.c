/* sun.c: sun position, Astronomical Almanac low-precision formulae, precessed to the inertial
   frame.

   Astronomical Almanac (e.g. 2013 edition, p. C5; also Vallado 4th ed., Alg. 29), with
   n = JD_TT - 2451545.0 days:

       L = 280.460 deg + 0.9856474 deg n          (mean longitude, aberration included)
       g = 357.528 deg + 0.9856003 deg n          (mean anomaly)
       lambda = L + 1.915 deg sin g + 0.020 deg sin 2g,   beta = 0
       eps = 23.439 deg - 0.0000004 deg n
       R = 1.00014 - 0.01671 cos g - 0.00014 cos 2g   (AU)

       r_MOD = R (cos lambda, cos eps sin lambda, sin eps sin lambda)   (mean equator/equinox of date)
       r_I   = C_MI^T r_MOD                                             (frames_mod_from_j2000)

   The longitude includes the annual aberration (-20.5"), so the direction is the apparent one
   a sun sensor sees, which is what astropy's get_sun (GCRS) returns. Stated AA accuracy:
   0.01 deg in direction for 1950-2050; the precession step matters (0.35 deg in 2025).
   Measured against astropy get_sun: 0.011 deg at most over 2020-2030 (tests/models/common/test_sun.py).
   Distance accuracy ~1e-4 AU (irrelevant for the shadow cone, where it enters through the
   0.27 deg solar radius). */
#include <math.h>

#include "frames.h"
#include "rotation.h"
#include "sun.h"
#include "timescales.h"

#define DEG (3.141592653589793 / 180.0)

void sun_position_mod(double jd_utc, double r[3])
{
    const double n = jd_utc + TS_TT_MINUS_UTC / TS_SECONDS_PER_DAY - TS_JD_J2000;
    const double g = (357.528 + 0.9856003 * n) * DEG;
    const double lam = (280.460 + 0.9856474 * n) * DEG + (1.915 * sin(g) + 0.020 * sin(2.0 * g)) * DEG;
    const double eps = (23.439 - 0.0000004 * n) * DEG;
    const double dist = (1.00014 - 0.01671 * cos(g) - 0.00014 * cos(2.0 * g)) * AU;
    const double sl = sin(lam);
    r[0] = dist * cos(lam);
    r[1] = dist * cos(eps) * sl;
    r[2] = dist * sin(eps) * sl;
}

void sun_position_I(double jd_utc, double r[3])
{
    double c[9], s[3];
    frames_mod_from_j2000(jd_utc, c);
    sun_position_mod(jd_utc, s);
    rot_mtv(c, s, r);
}

void sun_direction_I(double jd_utc, double u[3])
{
    double s[3];
    sun_position_I(jd_utc, s);
    const double n = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    u[0] = s[0] / n;
    u[1] = s[1] / n;
    u[2] = s[2] / n;
}
