"""Control laws of the flight software, fmus/adcs_fsw/control.py, tested directly.

References: hand calculations of seed 001 eqs. 25, 30-32; vector identities
((B x u) x B = |B|^2 u - (u.B) B); exact solutions of the momentum-dumping recursion; and a
rigid-body simulation written here (RK4 on Euler's equation and the quaternion kinematics of
seed 001 eqs. 5, 7, no wheels) whose energy and momentum laws judge B-dot.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmus.adcs_fsw import control
from fmus.common import rotation as rot

J_CONASAT = ((0.0547, 0.0, 0.0), (0.0, 0.0519, 0.0), (0.0, 0.0, 0.0574))
M_MAX = (0.07, 0.07, 0.07)
KP, KD, KI = 0.006, 0.08, 4e-5       # seed 001 eq. 25 gains
TAU_MAX = 0.625e-3


# ---------------------------------------------------------------- helpers
def _clip_ok(m, limits, unclipped):
    """m within limits and parallel to the unclipped vector (same direction)."""
    m, u = np.array(m), np.array(unclipped)
    assert np.all(np.abs(m) <= np.array(limits) * (1 + 1e-12))
    assert np.linalg.norm(np.cross(m, u)) <= 1e-12 * np.linalg.norm(u) * np.linalg.norm(m) + 1e-300
    assert m @ u > 0.0


def _rigid_body_step(q, w, torque_fn, dt, n_sub, J, Jinv):
    """RK4 of J w' = g - w x J w, q' = 1/2 Omega(w) q with the torque function of q."""
    def f(q, w):
        g = torque_fn(q)
        jw = rot.mv(J, w)
        wd = rot.mv(Jinv, rot.sub(g, rot.cross(w, jw)))
        return rot.qdot(q, w), wd
    h = dt / n_sub
    for _ in range(n_sub):
        k1q, k1w = f(q, w)
        k2q, k2w = f(tuple(q[i] + 0.5 * h * k1q[i] for i in range(4)), rot.add(w, rot.scale(0.5 * h, k1w)))
        k3q, k3w = f(tuple(q[i] + 0.5 * h * k2q[i] for i in range(4)), rot.add(w, rot.scale(0.5 * h, k2w)))
        k4q, k4w = f(tuple(q[i] + h * k3q[i] for i in range(4)), rot.add(w, rot.scale(h, k3w)))
        q = rot.qnormalize(tuple(q[i] + h / 6 * (k1q[i] + 2 * k2q[i] + 2 * k3q[i] + k4q[i]) for i in range(4)))
        w = tuple(w[i] + h / 6 * (k1w[i] + 2 * k2w[i] + 2 * k3w[i] + k4w[i]) for i in range(3))
    return q, w


# ---------------------------------------------------------------- B-dot, eqs. 31-32
def test_bdot_hand_calculation_and_opposes_field_change():
    B_prev = (20e-6, -5e-6, 30e-6)
    B = (20.2e-6, -5.1e-6, 29.9e-6)
    dt = 0.1
    m = control.bdot_dipole(B, B_prev, dt, 5.0, (10.0,) * 3)      # no clipping
    bdot = np.subtract(B, B_prev) / dt
    expect = -5.0 * bdot / np.linalg.norm(B)                       # eq. 32
    np.testing.assert_allclose(m, expect, rtol=1e-14)
    assert np.dot(m, bdot) == pytest.approx(-np.linalg.norm(m) * np.linalg.norm(bdot), rel=1e-12)
    # with the seed's 0.07 A.m2 limit the vector is scaled, keeping its direction
    mc = control.bdot_dipole(B, B_prev, dt, 5.0, M_MAX)
    assert max(abs(x) for x in mc) == pytest.approx(0.07, rel=1e-14)
    _clip_ok(mc, M_MAX, expect)


def test_bdot_zero_field_or_zero_interval_gives_no_dipole():
    assert control.bdot_dipole((0.0, 0.0, 0.0), (1e-6, 0, 0), 0.1, 5.0, M_MAX) == (0.0, 0.0, 0.0)
    assert control.bdot_dipole((1e-5, 0, 0), (1e-6, 0, 0), 0.0, 5.0, M_MAX) == (0.0, 0.0, 0.0)


def test_bdot_detumbles_rigid_body_in_constant_field():
    """Sampled B-dot (0.1 s, commands held) on a tumbling body in a constant inertial field:
    the kinetic energy never rises over a cycle (power m.(B x w) = m.Bdot <= 0), the
    momentum along B is untouched (m x B is normal to B), and the momentum across B decays."""
    J = J_CONASAT
    Jinv = rot.inv3(J)
    B_I = (20e-6, -10e-6, 30e-6)
    q, w = rot.IDENTITY_Q, (0.05, 0.04, -0.02)         # momentum nearly normal to B
    dt = 0.1
    H_I = lambda q, w: rot.mtv(rot.dcm(q), rot.mv(J, w))          # noqa: E731
    E = lambda w: 0.5 * rot.dot(w, rot.mv(J, w))                   # noqa: E731
    b_hat = rot.unit(B_I)
    H0 = H_I(q, w)
    E0 = E(w)
    h_par0 = rot.dot(H0, b_hat)
    h_perp0 = rot.norm(rot.sub(H0, rot.scale(h_par0, b_hat)))
    B_prev = rot.rotate(q, B_I)
    e_prev = E0
    for k in range(15000):                                         # 1500 s
        B_B = rot.rotate(q, B_I)
        m = control.bdot_dipole(B_B, B_prev, dt, 5.0, M_MAX) if k else (0.0, 0.0, 0.0)
        B_prev = B_B
        q, w = _rigid_body_step(q, w, lambda qq: rot.cross(m, rot.rotate(qq, B_I)), dt, 2, J, Jinv)
        e = E(w)
        assert e <= e_prev * (1 + 1e-12), f"energy rose at cycle {k}"
        e_prev = e
    H = H_I(q, w)
    assert rot.dot(H, b_hat) == pytest.approx(h_par0, rel=1e-6)
    h_perp = rot.norm(rot.sub(H, rot.scale(rot.dot(H, b_hat), b_hat)))
    assert h_perp < 0.05 * h_perp0                                # measured 0.025
    assert E(w) < 0.01 * E0                                        # measured 6e-4


# ---------------------------------------------------------------- magnetic PD, eq. 30
def test_torque_to_dipole_projections():
    B = (20e-6, -10e-6, 30e-6)
    u = (1e-7, 2e-7, -3e-8)
    big = (1e9,) * 3
    b = np.array(B)
    u_perp = np.array(u) - (np.dot(u, b) / np.dot(b, b)) * b
    m0 = control.torque_to_dipole(u, B, 0, big)
    np.testing.assert_allclose(np.cross(m0, B), u_perp, rtol=1e-12, atol=1e-22)  # usual: m x B = u_perp
    m1 = control.torque_to_dipole(u, B, 1, big)
    np.testing.assert_allclose(np.cross(m1, B), np.linalg.norm(b) * u_perp, rtol=1e-12, atol=1e-27)
    np.testing.assert_allclose(m1, np.cross(B, u) / np.linalg.norm(b), rtol=1e-14)  # seed's print


def test_mag_pd_law_deadzone_and_clipping():
    B = (20e-6, -10e-6, 30e-6)
    theta, w = (0.2, -0.1, 0.3), (0.01, 0.0, -0.02)
    kp, kd, dz = 0.0008, 5.0, math.radians(5.0)
    u = -kp * np.array(theta) - kd * np.array(w)
    m, m_pd = control.mag_pd_dipole(theta, 0.4, w, B, kp, kd, dz, 0, (1e9,) * 3)
    np.testing.assert_allclose(m, np.cross(B, u) / np.dot(B, B), rtol=1e-12)
    assert m_pd == m                                          # unclipped PD dipole, no bias
    # inside the 5 deg dead zone the PD is off (only the bias remains)
    assert control.mag_pd_dipole(theta, math.radians(4.99), w, B, kp, kd, dz, 0, M_MAX)[0] == (0.0, 0.0, 0.0)
    bias = (0.01, -0.02, 0.005)
    assert control.mag_pd_dipole(theta, math.radians(4.99), w, B, kp, kd, dz, 0, M_MAX, bias=bias)[0] == bias
    mc, m_pd = control.mag_pd_dipole(theta, 0.4, w, B, kp, kd, dz, 0, M_MAX)
    _clip_ok(mc, M_MAX, m)
    assert m_pd == pytest.approx(m, rel=1e-15)                # the integral sees the unclipped dipole
    # per-axis clipping (seed 001: -m_max < m_i < m_max): every component's sign kept
    ma, _ = control.mag_pd_dipole(theta, 0.4, w, B, kp, kd, dz, 0, M_MAX, per_axis=True)
    assert ma == tuple(max(-0.07, min(0.07, x)) for x in m)


def test_bdot_per_axis_clipping_is_bang_bang_and_loses_more_energy():
    """Saturated, the per-axis clip gives m_i = -m_max sign(Bdot_i): -m.Bdot (the kinetic
    energy loss rate, w.(m x B) with Bdot = B x w) is, axis by axis, at least the scaled
    vector's (min(k |Bdot_i|, m_max) >= s k |Bdot_i| with s = min(1, m_max / (k |Bdot|_inf)))."""
    rng = np.random.default_rng(4)
    for _ in range(100):
        B, w = rng.uniform(-4e-5, 4e-5, 3), rng.uniform(-0.5, 0.5, 3)
        B_prev = B - 0.1 * np.cross(B, w)
        ms = np.array(control.bdot_dipole(tuple(B), tuple(B_prev), 0.1, 5.0, M_MAX))
        ma = np.array(control.bdot_dipole(tuple(B), tuple(B_prev), 0.1, 5.0, M_MAX, per_axis=True))
        bdot = (B - B_prev) / 0.1
        k = 5.0 / np.linalg.norm(B)
        sat = np.abs(k * bdot) > 0.07
        np.testing.assert_array_equal(ma[sat], -0.07 * np.sign(bdot[sat]))
        np.testing.assert_allclose(ma[~sat], -k * bdot[~sat], rtol=1e-9)
        assert -ma @ bdot >= -ms @ bdot * (1 - 1e-12) > 0.0


def test_dipole_integral_law_and_clamp():
    di = control.DipoleIntegral(1e-3, (0.035, 0.035, 0.035))
    assert di.update((0.01, -0.02, 0.0), 0.1) == pytest.approx((1e-6, -2e-6, 0.0), rel=1e-15)
    for _ in range(100000):
        di.update((1.0, -1.0, 0.0), 0.1)
    assert di.b == (0.035, -0.035, 0.0)


# ---------------------------------------------------------------- PID, eq. 25
def test_pid_matches_eq25_by_hand():
    pid = control.Pid(KP, KI, KD, TAU_MAX)
    dt = 0.1
    thetas = [(0.1, -0.2, 0.05), (0.09, -0.18, 0.04), (0.08, -0.15, 0.035)]
    w = (0.002, -0.001, 0.0005)
    for th in thetas:
        u = pid.command(th, w, dt)
    s = [sum(t[j] for t in thetas) for j in range(3)]       # sum_{i=0..k} theta_i
    # by hand, axis 1: -0.006*0.08 - 4e-5*0.1*0.27 - 0.08*0.002 = -6.4108e-4
    assert u[0] == pytest.approx(-0.006 * 0.08 - 4e-5 * 0.1 * 0.27 - 0.08 * 0.002, rel=1e-13)
    assert u[0] == pytest.approx(-6.4108e-4, rel=1e-13)
    for j in range(3):
        assert u[j] == pytest.approx(-KP * thetas[-1][j] - KI * s[j] * dt - KD * w[j], rel=1e-13)


def test_pid_anti_windup_bounds_integral():
    pid = control.Pid(KP, KI, KD, TAU_MAX)
    # saturated: the integral does not grow at all
    for _ in range(1000):
        pid.command((0.5, -0.5, 0.5), (0, 0, 0), 0.1, saturates=lambda u: True)
    assert pid.integral == (0.0, 0.0, 0.0)
    # unsaturated but a long-lasting error: clamped at |ki I| <= tau_max
    for _ in range(100000):
        pid.command((0.5, -0.5, 0.001), (0, 0, 0), 0.1)
    lim = TAU_MAX / KI
    assert pid.integral[0] == pytest.approx(lim, rel=1e-15)
    assert pid.integral[1] == pytest.approx(-lim, rel=1e-15)
    assert pid.integral[2] == pytest.approx(0.001 * 0.1 * 100000, rel=1e-9)   # 10 rad.s < lim = 15.6
    # while saturated, an axis may still unwind (integrate towards zero)
    before = pid.integral
    pid.command((-0.5, -0.5, 0.5), (0, 0, 0), 0.1, saturates=lambda u: True)
    assert pid.integral[0] == pytest.approx(before[0] - 0.05, rel=1e-12)   # unwinds
    assert pid.integral[1] == before[1] and pid.integral[2] == before[2]   # would wind: frozen


# ---------------------------------------------------------------- momentum dumping
def test_dump_dipole_torque_opposes_momentum():
    B = (20e-6, -10e-6, 30e-6)
    h = (3e-3, -1e-3, 2e-3)
    m = control.dump_dipole(h, B, 0.05, (1e9,) * 3)
    tq = np.cross(m, B)
    b = np.array(B)
    h_perp = np.array(h) - (np.dot(h, b) / np.dot(b, b)) * b
    np.testing.assert_allclose(tq, -0.05 * h_perp, rtol=1e-12)                 # m x B = -k h_perp
    assert np.dot(tq, h) < 0.0


def test_dumping_decays_perpendicular_momentum_exactly():
    """Body held by the wheels, constant field: h_(k+1) = h_k + (m x B) dt. Unsaturated,
    h_perp decays as (1 - k dt)^n and h_par is untouched; with the 0.07 A.m2 limit and h
    normal to B the decrease is linear, 0.07 |B| per second, until the law unsaturates."""
    B = (0.0, 0.0, 30e-6)
    k, dt = 0.05, 0.1
    h = np.array([3e-3, -1e-3, 2e-3])
    h0 = h.copy()
    for _ in range(600):
        h = h + np.cross(control.dump_dipole(tuple(h), B, k, (1e9,) * 3), B) * dt
    np.testing.assert_allclose(h[:2], h0[:2] * (1 - k * dt) ** 600, rtol=1e-9)
    assert h[2] == pytest.approx(h0[2], rel=1e-12)
    # saturated regime
    h = np.array([3e-3, 0.0, 0.0])
    for n in range(1, 501):
        h = h + np.cross(control.dump_dipole(tuple(h), B, k, M_MAX), B) * dt
        assert h[0] == pytest.approx(3e-3 - 0.07 * 30e-6 * n * dt, rel=1e-9)
    assert h[1] == 0.0 and h[2] == 0.0


def test_dumping_hysteresis():
    d = control.MomentumDumping(0.3)
    seq = [0.2, 0.3, 0.31, 0.2, 0.151, 0.15, 0.149, 0.2, 0.29, 0.31]
    got = [d.update(x) for x in seq]
    assert got == [False, False, True, True, True, True, False, False, False, True]


# ---------------------------------------------------------------- allocation
def test_allocation_orthogonal_wheels_is_minus_u_and_keeps_direction():
    axes = ((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0), (0.57735026918962573,) * 3)
    a = control.WheelAllocator(axes, (TAU_MAX,) * 4, 3, 4)
    act = (True, True, True)
    u = (1e-4, -2e-4, 3e-4)
    tau, sat = a.allocate(u, act)
    assert not sat
    np.testing.assert_allclose(tau, (-1e-4, 2e-4, -3e-4, 0.0), rtol=1e-14)
    np.testing.assert_allclose(a.body_torque(tau[:3]), u, rtol=1e-14)
    u = (1e-3, -2e-3, 0.5e-3)
    tau, sat = a.allocate(u, act)
    assert sat and max(abs(x) for x in tau) == pytest.approx(TAU_MAX, rel=1e-14)
    _clip_ok(tau[:3], (TAU_MAX,) * 3, -np.array(u))
    assert a.saturates(u, act) and not a.saturates((1e-4, 0, 0), act)


def test_allocation_pyramid_and_failed_wheel():
    s = 1 / math.sqrt(3)
    axes = ((s, s, s), (-s, s, s), (-s, -s, s), (s, -s, s))
    a = control.WheelAllocator(axes, (1.0,) * 4, 4, 4)
    u = (1e-4, -2e-4, 3e-4)
    tau, _ = a.allocate(u, (True,) * 4)
    np.testing.assert_allclose(a.body_torque(tau), u, rtol=1e-12, atol=1e-18)
    A = np.array(axes).T
    np.testing.assert_allclose(tau, -np.linalg.pinv(A) @ u, rtol=1e-12, atol=1e-18)  # minimum norm
    tau, _ = a.allocate(u, (True, False, True, True))                          # one failed
    assert tau[1] == 0.0
    np.testing.assert_allclose(a.body_torque(tau), u, rtol=1e-12, atol=1e-18)
    assert a.rank((True, False, True, True)) == 3 and a.rank((True, False, True, False)) == 2


def test_wheel_momentum_from_tachometers():
    axes = ((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0))
    h_B, hk = control.wheel_momentum(axes, (1.88e-5,) * 3, (100.0, -50.0, 10.0), 3)
    np.testing.assert_allclose(h_B, (1.88e-3, -0.94e-3, 1.88e-4), rtol=1e-14)
    np.testing.assert_allclose(hk, h_B, rtol=1e-14)
