"""Keplerian elements <-> inertial state, two-body + J2 gravity, period and J2 nodal rate.

Frame: the inertial frame I (GCRF, treated as J2000; see frames.py). Units m, m/s, rad.

Elements -> state (Vallado 4th ed., Alg. 10 "COE2RV"): with p = a (1 - e^2),

    r_PQW = p / (1 + e cos nu) (cos nu, sin nu, 0),  v_PQW = sqrt(mu / p) (-sin nu, e + cos nu, 0),
    r_I = R3(-raan) R1(-i) R3(-argp) r_PQW  (same for v).

State -> elements (Vallado Alg. 9 "RV2COE"), with the usual conventions at the singular
geometries so that the round trip r, v -> elements -> r, v is exact (no NaN):
  * circular (e < 1e-11): argp = 0 and nu is the argument of latitude u;
  * equatorial (sin i < 1e-11): raan = 0 and argp is the longitude of periapsis;
  * circular equatorial: raan = argp = 0 and nu is the true longitude.
All angles are returned in [0, 2 pi), i in [0, pi]. Elliptic orbits only (0 <= e < 1).

Gravity (Vallado eq. 8-30 for the zonal J2 term; Montenbruck & Gill eq. 3.33 give the same):

    a = -mu r / |r|^3 - (3/2) J2 mu R^2 / |r|^5 * ((1 - 5 z^2/r^2) x, (1 - 5 z^2/r^2) y, (3 - 5 z^2/r^2) z)

The J2 acceleration is written in I, i.e. the Earth's figure axis is taken as the I z axis:
precession since J2000 tilts the true pole by about 0.006 deg per decade, a relative error of
order 1e-4 in the J2 term itself.

Secular nodal regression (Vallado eq. 9-41): raan_dot = -(3/2) n J2 (R/p)^2 cos i, n = sqrt(mu/a^3).

Constants: EGM2008 / WGS-84 (mu, J2, equatorial radius, rotation rate).
"""
from __future__ import annotations

import math

MU_EARTH = 3.986004418e14      # m^3/s^2, EGM2008 / WGS-84 GM
R_EARTH = 6378137.0            # m, WGS-84 equatorial radius (also the J2 reference radius)
J2 = 1.0826261738522e-3        # EGM2008: J2 = -sqrt(5) Cbar20, Cbar20 = -4.84165143790815e-4
OMEGA_EARTH = 7.292115e-5      # rad/s, WGS-84 mean rotation rate

TWO_PI = 2.0 * math.pi
_SMALL = 1e-11


def period(a: float, mu: float = MU_EARTH) -> float:
    """Two-body orbital period (s) of semi-major axis a (m)."""
    return TWO_PI * math.sqrt(a * a * a / mu)


def raan_rate_j2(a: float, e: float, i: float) -> float:
    """Secular J2 rate of the right ascension of the ascending node (rad/s)."""
    p = a * (1.0 - e * e)
    n = math.sqrt(MU_EARTH / (a * a * a))
    return -1.5 * n * J2 * (R_EARTH / p) ** 2 * math.cos(i)


def elements_to_rv(a: float, e: float, i: float, raan: float, argp: float, nu: float,
                   mu: float = MU_EARTH):
    """Inertial position (m) and velocity (m/s) tuples from classical elements."""
    p = a * (1.0 - e * e)
    cn, sn = math.cos(nu), math.sin(nu)
    rr = p / (1.0 + e * cn)
    vk = math.sqrt(mu / p)
    rp, rq = rr * cn, rr * sn
    vp, vq = -vk * sn, vk * (e + cn)
    cO, sO = math.cos(raan), math.sin(raan)
    cw, sw = math.cos(argp), math.sin(argp)
    ci, si = math.cos(i), math.sin(i)
    # columns P and Q of R3(-raan) R1(-i) R3(-argp)
    px, py, pz = cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si
    qx, qy, qz = -cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si
    return ((px * rp + qx * rq, py * rp + qy * rq, pz * rp + qz * rq),
            (px * vp + qx * vq, py * vp + qy * vq, pz * vp + qz * vq))


def _angle(cos_value: float, sin_sign: float) -> float:
    """acos clipped to [-1, 1], mirrored to (pi, 2 pi) when sin_sign < 0."""
    ang = math.acos(max(-1.0, min(1.0, cos_value)))
    return TWO_PI - ang if sin_sign < 0.0 else ang


def rv_to_elements(r, v, mu: float = MU_EARTH):
    """(a, e, i, raan, argp, nu) from an inertial elliptic state (see module doc for the
    conventions at e = 0 and i = 0)."""
    rx, ry, rz = r
    vx, vy, vz = v
    rn = math.sqrt(rx * rx + ry * ry + rz * rz)
    v2 = vx * vx + vy * vy + vz * vz
    hx, hy, hz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    rv = rx * vx + ry * vy + rz * vz
    # eccentricity vector e = ((v^2 - mu/r) r - (r.v) v) / mu
    k = v2 - mu / rn
    ex, ey, ez = (k * rx - rv * vx) / mu, (k * ry - rv * vy) / mu, (k * rz - rv * vz) / mu
    e = math.sqrt(ex * ex + ey * ey + ez * ez)
    a = 1.0 / (2.0 / rn - v2 / mu)
    i = math.acos(max(-1.0, min(1.0, hz / hn)))
    nx, ny = -hy, hx                       # node vector z x h
    nn = math.hypot(nx, ny)
    equatorial = nn < _SMALL * hn
    circular = e < _SMALL
    if equatorial:
        raan = 0.0
        nx, ny, nn = 1.0, 0.0, 1.0         # measure from the I x axis
    else:
        raan = _angle(nx / nn, ny)
    # in-plane reference direction for the angles below, and its 90-deg partner (h x n)/|h|
    retro = 1.0 if hz >= 0.0 else -1.0
    if circular:
        argp = 0.0
        ref = (nx / nn, ny / nn, 0.0)
    else:
        nd = (nx * ex + ny * ey) / (nn * e)
        if equatorial:
            argp = _angle(nd, retro * ey)      # longitude of periapsis, sense of motion
        else:
            argp = _angle(nd, ez)
        ref = (ex / e, ey / e, ez / e)
    # true anomaly measured from ref in the sense of motion: sin from (ref x r).h
    c = (ref[0] * rx + ref[1] * ry + ref[2] * rz) / rn
    sx = ref[1] * rz - ref[2] * ry
    sy = ref[2] * rx - ref[0] * rz
    sz = ref[0] * ry - ref[1] * rx
    nu = _angle(c, sx * hx + sy * hy + sz * hz)
    return a, e, i, raan, argp, nu


def gravity_accel(r, j2_on: bool):
    """Two-body (+ J2 when j2_on) gravitational acceleration (m/s^2) at inertial r (m)."""
    x, y, z = r
    r2 = x * x + y * y + z * z
    rn = math.sqrt(r2)
    k = -MU_EARTH / (r2 * rn)
    if not j2_on:
        return (k * x, k * y, k * z)
    z2 = 5.0 * z * z / r2
    kj = 1.5 * J2 * R_EARTH * R_EARTH / r2 * k    # k < 0 carries the minus sign
    return (k * x + kj * (1.0 - z2) * x, k * y + kj * (1.0 - z2) * y, k * z + kj * (3.0 - z2) * z)
