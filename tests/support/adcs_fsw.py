"""Helpers of the flight-software tests (no tests here): the C functions of fmus/adcs_fsw
through tests/support/clib.py with ctypes mirrors of the structs of state.h, rotations written here in
numpy (seed 001 eq. 3, the project's scalar-last convention), the AdcsFsw core through
fmus.core.Core, a truth world (circular orbit, IGRF-14 degree 13, sun, cylindrical shadow) with
ideal sensors, and a rigid-body + wheels plant for closed loops.

The truth world is independent of the FSW's onboard models where it matters: the orbit is
analytic (Keplerian circle, no J2; the FSW propagates GNSS fixes with RK4 and J2), the field is
IGRF degree 13 (the FSW uses degree 8), the shadow is a cylinder.
"""
from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, Structure, c_char_p, c_double, c_int, c_int64

import numpy as np

from fmus.adcs_fsw.interface import ADCS_FSW
from support import clib
from support.cores import ModelCore, core_values
from support.fmu_harness import flat

D = POINTER(c_double)
DEG = math.pi / 180.0
RPM = 2.0 * math.pi / 60.0
MU_EARTH, R_EARTH = 3.986004418e14, 6378137.0
EPOCH = "2026-03-20T00:00:00Z"
A_ORBIT = R_EARTH + 630e3
INC = math.radians(25.0)
N_ORBIT = math.sqrt(MU_EARTH / A_ORBIT ** 3)
NORMALS = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
           (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0))
MAX_WHEELS = 4


# ---------------------------------------------------------------- rotations (numpy)
def dcm(q) -> np.ndarray:
    """C(q) = (eta^2 - e.e) I + 2 e e^T - 2 eta [e x] (seed 001 eq. 3), q scalar last."""
    e1, e2, e3, n = (float(x) for x in q)
    return np.array([[n * n + e1 * e1 - e2 * e2 - e3 * e3, 2.0 * (e1 * e2 + n * e3), 2.0 * (e1 * e3 - n * e2)],
                     [2.0 * (e1 * e2 - n * e3), n * n - e1 * e1 + e2 * e2 - e3 * e3, 2.0 * (e2 * e3 + n * e1)],
                     [2.0 * (e1 * e3 + n * e2), 2.0 * (e2 * e3 - n * e1), n * n - e1 * e1 - e2 * e2 + e3 * e3]])


def qmul(q, p) -> np.ndarray:
    """The product with dcm(qmul(q, p)) = dcm(q) dcm(p)."""
    q1, q2, q3, q4 = q
    p1, p2, p3, p4 = p
    return np.array([q4 * p1 + p4 * q1 - (q2 * p3 - q3 * p2), q4 * p2 + p4 * q2 - (q3 * p1 - q1 * p3),
                     q4 * p3 + p4 * q3 - (q1 * p2 - q2 * p1), q4 * p4 - (q1 * p1 + q2 * p2 + q3 * p3)])


def cross(a, b) -> np.ndarray:
    """a x b (numpy's cross costs 50 times more on 3-vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def qconj(q) -> np.ndarray:
    return np.array([-q[0], -q[1], -q[2], q[3]])


def qpositive(q) -> np.ndarray:
    q = np.asarray(q, float)
    return q if q[3] >= 0.0 else -q


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def quat_from_axis_angle(axis, angle) -> np.ndarray:
    a = unit(axis)
    return np.array([*(a * math.sin(0.5 * angle)), math.cos(0.5 * angle)])


def quat_from_dcm(c) -> np.ndarray:
    """The unit quaternion (eta >= 0) of a rotation matrix (largest-component method)."""
    c = np.asarray(c, float)
    tr = np.trace(c)
    k = int(np.argmax([c[0, 0], c[1, 1], c[2, 2], tr]))
    if k == 3:
        q4 = 0.5 * math.sqrt(1.0 + tr)
        q = [(c[1, 2] - c[2, 1]) / (4 * q4), (c[2, 0] - c[0, 2]) / (4 * q4), (c[0, 1] - c[1, 0]) / (4 * q4), q4]
    else:
        i, j, l = k, (k + 1) % 3, (k + 2) % 3
        qi = 0.5 * math.sqrt(1.0 + 2.0 * c[i, i] - tr)
        q = [0.0] * 4
        q[i] = qi
        q[j] = (c[i, j] + c[j, i]) / (4 * qi)
        q[l] = (c[i, l] + c[l, i]) / (4 * qi)
        q[3] = (c[j, l] - c[l, j]) / (4 * qi)
    return qpositive(np.array(q) / np.linalg.norm(q))


def rotation_angle(q) -> float:
    return 2.0 * math.atan2(float(np.linalg.norm(q[:3])), abs(float(q[3])))


def elementary(axis: int, t: float) -> np.ndarray:
    """R_axis(t), the frame rotation about body axis 1, 2 or 3."""
    c, s = math.cos(t), math.sin(t)
    if axis == 1:
        return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])
    if axis == 2:
        return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def quat_from_euler123(angles) -> np.ndarray:
    """C = R3(t3) R2(t2) R1(t1)."""
    return quat_from_dcm(elementary(3, angles[2]) @ elementary(2, angles[1]) @ elementary(1, angles[0]))


def euler123(c) -> np.ndarray:
    """The 1-2-3 angles of C = R3(t3) R2(t2) R1(t1) (|t2| < pi/2)."""
    c = np.asarray(c, float)
    return np.array([math.atan2(-c[2, 1], c[2, 2]), math.asin(c[2, 0]), math.atan2(-c[1, 0], c[0, 0])])


def qdot(q, w) -> np.ndarray:
    """q_dot = 1/2 Omega(w) q (seed 001 eq. 5)."""
    e1, e2, e3, n = q
    wx, wy, wz = w
    return 0.5 * np.array([wz * e2 - wy * e3 + wx * n, -wz * e1 + wx * e3 + wy * n,
                           wy * e1 - wx * e2 + wz * n, -(wx * e1 + wy * e2 + wz * e3)])


# ---------------------------------------------------------------- the C functions
def lib():
    return clib.model("AdcsFsw")


def fn(name, restype, *argtypes):
    return clib.fn(lib(), name, restype, *argtypes)


def darr(x, n=None):
    """A C double array of the flattened values."""
    flat = np.asarray(x, float).ravel()
    return (c_double * (n or len(flat)))(*flat)


def vec(a, n=None) -> np.ndarray:
    return np.array(a[:n] if n else a[:], float)


class Mekf(Structure):
    """state.h's FswMekf."""
    _fields_ = [("q", c_double * 4), ("b", c_double * 3), ("A", c_double * 9), ("B", c_double * 9),
                ("D", c_double * 9), ("qd", c_double * 9), ("qd_dt", c_double), ("w_meas", c_double * 3),
                ("R", c_double * 9), ("qq", c_double * 3), ("qb", c_double * 3), ("consider", c_int),
                ("Xa", c_double * 9), ("Xb", c_double * 9), ("Pp", c_double * 9), ("field_consider", c_int),
                ("Xsa", c_double * 9), ("Xsb", c_double * 9), ("var_s", c_double), ("tau_s", c_double),
                ("Xna", c_double * 9), ("Xnb", c_double * 9), ("Xra", c_double * 9), ("Xrb", c_double * 9),
                ("var_n", c_double), ("w_n", c_double), ("zeta_n", c_double)]

    def P_reduced(self) -> np.ndarray:
        a, b, d = (np.array(x[:]).reshape(3, 3) for x in (self.A, self.B, self.D))
        return np.block([[a, b], [b.T, d]])


class Rate(Structure):
    """state.h's FswRate."""
    _fields_ = [("dtheta", c_double), ("max_interval", c_double), ("has_ref", c_int), ("valid", c_int),
                ("has_estimate", c_int), ("t_ref", c_double), ("c_ref", c_double * 9), ("w", c_double * 3),
                ("interval", c_double), ("t_estimate", c_double)]


class Persistence(Structure):
    _fields_ = [("n", c_int64), ("count", c_int64)]


class Modes(Structure):
    """state.h's FswModes."""
    _fields_ = [("mode", c_int), ("last_reason", c_int), ("last_faults", c_int), ("n_sep", c_int64),
                ("cycles_in_mode", c_int64), ("rates_low", Persistence), ("faults", Persistence * 4),
                ("two_axis_pointing", Persistence)]


class Mres(Structure):
    """state.h's FswMres."""
    _fields_ = [("J", c_double * 9), ("P", c_double), ("forget", c_double), ("rate_max", c_double),
                ("n", c_int64), ("min_blocks", c_int64), ("blocks", c_int64), ("count", c_int64),
                ("M", c_double * 9), ("c", c_double * 3), ("estimate", c_double * 3), ("open", c_int),
                ("calm", c_int), ("w0", c_double * 3), ("h0", c_double * 3), ("tau", c_double * 3),
                ("S", c_double * 3)]


class DipoleIntegral(Structure):
    _fields_ = [("k", c_double), ("lim", c_double * 3), ("b", c_double * 3)]


class Dumping(Structure):
    _fields_ = [("on_level", c_double), ("off_level", c_double), ("active", c_int)]


class Pid(Structure):
    _fields_ = [("kp", c_double), ("ki", c_double), ("kd", c_double), ("i_max", c_double),
                ("integral", c_double * 3)]


class Allocator(Structure):
    """state.h's FswAllocator."""
    _fields_ = [("n", c_int), ("axes", (c_double * 3) * MAX_WHEELS), ("tmax", c_double * MAX_WHEELS),
                ("active", c_int), ("rank", c_int), ("rows", (c_double * 3) * MAX_WHEELS)]


def allocator(axes, torque_max, n, active=None) -> Allocator:
    """An allocator of the first n axes (normalised), configured for `active` (all by default)."""
    a = Allocator()
    a.n = n
    for k in range(n):
        u = unit(axes[k])
        for i in range(3):
            a.axes[k][i] = u[i]
        a.tmax[k] = torque_max[k]
    mask = (1 << n) - 1 if active is None else sum(1 << k for k, on in enumerate(active) if on)
    fn("fsw_alloc_configure", None, POINTER(Allocator), c_int)(ctypes.byref(a), mask)
    return a


def rotate(q, v):
    """C(q) v (seed 001 eq. 3) in plain floats, for the tests' own rigid bodies (tens of
    thousands of RK4 stages): an independent truth, not the C's rot_* functions."""
    e1, e2, e3, n = q
    x, y, z = v
    return ((n * n + e1 * e1 - e2 * e2 - e3 * e3) * x + 2.0 * (e1 * e2 + n * e3) * y + 2.0 * (e1 * e3 - n * e2) * z,
            2.0 * (e1 * e2 - n * e3) * x + (n * n - e1 * e1 + e2 * e2 - e3 * e3) * y + 2.0 * (e2 * e3 + n * e1) * z,
            2.0 * (e1 * e3 + n * e2) * x + 2.0 * (e2 * e3 - n * e1) * y + (n * n - e1 * e1 - e2 * e2 + e3 * e3) * z)


# ---------------------------------------------------------------- the AdcsFsw core
class FswCore(ModelCore):
    """The AdcsFsw C core (fmus.core.Core) with the truth world's epoch; `put(inputs)` sets
    inputs by FMI or base name, `step(h)` advances from the current time, `vec(name)` reads a
    whole variable as a tuple."""

    def __init__(self, params: dict | None = None, inputs: dict | None = None, start_time: float = 0.0,
                 logging_on: bool = False):
        super().__init__("AdcsFsw", start_time, [flat({"epoch_utc": EPOCH, **(params or {})}), flat(inputs or {})],
                         logging_on=logging_on)

    def put(self, inputs: dict):
        self.core.set(flat(inputs))

    def get(self, name: str):
        return self.core.get(name)

    def vec(self, name: str) -> tuple:
        return tuple(self.core.get(name))


def defaults(kind: str) -> dict:
    return core_values(ADCS_FSW, kind)


# ---------------------------------------------------------------- truth world
class GeoField(Structure):
    """Room for fmus/common/geomagnetic.h's GeoField (plain data, about 13 kB: its kind,
    degree and tables), used only through geo_init and geo_field_I."""
    _fields_ = [("opaque", c_double * 8192)]


class World:
    """Circular 630 km, 25 deg orbit (RAAN 0, starting at the ascending node), IGRF-14 degree 13
    (the C of fmus/common), the sun, a cylindrical shadow."""

    def __init__(self):
        common = clib.common()
        self._jd = clib.fn(common, "ts_jd_from_iso", c_int, c_char_p, D)
        self._field = clib.fn(common, "geo_field_I", c_int, POINTER(GeoField), D, c_double, D)
        self._sun = clib.fn(common, "sun_position_I", None, c_double, D)
        self.geo = GeoField()
        clib.fn(common, "geo_init", c_int, POINTER(GeoField), c_int, c_int)(ctypes.byref(self.geo), 0, 13)
        jd = c_double()
        self._jd(EPOCH.encode(), ctypes.byref(jd))
        self.jd0 = jd.value

    def rv(self, t):
        u = N_ORBIT * t
        c, s, ci, si = math.cos(u), math.sin(u), math.cos(INC), math.sin(INC)
        r = A_ORBIT * np.array([c, s * ci, s * si])
        v = A_ORBIT * N_ORBIT * np.array([-s, c * ci, c * si])
        return r, v

    def C_OI(self, t):
        r, v = self.rv(t)
        x = unit(r)
        z = unit(cross(r, v))
        return np.array([x, cross(z, x), z])

    def q_OI(self, t):
        return quat_from_dcm(self.C_OI(t))

    def w_OI_O(self):
        return np.array([0.0, 0.0, N_ORBIT])

    def env(self, t):
        """(r, v, B_I, s_I, lit) at time t."""
        r, v = self.rv(t)
        jd = self.jd0 + t / 86400.0
        b, s = clib.zeros(3), clib.zeros(3)
        self._field(ctypes.byref(self.geo), darr(r), jd, b)
        self._sun(jd, s)
        s_I = unit(vec(s) - r)   # seen from the spacecraft, as the plant's sun sensors see it
        rs = r @ s_I
        lit = rs > 0.0 or np.linalg.norm(r - rs * s_I) > R_EARTH
        return r, v, vec(b), s_I, lit

    def sensors(self, t, q_BI, w_BI_B, w_wheel=(0.0,) * 4, env=None):
        """Ideal measurements: no noise, no bias."""
        r, v, B_I, s_I, lit = env or self.env(t)
        C = dcm(q_BI)
        s_B = C @ s_I
        css = tuple(max(0.0, float(np.dot(n, s_B))) if lit else 0.0 for n in NORMALS)
        return {"gyro_w_B": tuple(w_BI_B), "mag_B_B": tuple(C @ B_I), "css_I": css,
                "gnss_r_I": tuple(r), "gnss_v_I": tuple(v), "tach_w_wheel": tuple(w_wheel)}


# ---------------------------------------------------------------- plant for closed loops
class RigidBodyWithWheels:
    """J w' = -A tau + m x B - w x (J w + A h), h' = tau (seed 001 eq. 7 with the project's
    sign convention: the wheel motor torque tau spins the wheel up and the body feels -tau),
    q' = 1/2 Omega(w) q (eq. 5). Three wheels on the body axes, J_B (diagonal) includes the
    rotors. Plain floats: a closed loop runs eight derivatives a step."""

    J = (0.0547, 0.0519, 0.0574)
    J_W = 1.88e-5
    TAU_MAX, H_MAX = 0.625e-3, 0.0118

    def __init__(self, q, w, h=(0.0, 0.0, 0.0)):
        self.q, self.w, self.h = (tuple(float(x) for x in v) for v in (q, w, h))

    def step(self, dt, tau, m_B, B_I, m_res=(0.0, 0.0, 0.0), n_sub=2):
        lim = self.TAU_MAX
        tau = tuple(max(-lim, min(lim, float(x))) for x in tau[:3])
        m = tuple(float(a) + float(b) for a, b in zip(m_B, m_res))
        bx, by, bz = (float(x) for x in B_I)
        jx, jy, jz = self.J

        def f(q, w, h):
            e1, e2, e3, n = q
            # B in body axes: C(q) B_I (seed 001 eq. 3)
            B = ((n * n + e1 * e1 - e2 * e2 - e3 * e3) * bx + 2.0 * (e1 * e2 + n * e3) * by
                 + 2.0 * (e1 * e3 - n * e2) * bz,
                 2.0 * (e1 * e2 - n * e3) * bx + (n * n - e1 * e1 + e2 * e2 - e3 * e3) * by
                 + 2.0 * (e2 * e3 + n * e1) * bz,
                 2.0 * (e1 * e3 + n * e2) * bx + 2.0 * (e2 * e3 - n * e1) * by
                 + (n * n - e1 * e1 - e2 * e2 + e3 * e3) * bz)
            wx, wy, wz = w
            Hx, Hy, Hz = jx * wx + h[0], jy * wy + h[1], jz * wz + h[2]
            g = (-tau[0] + m[1] * B[2] - m[2] * B[1] - (wy * Hz - wz * Hy),
                 -tau[1] + m[2] * B[0] - m[0] * B[2] - (wz * Hx - wx * Hz),
                 -tau[2] + m[0] * B[1] - m[1] * B[0] - (wx * Hy - wy * Hx))
            qd = (0.5 * (wz * e2 - wy * e3 + wx * n), 0.5 * (-wz * e1 + wx * e3 + wy * n),
                  0.5 * (wy * e1 - wx * e2 + wz * n), -0.5 * (wx * e1 + wy * e2 + wz * e3))
            return qd, (g[0] / jx, g[1] / jy, g[2] / jz), tau

        def add(x, k, d):
            return tuple(a + k * b for a, b in zip(x, d))

        q, w, h = self.q, self.w, self.h
        s = dt / n_sub
        for _ in range(n_sub):
            k1 = f(q, w, h)
            k2 = f(add(q, 0.5 * s, k1[0]), add(w, 0.5 * s, k1[1]), add(h, 0.5 * s, k1[2]))
            k3 = f(add(q, 0.5 * s, k2[0]), add(w, 0.5 * s, k2[1]), add(h, 0.5 * s, k2[2]))
            k4 = f(add(q, s, k3[0]), add(w, s, k3[1]), add(h, s, k3[2]))
            q, w, h = (tuple(x[i] + s / 6 * (a[i] + 2 * b[i] + 2 * c[i] + d[i]) for i in range(len(x)))
                       for x, a, b, c, d in zip((q, w, h), k1, k2, k3, k4))
            nq = math.sqrt(sum(x * x for x in q))
            q = tuple(x / nq for x in q)
        self.q, self.w, self.h = q, w, h

    @property
    def w_wheel(self):
        """Wheel speed relative to the body: h = J_w (w_wheel + a.w) ~ J_w w_wheel; the
        tachometer model here takes h / J_w."""
        return tuple(x / self.J_W for x in self.h) + (0.0,)


CLOSED_LOOP_COLUMNS = ("t", "mode", "err_true_deg", "est_err_deg", "w_true_deg_s", "h_wheels",
                       "tau_w_cmd_1", "tau_w_cmd_2", "tau_w_cmd_3", "m_cmd_1", "m_cmd_2", "m_cmd_3",
                       "filter_converged")


def closed_loop(t_end, q_BO0, w0_rpm, params, h0=(0.0, 0.0, 0.0), m_res=(0.0, 0.0, 0.0), h=0.1):
    """The AdcsFsw core + the ideal plant; one row (CLOSED_LOOP_COLUMNS) per communication
    step: the truth error angle of q_BO at t, the FSW's estimation error at t, the commands of
    the cycle at t, the truth rate norm and the wheel momentum norm at t. Co-simulation order
    as the orchestrator's: sensors at t_n, the FSW steps from t_n, the plant t_n -> t_n + h."""
    world = World()
    plant = RigidBodyWithWheels(qmul(q_BO0, world.q_OI(0.0)), np.asarray(w0_rpm, float) * RPM, h0)
    rows = []
    env = world.env(0.0)
    fsw = FswCore(params, inputs=world.sensors(0.0, plant.q, plant.w, plant.w_wheel, env))
    for k in range(round(t_end / h)):
        t = k * h
        env = world.env(t)
        fsw.put(world.sensors(t, plant.q, plant.w, plant.w_wheel, env))
        fsw.step(h)
        tau, m = fsw.vec("tau_w_cmd"), fsw.vec("m_cmd_B")
        q_est = fsw.vec("q_BI_est")
        q_BO = qmul(plant.q, qconj(world.q_OI(t)))
        rows.append((t, fsw.get("mode"), math.degrees(rotation_angle(q_BO)),
                     math.degrees(rotation_angle(qmul(q_est, qconj(plant.q)))),
                     math.degrees(math.sqrt(sum(x * x for x in plant.w))), math.sqrt(sum(x * x for x in plant.h)),
                     *tau[:3], *m, float(fsw.get("filter_converged"))))
        plant.step(h, tau, m, env[2], m_res)
    return rows


# ---------------------------------------------------------------- single laws, Python-shaped
def triad_frame(v1, v2) -> np.ndarray:
    s = clib.zeros(9)
    if not fn("fsw_triad_frame", c_int, D, D, D)(darr(v1), darr(v2), s):
        raise ValueError("TRIAD: no frame from these vectors")
    return vec(s).reshape(3, 3)


def triad(b1, b2, r1, r2) -> np.ndarray:
    c = clib.zeros(9)
    if not fn("fsw_triad", c_int, D, D, D, D, D)(darr(b1), darr(b2), darr(r1), darr(r2), c):
        raise ValueError("TRIAD: the vectors do not determine an attitude")
    return vec(c).reshape(3, 3)


def quest(b_list, r_list, weights) -> np.ndarray:
    q = clib.zeros(4)
    n = len(b_list)
    if not fn("fsw_quest", c_int, c_int, D, D, D, D)(n, darr(b_list), darr(r_list), darr(weights, max(n, 1)), q):
        raise ValueError("QUEST: the vectors do not determine an attitude")
    return vec(q)


def sun_vector(css, normals=NORMALS, min_current=0.1):
    """(s_B, valid) from the six currents."""
    s = clib.zeros(3)
    ok = fn("fsw_sun_vector", c_int, D, D, c_double, D)(darr(css), darr(normals), min_current, s)
    return tuple(s[:]), bool(ok)


def eclipse(css, min_current) -> bool:
    return bool(fn("fsw_eclipse", c_int, D, c_double)(darr(css), min_current))


class FiniteDifferenceRate:
    """fsw_rate_* on one FswRate, shaped as the reference's class."""

    def __init__(self, dtheta_rad=math.radians(0.6), max_interval=60.0):
        self.s = Rate()
        fn("fsw_rate_init", None, POINTER(Rate), c_double, c_double)(ctypes.byref(self.s), dtheta_rad, max_interval)

    def reset(self):
        fn("fsw_rate_reset", None, POINTER(Rate))(ctypes.byref(self.s))

    def required_interval(self) -> float:
        return fn("fsw_rate_required_interval", c_double, POINTER(Rate))(ctypes.byref(self.s))

    def update(self, t, c):
        """The estimate after the sample (t, C_bo); ValueError when t is before the reference."""
        w = clib.zeros(3)
        if fn("fsw_rate_update", c_int, POINTER(Rate), c_double, D, D)(ctypes.byref(self.s), t, darr(c), w):
            raise ValueError(f"time went backwards: {t!r}")
        return tuple(w[:])

    @property
    def w(self):
        return tuple(self.s.w[:])

    @property
    def valid(self) -> bool:
        return bool(self.s.valid)

    @property
    def interval(self) -> float:
        return self.s.interval

    @property
    def t_estimate(self):
        return self.s.t_estimate if self.s.has_estimate else None


class MekfFilter:
    """fsw_mekf_* on one FswMekf; defaults are the seed's tuning (sec. 3.3)."""

    def __init__(self, q0=(0.0, 0.0, 0.0, 1.0), bias0=(0.0, 0.0, 0.0), P0_q=0.0025, P0_b=0.001,
                 Q_q=1e-4, Q_b=1e-10, R=1e-4):
        self.s = Mekf()
        self._ref = ctypes.byref(self.s)
        fn("fsw_mekf_init", None, POINTER(Mekf), D, D, c_double, c_double, c_double, c_double, c_double)(
            self._ref, darr(q0), darr(bias0), P0_q, P0_b, Q_q, Q_b, R)
        self._propagate = fn("fsw_mekf_propagate", None, POINTER(Mekf), D, c_double)
        self._update = fn("fsw_mekf_update", None, POINTER(Mekf), D)
        self._converged = fn("fsw_mekf_converged", c_int, POINTER(Mekf), c_double)

    def propagate(self, w_meas, dt):
        self._propagate(self._ref, darr(w_meas), dt)

    def update(self, q_meas):
        self._update(self._ref, darr(q_meas))

    def converged(self, sigma3_deg) -> bool:
        return bool(self._converged(self._ref, sigma3_deg))

    @property
    def q(self):
        return tuple(self.s.q[:])

    @property
    def bias(self):
        return tuple(self.s.b[:])

    @property
    def w(self):
        """The last propagate's gyro reading minus the current bias (eq. 13)."""
        return tuple(a - b for a, b in zip(self.s.w_meas, self.s.b))

    @property
    def P_reduced(self) -> np.ndarray:
        return self.s.P_reduced()

    def P_att_diag(self):
        return tuple(4.0 * self.s.A[i] for i in (0, 4, 8))

    def P_bias_diag(self):
        return tuple(self.s.D[i] for i in (0, 4, 8))


def bdot_dipole(B, B_prev, dt, gain, m_max, per_axis=False, bias=(0.0, 0.0, 0.0)):
    m = clib.zeros(3)
    fn("fsw_bdot_dipole", None, D, D, c_double, c_double, D, c_int, D, D)(
        darr(B), darr(B_prev), dt, gain, darr(m_max), int(per_axis), darr(bias), m)
    return tuple(m[:])


def torque_to_dipole(u, B, projection, m_max, per_axis=False):
    m = clib.zeros(3)
    fn("fsw_torque_to_dipole", None, D, D, c_int, D, c_int, D)(darr(u), darr(B), projection, darr(m_max),
                                                               int(per_axis), m)
    return tuple(m[:])


def mag_pd_dipole(theta, error_angle, w, B, kp, kd, deadzone, projection, m_max, per_axis=False,
                  bias=(0.0, 0.0, 0.0)):
    """(m, unclipped PD dipole)."""
    m, m_pd = clib.zeros(3), clib.zeros(3)
    fn("fsw_mag_pd_dipole", None, D, c_double, D, D, c_double, c_double, c_double, c_int, D, c_int, D, D, D)(
        darr(theta), error_angle, darr(w), darr(B), kp, kd, deadzone, projection, darr(m_max), int(per_axis),
        darr(bias), m, m_pd)
    return tuple(m[:]), tuple(m_pd[:])


def attitude_error(q):
    t = clib.zeros(3)
    fn("fsw_attitude_error", None, D, D)(darr(q), t)
    return tuple(t[:])


def dump_dipole(h_B, B, gain, m_max):
    m = clib.zeros(3)
    fn("fsw_dump_dipole", None, D, D, c_double, D, D)(darr(h_B), darr(B), gain, darr(m_max), m)
    return tuple(m[:])


def wheel_momentum(axes, wheel_J, w_wheel, n):
    h_B, h_k = clib.zeros(3), clib.zeros(MAX_WHEELS)
    fn("fsw_wheel_momentum", None, D, D, D, c_int, D, D)(darr(axes), darr(wheel_J), darr(w_wheel), n, h_B, h_k)
    return tuple(h_B[:]), tuple(h_k[:n])


def clip_axes(v, limits):
    out = clib.zeros(3)
    fn("fsw_clip_axes", None, D, D, D)(darr(v), darr(limits), out)
    return tuple(out[:])


class DipoleIntegralLaw:
    def __init__(self, gain, limits):
        self.s = DipoleIntegral()
        self.s.k = gain
        for i in range(3):
            self.s.lim[i] = limits[i]

    def update(self, m_pd, dt):
        fn("fsw_dipole_integral_update", None, POINTER(DipoleIntegral), D, c_double)(
            ctypes.byref(self.s), darr(m_pd), dt)
        return self.b

    @property
    def b(self):
        return tuple(self.s.b[:])


class MomentumDumping:
    def __init__(self, threshold):
        self.s = Dumping(threshold, 0.5 * threshold, 0)

    def update(self, fraction) -> bool:
        return bool(fn("fsw_dumping_update", c_int, POINTER(Dumping), c_double)(ctypes.byref(self.s), fraction))


class PidLaw:
    """fsw_pid_command; `saturates`: an FswAllocator whose limits decide saturation, or None."""

    def __init__(self, kp, ki, kd, u_int_max):
        self.s = Pid(kp, ki, kd, u_int_max / ki if ki > 0.0 else 0.0)

    def command(self, theta, w, dt, saturates=None):
        u = clib.zeros(3)
        a = ctypes.byref(saturates) if saturates is not None else None
        fn("fsw_pid_command", None, POINTER(Pid), D, D, c_double, POINTER(Allocator), D)(
            ctypes.byref(self.s), darr(theta), darr(w), dt, a, u)
        return tuple(u[:])

    @property
    def integral(self):
        return tuple(self.s.integral[:])


def allocate(a: Allocator, u):
    """(tau of every slot, saturated)."""
    tau = clib.zeros(MAX_WHEELS)
    sat = fn("fsw_alloc_allocate", c_int, POINTER(Allocator), D, D)(ctypes.byref(a), darr(u), tau)
    return tuple(tau[:]), bool(sat)


def saturates(a: Allocator, u) -> bool:
    return bool(fn("fsw_alloc_saturates", c_int, POINTER(Allocator), D)(ctypes.byref(a), darr(u)))


def body_torque(a: Allocator, tau):
    t = clib.zeros(3)
    fn("fsw_alloc_body_torque", None, POINTER(Allocator), D, D)(ctypes.byref(a), darr(tau, MAX_WHEELS), t)
    return tuple(t[:])


STANDBY, ACQUISITION, NOMINAL, TWO_AXIS = 0, 1, 2, 3
WHEELS_3AXIS, WHEELS_XY, WHEELS_NONE = 0, 1, 2
FAULTS = ("pointing", "wheel_saturation", "filter", "sensors")


def cycles(persistence, period) -> int:
    return fn("fsw_cycles", c_int64, c_double, c_double)(persistence, period)


class ModeLogic:
    """fsw_modes_* on one FswModes, shaped as the reference's class."""

    def __init__(self, period, mode_initial, separation_delay, acq_persistence, safe_persistence,
                 two_axis_persistence=None):
        self.s = Modes()
        fn("fsw_modes_init", None, POINTER(Modes), c_double, c_int, c_double, c_double, c_double, c_double)(
            ctypes.byref(self.s), period, mode_initial, separation_delay, acq_persistence, safe_persistence,
            safe_persistence if two_axis_persistence is None else two_axis_persistence)
        self._update = fn("fsw_modes_update", c_int, POINTER(Modes), c_int, c_int, c_int, c_int, c_int, c_int,
                          c_int, c_int, c_int)

    def update(self, request, rates_low, filter_converged, wheels, pointing_fault, wheel_saturation,
               filter_fault, sensor_fault, eclipse_near=False) -> int:
        return self._update(ctypes.byref(self.s), request, rates_low, filter_converged, eclipse_near, wheels,
                            pointing_fault, wheel_saturation, filter_fault, sensor_fault)

    @property
    def mode(self) -> int:
        return self.s.mode

    @property
    def last_faults(self) -> tuple:
        return tuple(name for i, name in enumerate(FAULTS) if self.s.last_faults & (1 << i))

    @property
    def last_reason(self) -> str:
        text = ctypes.create_string_buffer(128)
        fn("fsw_modes_reason", None, POINTER(Modes), c_char_p, c_int)(ctypes.byref(self.s), text, 128)
        return text.value.decode()


class ResidualDipoleEstimator:
    """fsw_mres_* on one FswMres, shaped as the reference's class."""

    def __init__(self, J, period, block_cycles, min_blocks, forget, rate_max):
        self.s = Mres()
        fn("fsw_mres_init", None, POINTER(Mres), D, c_double, c_int64, c_int64, c_double, c_double)(
            ctypes.byref(self.s), darr(J), period, block_cycles, min_blocks, forget, rate_max)
        self._update = fn("fsw_mres_update", c_int, POINTER(Mres), D, D, D, D)

    def reset(self):
        fn("fsw_mres_reset", None, POINTER(Mres))(ctypes.byref(self.s))

    def update(self, w, m, B, h):
        if self._update(ctypes.byref(self.s), darr(w), darr(m), darr(B), darr(h)):
            raise ZeroDivisionError("the residual-dipole normal equations are singular")
        return self.estimate

    @property
    def estimate(self):
        return tuple(self.s.estimate[:])

    @property
    def blocks(self) -> int:
        return self.s.blocks
