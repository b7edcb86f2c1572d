"""Two-axis (wheels on body x and y only) attitude control, fmus/adcs_fsw/two_axis.c, called
through ctypes (tests/support/clib.py).

Closed loop against an ideal rigid body simulated here, independently of the plant FMU:
full Euler equation with the wheel momenta, J w' = T - w x (J w + h), h' = -T (the body
feels T = -tau_w), q_BI' = 1/2 Omega(w) q_BI (seed 001 eq. 5), RK4 with 4 substeps per
control period; the controller is sampled at 10 Hz and its torque held (zero-order hold).
The simulation is vectorised across cases with numpy; the controller runs per case.
The simulator itself is checked against conservation of the inertial angular momentum and
against scipy's solve_ivp (DOP853) before it is used to judge the controller. Attitudes are
built and measured here with numpy (Shuster's product, elementary frame rotations) and
scipy's Rotation, not with the C under test.

Requirement (issue 4, Goliat, seed 000): from rest relative to the target, from any
attitude, reach < 0.5 deg attitude error and < 0.01 deg/s rate error (norm of all three
axes, relative to the target) within 100 s, and stay there; |Tx|, |Ty| <= 0.12e-3 N.m at
every sample. "Reach" is checked as a settling time: the last instant the error was
outside the bounds, over a run of T_END = 150 s.
"""
from __future__ import annotations

import ctypes
import functools
import math
from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_void_p

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from support import clib

J_GOLIAT = np.diag([1.651e-3, 1.651e-3, 1.680e-3])
TMAX = 0.12e-3
DT = 0.1
T_END = 150.0
T_REQ = 100.0
ATT_TOL = math.radians(0.5)
RATE_TOL = math.radians(0.01)
N_ORBIT = 2.0 * math.pi / 6020.8
W_LVLH = (0.0, -N_ORBIT, 0.0)  # w_LI_L: LVLH turns about -y_L (y_L opposite the orbit normal)
DEG = math.pi / 180.0
TABLE1 = {"case1": (-117.74, 172.71, -82.29), "case2": (131.62, -96.35, 109.76)}
DAMP, SLEW, FINE = 0, 1, 2       # two_axis.h TWO_AXIS_DAMP, _SLEW, _FINE
MAX_SLEWS = 6                    # TWO_AXIS_MAX_SLEWS


# ---------------------------------------------------------------- the C, through ctypes
class Slew(ctypes.Structure):
    _fields_ = [("axis", c_int), ("angle", c_double), ("t_start", c_double), ("n_acc", c_double),
                ("n_coast", c_double), ("accel", c_double), ("q_start", c_double * 4)]


class TwoAxis(ctypes.Structure):
    """two_axis.h's TwoAxis, field by field."""
    _fields_ = [("J", c_double * 3), ("torque_max", c_double * 2), ("h", c_double),
                ("accel_max", c_double * 2), ("rate_max", c_double), ("kp", c_double * 2),
                ("kd", c_double * 2), ("wn2", c_double), ("zwn2", c_double), ("replan", c_double),
                ("settle_time", c_double), ("abort2", c_double), ("rest_rate", c_double),
                ("phase", c_int), ("plans", c_int), ("n_plan", c_int), ("k", c_int),
                ("plan", Slew * MAX_SLEWS), ("plan_end", c_double), ("axis", c_int), ("t0", c_double),
                ("a", c_double), ("q0", c_double * 4), ("T1", c_double), ("T2", c_double),
                ("Tf", c_double), ("wc", c_double), ("thf", c_double), ("t_fine", c_double)]


class Guarded(ctypes.Structure):
    """A TwoAxis followed by bytes that two_axis_init must not touch: its memset of the whole C
    struct reaches them if the mirror above is shorter than two_axis.h's TwoAxis."""
    _fields_ = [("c", TwoAxis), ("canary", c_double * 8)]


class Options(ctypes.Structure):
    _fields_ = [(n, c_double) for n in ("accel_fraction", "rate_max", "bandwidth", "damping",
                                         "replan_deg", "settle_time", "abort_deg", "rest_rate")]


@functools.lru_cache(maxsize=None)
def lib():
    D, P = POINTER(c_double), POINTER(c_int)
    return clib.functions(clib.model("AdcsFsw"), {
        "two_axis_options": (None, POINTER(Options)),
        "two_axis_init": (c_int, c_void_p, D, D, c_double, POINTER(Options), c_char_p, c_size_t),
        "two_axis_reset": (None, c_void_p, c_double, c_void_p, c_void_p),
        "two_axis_command": (None, c_void_p, c_double, c_void_p, c_void_p, c_void_p),
        "two_axis_decompose": (c_int, c_void_p, D, P, D),
        "two_axis_sequence": (c_int, c_void_p, D, P, D),
        "two_axis_slew_time": (c_double, c_void_p, c_int, c_double),
        "two_axis_slew_profile": (None, c_double, c_double, c_double, c_double, D, D, D),
        "two_axis_fine_pointing_xy": (None, D, D, D, D, D, D),
        "two_axis_fine_pointing_z": (c_double, D, D, c_double, c_double),
        "two_axis_magnetic_z_leak_xy": (None, c_double, D, D),
        "two_axis_magnetic_assist_dipole": (None, c_double, D, D, D, D),
    })


class TwoAxisError(Exception):
    pass


def init(g: Guarded, J_B, torque_max_xy, dt=DT, **options) -> None:
    """two_axis_init of g.c with TwoAxisController's arguments (a scalar torque limit is a pair)."""
    o = Options()
    lib().two_axis_options(byref(o))
    for name, value in options.items():
        setattr(o, name, value)
    tm = (torque_max_xy,) * 2 if np.isscalar(torque_max_xy) else tuple(torque_max_xy)
    error = ctypes.create_string_buffer(512)
    g.canary[:] = [1.0] * 8
    if lib().two_axis_init(ctypes.addressof(g.c), clib.arr(np.asarray(J_B, float).ravel().tolist()),
                           clib.arr(*tm), dt, byref(o), error, 512):
        raise TwoAxisError(error.value.decode())
    assert list(g.canary) == [1.0] * 8 and g.c.h == dt and g.c.phase == DAMP, "TwoAxis mirror out of date"


class Controller:
    """One C controller with TwoAxisController's methods."""

    def __init__(self, J_B, torque_max_xy, dt=DT, **options):
        self.g = Guarded()
        init(self.g, J_B, torque_max_xy, dt, **options)
        self.c = self.g.c
        self.p = ctypes.addressof(self.c)

    def reset(self, t, q, w):
        q, w = clib.arr(*q), clib.arr(*w)
        lib().two_axis_reset(self.p, t, ctypes.addressof(q), ctypes.addressof(w))

    def decompose(self, q, every=False):
        """The slews (axis, angle) as flown (every=False) or all of the quickest candidate."""
        axes, angles = (c_int * MAX_SLEWS)(), clib.zeros(MAX_SLEWS)
        f = lib().two_axis_sequence if every else lib().two_axis_decompose
        n = f(self.p, clib.arr(*q), axes, angles)
        return [(axes[i], angles[i]) for i in range(n)]

    def slew_time(self, axis, angle):
        return lib().two_axis_slew_time(self.p, axis, angle)


def slew_profile(angle, accel_max, rate_max, h):
    n_acc, n_coast, a = c_double(), c_double(), c_double()
    lib().two_axis_slew_profile(angle, accel_max, rate_max, h, byref(n_acc), byref(n_coast), byref(a))
    return int(n_acc.value), int(n_coast.value), a.value


def fine_pointing_xy(q, w, kp, kd, tm):
    T = clib.zeros(2)
    lib().two_axis_fine_pointing_xy(clib.arr(*q), clib.arr(*w), clib.arr(*kp), clib.arr(*kd), clib.arr(*tm), T)
    return T[0], T[1]


def fine_pointing_z(q, w, kp_z, kd_z):
    return lib().two_axis_fine_pointing_z(clib.arr(*q), clib.arr(*w), kp_z, kd_z)


def magnetic_z_leak_xy(u_z, B):
    T = clib.zeros(2)
    lib().two_axis_magnetic_z_leak_xy(u_z, clib.arr(*B), T)
    return T[0], T[1]


def magnetic_assist_dipole(u_z, d, B, m_max):
    m = clib.zeros(3)
    lib().two_axis_magnetic_assist_dipole(u_z, clib.arr(*d), clib.arr(*B), clib.arr(*m_max), m)
    return tuple(m)


# ---------------------------------------------------------------- vectorised quaternion algebra
def qmul(q, p):
    """Shuster's product on (..., 4) arrays: C(qmul(q, p)) = C(q) C(p)."""
    q1, q2, q3, q4 = np.moveaxis(np.asarray(q, float), -1, 0)
    p1, p2, p3, p4 = np.moveaxis(np.asarray(p, float), -1, 0)
    return np.stack([q4 * p1 + p4 * q1 - (q2 * p3 - q3 * p2),
                     q4 * p2 + p4 * q2 - (q3 * p1 - q1 * p3),
                     q4 * p3 + p4 * q3 - (q1 * p2 - q2 * p1),
                     q4 * p4 - (q1 * p1 + q2 * p2 + q3 * p3)], axis=-1)


def conj(q):
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def rotate(q, v):
    """C(q) v for q_BA, v_A -> v_B, on (..., 4) and (..., 3) arrays."""
    e, n = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(v, e)  # C v = v + 2 eta (v x e) + 2 (v x e) x e  (seed 001 eq. 3 expanded)
    return v + n * t + np.cross(t, e)


def angle_of(q):
    return 2.0 * np.arctan2(np.linalg.norm(q[..., :3], axis=-1), np.abs(q[..., 3]))


def axis_angle(axis, angle):
    """Frame rotation by `angle` about `axis` (normalised here): (a sin(angle/2), cos(angle/2))."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([a * math.sin(0.5 * angle), [math.cos(0.5 * angle)]])


def elementary(axis, angle):
    """R_axis(angle), a frame rotation about body axis 0 (x), 1 (y) or 2 (z), as a quaternion."""
    return axis_angle(np.eye(3)[axis], angle)


def apply_slews(seq, q):
    """q_BT after the body slews [(axis, angle)] in order: C <- R_axis(angle) C each."""
    q = np.asarray(q, float)
    for axis, angle in seq:
        q = qmul(elementary(axis, angle), q)
    return q


def target_quat(t, w_TI_T):
    """q_TI(t) for a target turning at the constant rate w_TI_T from q_TI(0) = identity."""
    w = np.asarray(w_TI_T, float)
    wn = np.linalg.norm(w)
    if wn == 0.0:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return axis_angle(w / wn, wn * t)


def random_quats(n, seed):
    """Uniform on SO(3): normalised 4-D Gaussians (Shoemake)."""
    q = np.random.default_rng(seed).standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def euler_quats(cases_deg):
    """x-y-x (sequence 121) angles (alpha, beta, gamma) in degrees: C_BT = R1(gamma) R2(beta)
    R1(alpha), scalar part >= 0."""
    out = []
    for a, b, g in cases_deg:
        q = qmul(elementary(0, g * DEG), qmul(elementary(1, b * DEG), elementary(0, a * DEG)))
        out.append(q if q[3] >= 0.0 else -q)
    return np.array(out)


# ---------------------------------------------------------------- the rigid body
def _deriv(q, w, h, T, J, Jinv, T_ext=0.0):
    """T: wheel torque on the body (h' = -T); T_ext: external torque (magnetorquers)."""
    H = w @ J + h  # J symmetric: (J w) row-wise
    wdot = (T + T_ext - np.cross(w, H)) @ Jinv
    qdot = 0.5 * np.stack([w[:, 2] * q[:, 1] - w[:, 1] * q[:, 2] + w[:, 0] * q[:, 3],
                           -w[:, 2] * q[:, 0] + w[:, 0] * q[:, 2] + w[:, 1] * q[:, 3],
                           w[:, 1] * q[:, 0] - w[:, 0] * q[:, 1] + w[:, 2] * q[:, 3],
                           -(w[:, 0] * q[:, 0] + w[:, 1] * q[:, 1] + w[:, 2] * q[:, 2])], axis=1)
    return qdot, wdot, -T


def rk4(q, w, h, T, dt, J, Jinv, T_ext=0.0):
    k1 = _deriv(q, w, h, T, J, Jinv, T_ext)
    k2 = _deriv(q + 0.5 * dt * k1[0], w + 0.5 * dt * k1[1], h + 0.5 * dt * k1[2], T, J, Jinv, T_ext)
    k3 = _deriv(q + 0.5 * dt * k2[0], w + 0.5 * dt * k2[1], h + 0.5 * dt * k2[2], T, J, Jinv, T_ext)
    k4 = _deriv(q + dt * k3[0], w + dt * k3[1], h + dt * k3[2], T, J, Jinv, T_ext)
    q = q + dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    w = w + dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    h = h + dt / 6.0 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
    return q / np.linalg.norm(q, axis=1, keepdims=True), w, h


def simulate(q_BT0, w_TI_T=(0.0, 0.0, 0.0), t_end=T_END, J=J_GOLIAT, tmax=TMAX,
             rest="target", w_BT0=None, kick=None, record=False, substeps=4, **options):
    """Closed loop for every initial attitude in q_BT0 (n, 4), from rest relative to the
    target (rest="target": w_BI = w_TI) or inertially (rest="inertial"), wheels at zero.
    w_BT0 (x, y only) adds an initial rate relative to the target held against wheels
    spinning the other way (h = -J w_BT0: the total momentum is unchanged). kick = (t, dw)
    adds dw (body x, y) to the body rate at time t against the wheels, likewise (an
    internal impulse, e.g. a wheel glitch). Returns a dict with time, error angle and rate
    norm (samples x cases), max |T| per case, inertial momentum, the controllers, and with
    record=True the q_BT, w_BT_B and T histories."""
    q_BT0 = np.atleast_2d(np.asarray(q_BT0, float))
    n = len(q_BT0)
    J = np.asarray(J, float)
    Jinv = np.linalg.inv(J)
    w_T = np.broadcast_to(np.asarray(w_TI_T, float), (n, 3))
    q = q_BT0.copy()  # q_TI(0) = identity, so q_BI(0) = q_BT(0)
    w = rotate(q, w_T) if rest == "target" else np.zeros((n, 3))
    h = np.zeros((n, 3))
    if w_BT0 is not None:
        dw = np.broadcast_to(np.asarray(w_BT0, float), (n, 3))
        assert not dw[:, 2].any(), "no z wheel to hold a z rate"
        w, h = w + dw, h - dw @ J
    ctrls = (Guarded * n)()
    for g in ctrls:
        init(g, J, tmax, DT, **options)
    base, size = ctypes.addressof(ctrls), ctypes.sizeof(Guarded)
    reset, command = lib().two_axis_reset, lib().two_axis_command
    steps = int(round(t_end / DT))
    out = {"t": np.arange(steps + 1) * DT, "angle": np.empty((steps + 1, n)),
           "rate": np.empty((steps + 1, n)), "tmax": np.zeros(n), "ctrls": [g.c for g in ctrls], "H_I": []}
    if record:
        out.update(q_BT=np.empty((steps + 1, n, 4)), w_BT=np.empty((steps + 1, n, 3)),
                   T=np.zeros((steps + 1, n, 2)))
    T = np.zeros((n, 3))
    Txy = np.zeros((n, 2))
    for k in range(steps + 1):
        t = k * DT
        q_TI = target_quat(t, w_TI_T)
        q_BT = np.ascontiguousarray(qmul(q, conj(q_TI)[None, :]))
        w_BT = np.ascontiguousarray(w - rotate(q_BT, w_T))
        out["angle"][k] = angle_of(q_BT)
        out["rate"][k] = np.linalg.norm(w_BT, axis=1)
        out["H_I"].append(rotate(conj(q), w @ J + h))
        if record:
            out["q_BT"][k], out["w_BT"][k] = q_BT, w_BT
        if k == steps:
            break
        qa, wa, ta = q_BT.ctypes.data, w_BT.ctypes.data, Txy.ctypes.data
        if k == 0:
            for i in range(n):
                reset(base + i * size, t, qa + 32 * i, wa + 24 * i)
        for i in range(n):
            command(base + i * size, t, qa + 32 * i, wa + 24 * i, ta + 16 * i)
        T[:, :2] = Txy
        np.maximum(out["tmax"], np.abs(Txy).max(axis=1), out=out["tmax"])
        if record:
            out["T"][k] = Txy
        for _ in range(substeps):
            q, w, h = rk4(q, w, h, T, DT / substeps, J, Jinv)
        if kick is not None and k + 1 == int(round(kick[0] / DT)):
            dw = np.array([kick[1][0], kick[1][1], 0.0])
            w, h = w + dw, h - dw @ J
    out["H_I"] = np.array(out["H_I"])
    ok = (out["angle"] < ATT_TOL) & (out["rate"] < RATE_TOL)
    bad = ~ok
    # settling time: just after the last sample outside the bounds (inf if the last one is)
    last_bad = np.where(bad.any(axis=0), steps - np.argmax(bad[::-1], axis=0), 0)
    out["settle"] = np.where(bad[-1], np.inf, last_bad * DT)
    return out


def assert_meets_requirement(res, t_req=T_REQ):
    worst = int(np.argmax(res["settle"]))
    assert res["settle"].max() <= t_req, (
        f"case {worst} settles at {res['settle'][worst]} s; final error "
        f"{math.degrees(res['angle'][-1, worst]):.3g} deg, {math.degrees(res['rate'][-1, worst]):.3g} deg/s")
    # the clip is exact: a torque above the limit by any amount is a failure
    assert res["tmax"].max() <= TMAX
    # the bounds hold to the end of the run (settle is after the last violation)
    assert res["angle"][-1].max() < ATT_TOL and res["rate"][-1].max() < RATE_TOL


# ---------------------------------------------------------------- the simulator is right
def test_simulator_conserves_inertial_momentum():
    """No external torque: J w + h, rotated to inertial axes, is constant along the run."""
    res = simulate(random_quats(20, seed=7), W_LVLH, t_end=60.0)
    H = res["H_I"]
    drift = np.abs(H - H[0]).max()
    assert drift < 1e-12 * 1e-3, drift  # peak |h| ~ 1e-3 N.m.s during slews


def test_simulator_matches_solve_ivp():
    """The RK4 run reproduces a DOP853 integration (rtol 1e-12) of the same equations with
    the recorded zero-order-hold torques, to 1e-7 rad over 40 s of Table 1 case 1."""
    q0 = euler_quats([TABLE1["case1"]])
    res = simulate(q0, W_LVLH, t_end=40.0, record=True)
    J = J_GOLIAT
    Jinv = np.linalg.inv(J)

    def f(_, x, T):
        q, w, h = x[:4], x[4:7], x[7:]
        Tb = np.array([T[0], T[1], 0.0])
        wdot = Jinv @ (Tb - np.cross(w, J @ w + h))
        qdot = 0.5 * np.array([w[2] * q[1] - w[1] * q[2] + w[0] * q[3], -w[2] * q[0] + w[0] * q[2] + w[1] * q[3],
                               w[1] * q[0] - w[0] * q[1] + w[2] * q[3], -(w[0] * q[0] + w[1] * q[1] + w[2] * q[2])])
        return np.concatenate([qdot, wdot, -Tb])

    x = np.concatenate([q0[0], rotate(q0[0], np.array(W_LVLH)), np.zeros(3)])
    for k in range(len(res["t"]) - 1):
        sol = solve_ivp(f, (0.0, DT), x, method="DOP853", rtol=1e-12, atol=1e-14, args=(res["T"][k, 0],))
        x = sol.y[:, -1]
    q_BT = qmul(x[:4], conj(target_quat(40.0, W_LVLH)))
    err = angle_of(qmul(q_BT, conj(res["q_BT"][-1, 0])))
    assert err < 1e-7, err


# ---------------------------------------------------------------- planner pieces
@pytest.mark.parametrize("angle", [1e-5, 0.01, 0.3, 1.0, math.pi, -2.5])
@pytest.mark.parametrize("rate_max", [math.inf, 0.05])
def test_slew_profile_is_exact_and_within_limits(angle, rate_max):
    """The bang-coast-bang profile in whole periods: accelerate n_acc periods, coast n_coast,
    decelerate n_acc, so the angle is a n_acc (n_acc + n_coast) h^2 and the peak rate
    a n_acc h; the tolerances are a few ulps of that product."""
    a_max = 0.8 * TMAX / 1.651e-3
    n_acc, n_coast, a = slew_profile(angle, a_max, rate_max, DT)
    # rest to rest in whole periods: the angle is covered exactly, a and the peak rate in bounds
    assert a * n_acc * (n_acc + n_coast) * DT ** 2 == pytest.approx(angle, rel=1e-14)
    assert abs(a) <= a_max * (1 + 1e-12) and abs(a) * n_acc * DT <= rate_max * (1 + 1e-12)
    if n_coast == 0 and n_acc > 1:  # one period less would need more than a_max
        assert abs(angle) / ((n_acc - 1) * DT) ** 2 > a_max
    if n_coast > 0:  # rate-limited: one coast period less would need more than rate_max
        assert abs(angle) / ((n_acc + n_coast - 1) * DT) > rate_max


def test_slew_time_budget():
    """Seed 000: 'a full 360 deg rotation in around 40 s'. Bang-bang over pi about x at
    the full limit takes 2 sqrt(pi J / T) = 13.2 s; the profiles use 0.8 of it."""
    c = Controller(J_GOLIAT, TMAX, DT)
    assert 2 * math.sqrt(math.pi * 1.651e-3 / TMAX) == pytest.approx(13.15, abs=0.01)
    t_pi = c.slew_time(0, math.pi)
    assert 2 * math.sqrt(math.pi * 1.651e-3 / (0.8 * TMAX)) <= t_pi < 14.8 + DT
    assert 2 * c.slew_time(0, math.pi) < 30.0  # a full turn, as a two-slew of pi each
    assert c.slew_time(1, 0.9e-6) == 0.0      # under TWO_AXIS_MIN_SLEW: skipped


def _residual(q, seq):
    return float(angle_of(apply_slews(seq, q)))


@pytest.mark.parametrize("q", list(random_quats(200, seed=11)))
def test_decomposition_reaches_target_exactly(q):
    """The planned slews (every one kept: two_axis_sequence), applied exactly, leave < 1e-9
    rad (Euler plans: rounding of the angles) or < psi^3 (the z loop, whose two closing
    slews are exact to first order in their ~psi^1.5 / 2 angles); the plan never takes
    longer than three slews of pi (time budget). As flown (two_axis_decompose) the slews
    under 1e-6 rad are dropped: < 3e-6 rad in all."""
    c = Controller(J_GOLIAT, TMAX, DT)
    seq = c.decompose(q, every=True)
    assert _residual(q, seq) < (1e-9 if len(seq) <= 3 else float(angle_of(q)) ** 3)
    assert sum(c.slew_time(ax, an) for ax, an in seq) <= 3 * c.slew_time(0, math.pi)
    flown = c.decompose(q)
    assert all(abs(an) >= 1e-6 for _, an in flown) and _residual(q, flown) < 3e-6


@pytest.mark.parametrize("euler_deg", [(a, b, g) for b in (0.0, 1e-4, 180.0, 180.0 - 1e-4)
                                       for a, g in [(0, 0), (40, -40), (179.9, 60), (-90, 90)]])
def test_decomposition_at_euler_singularities(euler_deg):
    """At and 1.7e-6 rad from beta = 0 or pi: rot_euler_from_dcm puts the whole x rotation
    into one angle within ~1e-6 rad of the singularity (inexact there by up to ~1.4e-6
    rad), so the plan leaves < 3e-6 rad, cleared by the fine PD."""
    q = euler_quats([euler_deg])[0]
    c = Controller(J_GOLIAT, TMAX, DT)
    seq = c.decompose(q)
    assert _residual(q, seq) < 3e-6
    assert sum(c.slew_time(ax, an) for ax, an in seq) <= 3 * c.slew_time(0, math.pi)


@pytest.mark.parametrize("psi_deg", [0.05, 0.3, 2.0, 8.0, -4.0])
def test_small_z_error_uses_the_commutator_loop(psi_deg):
    """A z error no actuated axis can reach directly: x s, y r, x -s, y -r with |s| ~
    sqrt(|psi|), far quicker than the two ~90 deg x slews of the Euler decomposition."""
    c = Controller(J_GOLIAT, TMAX, DT)
    q = elementary(2, math.radians(psi_deg))
    seq = c.decompose(q)
    assert [ax for ax, _ in seq[:4]] == [0, 1, 0, 1]
    assert abs(seq[0][1]) == pytest.approx(math.sqrt(math.radians(abs(psi_deg))), rel=0.05)
    assert _residual(q, seq) < math.radians(abs(psi_deg)) ** 3 + 1e-9
    # the Euler plans: C = R_f(t3) R_o(t2) R_f(t1) (scipy's intrinsic angles of C^T), undone by
    # slews of t3, t2, t1 about f, o, f
    euler = min(sum(c.slew_time(ax, -a) for ax, a in zip(axes, Rotation.from_quat(q).as_euler(seq_name)[::-1]))
                for axes, seq_name in (((0, 1, 0), "XYX"), ((1, 0, 1), "YXY")))
    assert sum(c.slew_time(ax, an) for ax, an in seq) < euler


def test_fine_pointing_laws():
    """By hand: T_i = -kp_i 2 eps_i - kd_i w_i, the same for -q, clipped per axis; u_z likewise."""
    kp, kd, tm = (2e-3, 3e-3), (4e-3, 5e-3), (1e-4, 1e-4)
    q = axis_angle((1.0, -2.0, 0.5), 1e-3)
    w = (1e-4, 2e-4, -3e-4)
    tx, ty = fine_pointing_xy(q, w, kp, kd, tm)
    d = 2.0 * q[:3]
    assert (tx, ty) == pytest.approx((-kp[0] * d[0] - kd[0] * w[0], -kp[1] * d[1] - kd[1] * w[1]), rel=1e-14)
    # -q is the same attitude; large errors clip per axis
    assert fine_pointing_xy(-q, w, kp, kd, tm) == pytest.approx((tx, ty), rel=1e-14)
    assert fine_pointing_xy(axis_angle((1, 1, 0), 1.0), (0, 0, 0), kp, kd, tm) == (-1e-4, -1e-4)
    assert fine_pointing_xy(axis_angle((1, 1, 0), -1.0), (0, 0, 0), kp, (0.0, 0.0), (1e-4, 2e-4)) == (1e-4, 2e-4)
    assert fine_pointing_z(q, w, 5.0, 7.0) == pytest.approx(-5.0 * d[2] - 7.0 * w[2], rel=1e-14)
    assert fine_pointing_z(-q, w, 5.0, 7.0) == pytest.approx(-5.0 * d[2] - 7.0 * w[2], rel=1e-14)


def _profile(tau, a, T1, T2, Tf):
    """(angle, rate) of the bang-coast-bang profile: a for T1, coast to T2, -a to Tf."""
    if tau <= 0.0:
        return 0.0, 0.0
    if tau < T1:
        return 0.5 * a * tau ** 2, a * tau
    if tau < T2:
        return a * T1 * (tau - 0.5 * T1), a * T1
    if tau < Tf:
        return a * T1 * T2 - 0.5 * a * (Tf - tau) ** 2, a * (Tf - tau)
    return a * T1 * T2, 0.0


def test_slew_tracking_law_by_hand():
    """Mid-slew commands against the law written out: reference R(tau) = R_axis(theta(tau))
    Q0 on the profile, error d = 2 sign(eta) eps of q_BR = q_BT (x) q_RT^-1, rate error
    w_BR = w_BT - C_BR theta' e_axis with C_BR ~ 1 - [d x], T_i = J_i (ff_i - wn^2 d_i -
    2 zeta wn w_BR,i), ff = the profile's mean acceleration over [t, t + h) on the slew axis,
    at samples in the acceleration, coast and deceleration of an x and a y slew (rate-limited
    profiles, so they coast), with a 1 deg error about a tilted axis and a rate error. The
    phase advances at each slew's end (t = t_start + (2 n_acc + n_coast) h): the next slew,
    and FINE at plan_end. rel 1e-9: the law's rounding differs from numpy's, no more."""
    wn, zeta, rate_max = 1.5, 0.9, 0.05
    c = Controller(J_GOLIAT, TMAX, DT, rate_max=rate_max)
    c.reset(0.0, euler_quats([TABLE1["case1"]])[0], (0.0, 0.0, 0.0))
    plan = [c.c.plan[i] for i in range(c.c.n_plan)]
    assert c.c.phase == SLEW and {s.axis for s in plan[:2]} == {0, 1} and all(s.n_coast > 0 for s in plan[:2])
    rng = np.random.default_rng(4)
    for k, s in enumerate(plan[:2]):
        T1, T2 = s.n_acc * DT, (s.n_acc + s.n_coast) * DT
        Tf = T2 + s.n_acc * DT
        assert s.accel * T1 * T2 == pytest.approx(s.angle, rel=1e-14) and abs(s.accel) * T1 <= rate_max
        for tau in (2 * DT, T1 - DT, T1, 0.5 * (T1 + T2), T2, Tf - DT):
            tau = round(tau / DT) * DT
            t = s.t_start + tau
            th, rate = _profile(tau, s.accel, T1, T2, Tf)
            ff = (_profile(tau + DT, s.accel, T1, T2, Tf)[1] - rate) / DT
            q_RT = qmul(elementary(s.axis, th), np.array(s.q_start))
            q_BT = qmul(axis_angle(rng.normal(size=3), math.radians(1.0)), q_RT)
            w_BT = rate * np.eye(3)[s.axis] + rng.normal(scale=1e-3, size=3)
            e = qmul(q_BT, conj(q_RT))
            d = 2.0 * np.sign(e[3]) * e[:3]
            w_BR = w_BT - rate * (np.eye(3)[s.axis] - np.cross(d, np.eye(3)[s.axis]))
            T = np.diag(J_GOLIAT)[:2] * (ff * np.eye(3)[s.axis][:2] - wn ** 2 * d[:2] - 2 * zeta * wn * w_BR[:2])
            T = np.clip(T, -TMAX, TMAX)
            Tc = np.zeros(2)
            lib().two_axis_command(c.p, t, q_BT.ctypes.data, w_BT.ctypes.data, Tc.ctypes.data)
            assert c.c.phase == SLEW and c.c.k == k
            assert Tc == pytest.approx(T, rel=1e-9, abs=1e-18), (k, tau)
        Tc = np.zeros(2)
        lib().two_axis_command(c.p, s.t_start + round(Tf / DT) * DT, q_BT.ctypes.data, w_BT.ctypes.data, Tc.ctypes.data)
        assert c.c.phase == SLEW and c.c.k == k + 1 and c.c.t0 == plan[k + 1].t_start
    q = np.array([0.0, 0.0, 0.0, 1.0])
    w = np.zeros(3)
    Tc = np.zeros(2)
    lib().two_axis_command(c.p, c.c.plan_end - DT, q.ctypes.data, w.ctypes.data, Tc.ctypes.data)
    assert c.c.phase == SLEW
    lib().two_axis_command(c.p, c.c.plan_end, q.ctypes.data, w.ctypes.data, Tc.ctypes.data)
    assert c.c.phase == FINE and c.c.t_fine == c.c.plan_end


def test_magnetic_z_leak_is_the_x_y_torque_of_the_dipole():
    """The x-y torque of m = B x (0, 0, u_z) / |B|^2, by the cross products."""
    B = np.array([2.1e-5, -3.3e-5, 1.7e-5])
    u_z = 3e-6
    b2 = B @ B
    m = np.cross(B, (0.0, 0.0, u_z)) / b2
    torque = np.cross(m, B)
    assert magnetic_z_leak_xy(u_z, B) == pytest.approx(torque[:2], rel=1e-12, abs=1e-22)
    assert torque[2] == pytest.approx(u_z * (1.0 - B[2] ** 2 / b2), rel=1e-12)


@pytest.mark.parametrize("kw,message", [
    ({"J_B": ((1.0, 0.1, 0.0), (0.1, 1.0, 0.0), (0.0, 0.0, 1.0))},
     "parameter J_B = ((1, 0.1, 0), (0.1, 1, 0), (0, 0, 1)) is invalid: valid range is diagonal "
     "(body axes principal) with positive diagonal"),
    ({"J_B": ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0))}, "parameter J_B = ((1, 0, 0), (0, -1, 0)"),
    ({"torque_max_xy": 0.0}, "parameter torque_max_xy = (0, 0) is invalid: valid range is > 0 N.m (scalar or pair)"),
    ({"torque_max_xy": (1e-4, -2e-4)}, "parameter torque_max_xy = (0.0001, -0.0002) is invalid"),
    ({"dt": 0.0}, "parameter dt = 0 is invalid: valid range is > 0 s"),
    ({"accel_fraction": 1.0}, "parameter accel_fraction = 1 is invalid: valid range is (0, 1)"),
    ({"bandwidth": 6.0}, "parameter bandwidth = 6 is invalid: valid range is (0, 5) rad/s"),
    ({"dt": 0.3, "bandwidth": 1.7}, "parameter bandwidth = 1.7 is invalid: valid range is (0, 1.66667) rad/s"),
    ({"damping": 0.1}, "parameter damping = 0.1 is invalid: valid range is [0.3, 2]"),
    ({"rate_max": -1.0}, "parameter rate_max = -1 is invalid: valid range is > 0 rad/s"),
    ({"replan_deg": 0.0}, "parameter replan_deg = 0 is invalid: valid range is > 0 deg"),
    ({"settle_time": -1.0}, "parameter settle_time = -1 is invalid: valid range is >= 0 s"),
    ({"abort_deg": 120.0}, "parameter abort_deg = 120 is invalid: valid range is (0, 90] deg"),
    ({"rest_rate": 0.0}, "parameter rest_rate = 0 is invalid: valid range is > 0 rad/s")])
def test_bad_parameters_are_named(kw, message):
    """The reference's ParameterError texts, word for word (each check and its wording)."""
    args = {"J_B": J_GOLIAT, "torque_max_xy": TMAX, "dt": DT} | kw
    with pytest.raises(TwoAxisError) as e:
        Controller(args.pop("J_B"), args.pop("torque_max_xy"), **args)
    assert str(e.value).startswith(message)


def test_limits_of_the_parameters_are_accepted():
    """The closed ends of the ranges, and an off-diagonal inertia at 1e-9 of the largest."""
    Controller(J_GOLIAT, TMAX, DT, damping=0.3, abort_deg=90.0, settle_time=0.0)
    Controller(J_GOLIAT, TMAX, DT, damping=2.0)
    J = J_GOLIAT.copy()
    J[0, 2] = J[2, 0] = 1e-9 * J.max()
    Controller(J, TMAX, DT)


# ---------------------------------------------------------------- the controller meets the requirement
@pytest.mark.parametrize("w_target", [(0.0, 0.0, 0.0), W_LVLH], ids=["inertial_target", "lvlh_orbit_rate"])
def test_table1_cases(w_target):
    res = simulate(euler_quats(TABLE1.values()), w_target)
    assert_meets_requirement(res, t_req=40.0)  # seed 000 took 100 s
    assert all(c.plans == 1 for c in res["ctrls"])  # no correction manoeuvre needed


def test_euler_singularities():
    """beta = 0 and beta = pi, where the x-y-x angles are not unique and the seed's
    inverse dynamics (eq. 10 divides by sin beta) fails; also 1e-6 rad either side."""
    cases = [(a, b + d, g) for b in (0.0, 180.0) for a, g in [(0, 0), (179, -60), (-135, 135), (90, 90)]
             for d in (0.0, 1e-6 / DEG, -1e-6 / DEG)]
    assert_meets_requirement(simulate(euler_quats(cases), W_LVLH))


def test_pure_z_errors():
    """Rotations about the unactuated axis, from 0.1 deg (commutator loop) to 180 deg."""
    q = [elementary(2, math.radians(a)) for a in (0.1, 0.6, 3.0, 10.0, 45.0, 120.0, 180.0)]
    assert_meets_requirement(simulate(q, W_LVLH))


def test_random_attitudes_1000():
    """The full sweep: 1000 attitudes uniform on SO(3), target at the LVLH orbit rate."""
    res = simulate(random_quats(1000, seed=2025), W_LVLH)
    assert_meets_requirement(res)
    assert res["settle"].max() < 40.0 and np.degrees(res["angle"][-1]).max() < 0.1


def test_random_attitudes_at_inertial_rest_with_rotating_target():
    """Start at rest inertially (zero total momentum) while the target turns at orbit
    rate: the body z rate relative to the target is then -w_TI.z_B during the slews, which
    no slew plans for; the settled error check replans and corrects it."""
    res = simulate(random_quats(200, seed=5), W_LVLH, rest="inertial")
    assert_meets_requirement(res, t_req=60.0)


def test_initial_rates_are_damped_first():
    """Body tumbling at up to 3 deg/s on x and y against counter-spinning wheels: DAMP
    first (no plan while the x-y rate is above rest_rate), then the plan."""
    rng = np.random.default_rng(3)
    w0 = np.zeros((50, 3))
    w0[:, :2] = rng.uniform(-0.05, 0.05, (50, 2))
    c = Controller(J_GOLIAT, TMAX, DT)
    c.reset(0.0, (0.0, 0.0, 0.0, 1.0), w0[0])
    assert c.c.phase == DAMP and c.c.plans == 0
    res = simulate(random_quats(50, seed=9), W_LVLH, w_BT0=w0)
    assert_meets_requirement(res, t_req=50.0)


def test_internal_kick_aborts_and_replans():
    """A 17 deg/s internal rate kick in mid-slew (momentum conserved): the tracking error
    passes abort_deg, the controller damps, replans and still meets the requirement."""
    res = simulate(random_quats(50, seed=10), W_LVLH, kick=(8.0, (0.3, -0.2)))
    assert_meets_requirement(res, t_req=60.0)
    assert all(c.plans >= 2 for c in res["ctrls"])


def test_conasat_after_z_wheel_failure():
    """CONASAT inertia and wheel torque (seed 001), wheels on x and y only, 100 attitudes:
    J/T is 6x Goliat's, so slews are 2.5x slower; the error reaches the bounds within
    150 s and the torque stays within 0.625e-3 N.m."""
    J = np.diag([0.0547, 0.0519, 0.0574])
    res = simulate(random_quats(100, seed=12), (0.0, -2.0 * math.pi / 5800.0, 0.0), t_end=160.0, J=J, tmax=0.625e-3)
    inside = (res["angle"] < ATT_TOL) & (res["rate"] < RATE_TOL)
    assert inside.any(axis=0).all()
    assert res["t"][np.argmax(inside, axis=0)].max() <= 150.0
    assert res["tmax"].max() <= 0.625e-3


def test_conasat_magnetic_z_assist_removes_a_yaw_error():
    """Fine pointing after a z-wheel failure: wheels hold x and y (fine_pointing_xy), the
    magnetorquers make the z torque of fine_pointing_z with m = B x u / |B|^2 (clipped to
    0.07 A.m2 per axis, the wheels cancelling the dipole's x-y torque). A 10 deg yaw error,
    neutral without the magnetorquers, is removed in 1500 s; B turns at twice the orbit
    rate on a 60 deg cone about the inertial z axis (a stand-in for a dipole field)."""
    J = np.diag([0.0547, 0.0519, 0.0574])
    Jinv = np.linalg.inv(J)
    wn, zeta = 2.0, 0.9
    kp, kd = (J[0, 0] * wn ** 2, J[1, 1] * wn ** 2), (2 * zeta * wn * J[0, 0], 2 * zeta * wn * J[1, 1])
    kpz, kdz = J[2, 2] * 0.01 ** 2, 2.0 * 0.01 * J[2, 2]
    n2 = 2.0 * 2.0 * math.pi / 5800.0
    q = np.array([elementary(2, math.radians(10.0))] * 2)
    w, h = np.zeros((2, 3)), np.zeros((2, 3))
    err = []
    for k in range(15000):
        t = k * DT
        B_I = 3e-5 * np.array([math.sin(math.pi / 3) * math.cos(n2 * t), math.sin(math.pi / 3) * math.sin(n2 * t),
                               math.cos(math.pi / 3)])
        T, Tm = np.zeros((2, 3)), np.zeros((2, 3))
        for i, assist in enumerate((True, False)):
            T[i, :2] = fine_pointing_xy(q[i], w[i], kp, kd, (0.625e-3, 0.625e-3))
            if assist:
                B = rotate(q[i], B_I)
                m = np.cross(B, (0.0, 0.0, fine_pointing_z(q[i], w[i], kpz, kdz))) / (B @ B)
                m = m * min(1.0, 0.07 / np.abs(m).max())
                Tm[i] = np.cross(m, B)
                T[i, :2] -= Tm[i, :2]
        q, w, h = rk4(q, w, h, T, DT, J, Jinv, Tm)
        err.append(angle_of(q))
    err = np.degrees(np.array(err))
    assert err[10000:, 0].max() < 0.5  # assisted: removed after ~1000 s
    assert err[:, 1].min() > 9.9  # without the z assist the yaw error stays (neutral axis)


def test_magnetic_assist_dipole_z_first_dumping_normal_to_z():
    """magnetic_assist_dipole: the torque m x B is exactly the z demand projected normal to B
    plus the dumping demand projected on v = b x e_z (so dumping leaves z alone), both while
    within the limits; saturated, z keeps its direction and dumping gets what is left."""
    rng = np.random.default_rng(7)
    lim = (0.07, 0.07, 0.07)
    for _ in range(200):
        B = rng.uniform(-4e-5, 4e-5, 3)
        b = B / np.linalg.norm(B)
        u_z, d = rng.uniform(-3e-7, 3e-7), rng.uniform(-3e-7, 3e-7, 2)
        m = magnetic_assist_dipole(u_z, d, B, (1e9,) * 3)         # unlimited
        T = np.cross(m, B)
        v = np.array([b[1], -b[0], 0.0]) / math.hypot(b[0], b[1])
        expect = u_z * (np.array([0.0, 0.0, 1.0]) - b[2] * b) + (d @ v[:2]) * v
        assert T == pytest.approx(expect, rel=1e-9, abs=1e-20)
        assert T[2] == pytest.approx(u_z * (1.0 - b[2] ** 2), rel=1e-9, abs=1e-20)
        ml = magnetic_assist_dipole(u_z, d, B, lim)
        assert max(abs(x) for x in ml) <= 0.07 * (1 + 1e-12)
    # saturated z: direction kept, dumping squeezed out on the saturated axis
    B = np.array([1e-5, 2e-5, 3e-5])
    mz = magnetic_assist_dipole(1e-5, (0.0, 0.0), B, lim)
    m = magnetic_assist_dipole(1e-5, (1e-5, -1e-5), B, lim)
    assert max(abs(x) for x in mz) == pytest.approx(0.07)
    assert np.cross(m, B)[2] == pytest.approx(np.cross(mz, B)[2], rel=1e-12)
    assert max(abs(x) for x in m) <= 0.07 * (1 + 1e-12)
    assert magnetic_assist_dipole(1e-6, (1e-6, 1e-6), (0.0, 0.0, 0.0), lim) == (0.0, 0.0, 0.0)
    # B along z: no direction normal to both B and z, so no dumping (only the z part, here 0)
    assert magnetic_assist_dipole(1e-6, (1e-6, 1e-6), (0.0, 0.0, 3e-5), lim) == (0.0, 0.0, 0.0)
