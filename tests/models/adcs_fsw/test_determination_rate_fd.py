"""Finite-difference safe-mode rate (fmus/adcs_fsw/rate_fd.c, seed 001 eqs. 27-29) against
analytic constant-rate rotations."""
import math

import numpy as np
import pytest

from support.adcs_fsw import FiniteDifferenceRate, dcm, quat_from_axis_angle, unit

DEG = math.pi / 180.0
RPM = 2.0 * math.pi / 60.0
T_SAMPLE = 0.1


def _c_at(w, t, c0):
    """Constant body rate w: C(t) = exp(-[w x] t) C0, the solution of C_dot = -[w x] C (eq. 27)."""
    wn = np.linalg.norm(w)
    if wn == 0.0:
        return c0
    return dcm(quat_from_axis_angle(w, wn * t)) @ c0


@pytest.mark.parametrize("w", [(0.01, -0.02, 0.005), (0.3 * RPM, 0.0, -0.4 * RPM),
                               (2.0 * RPM, -3.0 * RPM, 3.5 * RPM), (0.0, 0.0, 1e-3)])
def test_constant_rate_is_recovered_exactly(w):
    """To 1e-9 relative: the rotation vector of C_k C_(k-1)^T is w dt exactly, up to the
    round-off of the matrices (~1e-16) over dt >= 0.1 s."""
    rng = np.random.default_rng(41)
    c0 = dcm(unit(rng.normal(size=4)))
    fd = FiniteDifferenceRate(0.6 * DEG)
    n_est = 0
    for k in range(600):
        t = 100.0 + k * T_SAMPLE
        est = fd.update(t, _c_at(np.array(w), t - 100.0, c0))
        if fd.valid:
            n_est += 1
            assert np.abs(np.array(est) - w).max() < 1e-9 * max(1.0, np.linalg.norm(w))
    assert n_est == 599  # valid from the second sample on


def test_adaptive_interval_satisfies_eq29_and_is_the_shortest_that_does():
    w = np.array([0.02, -0.01, 0.015])  # |w| = 0.027 rad/s: dtheta/|w| = 0.39 s -> every 4th sample
    c0 = np.eye(3)
    fd = FiniteDifferenceRate(0.6 * DEG)
    new, held = [], []
    for k in range(200):
        t = k * T_SAMPLE
        required, last = fd.required_interval(), fd.w
        est = fd.update(t, _c_at(w, t, c0))
        if fd.t_estimate == t:
            new.append((fd.interval, required))
        elif fd.valid:
            held.append(est == last)
    first, rest = new[0], new[1:]
    assert first[0] == pytest.approx(T_SAMPLE, abs=1e-12)  # starts with the shortest interval
    need = 0.6 * DEG / np.linalg.norm(w)
    for dt, req in rest:
        assert req == pytest.approx(need, rel=1e-9)
        assert dt > req                       # eq. 29
        assert dt - T_SAMPLE <= req + 1e-12   # and the first sample that satisfies it
    assert len(rest) > 40 and len(held) > 100 and all(held)  # estimate held in between


def test_interval_follows_the_previous_rate():
    """After a rate change the next interval uses the previous estimate's |w| (eq. 29)."""
    c = np.eye(3)
    fd = FiniteDifferenceRate(0.6 * DEG)
    t = 0.0
    fd.update(t, c)
    for w_new, n in ((np.array([0.0, 0.0, 0.1]), 20), (np.array([0.0, 0.0, 0.01]), 200)):
        for _ in range(n):
            t += T_SAMPLE
            c = dcm(quat_from_axis_angle(w_new, np.linalg.norm(w_new) * T_SAMPLE)) @ c
            fd.update(t, c)
    assert fd.w == pytest.approx((0.0, 0.0, 0.01), abs=1e-12)
    assert fd.required_interval() == pytest.approx(0.6 * DEG / 0.01, rel=1e-9)


def test_seed_difference_quotient_agrees_to_first_order():
    """Eq. 28's -(C_k - C_k-1) C_k^T / dt has skew part sin(th)/th * w: the rotation-vector
    estimate is exact, the seed's quotient 2e-5 low at th = 0.6 deg."""
    w = np.array([0.01, 0.02, -0.015])
    dt = 0.6 * DEG / np.linalg.norm(w)
    c0 = dcm(unit((0.1, -0.2, 0.3, 0.927)))
    c1 = _c_at(w, dt, c0)
    wx = -(c1 - c0) @ c1.T / dt
    w_seed = np.array([wx[2, 1] - wx[1, 2], wx[0, 2] - wx[2, 0], wx[1, 0] - wx[0, 1]]) / 2
    th = np.linalg.norm(w) * dt
    assert np.abs(w_seed - w * math.sin(th) / th).max() < 1e-12
    fd = FiniteDifferenceRate(0.6 * DEG)
    fd.update(0.0, c0)
    assert np.abs(np.array(fd.update(dt, c1)) - w).max() < 1e-14


def test_zero_rate_waits_at_most_max_interval_and_reset_restarts():
    c = np.eye(3)
    fd = FiniteDifferenceRate(0.6 * DEG, max_interval=5.0)
    for k in range(200):
        fd.update(k * T_SAMPLE, c)
    assert fd.valid and fd.w == (0.0, 0.0, 0.0)
    assert fd.interval == pytest.approx(5.0, abs=1e-9)
    fd.reset()
    assert not fd.valid and fd.update(50.0, c) == (0.0, 0.0, 0.0) and not fd.valid
    with pytest.raises(ValueError):
        fd.update(49.0, c)
