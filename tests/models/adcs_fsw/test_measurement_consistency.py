"""The spec tuning's measurement model inside the flight software (fsw.c): the sun and the field
enter the MEKF as two vector updates, each with the covariance of its own error.

A Monte Carlo on noisy sensors drawn as the sensors FMU draws them (Carrara et al.: each cell's
current c (1 + tau), tau ~ N(0, 0.01^2), eq. 21; the magnetometer's 100 nT per axis, eq. 23; the
gyro's 5 deg/h per sample, eq. 24), the field of the truth world at IGRF degree 13 against the
onboard degree 8 (the correlated model error the spec_field_model_* parameters
describe, the filter's consider parameter c). The body turns
slowly about a fixed axis, so that the sun's components in body axes cross zero, where one
cell's current vanishes and with it the sun's covariance in one direction. With the attitude TRIAD
made of the two directions as the measurement, its second-order error there was taken as exact
(NEES 23 over conasat-nominal); with TRIAD's covariance averaged over the axes the filter was
too cautious (here NEES 1.07, the ensemble average never inside its interval; now 3.35 and 100 %).

Consistency (Bar-Shalom, Li and Kirubarajan 2001, sec. 5.4.2): the attitude NEES e^T P^-1 e
averaged over the runs and the time after 100 s lies in [2.4, 3.6] (3 expected), and the
ensemble-average NEES lies inside its two-sided 95 % chi-square interval (3 N degrees of
freedom, / N) at >= 80 % of the times (one run's NEES is correlated in time).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.stats import chi2

from support.adcs_fsw import N_ORBIT, NORMALS, FswCore, World, dcm, qconj, qmul, qpositive, quat_from_axis_angle

P = 0.1
N_RUNS, T_END, AFTER = 12, 400.0, 100.0
ORBIT_S = 2.0 * math.pi / N_ORBIT        # the truth world's orbit period
AXIS = np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93])
RATE = math.radians(0.3)                 # rad/s about AXIS (body axes)
CSS_NOISE, MAG_NOISE, GYRO_NOISE = 0.01, 100e-9, math.radians(5.0 / 3600.0)


def _nees_run(seed):
    """(t, attitude NEES, sun's smallest body component) every cycle of one run. Each run starts
    at its own place in sunlight along the orbit (t0), so that the runs meet independent stretches
    of the field model's error, which the orbit alone sets."""
    rng = np.random.default_rng(seed)
    world = World()
    t0 = ORBIT_S * (seed // 4) + 400.0 * (seed % 4)
    q0 = qmul(quat_from_axis_angle(rng.normal(size=3), 2.0), world.q_OI(t0))
    fsw = FswCore({"mode_initial": 2, "fdir_sensors": False, "mag_cal_on": False}, start_time=t0)
    normals = np.array(NORMALS)
    rows = []
    for k in range(round(T_END / P)):
        t = t0 + k * P
        q = qmul(quat_from_axis_angle(AXIS, RATE * (t - t0)), q0)
        r, v, B_I, s_I, _ = world.env(t)
        C = dcm(q)
        c = normals @ (C @ s_I)
        css = np.where(c > 0.0, c * (1.0 + CSS_NOISE * rng.normal(size=6)), 0.0)
        fsw.put({"gyro_w_B": tuple(RATE * AXIS + GYRO_NOISE * rng.normal(size=3)),
                 "mag_B_B": tuple(C @ B_I + MAG_NOISE * rng.normal(size=3)), "css_I": tuple(css),
                 "gnss_r_I": tuple(r), "gnss_v_I": tuple(v)})
        fsw.step(P)
        if t - t0 < AFTER:
            continue
        e = 2.0 * np.asarray(qpositive(qmul(np.array(fsw.vec("q_BI_est")), qconj(q)))[:3])
        d, o = fsw.vec("P_att_diag"), fsw.vec("P_att_offdiag")
        cov = np.array([[d[0], o[0], o[1]], [o[0], d[1], o[2]], [o[1], o[2], d[2]]])
        rows.append((t, e @ np.linalg.solve(cov, e), np.min(np.abs(C @ s_I))))
    return np.array(rows)


def test_the_attitude_nees_is_consistent_where_the_sun_crosses_a_face():
    runs = [_nees_run(seed) for seed in range(N_RUNS)]
    assert min(r[:, 2].min() for r in runs) < 1e-3        # a sun component crosses zero in every run
    nees = np.array([r[:, 1] for r in runs])
    avg = nees.mean(axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], 3 * N_RUNS) / N_RUNS
    inside = np.mean((avg >= lo) & (avg <= hi))
    print(f"attitude NEES over {N_RUNS} runs: mean {nees.mean():.2f}, ensemble average inside "
          f"[{lo:.2f}, {hi:.2f}] at {100 * inside:.0f} % of the times")
    assert 2.4 < nees.mean() < 3.6
    assert inside >= 0.8
