"""Mode transitions of the AdcsFsw core (fmus.core.Core) with prescribed, consistent ideal inputs
(body at a fixed attitude in the orbit frame; sensors computed from truth). Each transition
fires on the cycle at its threshold time and not one cycle before; h = fsw_period = 0.1 s, so
the mode output after the step from t is the mode of the cycle at t."""
from __future__ import annotations

import math

import numpy as np

from support.adcs_fsw import FswCore, World, dcm, qmul, quat_from_axis_angle

H = 0.1
DEG = math.pi / 180.0


def _run(params, t_end, q_BO_of_t=lambda t: np.array([0.0, 0.0, 0.0, 1.0]), extra=lambda t: {}):
    """[(t, mode, outputs...)] for the prescribed attitude history (slowly varying)."""
    world = World()
    rows = []
    # no wheel dynamics here (the tachometers read 0) and ideal sensors (a constant gyro): faults
    # to the FDIR, which would keep the modes from what these tests check; the paper's entry (no
    # eclipse look-ahead, which has its own tests in test_nominal_entry_eclipse.py); no magnetometer
    # bias to calibrate (at rest in the orbit frame TWOSTEP pins its prior down only after ~190 s,
    # and until then the filter counts as unconverged about the sun)
    fsw = FswCore({"fdir_wheels": False, "fdir_sensors": False, "acq_eclipse_margin": 0.0,
                   "mag_cal_on": False, **params})
    for k in range(round(t_end / H)):
        t = k * H
        q_BO = q_BO_of_t(t)
        ins = world.sensors(t, qmul(q_BO, world.q_OI(t)), dcm(q_BO) @ world.w_OI_O())
        ins.update(extra(t))
        fsw.put(ins)
        fsw.step(H)
        rows.append((t, fsw.get("mode"), fsw.get("filter_converged"), fsw.vec("tau_w_cmd"),
                     fsw.vec("m_cmd_B")))
    return rows


def _first(rows, mode):
    return next(r[0] for r in rows if r[1] == mode)


def _transitions(rows):
    return [(rows[k][0], rows[k][1]) for k in range(1, len(rows)) if rows[k][1] != rows[k - 1][1]]


def test_acquisition_to_nominal_exactly_at_persistence():
    rows = _run({"mode_initial": 1, "acq_persistence": 60.0}, 70.0)
    assert any(r[2] for r in rows if r[0] < 60.0)          # filter converged before 60 s
    assert _transitions(rows) == [(60.0, 2)]                # rates low from t = 0


def test_acquisition_waits_for_the_filter():
    """acq_persistence 0: NOMINAL on the first cycle at which the MEKF reports convergence (the
    paper's tuning, whose loose R takes a dozen cycles; the spec tuning's converges at once)."""
    rows = _run({"mode_initial": 1, "acq_persistence": 0.0, "mekf_tuning": 0}, 60.0)
    t_conv = next(r[0] for r in rows if r[2])
    assert t_conv > 1.0
    assert _transitions(rows) == [(t_conv, 2)]


def test_standby_to_acquisition_to_nominal():
    rows = _run({"mode_initial": 0, "separation_delay": 10.0, "acq_persistence": 60.0}, 80.0)
    assert [(round(t, 6), m) for t, m in _transitions(rows)] == [(10.0, 1), (70.1, 2)]
    # STANDBY commands nothing; the entry cycle at 10.0 counts as ACQUISITION's cycle 0 and
    # the rate persistence starts on the next cycle (10.1), hence 70.1
    assert all(r[3] == (0.0,) * 4 and r[4] == (0.0,) * 3 for r in rows if r[1] == 0)


def test_nominal_to_safe_on_persistent_pointing_error():
    q40 = quat_from_axis_angle((1.0, 0.0, 0.0), 40.0 * DEG)
    rows = _run({"mode_initial": 2, "safe_persistence": 20.0}, 30.0, lambda t: q40)
    assert _transitions(rows) == [(20.0, 1)]


def test_nominal_to_safe_on_invalid_magnetometer():
    rows = _run({"mode_initial": 2, "safe_persistence": 20.0}, 40.0,
                extra=lambda t: {"mag_B_B": (0.0, 0.0, 0.0)} if t >= 5.0 else {})
    assert [(round(t, 6), m) for t, m in _transitions(rows)] == [(25.0, 1)]


def test_nominal_to_safe_on_wheel_saturation():
    w_sat = 0.96 * 0.0118 / 1.88e-5          # 96 % of h_max on wheel 2 (threshold 95 %)
    rows = _run({"mode_initial": 2, "safe_persistence": 20.0}, 40.0,
                extra=lambda t: {"tach_w_wheel": (0.0, w_sat, 0.0, 0.0)} if t >= 3.0 else {})
    assert [(round(t, 6), m) for t, m in _transitions(rows)] == [(23.0, 1)]


def test_no_chattering_with_pointing_error_around_threshold():
    """Error alternating 29 / 31 deg every 10 s with a 20 s persistence: no transition;
    then held at 31 deg: exactly one transition, 20 s after the hold began."""
    def q(t):
        a = 31.0 if (t >= 60.0 or int(t // 10.0) % 2) else 29.0
        return quat_from_axis_angle((0.0, 1.0, 0.0), a * DEG)
    # the paper's tuning: the spec tuning's filter follows an attitude that jumps without any
    # gyro rate more slowly
    rows = _run({"mode_initial": 2, "safe_persistence": 20.0, "acq_persistence": 1e4, "mekf_tuning": 0}, 100.0, q)
    # 31 deg from t = 50 (the 50-60 odd window) and then for good: SAFE 20 s later, plus the
    # filter's lag in following the 2 deg jump across the threshold (a few cycles)
    (t_safe, mode), = _transitions(rows)
    assert mode == 1 and 70.0 <= t_safe <= 70.5


def test_wheel_failure_telecommand_to_two_axis():
    rows = _run({"mode_initial": 2}, 20.0, extra=lambda t: {"wheel_failed_tc[3]": t >= 10.0})
    assert [(round(t, 6), m) for t, m in _transitions(rows)] == [(10.0, 3)]
    assert all(r[3][2] == 0.0 for r in rows if r[1] == 3)     # no torque on the failed z wheel


def test_mode_request_overrides():
    rows = _run({"mode_initial": 2}, 10.0, extra=lambda t: {"mode_request": 0 if t >= 5.0 else -1})
    assert [(round(t, 6), m) for t, m in _transitions(rows)] == [(5.0, 0)]
    assert all(r[3] == (0.0,) * 4 and r[4] == (0.0,) * 3 for r in rows if r[0] >= 5.0)


def test_no_magnetorquers_fitted_means_no_dipole_ever():
    """mtq_dipole_max = 0 (Goliat): accepted; ACQUISITION commands no dipole (no B-dot, no
    magnetic PD), TWO_AXIS runs the slew planner on the x and y wheels without z help."""
    none = {"mtq_dipole_max": (0.0, 0.0, 0.0)}
    q10 = quat_from_axis_angle((0.0, 0.0, 1.0), 10.0 * DEG)
    rows = _run({"mode_initial": 1, "acq_persistence": 1e4, **none}, 20.0, lambda t: q10)
    assert {r[1] for r in rows} == {1} and all(r[4] == (0.0, 0.0, 0.0) for r in rows)
    rows = _run({"mode_initial": 3, "wheel_failed_tc[3]": True, **none}, 20.0, lambda t: q10)
    assert {r[1] for r in rows} == {3} and all(r[4] == (0.0, 0.0, 0.0) for r in rows)
    assert any(r[3][0] != 0.0 for r in rows) and all(r[3][2] == 0.0 for r in rows)
    # with the coils (default), the same TWO_AXIS case commands a z dipole
    rows = _run({"mode_initial": 3, "wheel_failed_tc[3]": True}, 20.0, lambda t: q10)
    assert any(r[4] != (0.0, 0.0, 0.0) for r in rows)
