/* shadow.c: Earth shadow, conical umbra/penumbra, illumination = visible fraction of the solar
   disc.

   Montenbruck & Gill, Satellite Orbits (2000), sec. 3.4.2, eqs. 3.85-3.87. Seen from the
   spacecraft at r (inertial, m), with the sun at r_sun:

       a = asin(R_SUN / |r_sun - r|)      apparent radius of the sun
       b = asin(R_EARTH / |r|)            apparent radius of the Earth
       c = acos(-r . (r_sun - r) / (|r| |r_sun - r|))   angular separation of the two centres

       c >= a + b          full sun, illumination 1
       c <= b - a          umbra, 0
       c <= a - b          annular (Earth disc inside the sun disc): 1 - (b/a)^2
       otherwise           penumbra: 1 - A / (pi a^2), with the circle-overlap area
                           x = (c^2 + a^2 - b^2) / (2 c),  y = sqrt(a^2 - x^2)
                           A = a^2 acos(x / a) + b^2 acos((c - x) / b) - c y

   The discs are treated as plane circles with the angular radii as radii, and the Earth as a
   sphere of the WGS-84 equatorial radius (no oblateness, no atmosphere). Error budget: the
   planar overlap mis-states the Earth limb's curvature across the 0.27 deg sun disc, a relative
   error of the overlap area below ~1e-3 in LEO; the 21 km polar flattening shifts shadow entry
   and exit by up to ~3 s; atmospheric refraction and absorption, which blur the real penumbra
   by a few seconds more, are ignored.

   Clips are Python's max(-1.0, min(1.0, x)), min(1.0, x) and max(0.0, x) as written there:
   the first argument unless the second is strictly beyond it. */
#include <math.h>

#include "orbit.h"
#include "pyfloat.h"
#include "shadow.h"
#include "sun.h"

static double clip1(double x)
{
    const double m = x < 1.0 ? x : 1.0;
    return m > -1.0 ? m : -1.0;
}

double shadow_illumination(const double r_I[3], const double r_sun_I[3])
{
    const double rx = r_I[0], ry = r_I[1], rz = r_I[2];
    const double dx = r_sun_I[0] - rx, dy = r_sun_I[1] - ry, dz = r_sun_I[2] - rz;
    const double r2 = rx * rx + ry * ry + rz * rz, d2 = dx * dx + dy * dy + dz * dz;
    const double rd = rx * dx + ry * dy + rz * dz;
    /* Fast path, half of every orbit: facing the sun (r . d >= 0, so c >= 90 deg) it is full sun
       whenever a + b <= 90 deg, i.e. sin b <= cos a: R^2 |d|^2 <= |r|^2 (|d|^2 - R_SUN^2), here
       with a margin far above rounding so that the result is the one of the formulas below. */
    if (rd >= 0.0 && R_EARTH * R_EARTH * d2 * (1.0 + 1e-9) <= r2 * (d2 - R_SUN * R_SUN)) return 1.0;
    const double rn = sqrt(r2), dn = sqrt(d2);
    const double a = asin(R_SUN / dn), sb = R_EARTH / rn;
    const double b = asin(sb < 1.0 ? sb : 1.0);
    const double c = acos(clip1(-rd / (rn * dn)));
    if (c >= a + b) return 1.0;
    if (c <= b - a) return 0.0;
    if (c <= a - b) return 1.0 - py_pow(b / a, 2.0);
    const double x = (c * c + a * a - b * b) / (2.0 * c);
    const double yv = a * a - x * x;
    const double y = sqrt(yv > 0.0 ? yv : 0.0);
    const double area = a * a * acos(clip1(x / a)) + b * b * acos(clip1((c - x) / b)) - c * y;
    double ill = 1.0 - area / (3.141592653589793 * a * a);
    ill = ill > 0.0 ? ill : 0.0;
    return ill < 1.0 ? ill : 1.0;
}
