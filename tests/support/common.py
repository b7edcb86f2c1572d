"""Shared helpers of the fmus/common tests (no tests here): the C functions of fmus/common,
compiled with every function visible (tests/support/clib.py), wrapped so that a test calls them with
Python numbers and sequences and gets tuples back (3x3 matrices as tuples of rows).

    from support.common import C
    C.dcm((0, 0, 0, 1))            # ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    C.field_I(field, r_I, jd)      # field = C.GeoField(kind, degree); ValueError outside the years
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, c_char_p, c_double, c_int, c_int32, c_int64

import numpy as np

from support import clib

_lib = clib.common()
_D = POINTER(c_double)
GEO_MAX_DEGREE = 13
GEO_YEAR_MIN, GEO_YEAR_MAX = 1900.0, 2035.0
_MAX_HARMONICS = (GEO_MAX_DEGREE + 2) * (GEO_MAX_DEGREE + 3) // 2


def _fn(name, res, *args):
    return clib.fn(_lib, name, res, *args)


def _rows(flat):
    return tuple(tuple(flat[3 * i:3 * i + 3]) for i in range(3))


def _arr(x):
    """A C double array of a number, a sequence, a sequence of rows or a numpy array."""
    flat = np.ravel(np.asarray(x, dtype=float))
    return (c_double * flat.size)(*flat.tolist())


class _GeoFieldStruct(ctypes.Structure):
    """geomagnetic.h's GeoField."""
    _fields_ = [("kind", c_int32), ("degree", c_int32), ("segment", c_int32), ("n_harmonics", c_int32),
                ("factors", c_double * ((GEO_MAX_DEGREE + 2) ** 2)),
                ("weights", c_double * (6 * 2 * _MAX_HARMONICS))]


class _Common:
    def __init__(self):
        self.lib = _lib
        f = _fn
        self._v3 = {n: f(f"rot_{n}", None, _D, _D, _D) for n in ("cross", "add", "sub")}
        self._dot = f("rot_dot", c_double, _D, _D)
        self._norm = f("rot_norm", c_double, _D)
        self._clamp = f("rot_clamp", c_double, c_double, c_double)
        self._unit = f("rot_unit", None, _D, _D)
        self._mv = f("rot_mv", None, _D, _D, _D)
        self._mtv = f("rot_mtv", None, _D, _D, _D)
        self._mm = f("rot_mm", None, _D, _D, _D)
        self._transpose = f("rot_transpose", None, _D, _D)
        self._inv3 = f("rot_inv3", c_int, _D, _D)
        self._q1 = {n: f(f"rot_{n}", None, _D, _D) for n in ("qnormalize", "qconj", "qpositive")}
        self._qnorm = f("rot_qnorm", c_double, _D)
        self._qmul = f("rot_qmul", None, _D, _D, _D)
        self._dcm = f("rot_dcm", None, _D, _D)
        self._rotate = f("rot_rotate", None, _D, _D, _D)
        self._quat_from_dcm = f("rot_quat_from_dcm", None, _D, _D)
        self._axis_angle = f("rot_quat_from_axis_angle", None, _D, c_double, _D)
        self._angle = f("rot_rotation_angle", c_double, _D)
        self._qdot = f("rot_qdot", None, _D, _D, _D)
        self._elementary = f("rot_elementary", c_int, c_int, c_double, _D)
        self._euler_valid = f("rot_euler_valid", c_int, c_int)
        self._euler = {n: f(f"rot_{n}", c_int, c_int, _D, _D)
                       for n in ("dcm_from_euler", "euler_from_dcm", "quat_from_euler", "euler_from_quat")}
        self._jd_from_iso = f("ts_jd_from_iso", c_int, c_char_p, _D)
        self._calendar_year = f("ts_calendar_year", c_int64, c_double)
        self._t1 = {n: f(f"ts_{n}", c_double, c_double) for n in ("decimal_year", "centuries_tt", "gmst")}
        self._period = f("orbit_period", c_double, c_double, c_double)
        self._raan_rate = f("orbit_raan_rate_j2", c_double, c_double, c_double, c_double)
        self._e2rv = f("orbit_elements_to_rv", None, *[c_double] * 7, _D, _D)
        self._rv2e = f("orbit_rv_to_elements", None, _D, _D, c_double, _D)
        self._gravity = f("orbit_gravity_accel", None, _D, c_int, _D)
        self._rk4 = f("orbit_rk4_step", None, _D, _D, c_double, c_int, _D, _D)
        self._frame = {n: f(f"frames_{n}", None, _D, _D, _D) for n in ("orbit_frame", "lvlh_frame")}
        self._jd9 = {n: f(f"frames_{n}", None, c_double, _D) for n in ("mod_from_j2000", "eci_to_ecef")}
        self._precession = f("frames_precession_angles", None, c_double, _D)
        self._sun = {n: f(f"sun_{n}", None, c_double, _D) for n in ("position_mod", "position_I", "direction_I")}
        self._illumination = f("shadow_illumination", c_double, _D, _D)
        self._density = f("atm_density", c_double, c_double)
        G = POINTER(_GeoFieldStruct)
        self._geo_init = f("geo_init", c_int, G, c_int, c_int)
        self._geo_segment = f("geo_segment", c_int, c_double)
        self._geo_ecef = f("geo_field_ecef", c_int, G, _D, c_double, _D)
        self._geo_I = f("geo_field_I", c_int, G, _D, c_double, _D)
        self._geo_moment = f("geo_dipole_moment", c_int, c_double, _D)
        self._geo_dipole = f("geo_dipole_field", None, _D, _D, _D)

    # ---------------------------------------------------------------- rotation
    def _out(self, f, n, *args):
        o = clib.zeros(n)
        f(*args, o)
        return tuple(o)

    def dot(self, a, b):
        return self._dot(_arr(a), _arr(b))

    def cross(self, a, b):
        return self._out(self._v3["cross"], 3, _arr(a), _arr(b))

    def add(self, a, b):
        return self._out(self._v3["add"], 3, _arr(a), _arr(b))

    def sub(self, a, b):
        return self._out(self._v3["sub"], 3, _arr(a), _arr(b))

    def norm(self, a):
        return self._norm(_arr(a))

    def clamp(self, x, limit):
        return self._clamp(x, limit)

    def unit(self, a):
        return self._out(self._unit, 3, _arr(a))

    def mv(self, m, v):
        return self._out(self._mv, 3, _arr(m), _arr(v))

    def mtv(self, m, v):
        return self._out(self._mtv, 3, _arr(m), _arr(v))

    def mm(self, a, b):
        return _rows(self._out(self._mm, 9, _arr(a), _arr(b)))

    def transpose(self, m):
        return _rows(self._out(self._transpose, 9, _arr(m)))

    def inv3(self, m):
        o = clib.zeros(9)
        if self._inv3(_arr(m), o):
            raise ZeroDivisionError("singular matrix")
        return _rows(tuple(o))

    def qnorm(self, q):
        return self._qnorm(_arr(q))

    def qnormalize(self, q):
        return self._out(self._q1["qnormalize"], 4, _arr(q))

    def qconj(self, q):
        return self._out(self._q1["qconj"], 4, _arr(q))

    def qpositive(self, q):
        return self._out(self._q1["qpositive"], 4, _arr(q))

    def qmul(self, q, p):
        return self._out(self._qmul, 4, _arr(q), _arr(p))

    def dcm(self, q):
        return _rows(self._out(self._dcm, 9, _arr(q)))

    def rotate(self, q, v):
        return self._out(self._rotate, 3, _arr(q), _arr(v))

    def quat_from_dcm(self, c):
        return self._out(self._quat_from_dcm, 4, _arr(c))

    def quat_from_axis_angle(self, axis, angle):
        return self._out(self._axis_angle, 4, _arr(axis), angle)

    def rotation_angle(self, q):
        return self._angle(_arr(q))

    def qdot(self, q, w):
        return self._out(self._qdot, 4, _arr(q), _arr(w))

    def elementary(self, axis, angle):
        o = clib.zeros(9)
        if self._elementary(axis, angle, o):
            raise ValueError(f"axis must be 1, 2 or 3, got {axis}")
        return _rows(tuple(o))

    def euler_valid(self, seq):
        return bool(self._euler_valid(seq))

    def _euler_call(self, name, seq, x, n):
        o = clib.zeros(n)
        if self._euler[name](seq, _arr(x), o):
            raise ValueError(f"unknown Euler sequence {seq}")
        return tuple(o)

    def dcm_from_euler(self, seq, t):
        return _rows(self._euler_call("dcm_from_euler", seq, t, 9))

    def euler_from_dcm(self, seq, c):
        return self._euler_call("euler_from_dcm", seq, c, 3)

    def quat_from_euler(self, seq, t):
        return self._euler_call("quat_from_euler", seq, t, 4)

    def euler_from_quat(self, seq, q):
        return self._euler_call("euler_from_quat", seq, q, 3)

    # ---------------------------------------------------------------- timescales
    def jd_from_iso(self, text: str) -> float:
        jd = c_double()
        if self._jd_from_iso(text.encode(), ctypes.byref(jd)):
            raise ValueError(f"epoch {text!r} is malformed or impossible")
        return jd.value

    def calendar_year(self, jd):
        return self._calendar_year(jd)

    def decimal_year(self, jd):
        return self._t1["decimal_year"](jd)

    def centuries_tt(self, jd):
        return self._t1["centuries_tt"](jd)

    def gmst(self, jd):
        return self._t1["gmst"](jd)

    # ---------------------------------------------------------------- orbit
    MU_EARTH, R_EARTH, J2, OMEGA_EARTH = 3.986004418e14, 6378137.0, 1.0826261738522e-3, 7.292115e-5

    def period(self, a, mu=MU_EARTH):
        return self._period(a, mu)

    def raan_rate_j2(self, a, e, i):
        return self._raan_rate(a, e, i)

    def elements_to_rv(self, a, e, i, raan, argp, nu, mu=MU_EARTH):
        r, v = clib.zeros(3), clib.zeros(3)
        self._e2rv(a, e, i, raan, argp, nu, mu, r, v)
        return tuple(r), tuple(v)

    def rv_to_elements(self, r, v, mu=MU_EARTH):
        return self._out(self._rv2e, 6, _arr(r), _arr(v), mu)

    def gravity_accel(self, r, j2_on):
        return self._out(self._gravity, 3, _arr(r), int(j2_on))

    def rk4_step(self, r, v, dt, j2_on):
        ro, vo = clib.zeros(3), clib.zeros(3)
        self._rk4(_arr(r), _arr(v), dt, int(j2_on), ro, vo)
        return tuple(ro), tuple(vo)

    # ---------------------------------------------------------------- frames, sun, shadow, atmosphere
    ARCSEC = 3.141592653589793 / (180.0 * 3600.0)

    def orbit_frame(self, r, v):
        return _rows(self._out(self._frame["orbit_frame"], 9, _arr(r), _arr(v)))

    def lvlh_frame(self, r, v):
        return _rows(self._out(self._frame["lvlh_frame"], 9, _arr(r), _arr(v)))

    def precession_angles(self, jd):
        return self._out(self._precession, 3, jd)

    def mod_from_j2000(self, jd):
        return _rows(self._out(self._jd9["mod_from_j2000"], 9, jd))

    def eci_to_ecef(self, jd):
        return _rows(self._out(self._jd9["eci_to_ecef"], 9, jd))

    AU, R_SUN = 149597870700.0, 695700000.0

    def sun_position_mod(self, jd):
        return self._out(self._sun["position_mod"], 3, jd)

    def sun_position_I(self, jd):
        return self._out(self._sun["position_I"], 3, jd)

    def sun_direction_I(self, jd):
        return self._out(self._sun["direction_I"], 3, jd)

    def illumination(self, r, r_sun):
        return self._illumination(_arr(r), _arr(r_sun))

    def density(self, altitude_m):
        return self._density(altitude_m)

    # ---------------------------------------------------------------- geomagnetic
    def GeoField(self, kind: int = 0, degree: int = GEO_MAX_DEGREE):
        g = _GeoFieldStruct()
        if self._geo_init(ctypes.byref(g), kind, degree):
            raise ValueError(f"field model kind {kind} / degree {degree} invalid")
        return g

    def segment(self, year):
        return self._geo_segment(year)

    def _geo(self, f, g, r, t):
        o = clib.zeros(3)
        if f(ctypes.byref(g), _arr(r), t, o):
            raise ValueError(f"date outside the IGRF-14 range {GEO_YEAR_MIN:.0f} .. {GEO_YEAR_MAX:.0f}")
        return tuple(o)

    def field_ecef(self, g, r_ecef, year):
        return self._geo(self._geo_ecef, g, r_ecef, year)

    def field_I(self, g, r_I, jd):
        return self._geo(self._geo_I, g, r_I, jd)

    def dipole_moment(self, year):
        o = clib.zeros(3)
        if self._geo_moment(year, o):
            raise ValueError("date outside the IGRF-14 range")
        return tuple(o)

    def dipole_field(self, m, r):
        return self._out(self._geo_dipole, 3, _arr(m), _arr(r))


C = _Common()
