"""Control laws of the flight software, fmus/adcs_fsw/control.c, tested directly.

References: hand calculations of seed 001 eqs. 25, 30-32; vector identities
((B x u) x B = |B|^2 u - (u.B) B); exact solutions of the momentum-dumping recursion; numpy's
pseudo-inverse and rank for the allocation; and a rigid-body simulation written here (RK4 on
Euler's equation and the quaternion kinematics of seed 001 eqs. 5, 7, no wheels) whose energy
and momentum laws judge B-dot.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from support.adcs_fsw import (DipoleIntegralLaw, MomentumDumping, PidLaw, allocate, allocator, bdot_dipole,
                              body_torque, dump_dipole, mag_pd_dipole, rotate, saturates, torque_to_dipole,
                              wheel_momentum)

J_CONASAT = np.diag([0.0547, 0.0519, 0.0574])
M_MAX = (0.07, 0.07, 0.07)
KP, KD, KI = 0.006, 0.08, 4e-5       # seed 001 eq. 25 gains
TAU_MAX = 0.625e-3
AXES = ((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0), (0.57735026918962573,) * 3)


# ---------------------------------------------------------------- helpers
def _clip_ok(m, limits, unclipped):
    """m within limits and parallel to the unclipped vector (same direction)."""
    m, u = np.array(m), np.array(unclipped)
    assert np.all(np.abs(m) <= np.array(limits) * (1 + 1e-12))
    assert np.linalg.norm(np.cross(m, u)) <= 1e-12 * np.linalg.norm(u) * np.linalg.norm(m) + 1e-300
    assert m @ u > 0.0


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _rigid_body_step(q, w, m, B_I, dt, n_sub, J):
    """RK4 of J w' = m x B - w x J w, q' = 1/2 Omega(w) q, J diagonal, the dipole m held."""
    jx, jy, jz = J

    def f(q, w):
        g = _cross(m, rotate(q, B_I))
        wx, wy, wz = w
        e1, e2, e3, n = q
        wd = ((g[0] - (wy * jz * wz - wz * jy * wy)) / jx, (g[1] - (wz * jx * wx - wx * jz * wz)) / jy,
              (g[2] - (wx * jy * wy - wy * jx * wx)) / jz)
        qd = (0.5 * (wz * e2 - wy * e3 + wx * n), 0.5 * (-wz * e1 + wx * e3 + wy * n),
              0.5 * (wy * e1 - wx * e2 + wz * n), -0.5 * (wx * e1 + wy * e2 + wz * e3))
        return qd, wd

    h = dt / n_sub
    for _ in range(n_sub):
        k1q, k1w = f(q, w)
        k2q, k2w = f(tuple(q[i] + 0.5 * h * k1q[i] for i in range(4)), tuple(w[i] + 0.5 * h * k1w[i] for i in range(3)))
        k3q, k3w = f(tuple(q[i] + 0.5 * h * k2q[i] for i in range(4)), tuple(w[i] + 0.5 * h * k2w[i] for i in range(3)))
        k4q, k4w = f(tuple(q[i] + h * k3q[i] for i in range(4)), tuple(w[i] + h * k3w[i] for i in range(3)))
        q = tuple(q[i] + h / 6 * (k1q[i] + 2 * k2q[i] + 2 * k3q[i] + k4q[i]) for i in range(4))
        n = math.sqrt(sum(x * x for x in q))
        q = tuple(x / n for x in q)
        w = tuple(w[i] + h / 6 * (k1w[i] + 2 * k2w[i] + 2 * k3w[i] + k4w[i]) for i in range(3))
    return q, w


# ---------------------------------------------------------------- B-dot, eqs. 31-32
def test_bdot_hand_calculation_and_opposes_field_change():
    B_prev = (20e-6, -5e-6, 30e-6)
    B = (20.2e-6, -5.1e-6, 29.9e-6)
    dt = 0.1
    m = bdot_dipole(B, B_prev, dt, 5.0, (10.0,) * 3)      # no clipping
    bdot = np.subtract(B, B_prev) / dt
    expect = -5.0 * bdot / np.linalg.norm(B)             # eq. 32
    np.testing.assert_allclose(m, expect, rtol=1e-14)
    assert np.dot(m, bdot) == pytest.approx(-np.linalg.norm(m) * np.linalg.norm(bdot), rel=1e-12)
    # with the seed's 0.07 A.m2 limit the vector is scaled, keeping its direction
    mc = bdot_dipole(B, B_prev, dt, 5.0, M_MAX)
    assert max(abs(x) for x in mc) == pytest.approx(0.07, rel=1e-14)
    _clip_ok(mc, M_MAX, expect)


def test_bdot_zero_field_or_zero_interval_gives_no_dipole():
    assert bdot_dipole((0.0, 0.0, 0.0), (1e-6, 0, 0), 0.1, 5.0, M_MAX) == (0.0, 0.0, 0.0)
    assert bdot_dipole((1e-5, 0, 0), (1e-6, 0, 0), 0.0, 5.0, M_MAX) == (0.0, 0.0, 0.0)


def test_bdot_bias_is_added_before_clipping():
    B_prev, B = (2e-5, 0.0, 1e-5), (2e-5, 1e-9, 1e-5)
    bias = (0.01, -0.02, 0.03)
    k = -1e-3 / (0.1 * np.linalg.norm(B))
    m = bdot_dipole(B, B_prev, 0.1, 1e-3, (0.07,) * 3, True, bias)
    assert m == pytest.approx((bias[0], 1e-9 * k + bias[1], bias[2]), rel=1e-14)
    assert bdot_dipole(B, B_prev, 0.1, 1e3, (0.07,) * 3, True, bias)[1] == -0.07   # the clipped sum
    assert bdot_dipole((0.0,) * 3, B_prev, 0.1, 1.0, (0.07,) * 3, True, bias) == bias


def test_bdot_detumbles_rigid_body_in_constant_field():
    """Sampled B-dot (0.1 s, commands held) on a tumbling body in a constant inertial field:
    the kinetic energy never rises over a cycle (power m.(B x w) = m.Bdot <= 0), the momentum
    along B is untouched (m x B is normal to B), and the momentum across B decays."""
    J = (0.0547, 0.0519, 0.0574)
    B_I = (20e-6, -10e-6, 30e-6)
    q, w = (0.0, 0.0, 0.0, 1.0), (0.05, 0.04, -0.02)         # momentum nearly normal to B
    dt = 0.1

    def H_I(q, w):
        e1, e2, e3, n = q
        return np.array(rotate((-e1, -e2, -e3, n), tuple(j * x for j, x in zip(J, w))))

    def E(w):
        return 0.5 * sum(j * x * x for j, x in zip(J, w))

    b_hat = np.array(B_I) / np.linalg.norm(B_I)
    H0, E0 = H_I(q, w), E(w)
    h_par0 = H0 @ b_hat
    h_perp0 = np.linalg.norm(H0 - h_par0 * b_hat)
    B_prev = rotate(q, B_I)
    e_prev = E0
    for k in range(15000):                                   # 1500 s
        B_B = rotate(q, B_I)
        m = bdot_dipole(B_B, B_prev, dt, 5.0, M_MAX) if k else (0.0, 0.0, 0.0)
        B_prev = B_B
        q, w = _rigid_body_step(q, w, m, B_I, dt, 2, J)
        e = E(w)
        assert e <= e_prev * (1 + 1e-12), f"energy rose at cycle {k}"
        e_prev = e
    H = H_I(q, w)
    assert H @ b_hat == pytest.approx(h_par0, rel=1e-6)
    h_perp = np.linalg.norm(H - (H @ b_hat) * b_hat)
    assert h_perp < 0.05 * h_perp0                          # measured 0.025
    assert E(w) < 0.01 * E0                                  # measured 6e-4


def test_bdot_per_axis_clipping_is_bang_bang_and_loses_more_energy():
    """Saturated, the per-axis clip gives m_i = -m_max sign(Bdot_i): -m.Bdot (the kinetic
    energy loss rate, w.(m x B) with Bdot = B x w) is, axis by axis, at least the scaled
    vector's (min(k |Bdot_i|, m_max) >= s k |Bdot_i| with s = min(1, m_max / (k |Bdot|_inf)))."""
    rng = np.random.default_rng(4)
    for _ in range(100):
        B, w = rng.uniform(-4e-5, 4e-5, 3), rng.uniform(-0.5, 0.5, 3)
        B_prev = B - 0.1 * np.cross(B, w)
        ms = np.array(bdot_dipole(B, B_prev, 0.1, 5.0, M_MAX))
        ma = np.array(bdot_dipole(B, B_prev, 0.1, 5.0, M_MAX, per_axis=True))
        bdot = (B - B_prev) / 0.1
        k = 5.0 / np.linalg.norm(B)
        sat = np.abs(k * bdot) > 0.07
        np.testing.assert_array_equal(ma[sat], -0.07 * np.sign(bdot[sat]))
        np.testing.assert_allclose(ma[~sat], -k * bdot[~sat], rtol=1e-9)
        assert -ma @ bdot >= -ms @ bdot * (1 - 1e-12) > 0.0


# ---------------------------------------------------------------- magnetic PD, eq. 30
def test_torque_to_dipole_projections():
    B = (20e-6, -10e-6, 30e-6)
    u = (1e-7, 2e-7, -3e-8)
    big = (1e9,) * 3
    b = np.array(B)
    u_perp = np.array(u) - (np.dot(u, b) / np.dot(b, b)) * b
    m0 = torque_to_dipole(u, B, 0, big)
    np.testing.assert_allclose(np.cross(m0, B), u_perp, rtol=1e-12, atol=1e-22)  # usual: m x B = u_perp
    m1 = torque_to_dipole(u, B, 1, big)
    np.testing.assert_allclose(np.cross(m1, B), np.linalg.norm(b) * u_perp, rtol=1e-12, atol=1e-27)
    np.testing.assert_allclose(m1, np.cross(B, u) / np.linalg.norm(b), rtol=1e-14)  # seed's print
    assert torque_to_dipole(u, (0.0, 0.0, 0.0), 0, big) == (0.0, 0.0, 0.0)


def test_mag_pd_law_deadzone_and_clipping():
    B = (20e-6, -10e-6, 30e-6)
    theta, w = (0.2, -0.1, 0.3), (0.01, 0.0, -0.02)
    kp, kd, dz = 0.0008, 5.0, math.radians(5.0)
    u = -kp * np.array(theta) - kd * np.array(w)
    m, m_pd = mag_pd_dipole(theta, 0.4, w, B, kp, kd, dz, 0, (1e9,) * 3)
    np.testing.assert_allclose(m, np.cross(B, u) / np.dot(B, B), rtol=1e-12)
    assert m_pd == m                                          # unclipped PD dipole, no bias
    # inside the 5 deg dead zone the PD is off (only the bias remains)
    assert mag_pd_dipole(theta, math.radians(4.99), w, B, kp, kd, dz, 0, M_MAX)[0] == (0.0, 0.0, 0.0)
    bias = (0.01, -0.02, 0.005)
    assert mag_pd_dipole(theta, math.radians(4.99), w, B, kp, kd, dz, 0, M_MAX, bias=bias)[0] == bias
    mc, m_pd = mag_pd_dipole(theta, 0.4, w, B, kp, kd, dz, 0, M_MAX)
    _clip_ok(mc, M_MAX, m)
    assert m_pd == pytest.approx(m, rel=1e-15)                # the integral sees the unclipped dipole
    # per-axis clipping (seed 001: -m_max < m_i < m_max): every component's sign kept
    ma, _ = mag_pd_dipole(theta, 0.4, w, B, kp, kd, dz, 0, M_MAX, per_axis=True)
    assert ma == tuple(max(-0.07, min(0.07, x)) for x in m)


def test_dipole_integral_law_and_clamp():
    di = DipoleIntegralLaw(1e-3, (0.035, 0.035, 0.035))
    assert di.update((0.01, -0.02, 0.0), 0.1) == pytest.approx((1e-6, -2e-6, 0.0), rel=1e-15)
    for _ in range(100000):
        di.update((1.0, -1.0, 0.0), 0.1)
    assert di.b == (0.035, -0.035, 0.0)


# ---------------------------------------------------------------- PID, eq. 25
def test_pid_matches_eq25_by_hand():
    pid = PidLaw(KP, KI, KD, TAU_MAX)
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
    pid = PidLaw(KP, KI, KD, TAU_MAX)
    always = allocator(AXES, (0.0,) * 4, 3)      # zero torque limits: every command saturates
    # saturated: the integral does not grow at all
    for _ in range(1000):
        pid.command((0.5, -0.5, 0.5), (0, 0, 0), 0.1, saturates=always)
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
    pid.command((-0.5, -0.5, 0.5), (0, 0, 0), 0.1, saturates=always)
    assert pid.integral[0] == pytest.approx(before[0] - 0.05, rel=1e-12)   # unwinds
    assert pid.integral[1] == before[1] and pid.integral[2] == before[2]   # would wind: frozen


def test_pid_integrates_while_the_wheels_deliver():
    """With the allocator of the real limits, an unsaturated command integrates as without."""
    pid, free = PidLaw(KP, KI, KD, TAU_MAX), PidLaw(KP, KI, KD, TAU_MAX)
    wheels = allocator(AXES, (TAU_MAX,) * 4, 3)
    for _ in range(10):
        assert pid.command((0.01, -0.02, 0.005), (0, 0, 0), 0.1, saturates=wheels) == \
            free.command((0.01, -0.02, 0.005), (0, 0, 0), 0.1)
    assert pid.integral == free.integral and pid.integral[0] > 0.0


# ---------------------------------------------------------------- momentum dumping
def test_dump_dipole_torque_opposes_momentum():
    B = (20e-6, -10e-6, 30e-6)
    h = (3e-3, -1e-3, 2e-3)
    m = dump_dipole(h, B, 0.05, (1e9,) * 3)
    tq = np.cross(m, B)
    b = np.array(B)
    h_perp = np.array(h) - (np.dot(h, b) / np.dot(b, b)) * b
    np.testing.assert_allclose(tq, -0.05 * h_perp, rtol=1e-12)                # m x B = -k h_perp
    assert np.dot(tq, h) < 0.0
    assert dump_dipole(h, (0.0, 0.0, 0.0), 0.05, M_MAX) == (0.0, 0.0, 0.0)


def test_dumping_decays_perpendicular_momentum_exactly():
    """Body held by the wheels, constant field: h_(k+1) = h_k + (m x B) dt. Unsaturated,
    h_perp decays as (1 - k dt)^n and h_par is untouched; with the 0.07 A.m2 limit and h
    normal to B the decrease is linear, 0.07 |B| per second, until the law unsaturates."""
    B = (0.0, 0.0, 30e-6)
    k, dt = 0.05, 0.1
    h = np.array([3e-3, -1e-3, 2e-3])
    h0 = h.copy()
    for _ in range(600):
        h = h + np.cross(dump_dipole(h, B, k, (1e9,) * 3), B) * dt
    np.testing.assert_allclose(h[:2], h0[:2] * (1 - k * dt) ** 600, rtol=1e-9)
    assert h[2] == pytest.approx(h0[2], rel=1e-12)
    # saturated regime
    h = np.array([3e-3, 0.0, 0.0])
    for n in range(1, 501):
        h = h + np.cross(dump_dipole(h, B, k, M_MAX), B) * dt
        assert h[0] == pytest.approx(3e-3 - 0.07 * 30e-6 * n * dt, rel=1e-9)
    assert h[1] == 0.0 and h[2] == 0.0


def test_dumping_hysteresis():
    d = MomentumDumping(0.3)
    seq = [0.2, 0.3, 0.31, 0.2, 0.151, 0.15, 0.149, 0.2, 0.29, 0.31]
    got = [d.update(x) for x in seq]
    assert got == [False, False, True, True, True, True, False, False, False, True]


# ---------------------------------------------------------------- allocation
def test_allocation_orthogonal_wheels_is_minus_u_and_keeps_direction():
    a = allocator(AXES, (TAU_MAX,) * 4, 3)
    assert a.rank == 3
    # three wheels on the body axes: rows -a_k exactly (numpy's -pinv(I) to the bit)
    np.testing.assert_array_equal(np.array(a.rows)[:3], -np.linalg.pinv(np.eye(3)))
    u = (1e-4, -2e-4, 3e-4)
    tau, sat = allocate(a, u)
    assert not sat
    assert tau == (-1e-4, 2e-4, -3e-4, 0.0)
    np.testing.assert_allclose(body_torque(a, tau), u, rtol=1e-14)
    u = (1e-3, -2e-3, 0.5e-3)
    tau, sat = allocate(a, u)
    assert sat and max(abs(x) for x in tau) == pytest.approx(TAU_MAX, rel=1e-14)
    _clip_ok(tau[:3], (TAU_MAX,) * 3, -np.array(u))
    assert saturates(a, u) and not saturates(a, (1e-4, 0, 0))


def test_allocation_pyramid_and_failed_wheel_against_numpy():
    """The minimum-norm torques -pinv(A) u of numpy (LAPACK's SVD) to 1e-12 relative (the
    Jacobi SVD here and LAPACK's round differently), and numpy's rank."""
    s = 1 / math.sqrt(3)
    axes = ((s, s, s), (-s, s, s), (-s, -s, s), (s, -s, s))
    u = (1e-4, -2e-4, 3e-4)
    for active in ((True,) * 4, (True, False, True, True), (True, False, True, False), (False, True, False, False)):
        a = allocator(axes, (1.0,) * 4, 4, active)
        idx = [k for k in range(4) if active[k]]
        A = np.array([axes[k] for k in idx]).T
        assert a.rank == np.linalg.matrix_rank(A.T)
        expect = np.zeros(4)
        expect[idx] = -np.linalg.pinv(A) @ u
        tau, _ = allocate(a, u)
        np.testing.assert_allclose(tau, expect, rtol=1e-12, atol=1e-12 * np.abs(expect).max())
        if a.rank == 3:
            np.testing.assert_allclose(body_torque(a, tau), u, rtol=1e-12, atol=1e-18)
    tau, _ = allocate(allocator(axes, (1.0,) * 4, 4, (True, False, True, True)), u)
    assert tau[1] == 0.0


def test_allocation_rank_of_degenerate_sets():
    """Parallel and repeated axes: the rank numpy gives, and the pseudo-inverse's minimum-norm
    split between the parallel wheels."""
    axes = ((1.0, 0, 0), (1.0, 0, 0), (0, 1.0, 0), (-1.0, 0, 0))
    a = allocator(axes, (1.0,) * 4, 4)
    assert a.rank == np.linalg.matrix_rank(np.array(axes)) == 2
    tau, _ = allocate(a, (3e-4, 1e-4, 0.0))
    np.testing.assert_allclose(tau, -np.linalg.pinv(np.array(axes).T) @ (3e-4, 1e-4, 0.0), rtol=1e-12, atol=1e-18)
    assert allocator(axes, (1.0,) * 4, 4, (False,) * 4).rank == 0


def test_wheel_momentum_from_tachometers():
    axes = ((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0))
    h_B, hk = wheel_momentum(axes, (1.88e-5,) * 3, (100.0, -50.0, 10.0), 3)
    np.testing.assert_allclose(h_B, (1.88e-3, -0.94e-3, 1.88e-4), rtol=1e-14)
    np.testing.assert_allclose(hk, h_B, rtol=1e-14)
