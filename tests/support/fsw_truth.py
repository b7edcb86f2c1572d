"""Truth for driving the AdcsFsw core (fmus.core.Core) in these tests, written here with numpy,
independently of fmus/common: a circular two-body orbit, the sun's direction (Astronomical
Almanac low-precision formulae, 0.01 deg), a cylindrical Earth shadow, the project's quaternion
convention (scalar last, v_B = C(q_BA) v_A, C(q) = (eta^2 - e.e) I + 2 e e^T - 2 eta [e x]).
"""
from __future__ import annotations

import datetime as dt
import math
import warnings

import numpy as np

from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.core import Core
from support.cores import core_values

MU_EARTH, R_EARTH = 3.986004418e14, 6378137.0
CUBE_NORMALS = np.array([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)], float)


def jd_of(epoch_jd: float, t: float) -> float:
    return epoch_jd + t / 86400.0


def sun_direction_I(jd: float) -> np.ndarray:
    """Unit vector Earth -> sun, mean equator and equinox (Astronomical Almanac, C5)."""
    n = jd - 2451545.0
    L = math.radians(280.460 + 0.9856474 * n)
    g = math.radians(357.528 + 0.9856003 * n)
    lam = L + math.radians(1.915) * math.sin(g) + math.radians(0.020) * math.sin(2.0 * g)
    eps = math.radians(23.439 - 4e-7 * n)
    return np.array([math.cos(lam), math.cos(eps) * math.sin(lam), math.sin(eps) * math.sin(lam)])


def field_I(r_I: np.ndarray, jd: float) -> np.ndarray:
    """IGRF-14 (ppigrf, degree 13) at the inertial position r_I (m), inertial axes (T): the
    Earth turned by the mean sidereal angle (precession and nutation neglected, 0.4 deg)."""
    import ppigrf
    gmst = math.radians((280.46061837 + 360.98564736629 * (jd - 2451545.0)) % 360.0)
    c, s = math.cos(gmst), math.sin(gmst)
    C_EI = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    x, y, z = C_EI @ r_I
    r = math.sqrt(x * x + y * y + z * z)
    theta, phi = math.acos(z / r), math.atan2(y, x)
    when = dt.datetime(2000, 1, 1, 12) + dt.timedelta(days=jd - 2451545.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b_r, b_t, b_p = (float(np.ravel(v)[0]) for v in ppigrf.igrf_gc(r / 1e3, math.degrees(theta),
                                                                        math.degrees(phi), when))
    st, ct, sp, cp = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
    B_E = b_r * np.array([st * cp, st * sp, ct]) + b_t * np.array([ct * cp, ct * sp, -st]) + b_p * np.array([-sp, cp, 0.0])
    return 1e-9 * (C_EI.T @ B_E)


def in_shadow(r: np.ndarray, s: np.ndarray) -> bool:
    """Cylindrical shadow: behind the Earth and within R_E of the Earth-sun line."""
    rs = float(r @ s)
    return rs < 0.0 and float(np.linalg.norm(r - rs * s)) < R_EARTH


class CircularOrbit:
    """r(t) = a (cos u P + sin u Q), u = u0 + n t, with P the ascending node's direction and Q
    90 deg ahead in the orbit plane (inclination i, RAAN raan)."""

    def __init__(self, a: float, inc: float, raan: float, u0: float):
        self.a, self.u0 = a, u0
        self.n = math.sqrt(MU_EARTH / a ** 3)
        co, so, ci, si = math.cos(raan), math.sin(raan), math.cos(inc), math.sin(inc)
        self.P = np.array([co, so, 0.0])
        self.Q = np.array([-so * ci, co * ci, si])

    def rv(self, t: float):
        u = self.u0 + self.n * t
        r = self.a * (math.cos(u) * self.P + math.sin(u) * self.Q)
        v = self.a * self.n * (-math.sin(u) * self.P + math.cos(u) * self.Q)
        return r, v

    def C_LI(self, t: float) -> np.ndarray:
        """LVLH of Dumitriu and Secara: z nadir, y anti-normal, x = y x z (rows: its axes in I)."""
        r, v = self.rv(t)
        z = -r / np.linalg.norm(r)
        y = -np.cross(r, v) / np.linalg.norm(np.cross(r, v))
        return np.array([np.cross(y, z), y, z])

    def C_OI(self, t: float) -> np.ndarray:
        """Orbit frame of Carrara et al.: x zenith, z orbit normal, y = z x x."""
        r, v = self.rv(t)
        x = r / np.linalg.norm(r)
        z = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
        return np.array([x, np.cross(z, x), z])


def dcm(q) -> np.ndarray:
    e, n = np.asarray(q[:3], float), float(q[3])
    ex = np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])
    return (n * n - e @ e) * np.eye(3) + 2.0 * np.outer(e, e) - 2.0 * n * ex


def quat(c) -> np.ndarray:
    """q with dcm(q) = c (Shepperd's method, scalar last, eta >= 0)."""
    c = np.asarray(c, float)
    tr = np.trace(c)
    k = int(np.argmax([c[0, 0], c[1, 1], c[2, 2], tr]))
    if k == 3:
        q = np.array([c[1, 2] - c[2, 1], c[2, 0] - c[0, 2], c[0, 1] - c[1, 0], 1.0 + tr])
    else:
        i, j, m = k, (k + 1) % 3, (k + 2) % 3
        q = np.zeros(4)
        q[i] = 1.0 + 2.0 * c[i, i] - tr
        q[j], q[m] = c[i, j] + c[j, i], c[i, m] + c[m, i]
        q[3] = c[j, m] - c[m, j]
    q = q / np.linalg.norm(q)
    return q if q[3] >= 0.0 else -q


def qdot(q, w) -> np.ndarray:
    """Kinematics of q_BI with w = w_BI_B (Carrara et al., eq. 5)."""
    e, n = q[:3], q[3]
    return 0.5 * np.concatenate([n * w - np.cross(w, e), [-(w @ e)]])


def angle_deg(c) -> float:
    """Principal angle of the rotation c."""
    return math.degrees(math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(c) - 1.0)))))


def css_currents(s_B, lit: bool) -> tuple:
    """Ideal cube sun sensors: I_k = max(0, n_k . s) in sunlight, zero in shadow."""
    return tuple(max(0.0, float(n @ s_B)) if lit else 0.0 for n in CUBE_NORMALS)


def fsw_core(spacecraft: dict, params: dict, inputs: dict) -> Core:
    """The AdcsFsw core with a reference spacecraft's values (fmus.common: CONASAT, GOLIAT) and
    `params`, initialised at t = 0."""
    declared = {v.name for v in ADCS_FSW.of("parameter")}
    core = Core.load("AdcsFsw")
    core.setup(0.0)
    core.enter_init()
    core.set(core_values(ADCS_FSW, "parameter", {**{k: v for k, v in spacecraft.items() if k in declared}, **params}))
    core.set(inputs)
    core.exit_init()
    return core
