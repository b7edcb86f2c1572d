"""The MEKF's attitude propagation inside the flight software (fsw.c): over each cycle the rate is
the mean of the cycle's two gyro samples (the trapezoid rule).

Reference: a body spun up about a fixed axis with a constant angular acceleration, where the
attitude is analytic, theta(t) = alpha t^2 / 2, and an ideal gyro samples w(t_k) = alpha t_k. In
eclipse the filter only propagates, so the attitude it has turned through from its first
estimate must be theta itself: the trapezoid rule is exact for a rate changing linearly. The
sample held over the cycle (Carrara et al., eq. 10) falls short by P/2 times the rate's change,
0.3 deg for 0 -> 1 rpm.
"""
from __future__ import annotations

import math

import numpy as np

from support.adcs_fsw import RPM, FswCore, World, dcm, qconj, qmul, quat_from_axis_angle, rotation_angle

P = 0.1                                  # fsw_period, the communication step
T = 30.0                                 # spin-up time
ALPHA = 1.0 * RPM / T                    # rad/s^2: 0 -> 1 rpm in T
AXIS = np.array([0.48, -0.6, 0.64])      # body axes (unit)


def _truth(q0, t):
    """q_BI(t): the body turned by theta(t) about AXIS (body axes) from q0."""
    return qmul(quat_from_axis_angle(AXIS, 0.5 * ALPHA * t * t), q0)


def test_the_attitude_propagates_exactly_through_a_linear_spin_up():
    world = World()
    q0 = qmul(quat_from_axis_angle((0.0, 0.0, 1.0), 0.4), world.q_OI(0.0))
    fsw = FswCore({"mode_initial": 2, "fdir_sensors": False})
    q_est0 = None
    for k in range(round(T / P) + 1):
        t = k * P
        q = _truth(q0, t)
        ins = world.sensors(t, q, ALPHA * t * AXIS)
        if k > 0:
            ins["css_I"] = (0.0,) * 6    # eclipse from the second cycle on: propagation only
        fsw.put(ins)
        fsw.step(P)
        q_est = np.array(fsw.vec("q_BI_est"))
        if k == 0:
            q_est0 = q_est               # the first TRIAD attitude (its own error cancels below)
    turned_est = qmul(q_est, qconj(q_est0))
    turned_true = qmul(_truth(q0, T), qconj(q0))
    err = rotation_angle(qmul(turned_est, qconj(turned_true)))
    held_shortfall = 0.5 * P * ALPHA * T           # the held sample's error, rad
    print(f"trapezoid: {err:.2e} rad after {math.degrees(0.5 * ALPHA * T * T):.0f} deg; "
          f"the held sample would err by {math.degrees(held_shortfall):.3f} deg")
    assert math.degrees(held_shortfall) > 0.29
    assert err < 1e-10, err
    assert np.allclose(dcm(turned_est), dcm(turned_true), rtol=0, atol=1e-10)
