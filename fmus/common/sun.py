"""Sun position: Astronomical Almanac low-precision formulae, precessed to the inertial frame.

Astronomical Almanac (e.g. 2013 edition, p. C5; also Vallado 4th ed., Alg. 29), with
n = JD_TT - 2451545.0 days:

    L = 280.460 deg + 0.9856474 deg n          (mean longitude, aberration included)
    g = 357.528 deg + 0.9856003 deg n          (mean anomaly)
    lambda = L + 1.915 deg sin g + 0.020 deg sin 2g,   beta = 0
    eps = 23.439 deg - 0.0000004 deg n
    R = 1.00014 - 0.01671 cos g - 0.00014 cos 2g   (AU)

    r_MOD = R (cos lambda, cos eps sin lambda, sin eps sin lambda)   (mean equator/equinox of date)
    r_I   = C_MI^T r_MOD                                             (frames.mod_from_j2000)

The longitude includes the annual aberration (-20.5"), so the direction is the apparent one a sun
sensor sees, which is what astropy's get_sun (GCRS) returns. Stated AA accuracy: 0.01 deg in
direction for 1950-2050; the precession step matters (0.35 deg in 2025). Measured against astropy
get_sun: see docs/environment.md (tests/test_env_sun.py). Distance accuracy ~1e-4 AU
(irrelevant for the shadow cone, where it enters through the 0.27 deg solar radius).
"""
from __future__ import annotations

import math

from . import frames, timescales

AU = 149597870700.0            # m, IAU 2012 Resolution B2
R_SUN = 695700000.0            # m, IAU 2015 Resolution B3 nominal solar radius
_DEG = math.pi / 180.0


def _sun_mod(jd_utc: float):
    n = jd_utc + timescales.TT_MINUS_UTC / timescales.SECONDS_PER_DAY - timescales.JD_J2000
    g = (357.528 + 0.9856003 * n) * _DEG
    lam = (280.460 + 0.9856474 * n) * _DEG + (1.915 * math.sin(g) + 0.020 * math.sin(2.0 * g)) * _DEG
    eps = (23.439 - 0.0000004 * n) * _DEG
    dist = (1.00014 - 0.01671 * math.cos(g) - 0.00014 * math.cos(2.0 * g)) * AU
    sl = math.sin(lam)
    return (dist * math.cos(lam), dist * math.cos(eps) * sl, dist * math.sin(eps) * sl)


def sun_position_I(jd_utc: float):
    """Geocentric sun position (m) in the inertial frame (GCRF ~ J2000)."""
    c = frames.mod_from_j2000(jd_utc)
    x, y, z = _sun_mod(jd_utc)
    return (c[0][0] * x + c[1][0] * y + c[2][0] * z,
            c[0][1] * x + c[1][1] * y + c[2][1] * z,
            c[0][2] * x + c[1][2] * y + c[2][2] * z)


def sun_direction_I(jd_utc: float):
    """Unit vector from the Earth's centre to the sun, inertial frame."""
    x, y, z = sun_position_I(jd_utc)
    n = math.sqrt(x * x + y * y + z * z)
    return (x / n, y / n, z / n)
