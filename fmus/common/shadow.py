"""Earth shadow: conical umbra/penumbra model, illumination = visible fraction of the solar disc.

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
sphere of the WGS-84 equatorial radius (no oblateness, no atmosphere). Error budget: the planar
overlap mis-states the Earth limb's curvature across the 0.27 deg sun disc, a relative error of
the overlap area below ~1e-3 in LEO; the 21 km polar flattening shifts shadow entry and exit by
up to ~3 s; atmospheric refraction and absorption, which blur the real penumbra by a few
seconds more, are ignored.
"""
from __future__ import annotations

import math

from .orbit import R_EARTH
from .sun import R_SUN


def illumination(r_I, r_sun_I) -> float:
    """Fraction (0..1) of the solar disc visible from the inertial position r_I (m)."""
    rx, ry, rz = r_I
    dx, dy, dz = r_sun_I[0] - rx, r_sun_I[1] - ry, r_sun_I[2] - rz
    r2, d2 = rx * rx + ry * ry + rz * rz, dx * dx + dy * dy + dz * dz
    rd = rx * dx + ry * dy + rz * dz
    # Fast path, half of every orbit: facing the sun (r . d >= 0, so c >= 90 deg) it is full sun
    # whenever a + b <= 90 deg, i.e. sin b <= cos a: R^2 |d|^2 <= |r|^2 (|d|^2 - R_SUN^2), here
    # with a margin far above rounding so that the result is the one of the formulas below.
    if rd >= 0.0 and R_EARTH * R_EARTH * d2 * (1.0 + 1e-9) <= r2 * (d2 - R_SUN * R_SUN):
        return 1.0
    rn = math.sqrt(r2)
    dn = math.sqrt(d2)
    a = math.asin(R_SUN / dn)
    b = math.asin(min(1.0, R_EARTH / rn))
    c = math.acos(max(-1.0, min(1.0, -rd / (rn * dn))))
    if c >= a + b:
        return 1.0
    if c <= b - a:
        return 0.0
    if c <= a - b:
        return 1.0 - (b / a) ** 2
    x = (c * c + a * a - b * b) / (2.0 * c)
    y = math.sqrt(max(0.0, a * a - x * x))
    area = (a * a * math.acos(max(-1.0, min(1.0, x / a)))
            + b * b * math.acos(max(-1.0, min(1.0, (c - x) / b))) - c * y)
    return min(1.0, max(0.0, 1.0 - area / (math.pi * a * a)))
