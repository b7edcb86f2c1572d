"""Magnetic-only safe-mode pointing (ACQUISITION once the MEKF runs), fmus/adcs_fsw/control.c
with the flight software's default gains, against a rigid body written here: CONASAT's inertia
on its 630 km, 25 deg circular orbit, a tilted-dipole field (11 deg, turning with the Earth),
gravity gradient and the seed's residual dipole (0.01, -0.01, 0.005) A.m2. Knowledge is
perfect except the gyro noise (5 deg/h per sample) the residual-dipole estimator works on.
"""
from __future__ import annotations

import math
import random

import numpy as np
import pytest

from support.adcs_fsw import ResidualDipoleEstimator, attitude_error, defaults, mag_pd_dipole, rotate

# fsw.c's estimator: 60 s blocks, 10 blocks before an estimate, forgetting 0.99 per block,
# blocks with a rate above 0.01 rad/s dropped
MRES_BLOCK_S, MRES_MIN_BLOCKS, MRES_FORGET, MRES_RATE_MAX = 60.0, 10, 0.99, 0.01

J = ((0.0547, 0.0, 0.0), (0.0, 0.0519, 0.0), (0.0, 0.0, 0.0574))
J_DIAG = (0.0547, 0.0519, 0.0574)
M_MAX = (0.07, 0.07, 0.07)
M_RES = (0.01, -0.01, 0.005)
MU, R_E, W_E = 3.986004418e14, 6378137.0, 7.292115e-5
R = R_E + 630e3
N = math.sqrt(MU / R ** 3)
INC, TILT = math.radians(25.0), math.radians(11.0)
DT = 1.0                                  # control cycle and integration step (s)
GYRO_SIGMA = math.radians(5.0) / 3600.0
DEFAULTS = defaults("parameter")


# ---------------------------------------------------------------- vectors and rotations, plain floats
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _norm(a):
    return math.sqrt(_dot(a, a))


def _scale(k, a):
    return (k * a[0], k * a[1], k * a[2])


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _unit(a):
    return _scale(1.0 / _norm(a), a)


def _qmul(q, p):
    q1, q2, q3, q4 = q
    p1, p2, p3, p4 = p
    return (q4 * p1 + p4 * q1 - (q2 * p3 - q3 * p2), q4 * p2 + p4 * q2 - (q3 * p1 - q1 * p3),
            q4 * p3 + p4 * q3 - (q1 * p2 - q2 * p1), q4 * p4 - (q1 * p1 + q2 * p2 + q3 * p3))


def _qconj(q):
    return (-q[0], -q[1], -q[2], q[3])


def _quat_axis(axis, angle):
    a = _unit(axis)
    return (*_scale(math.sin(0.5 * angle), a), math.cos(0.5 * angle))


def _quat_from_rows(x, y, z):
    """q (eta >= 0) of the rotation matrix with rows x, y, z (largest-component method)."""
    c = (x, y, z)
    tr = x[0] + y[1] + z[2]
    k = max(range(4), key=lambda i: (x[0], y[1], z[2], tr)[i])
    if k == 3:
        q4 = 0.5 * math.sqrt(1.0 + tr)
        q = ((c[1][2] - c[2][1]) / (4 * q4), (c[2][0] - c[0][2]) / (4 * q4), (c[0][1] - c[1][0]) / (4 * q4), q4)
    else:
        i, j, l = k, (k + 1) % 3, (k + 2) % 3
        qq = [0.0] * 4
        qq[i] = 0.5 * math.sqrt(1.0 + 2.0 * c[i][i] - tr)
        qq[j], qq[l] = (c[i][j] + c[j][i]) / (4 * qq[i]), (c[i][l] + c[l][i]) / (4 * qq[i])
        qq[3] = (c[j][l] - c[l][j]) / (4 * qq[i])
        q = tuple(qq)
    return q if q[3] >= 0.0 else tuple(-e for e in q)


def _rotation_angle(q):
    return 2.0 * math.atan2(math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2), abs(q[3]))


def _euler123(q):
    """The 1-2-3 angles of C(q) = R3(t3) R2(t2) R1(t1)."""
    e1, e2, e3, n = q
    c20, c21, c22 = 2.0 * (e1 * e3 + n * e2), 2.0 * (e2 * e3 - n * e1), n * n - e1 * e1 - e2 * e2 + e3 * e3
    c10, c00 = 2.0 * (e1 * e2 - n * e3), n * n + e1 * e1 - e2 * e2 - e3 * e3
    return (math.atan2(-c21, c22), math.atan2(c20, math.sqrt(c21 * c21 + c22 * c22)), math.atan2(-c10, c00))


def _orbit_frame(r, v):
    """Rows of C_OI: x zenith, z orbit normal, y = z x x (seed 001's orbit frame)."""
    x = _unit(r)
    z = _unit(_cross(r, v))
    return (x, _cross(z, x), z)


def _orbit(t):
    u = N * t
    c, s = math.cos(u), math.sin(u)
    return (R * c, R * s * math.cos(INC), R * s * math.sin(INC)), (-s, c * math.cos(INC), c * math.sin(INC))


def _field_I(r, t):
    """Tilted dipole, 30 uT at the equator on the surface."""
    ph = W_E * t
    m_hat = (-math.sin(TILT) * math.cos(ph), -math.sin(TILT) * math.sin(ph), -math.cos(TILT))
    rn = _norm(r)
    r_hat = _scale(1.0 / rn, r)
    return _scale(3.0e-5 * (R_E / rn) ** 3, _sub(_scale(3.0 * _dot(m_hat, r_hat), r_hat), m_hat))


def _fly(law, q0_BO, w0_BO, t_end, estimator=None, seed=1):
    """Closed loop; returns the principal angle of q_BO (deg) every cycle."""
    rng = random.Random(seed)
    r, v = _orbit(0.0)
    q_OI = _quat_from_rows(*_orbit_frame(r, v))
    q = _qmul(q0_BO, q_OI)
    w = _add(w0_BO, rotate(q, _scale(N, _orbit_frame(r, v)[2])))
    err = []
    for k in range(round(t_end / DT)):
        t = k * DT
        r, v = _orbit(t)
        C_OI = _orbit_frame(r, v)
        q_BO = _qmul(q, _qconj(_quat_from_rows(*C_OI)))
        w_BO = _sub(w, rotate(q, _scale(N, C_OI[2])))
        B_I = _field_I(r, t)
        B_B = rotate(q, B_I)
        m_res_est = estimator.estimate if estimator is not None else (0.0, 0.0, 0.0)
        m = law(q_BO, w_BO, B_B, _scale(-1.0, m_res_est))
        if estimator is not None:
            estimator.update(tuple(x + rng.gauss(0.0, GYRO_SIGMA) for x in w), m, B_B, (0.0, 0.0, 0.0))
        err.append(math.degrees(_rotation_angle(q_BO)))
        q, w = _rk4(q, w, _add(m, M_RES), B_I, _unit(r))
    return err


def _rk4(q, w, m, B_I, r_hat):
    def f(qq, ww):
        rb = rotate(qq, r_hat)
        jr = tuple(j * x for j, x in zip(J_DIAG, rb))
        jw = tuple(j * x for j, x in zip(J_DIAG, ww))
        g = _add(_cross(m, rotate(qq, B_I)), _scale(3.0 * N * N, _cross(rb, jr)))
        wd = tuple(x / j for x, j in zip(_sub(g, _cross(ww, jw)), J_DIAG))
        e1, e2, e3, n = qq
        wx, wy, wz = ww
        qd = (0.5 * (wz * e2 - wy * e3 + wx * n), 0.5 * (-wz * e1 + wx * e3 + wy * n),
              0.5 * (wy * e1 - wx * e2 + wz * n), -0.5 * (wx * e1 + wy * e2 + wz * e3))
        return qd, wd
    h = DT
    k1q, k1w = f(q, w)
    k2q, k2w = f(tuple(q[i] + 0.5 * h * k1q[i] for i in range(4)), _add(w, _scale(0.5 * h, k1w)))
    k3q, k3w = f(tuple(q[i] + 0.5 * h * k2q[i] for i in range(4)), _add(w, _scale(0.5 * h, k2w)))
    k4q, k4w = f(tuple(q[i] + h * k3q[i] for i in range(4)), _add(w, _scale(h, k3w)))
    q = tuple(q[i] + h / 6 * (k1q[i] + 2 * k2q[i] + 2 * k3q[i] + k4q[i]) for i in range(4))
    nq = math.sqrt(sum(x * x for x in q))
    q = tuple(x / nq for x in q)
    return q, tuple(w[i] + h / 6 * (k1w[i] + 2 * k2w[i] + 2 * k3w[i] + k4w[i]) for i in range(3))


def _pointing_law(q_BO, w_BO, B_B, bias):
    p = DEFAULTS
    return mag_pd_dipole(attitude_error(q_BO), _rotation_angle(q_BO), w_BO, B_B,
                                 p["acq_point_kp"], p["acq_point_kd"], math.radians(p["mag_deadzone_deg"]),
                                 p["mag_projection"], M_MAX, p["mag_clip"] == 1, bias)[0]


def _seed_law(q_BO, w_BO, B_B, bias):
    """Eq. 30 with the seed's gains as printed, on the 1-2-3 Euler angles."""
    return mag_pd_dipole(_euler123(q_BO), _rotation_angle(q_BO), w_BO, B_B,
                                 0.0008, 5.0, math.radians(5.0), 0, M_MAX, True, bias)[0]


def _estimator():
    return ResidualDipoleEstimator(J, DT, round(MRES_BLOCK_S / DT), MRES_MIN_BLOCKS, MRES_FORGET, MRES_RATE_MAX)


Q0 = _quat_axis((1.0, -2.0, 0.5), math.radians(150.0))   # after detumbling
W0 = (0.004, -0.002, 0.003)                                                         # rad/s, 0.3 deg/s


def test_attitude_error_is_twice_the_vector_part_with_the_sign_of_eta():
    a = _unit((1.0, -2.0, 0.5))
    for deg in (1.0, 90.0, 179.0):
        q = _quat_axis(a, math.radians(deg))
        th = attitude_error(q)
        assert th == pytest.approx(_scale(2.0 * math.sin(math.radians(deg) / 2.0), a), rel=1e-12)
        assert attitude_error(tuple(-x for x in q)) == pytest.approx(th, rel=1e-15)  # same rotation
    small = _quat_axis(a, math.radians(0.05))      # Euler 1-2-3 to first order
    assert attitude_error(small) == pytest.approx(_euler123(small), rel=2e-3)


def test_residual_dipole_estimator_needs_min_blocks_then_finds_the_dipole():
    est = _estimator()
    _fly(_pointing_law, Q0, W0, MRES_BLOCK_S * (MRES_MIN_BLOCKS - 1) + 1.0, est)
    assert est.estimate == (0.0, 0.0, 0.0)                    # not before MRES_MIN_BLOCKS blocks
    _fly(_pointing_law, Q0, W0, 3600.0, est := _estimator())
    assert _norm(_sub(est.estimate, M_RES)) < 0.02 * _norm(M_RES)   # measured 0.7 %


def test_safe_mode_pointing_reaches_and_holds_10_deg():
    """From 150 deg and 0.3 deg/s relative to the orbit frame: below 10 deg from 6.5 h on and
    below 6 deg at 8 h (measured: below 10 deg for good from 6.0 h, 5.2 deg at 8 h). The seed's
    gains, or the same law without the residual-dipole estimate, end far off (measured: up to
    170 and 180 deg after 6 h)."""
    t_end = 8.0 * 3600.0
    err = _fly(_pointing_law, Q0, W0, t_end, _estimator())
    k = round(6.5 * 3600.0 / DT)
    assert max(err[k:]) < 10.0, max(err[k:])
    assert err[-1] < 6.0
    assert max(_fly(_seed_law, Q0, W0, t_end, _estimator())[k:]) > 30.0
    assert max(_fly(_pointing_law, Q0, W0, t_end)[k:]) > 30.0


def test_residual_dipole_estimator_block_restarts_after_a_gap():
    """reset() (the model calls it on every cycle the safe-mode pointing does not run) drops the
    open block: a block never spans cycles the estimator did not see."""
    est = ResidualDipoleEstimator(J, DT, 3, 1, 1.0, 1.0)
    B, m, h = (2e-5, -1e-5, 3e-5), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for w in ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)):
        est.update(w, m, B, h)
    est.reset()
    for w in ((0.1, 0.0, 0.0), (0.1, 0.0, 0.0), (0.1, 0.0, 0.0)):
        est.update(w, m, B, h)
    assert est.blocks == 0                          # the jump of w across the gap is not a block
    est.update((0.1, 0.0, 0.0), m, B, h)
    assert est.blocks == 1 and est.estimate == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_residual_dipole_estimator_with_the_wheels_driven():
    """NOMINAL feeds the estimator too (the rate without the gyro needs its estimate): there the
    wheels trade momentum with the body, d(J w + h)/dt = (m + m_res) x B - w x (J w + h). A body
    near the orbit rate with wheel torques of 2e-6 N.m (4 times the residual torque) and a field
    turning at 2 n in the body: the estimate from w and h is within 1 % of m_res; without the
    wheels' momentum change (h held) it is far off."""
    Jm, m_res, dt, n = np.array(J), np.array(M_RES), 0.1, 1.07e-3
    est, blind = (ResidualDipoleEstimator(J, dt, round(MRES_BLOCK_S / dt), MRES_MIN_BLOCKS, MRES_FORGET,
                                          MRES_RATE_MAX) for _ in range(2))
    w, h = np.array([1e-4, -n, 2e-4]), np.array([1e-3, -2e-3, 5e-4])
    for k in range(round(3600.0 / dt)):
        t = k * dt
        B = 3e-5 * np.array([math.cos(2 * n * t), math.sin(2 * n * t) * 0.8, 0.6 * math.sin(2 * n * t)])
        tau_w = 2e-6 * np.array([math.sin(t / 50.0), math.cos(t / 70.0), math.sin(t / 90.0 + 1.0)])
        est.update(tuple(w), (0.0, 0.0, 0.0), tuple(B), tuple(h))
        blind.update(tuple(w), (0.0, 0.0, 0.0), tuple(B), (0.0, 0.0, 0.0))

        def f(x):   # (w, h) over the cycle, B and tau_w held
            wx, hx = x[:3], x[3:]
            return np.concatenate([np.linalg.solve(Jm, np.cross(m_res, B) - tau_w - np.cross(wx, Jm @ wx + hx)),
                                   tau_w])
        x = np.concatenate([w, h])
        k1 = f(x); k2 = f(x + dt / 2 * k1); k3 = f(x + dt / 2 * k2); k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        w, h = x[:3], x[3:]
    assert np.linalg.norm(np.array(est.estimate) - m_res) < 0.01 * np.linalg.norm(m_res)    # measured 0.01 %
    assert np.linalg.norm(np.array(blind.estimate) - m_res) > 0.5 * np.linalg.norm(m_res)   # measured 106 %
