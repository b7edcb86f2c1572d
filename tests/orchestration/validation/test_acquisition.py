"""Reduced issue-6 validation of conasat-acquisition: the hand-over phase. From a slow tumble
(0.3 rpm per axis) in ACQUISITION with the automatic mode logic, the flight software must
switch to NOMINAL once the rates have been low for acq_persistence (300 s) and the filter has
converged, exactly once, and then point within 5 deg; the run stops early (AcquisitionStop)
300 s after the error has stayed below 5 deg. The 5 rpm detumbling and the 50-run campaign
are `make validate`."""
import math

import numpy as np

from fmus.plant.interface import PLANT
from orchestration.analysis import kpi
from orchestration.api import run_scenario
from orchestration.validation.acquisition import (SMALL_START, AcquisitionStop, _first_10deg, _phases_row, acquisition_metrics,
                                                  euler_error_deg)


class FakeMaster:
    def __init__(self):
        self.time, self.mode, self.q = 0.0, 1, (0.0, 0.0, 0.0, 1.0)

    def value(self, comp, name):
        if name == "mode":
            return self.mode
        return self.q[int(name[-2]) - 1]


def test_stop_condition_needs_nominal_and_5_deg_held():
    stop, m = AcquisitionStop(hold=100.0), FakeMaster()
    for m.time in (0.0, 50.0, 200.0):               # ACQUISITION: never stops
        assert not stop(m)
    m.mode = 2
    s6 = 0.05233595624294383                         # sin(3 deg): a 6 deg rotation about x
    m.q = (s6, 0.0, 0.0, (1 - s6 * s6) ** 0.5)
    for m.time in (210.0, 400.0):
        assert not stop(m)
    m.q = (0.0, 0.0, 0.0, 1.0)
    m.time = 410.0
    assert not stop(m)
    m.time = 509.0
    assert not stop(m)
    m.time = 510.0
    assert stop(m)
    m.mode, m.time = 1, 520.0                        # leaving NOMINAL restarts the clock
    assert not stop(m)


def test_switches_to_nominal_once_and_points_within_5_deg(tmp_path):
    r = run_scenario("conasat-acquisition", stop_time=2000.0, plots=False, out_dir=tmp_path,
                     overrides={"plant.w0_BI_B_rpm": [0.3, -0.3, 0.3],
                                "adcs_fsw.acq_eclipse_margin": 0.0},   # the paper's entry, before the eclipse
                     stop_when=AcquisitionStop(hold=300.0))
    m = acquisition_metrics(r.signals)
    assert r.complete and r.summary["stopped_early_at"] is not None
    assert m["switches"] == 1 and m["final_mode"] == 2
    assert 300.0 <= m["t_nominal_s"] <= 400.0       # the 300 s persistence, the filter converged
    assert m["t_within_5deg_s"] is not None and m["t_within_5deg_s"] < 1000.0


def test_the_periodic_lqr_points_where_the_pd_does_not(tmp_path):
    """Mode held in ACQUISITION (magnetic only), 20 deg off the orbit frame at rest in it, the
    scenario's nominal values, 4 h: the periodic LQR (acq_point_law 1, within 30 deg) keeps every
    axis within 3 deg from 2 h on (measured 2.17 deg) and ends within 0.5 deg (0.15); the PD
    of eq. 30 on the same filter (acq_point_law 0) swings out to 138 deg and is still 30 deg
    off after 2 h. The residual-dipole estimate it cancels (output m_residual_est_B) is zero
    for the estimator's first 10 blocks of 60 s and then the plant's m_residual_B: within 3 %
    from 1 h on (measured 1.5 %, 0.3 % at 4 h)."""
    worst = {}
    for law in (1, 0):
        r = run_scenario("conasat-acquisition", stop_time=4 * 3600.0, plots=False, out_dir=tmp_path / str(law),
                         engine="inprocess",
                         overrides={**SMALL_START, "adcs_fsw.mode_request": 1, "adcs_fsw.acq_point_law": law,
                                    "adcs_fsw.acq_lqr_angle_deg": 30.0})
        t, e = r.signals["time"], euler_error_deg(r.signals)
        worst[law] = float(e[t >= 7200.0].max())
        if law == 1:
            assert e[-1] < 0.5
            m_est, m_res = kpi.vec(r.signals, "adcs_fsw.m_residual_est_B"), np.array(PLANT.by_name["m_residual_B"].start)
            assert not m_est[t < 600.0].any()
            assert np.max(np.linalg.norm(m_est[t >= 3600.0] - m_res, axis=1)) < 0.03 * np.linalg.norm(m_res)
    assert worst[1] < 3.0 and worst[0] > 10.0, worst


def test_the_mpc_turns_the_body_from_150_deg(tmp_path):
    """Mode held, 1-2-3 Euler (150, 30, -60) deg off the orbit frame at rest in it, 5 h: the
    default (acq_point_law 2: the MPC beyond 12 deg, the LQR within 8) is within 10 deg on every
    axis from 1 h on (measured from 0.60 h) and within 1 deg after 2 h (0.43); the PD of eq. 30
    (acq_point_law 0) is still 36 deg off after 2 h and the LQR with the PD beyond 45 deg
    (law 1, acq_lqr_angle_deg 30) never within 10 deg."""
    big = {**SMALL_START, "plant.att0_euler_deg": (150.0, 30.0, -60.0), "adcs_fsw.mode_request": 1}
    after_2h = {}
    for law, extra in ((2, {}), (0, {}), (1, {"adcs_fsw.acq_lqr_angle_deg": 30.0})):
        r = run_scenario("conasat-acquisition", stop_time=5 * 3600.0, plots=False, out_dir=tmp_path / str(law),
                         engine="inprocess", overrides={**big, "adcs_fsw.acq_point_law": law, **extra})
        t, e = r.signals["time"], euler_error_deg(r.signals)
        assert e[0] > 149.0
        after_2h[law] = float(e[t >= 7200.0].max())
        if law == 2:
            assert e[t >= 3600.0].max() < 10.0
    assert after_2h[2] < 1.0 and after_2h[0] > 20.0 and after_2h[1] > 20.0, after_2h


def test_metrics_report_the_first_dip_below_10_deg_and_the_worst_error_after_it():
    """A 40 deg error dipping to 8 deg at t = 2, back to 30 deg, settling at 6 deg from t = 5:
    first below 10 deg at 2, max 30 deg after that, within 10 deg (for good) from 5."""
    err_deg = [40.0, 20.0, 8.0, 30.0, 12.0, 6.0, 6.0]
    names = ["time", "adcs_fsw.mode"] + [f"plant.w_BI_B[{k}]" for k in (1, 2, 3)] + \
        [f"plant.q_BO[{k}]" for k in (1, 2, 3, 4)]
    sig = np.zeros(len(err_deg), dtype=[(n, float) for n in names])
    sig["time"] = np.arange(len(err_deg))
    sig["adcs_fsw.mode"] = 1
    half = np.radians(err_deg) / 2.0
    sig["plant.q_BO[1]"], sig["plant.q_BO[4]"] = np.sin(half), np.cos(half)
    m = acquisition_metrics(sig)
    assert m["t_first_10deg_s"] == 2.0 and m["t_within_10deg_s"] == 5.0
    assert math.isclose(m["max_error_after_first_10deg_deg"], 30.0, rel_tol=1e-12)
    assert _first_10deg(m) == "first below 10 deg at 0.00 h, max 30.0 deg after that; 6.0 deg at 0.0 h"
    sig["plant.q_BO[1]"], sig["plant.q_BO[4]"] = np.sin(np.radians(20.0)), np.cos(np.radians(20.0))
    m = acquisition_metrics(sig)
    assert m["t_first_10deg_s"] is None and m["max_error_after_first_10deg_deg"] is None
    assert _first_10deg(m) == "never below 10 deg; 40.0 deg at 0.0 h"


def test_the_phase_row_times_each_phase_over_the_draws_that_completed_it():
    """Three draws (s): detumbled at 3600, 7200 and 10800, damped 1800 s later (the third never),
    within 10 deg 7200 s after that (the second never): detumbling median 2 h; damping 0.5 h over
    two draws; the slew 2 h over one; left: 8 h less the damping's 95th-percentile end (2.45 h)."""
    h = 3600.0
    rs = [{"t_detumble_s": 1 * h, "t_damped_s": 1.5 * h, "t_within_10deg_s": 3.5 * h},
          {"t_detumble_s": 2 * h, "t_damped_s": 2.5 * h, "t_within_10deg_s": None},
          {"t_detumble_s": 3 * h, "t_damped_s": None, "t_within_10deg_s": None}]
    ours = _phases_row(rs, 3, "law", "cmd").ours
    assert "detumbling to 1 rpm median 2.00 h, p90 2.80 h (3/3)" in ours
    assert "orbit frame median 0.50 h, p90 0.50 h (2/3)" in ours
    assert "slew to within 10 deg median 2.00 h, p90 2.00 h (1/3)" in ours
    assert ours.endswith("damping's end: 5.55 h")
