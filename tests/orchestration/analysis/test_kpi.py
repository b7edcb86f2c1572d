"""KPI calculators on synthetic signals with known answers (orchestration/analysis/kpi.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from orchestration.analysis import kpi
from support import clib


def _sig(t, **cols):
    """A structured array like the recorder's: 'time' plus the given columns; a 2-D array
    column `name` becomes name[1], name[2], ..."""
    fields = {"time": np.asarray(t, float)}
    for name, x in cols.items():
        name = name.replace("__", ".")
        x = np.asarray(x)
        if x.ndim == 1:
            fields[name] = x
        else:
            for k in range(x.shape[1]):
                fields[f"{name}[{k + 1}]"] = x[:, k]
    out = np.empty(len(t), dtype=[(n, v.dtype) for n, v in fields.items()])
    for n, v in fields.items():
        out[n] = v
    return out


def _quat_about(axis, angles):
    """Scalar-last quaternions of rotations by `angles` about a unit axis."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    h = 0.5 * np.asarray(angles, float)
    return np.column_stack([np.outer(np.sin(h), a), np.cos(h)])


# ---------------------------------------------------------------------------- primitives
def test_quat_angle_and_rotation_vector_against_scipy():
    rng = np.random.default_rng(7)
    axes = rng.normal(size=(200, 3))
    rv = axes / np.linalg.norm(axes, axis=1)[:, None] * rng.uniform(0.0, np.pi, (200, 1))
    q = Rotation.from_rotvec(rv).as_quat()          # scipy is scalar-last too
    q[::2] *= -1.0                                  # q and -q are one attitude
    assert np.allclose(kpi.quat_angle(q), np.linalg.norm(rv, axis=1), atol=1e-12)
    ref = Rotation.from_quat(q).as_rotvec()
    assert np.allclose(kpi.rotation_vector(q), ref, atol=1e-12)
    assert np.allclose(kpi.rotation_vector(np.array([[0.0, 0.0, 0.0, 1.0]])), 0.0)


def test_qmul_is_the_projects_product():
    """kpi's numpy product and conjugate against the models' own (fmus/common/rotation.c)."""
    lib = clib.common()
    qmul = clib.fn(lib, "rot_qmul", None, clib.D4, clib.D4, clib.D4)
    qconj = clib.fn(lib, "rot_qconj", None, clib.D4, clib.D4)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, p = (x / np.linalg.norm(x) for x in rng.normal(size=(2, 4)))
        out = clib.zeros(4)
        qmul(clib.arr(q), clib.arr(p), out)
        assert np.allclose(kpi.qmul(q, p), list(out), atol=1e-15)
        qconj(clib.arr(q), out)
        assert np.array_equal(kpi.qconj(q), list(out))


def test_settle_time():
    t = np.arange(10.0)
    x = np.array([9, 8, 3, 6, 2, 1, 1, 0.5, 0.2, 0.1])
    assert kpi.settle_time(t, x, 5.0) == 4.0          # 6 at t = 3 is the last excursion
    assert kpi.settle_time(t, x, 100.0) == 0.0
    assert kpi.settle_time(t, x, 0.1) is None          # ends at the threshold: not settled
    assert kpi.first_time(t, x < 5.0) == 2.0


def test_stats():
    s = kpi.stats(np.arange(1.0, 101.0))
    assert s["mean"] == 50.5 and s["max"] == 100.0 and s["samples"] == 100
    assert s["rms"] == pytest.approx(math.sqrt(sum(k * k for k in range(1, 101)) / 100))
    assert s["p95"] == pytest.approx(95.05)
    assert kpi.stats(np.array([]))["mean"] is None


def test_intervals_below_interpolates_the_crossings():
    t = np.arange(0.0, 100.0, 1.0)
    x = np.cos(2 * np.pi * t / 50.0)                 # below 0 on (12.5, 37.5) and (62.5, 87.5)
    iv = kpi.intervals_below(t, x, 0.0)
    assert len(iv) == 2
    for got, (a, b) in zip(iv, [(12.5, 37.5), (62.5, 87.5)]):
        assert got["start_s"] == pytest.approx(a, abs=0.01) and got["end_s"] == pytest.approx(b, abs=0.01)
        assert got["duration_s"] == pytest.approx(25.0, abs=0.02)
    open_end = kpi.intervals_below(t, -np.ones(100), 0.0)
    assert open_end == [{"start_s": None, "end_s": None, "duration_s": None}]


def test_mode_segments():
    t = np.arange(0.0, 10.0)
    segs = kpi.mode_segments(t, np.array([0, 0, 1, 1, 1, 2, 2, 2, 3, 3]), t_end=10.0)
    assert [(s["name"], s["start_s"], s["end_s"]) for s in segs] == [
        ("STANDBY", 0.0, 2.0), ("ACQUISITION", 2.0, 5.0), ("NOMINAL", 5.0, 8.0), ("TWO_AXIS", 8.0, 10.0)]
    m = kpi.modes(_sig(t, adcs_fsw__mode=np.array([1, 1, 2, 2, 2, 2, 1, 1, 2, 2])), {}, {"t_end": 10.0})
    assert m["time_in_mode_s"] == {"ACQUISITION": 4.0, "NOMINAL": 6.0}
    assert m["switches"] == 3 and m["final"] == "NOMINAL"


# ---------------------------------------------------------------------------- KPIs
def test_pointing_exponential_decay():
    t = np.arange(0.0, 1000.0, 0.5)
    angle = np.radians(60.0) * np.exp(-t / 100.0)    # 5 deg at t = 100 ln 12 = 248.49 s
    sig = _sig(t, plant__q_BO=_quat_about([1.0, 2.0, -0.5], angle),
               plant__q_BL=_quat_about([0.0, 0.0, 1.0], 0.5 * angle))
    p = kpi.pointing(sig, {"threshold_deg": 5.0}, {})
    assert p["signal"] == "plant.q_BO"
    assert p["settles_at_s"] == 248.5                # first sample after the crossing
    assert p["initial_deg"] == pytest.approx(60.0) and p["final_deg"] == pytest.approx(60 * math.exp(-9.995))
    assert p["max_deg"] == pytest.approx(60.0 * math.exp(-2.485))
    w = kpi.pointing(sig, {"after": 500.0}, {})
    expect = np.degrees(angle[t >= 500.0])
    assert w["mean_deg"] == pytest.approx(np.mean(expect)) and w["samples"] == len(expect)
    lvlh = kpi.pointing(sig, {}, {"adcs_fsw.target_frame": 2})   # Goliat: LVLH target
    assert lvlh["signal"] == "plant.q_BL" and lvlh["initial_deg"] == pytest.approx(30.0)


def test_estimation_error_and_3sigma_fraction():
    t = np.arange(0.0, 100.0, 1.0)
    rng = np.random.default_rng(11)
    q_true = Rotation.from_rotvec(rng.normal(size=(100, 3))).as_quat()
    dtheta = np.zeros((100, 3))
    dtheta[:, 0] = np.where(np.arange(100) % 4 == 0, 0.02, 0.005)   # 25 % outside 3 sigma
    dq = Rotation.from_rotvec(dtheta).as_quat()
    q_est = kpi.qmul(dq, q_true)                                   # q_est = dq (x) q_true
    sigma = 0.01 / 3.0
    sig = _sig(t, plant__q_BI=q_true, adcs_fsw__q_BI_est=q_est,
               adcs_fsw__P_att_diag=np.full((100, 3), sigma ** 2),
               adcs_fsw__filter_converged=(t >= 10.0).astype(np.int32))
    e = kpi.estimation(sig, {}, {})
    assert e["after_s"] == 10.0
    sel = t >= 10.0
    assert e["max_deg"] == pytest.approx(np.degrees(0.02), rel=1e-9)
    assert e["mean_deg"] == pytest.approx(np.degrees(np.mean(dtheta[sel, 0])), rel=1e-9)
    assert e["within_3sigma"] == pytest.approx([np.mean(dtheta[sel, 0] <= 0.01), 1.0, 1.0])


def test_detumble_linear_decay():
    t = np.arange(0.0, 7200.0, 10.0)
    rpm = kpi.RPM
    w = np.column_stack([5.0 * rpm * (1 - t / 3600.0).clip(0.02), np.full_like(t, 0.3 * rpm),
                         -4.0 * rpm * (1 - t / 3000.0).clip(0.0)])
    d = kpi.detumble(_sig(t, plant__w_BI_B=w), {"threshold_rpm": 1.0}, {})
    assert d["time_to_detumble_s"] == 2880.0       # x falls below 1 rpm after 2880 s
    assert d["first_below_s"] == 2890.0 - 10.0
    assert d["initial_rate_rpm"] == pytest.approx(5.0)


def test_gyro_bias_first_order_convergence():
    t = np.arange(0.0, 5000.0, 1.0)
    b = np.array([50.0, 50.0, 50.0]) * kpi.DEG_H
    tau = 600.0
    est = np.outer(1.0 - np.exp(-t / tau), b)      # 90 % at tau ln 10 = 1381.55 s
    ctx = {f"sensors.gyro_bias_deg_h[{k}]": 50.0 for k in (1, 2, 3)}
    g = kpi.gyro_bias(_sig(t, adcs_fsw__gyro_bias_est=est), {}, ctx)
    assert g["time_to_converge_s"] == 1382.0
    assert g["initial_error_deg_h"] == pytest.approx(50.0 * math.sqrt(3.0))
    with pytest.raises(KeyError):
        kpi.gyro_bias(_sig(t, adcs_fsw__gyro_bias_est=est), {}, {})


def test_actuator_peaks():
    t = np.arange(0.0, 10.0, 0.5)
    h = np.column_stack([np.sin(t) * 0.004, -0.006 * t / 10, np.zeros_like(t), np.zeros_like(t)])
    tau = np.column_stack([np.full_like(t, -0.625e-3), np.zeros_like(t), 1e-4 * np.cos(t), np.zeros_like(t)])
    m = np.column_stack([0.07 * np.sign(np.sin(3 * t)), np.zeros_like(t), -0.02 * np.ones_like(t)])
    sig = _sig(t, plant__h_wheel=h, plant__tau_wheel=tau, plant__m_B=m, plant__tau_mtq_B=m * 1e-5)
    ctx = {f"plant.wheel_h_max[{k}]": 0.0118 for k in range(1, 5)}
    a = kpi.actuators(sig, {}, ctx)
    assert a["peak_wheel_momentum_Nms"] == pytest.approx([0.004 * np.max(np.abs(np.sin(t))), 0.006 * 9.5 / 10, 0, 0])
    assert a["peak_wheel_torque_Nm"][0] == 0.625e-3 and a["peak_dipole_Am2"] == [0.07, 0.0, 0.02]
    assert a["peak_wheel_momentum_fraction"][1] == pytest.approx(0.0057 / 0.0118)


def test_evaluate_reports_missing_signals():
    t = np.arange(3.0)
    out = kpi.evaluate(_sig(t, adcs_fsw__mode=np.zeros(3, np.int32)), {"modes": {}, "detumble": {}}, {})
    assert out["modes"]["final"] == "STANDBY"
    assert out["detumble"] == {"error": "signal or parameter plant.w_BI_B not recorded"}
