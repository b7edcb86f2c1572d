"""Reference frames: local orbital frames of the two seed papers, and inertial -> Earth-fixed.

Inertial frame I: GCRF, treated as J2000 (the 17-mas frame bias between them is neglected).
All matrices C_XI are direction-cosine matrices with v_X = C_XI v_I; their rows are the X axes
written in I (project convention, README).

Seed 001 local orbital frame O: x_O = r/|r| (zenith), z_O = h/|h| (orbit normal, h = r x v),
y_O = z_O x x_O (along-track on a circular orbit).
Seed 000 LVLH frame L: z_L = -r/|r| (nadir), y_L = -h/|h|, x_L = y_L x z_L (along-track on a
circular orbit). On any orbit L relabels O: x_L = y_O, y_L = -z_O, z_L = -x_O.

Inertial -> Earth-fixed (Vallado 4th ed., sec. 3.7, IAU-76/FK5 reduction without nutation and
polar motion):

    C_EI = R3(GMST) P^T,   P^T = R3(-z) R2(theta) R3(-zeta)      (J2000 -> mean of date)

with the IAU 1976 precession angles (Lieske et al. 1977; Vallado eq. 3-88), T in TT centuries:

    zeta  = 2306.2181" T + 0.30188" T^2 + 0.017998" T^3
    theta = 2004.3109" T - 0.42665" T^2 - 0.041833" T^3
    z     = 2306.2181" T + 1.09468" T^2 + 0.018203" T^3

and GMST from timescales.gmst (IAU 1982, UT1 = UTC). R_n are elementary frame rotations.

Neglected, and the size of each as an angle of the Earth-fixed frame: nutation (|dpsi| < 17.3",
|deps| < 9.3"; together with the equation of the equinoxes they move the frame by up to ~20"),
UT1 - UTC (< 0.9 s of rotation, < 13.5"), polar motion (< 0.5"), frame bias (0.02"). The bound
is about 35" (1.7e-4 rad, 1.2 km of position at 7000 km). Measured against astropy GCRS -> ITRS
(IAU 2006/2000A, IERS UT1 and polar motion) 2020-2026: 7-9". The precession matrix equals
ERFA's pmat76 to 2e-16.
"""
from __future__ import annotations

import math

from . import timescales

ARCSEC = math.pi / (180.0 * 3600.0)


def orbit_frame(r, v):
    """C_OI of seed 001's local orbital frame (x zenith, z orbit normal, y = z x x)."""
    rx, ry, rz = r
    vx, vy, vz = v
    rn = math.sqrt(rx * rx + ry * ry + rz * rz)
    x1, x2, x3 = rx / rn, ry / rn, rz / rn
    hx, hy, hz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx    # h = r x v
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    z1, z2, z3 = hx / hn, hy / hn, hz / hn
    return ((x1, x2, x3), (z2 * x3 - z3 * x2, z3 * x1 - z1 * x3, z1 * x2 - z2 * x1), (z1, z2, z3))


def lvlh_frame(r, v):
    """C_LI of seed 000's LVLH frame (z nadir, y = -h/|h|, x = y x z)."""
    x_o, y_o, z_o = orbit_frame(r, v)
    return (y_o, (-z_o[0], -z_o[1], -z_o[2]), (-x_o[0], -x_o[1], -x_o[2]))


def precession_angles(jd_utc: float):
    """IAU 1976 precession angles (zeta, theta, z) in rad."""
    t = timescales.centuries_tt(jd_utc)
    zeta = ((0.017998 * t + 0.30188) * t + 2306.2181) * t * ARCSEC
    theta = ((-0.041833 * t - 0.42665) * t + 2004.3109) * t * ARCSEC
    z = ((0.018203 * t + 1.09468) * t + 2306.2181) * t * ARCSEC
    return zeta, theta, z


def _r3_r2_r3(a1: float, a2: float, a3: float):
    """R3(a3) R2(a2) R3(a1), elementary frame rotations."""
    c1, s1 = math.cos(a1), math.sin(a1)
    c2, s2 = math.cos(a2), math.sin(a2)
    c3, s3 = math.cos(a3), math.sin(a3)
    return ((c3 * c2 * c1 - s3 * s1, c3 * c2 * s1 + s3 * c1, -c3 * s2),
            (-s3 * c2 * c1 - c3 * s1, -s3 * c2 * s1 + c3 * c1, s3 * s2),
            (s2 * c1, s2 * s1, c2))


def mod_from_j2000(jd_utc: float):
    """C_MI: J2000 -> mean equator and equinox of date (IAU 1976 precession)."""
    zeta, theta, z = precession_angles(jd_utc)
    return _r3_r2_r3(-zeta, theta, -z)


def eci_to_ecef(jd_utc: float):
    """C_EI: inertial (J2000) -> Earth-fixed, precession + GMST (see module doc)."""
    zeta, theta, z = precession_angles(jd_utc)
    # R3(GMST) R3(-z) = R3(GMST - z)
    return _r3_r2_r3(-zeta, theta, timescales.gmst(jd_utc) - z)
