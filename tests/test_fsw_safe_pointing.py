"""Magnetic-only safe-mode pointing (ACQUISITION once the MEKF runs), fmus/adcs_fsw/control.py
with the flight software's default gains, against a rigid body written here: CONASAT's inertia
on its 630 km, 25 deg circular orbit, a tilted-dipole field (11 deg, turning with the Earth),
gravity gradient and the seed's residual dipole (0.01, -0.01, 0.005) A.m2. Knowledge is
perfect except the gyro noise (5 deg/h per sample) the residual-dipole estimator works on.
"""
from __future__ import annotations

import math
import random

import pytest

from fmus.adcs_fsw import control
from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.adcs_fsw.model import MRES_BLOCK_S, MRES_FORGET, MRES_MIN_BLOCKS, MRES_RATE_MAX
from fmus.common import frames
from fmus.common import rotation as rot

J = ((0.0547, 0.0, 0.0), (0.0, 0.0519, 0.0), (0.0, 0.0, 0.0574))
J_INV = rot.inv3(J)
M_MAX = (0.07, 0.07, 0.07)
M_RES = (0.01, -0.01, 0.005)
MU, R_E, W_E = 3.986004418e14, 6378137.0, 7.292115e-5
R = R_E + 630e3
N = math.sqrt(MU / R ** 3)
INC, TILT = math.radians(25.0), math.radians(11.0)
DT = 1.0                                  # control cycle and integration step (s)
GYRO_SIGMA = math.radians(5.0) / 3600.0
DEFAULTS = {v.name: v.start for v in ADCS_FSW.of("parameter")}


def _orbit(t):
    u = N * t
    c, s = math.cos(u), math.sin(u)
    return (R * c, R * s * math.cos(INC), R * s * math.sin(INC)), (-s, c * math.cos(INC), c * math.sin(INC))


def _field_I(r, t):
    """Tilted dipole, 30 uT at the equator on the surface."""
    ph = W_E * t
    m_hat = (-math.sin(TILT) * math.cos(ph), -math.sin(TILT) * math.sin(ph), -math.cos(TILT))
    rn = rot.norm(r)
    r_hat = rot.scale(1.0 / rn, r)
    return rot.scale(3.0e-5 * (R_E / rn) ** 3, rot.sub(rot.scale(3.0 * rot.dot(m_hat, r_hat), r_hat), m_hat))


def _fly(law, q0_BO, w0_BO, t_end, estimator=None, seed=1):
    """Closed loop; returns the principal angle of q_BO (deg) every cycle."""
    rng = random.Random(seed)
    r, v = _orbit(0.0)
    q_OI = rot.quat_from_dcm(frames.orbit_frame(r, v))
    q = rot.qmul(q0_BO, q_OI)
    w = rot.add(w0_BO, rot.rotate(q, rot.scale(N, frames.orbit_frame(r, v)[2])))
    err = []
    for k in range(round(t_end / DT)):
        t = k * DT
        r, v = _orbit(t)
        C_OI = frames.orbit_frame(r, v)
        q_BO = rot.qmul(q, rot.qconj(rot.quat_from_dcm(C_OI)))
        w_BO = rot.sub(w, rot.rotate(q, rot.scale(N, C_OI[2])))
        B_I = _field_I(r, t)
        B_B = rot.rotate(q, B_I)
        m_res_est = estimator.estimate if estimator is not None else (0.0, 0.0, 0.0)
        m = law(q_BO, w_BO, B_B, rot.scale(-1.0, m_res_est))
        if estimator is not None:
            estimator.update(tuple(x + rng.gauss(0.0, GYRO_SIGMA) for x in w), m, B_B, (0.0, 0.0, 0.0))
        err.append(math.degrees(rot.rotation_angle(q_BO)))
        q, w = _rk4(q, w, rot.add(m, M_RES), B_I, rot.unit(r))
    return err


def _rk4(q, w, m, B_I, r_hat):
    def f(qq, ww):
        rb = rot.rotate(qq, r_hat)
        g = rot.add(rot.cross(m, rot.rotate(qq, B_I)), rot.scale(3.0 * N * N, rot.cross(rb, rot.mv(J, rb))))
        return rot.qdot(qq, ww), rot.mv(J_INV, rot.sub(g, rot.cross(ww, rot.mv(J, ww))))
    h = DT
    k1q, k1w = f(q, w)
    k2q, k2w = f(tuple(q[i] + 0.5 * h * k1q[i] for i in range(4)), rot.add(w, rot.scale(0.5 * h, k1w)))
    k3q, k3w = f(tuple(q[i] + 0.5 * h * k2q[i] for i in range(4)), rot.add(w, rot.scale(0.5 * h, k2w)))
    k4q, k4w = f(tuple(q[i] + h * k3q[i] for i in range(4)), rot.add(w, rot.scale(h, k3w)))
    q = rot.qnormalize(tuple(q[i] + h / 6 * (k1q[i] + 2 * k2q[i] + 2 * k3q[i] + k4q[i]) for i in range(4)))
    return q, tuple(w[i] + h / 6 * (k1w[i] + 2 * k2w[i] + 2 * k3w[i] + k4w[i]) for i in range(3))


def _pointing_law(q_BO, w_BO, B_B, bias):
    p = DEFAULTS
    return control.mag_pd_dipole(control.attitude_error(q_BO), rot.rotation_angle(q_BO), w_BO, B_B,
                                 p["acq_point_kp"], p["acq_point_kd"], math.radians(p["mag_deadzone_deg"]),
                                 p["mag_projection"], M_MAX, p["mag_clip"] == 1, bias)[0]


def _seed_law(q_BO, w_BO, B_B, bias):
    """Eq. 30 with the seed's gains as printed, on the 1-2-3 Euler angles."""
    return control.mag_pd_dipole(rot.euler_from_quat(123, q_BO), rot.rotation_angle(q_BO), w_BO, B_B,
                                 0.0008, 5.0, math.radians(5.0), 0, M_MAX, True, bias)[0]


def _estimator():
    return control.ResidualDipoleEstimator(J, DT, round(MRES_BLOCK_S / DT), MRES_MIN_BLOCKS, MRES_FORGET,
                                           MRES_RATE_MAX)


Q0 = rot.quat_from_axis_angle(rot.unit((1.0, -2.0, 0.5)), math.radians(150.0))   # after detumbling
W0 = (0.004, -0.002, 0.003)                                                         # rad/s, 0.3 deg/s


def test_attitude_error_is_twice_the_vector_part_with_the_sign_of_eta():
    a = rot.unit((1.0, -2.0, 0.5))
    for deg in (1.0, 90.0, 179.0):
        q = rot.quat_from_axis_angle(a, math.radians(deg))
        th = control.attitude_error(q)
        assert th == pytest.approx(rot.scale(2.0 * math.sin(math.radians(deg) / 2.0), a), rel=1e-12)
        assert control.attitude_error(tuple(-x for x in q)) == pytest.approx(th, rel=1e-15)  # same rotation
    small = rot.quat_from_axis_angle(a, math.radians(0.05))      # Euler 1-2-3 to first order
    assert control.attitude_error(small) == pytest.approx(rot.euler_from_quat(123, small), rel=2e-3)


def test_residual_dipole_estimator_needs_min_blocks_then_finds_the_dipole():
    est = _estimator()
    _fly(_pointing_law, Q0, W0, MRES_BLOCK_S * (MRES_MIN_BLOCKS - 1) + 1.0, est)
    assert est.estimate == (0.0, 0.0, 0.0)                    # not before MRES_MIN_BLOCKS blocks
    _fly(_pointing_law, Q0, W0, 3600.0, est := _estimator())
    assert rot.norm(rot.sub(est.estimate, M_RES)) < 0.02 * rot.norm(M_RES)   # measured 0.7 %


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
    est = control.ResidualDipoleEstimator(J, DT, 3, 1, 1.0, 1.0)
    B, m, h = (2e-5, -1e-5, 3e-5), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for w in ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)):
        est.update(w, m, B, h)
    est.reset()
    for w in ((0.1, 0.0, 0.0), (0.1, 0.0, 0.0), (0.1, 0.0, 0.0)):
        est.update(w, m, B, h)
    assert est.blocks == 0                          # the jump of w across the gap is not a block
    est.update((0.1, 0.0, 0.0), m, B, h)
    assert est.blocks == 1 and est.estimate == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
