"""Closed-loop tests of the AdcsFsw core (fmus.core.Core) with the simple ideal plant of
support.adcs_fsw (rigid body + three wheels, ideal sensors from truth).

Co-simulation order as the orchestrator's: sensors sample truth at t_n, the FSW steps from t_n
(its commands computed at t_n), the plant integrates t_n -> t_n + h with the commands held.
Truth attitude error = principal angle of q_BO = q_BI (x) q_OI^-1 (seed 001 orbit frame).
"""
from __future__ import annotations

import csv
import math
import sys

import numpy as np
import pytest

from support import ROOT
from support.adcs_fsw import CLOSED_LOOP_COLUMNS, RPM, closed_loop, quat_from_euler123

sys.path.insert(0, str(ROOT / "fmus" / "adcs_fsw" / "reference"))
import make_reference as ref  # noqa: E402

H = 0.1
M_RES = (0.01, -0.01, 0.005)  # seed 001 residual dipole


def _run(t_end, q_BO0, w0_rpm, params, h0=(0.0, 0.0, 0.0), m_res=(0.0, 0.0, 0.0)):
    """Rows (t, error deg, mode, |h|, |tau| per wheel)."""
    rows = closed_loop(t_end, q_BO0, w0_rpm, params, h0, m_res, H)
    return [(r[0], r[2], r[1], r[5], tuple(abs(x) for x in r[6:9])) for r in rows], rows


def test_nominal_from_seed_initial_error_converges_below_2deg_within_600s():
    """Seed 001 §5: start (60, 30, 40) deg 1-2-3 w.r.t. the orbit frame (84 deg principal
    angle), w = (0.6, 0.3, 0.9) rpm, NOMINAL from t = 0 (MEKF from the first TRIAD),
    residual dipole on, sunlit. Also the reference result: the run matches the CSV."""
    q0 = quat_from_euler123(tuple(math.radians(a) for a in ref.EULER0_DEG))
    hist, rows = _run(ref.T_END, q0, ref.W0_RPM, ref.PARAMS, m_res=ref.M_RES)
    assert {h[2] for h in hist} == {2}                       # stays NOMINAL
    assert max(max(h[4]) for h in hist) <= 0.625e-3 * (1 + 1e-12)
    assert max(max(h[4]) for h in hist[:50]) == pytest.approx(0.625e-3)   # at the limit at the start
    assert next(h[0] for h in hist if h[1] < 2.0) < 80.0      # measured 59 s
    assert max(h[1] for h in hist if h[0] >= 100.0) < 1.5    # measured 0.89 deg
    assert hist[-1][1] < 0.3                                  # measured 0.11 deg at 600 s
    assert max(abs(r[3]) for r in rows) < 0.2                 # estimation error, ideal sensors
    # reference result
    with open(ref.CSV) as f:
        table = list(csv.reader(f))
    assert tuple(table[0]) == CLOSED_LOOP_COLUMNS
    expect = np.array(table[1:], dtype=float)
    got = np.array(rows[::ref.DECIMATE], dtype=float)
    assert got.shape == expect.shape
    # relative 1e-7, plus 1e-9 of each column's range for values crossing zero (libm may
    # differ in the last bit between hosts; the loop is stable, so that does not grow)
    bad = np.abs(got - expect) > 1e-7 * np.abs(expect) + 1e-9 * np.abs(expect).max(axis=0)
    assert not bad.any(), f"differs from the reference at rows/cols {np.argwhere(bad)[:5].tolist()}"


def test_dumping_unloads_wheels_while_pointing_holds():
    """Start at the target with 50 % wheel momentum on x and z (above the 30 % threshold):
    with dumping the stored momentum falls at the rate the 0.07 A.m2 coils allow (a few
    uN.m), without it it stays; the PID keeps the pointing error below 1 deg meanwhile."""
    h0 = (0.5 * 0.0118, 0.0, -0.5 * 0.0118)
    w0 = (0.0, 0.0, 0.0011 / RPM)  # about the orbit rate on z: the start is near steady
    drop = {}
    for dump in (True, False):
        hist, _ = _run(600.0, (0.0, 0.0, 0.0, 1.0), w0, {"mode_initial": 2, "dump_on": dump}, h0=h0)
        assert {h[2] for h in hist} == {2}
        assert max(h[1] for h in hist if h[0] > 60.0) < 0.5   # measured 0.09 deg
        drop[dump] = hist[0][3] - hist[-1][3]
    assert abs(drop[False]) < 2e-5
    assert drop[True] > 4e-4          # measured 6.1e-4: 600 s at ~1e-6 N.m


def test_two_axis_after_z_wheel_failure_points_the_spacecraft():
    """wheel_failed_tc[3] from t = 0: TWO_AXIS on the x and y wheels (PD) plus the magnetic
    PD on z, from an 18 deg error at rest in the orbit frame. The x-y part goes at the wheel
    PD's pace, the 5 deg z part at the coils' (the z torque is u_z (1 - b_z^2)): below 0.5 deg
    from 200 s on; the failed z wheel never commanded. (The earlier slew planner reached
    0.5 deg at 40 s here, but without stored momentum only: see the next test.)"""
    q0 = quat_from_euler123(tuple(math.radians(a) for a in (10.0, -15.0, 5.0)))
    hist, rows = _run(400.0, q0, (0.0, 0.0, 0.0011 / RPM), {"mode_initial": 2, "wheel_failed_tc[3]": True})
    assert {h[2] for h in hist} == {3}
    assert all(r[8] == 0.0 for r in rows)
    assert max(h[1] for h in hist if h[0] >= 40.0) < 3.5       # measured 3.10 deg
    assert max(h[1] for h in hist if h[0] >= 200.0) < 0.5      # measured 0.44 deg
    # measured 0.22 deg at 400 s, nearly all of it the estimate's error about the sun (0.21 deg,
    # within its 0.87 deg sigma: the field counts only as far as the uncalibrated bias allows)
    assert hist[-1][1] < 0.3


def test_two_axis_holds_nadir_with_stored_momentum_and_residual_dipole():
    """The conasat-wheel-failure situation: the failed z wheel keeps 2.2 mN.m.s, the residual
    dipole (seed 001) disturbs. That momentum lies along the orbit normal and is compatible
    with steady pointing; the x-y wheels hold x and y, the coils z and the x-y dumping:
    within 1 deg for 1500 s. Without the z help (gains 0) the z axis drifts away (> 90 deg)."""
    common = dict(h0=(0.0, 0.0, 2.2e-3), m_res=M_RES)
    hist, rows = _run(1500.0, (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0011 / RPM),
                      {"mode_initial": 2, "wheel_failed_tc[3]": True}, **common)
    assert {h[2] for h in hist} == {3}
    assert all(r[8] == 0.0 for r in rows)
    assert max(h[1] for h in hist) < 1.0                       # measured 0.70 deg
    hist, _ = _run(1500.0, (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0011 / RPM),
                   {"mode_initial": 2, "wheel_failed_tc[3]": True, "two_axis_kp_z": 0.0, "two_axis_kd_z": 0.0},
                   **common)
    assert hist[-1][1] > 90.0                                  # measured 123 deg
