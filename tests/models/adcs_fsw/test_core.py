"""The AdcsFsw core as a component (fmus.core.Core): determinism, the cycle/communication-step
semantics, FMU states, invalid parameters and inputs give an error whose message names the
variable, its value and the valid range, the onboard orbit against scipy, and the estimates
against truth."""
from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

from fmus.core import CoreError
from support.adcs_fsw import (D, FswCore, World, darr, defaults, dcm, euler123, fn, qconj, qmul, quat_from_axis_angle,
                              quat_from_euler123, rotation_angle)

OUTS = ("tau_w_cmd", "m_cmd_B", "q_BI_est", "w_BI_B_est", "gyro_bias_est", "att_err_euler123",
        "P_att_diag", "P_bias_diag", "sun_B_est")
DEG = math.pi / 180.0


def _scenario(params, t_end, h, q_BO=None):
    """Prescribed ideal inputs for a body fixed in the orbit frame at q_BO; all outputs."""
    world = World()
    q_BO = quat_from_euler123((0.3, -0.2, 0.1)) if q_BO is None else q_BO
    rows = []
    fsw = FswCore(params)
    for k in range(round(t_end / h)):
        t = k * h
        q_BI = qmul(q_BO, world.q_OI(t))
        fsw.put(world.sensors(t, q_BI, dcm(q_BO) @ world.w_OI_O()))
        fsw.step(h)
        rows.append(tuple(fsw.vec(n) for n in OUTS) + (fsw.get("mode"), fsw.get("filter_converged")))
    return rows


# the World's first eclipse begins 1857 s after the start: beyond this margin, so the look-ahead
# runs (and is part of the state) without holding the entry back
MARGIN = {"acq_eclipse_margin": 1000.0}


def test_two_runs_are_bit_identical():
    # ideal sensors: their constant gyro would read as stuck to the sensor FDIR
    params = {"mode_initial": 1, "acq_persistence": 20.0, "fdir_sensors": False, **MARGIN}
    a = _scenario(params, 60.0, 0.5)
    b = _scenario(params, 60.0, 0.5)
    assert a == b
    assert {r[-2] for r in a} == {1, 2}          # both modes exercised


def _bdot_inputs():
    """Eclipse (no sun): ACQUISITION runs B-dot on the measured field change (acq_law 0 eq. 32, 1 bang-bang)."""
    world = World()
    q_BI = qmul(quat_from_euler123((0.5, 0.2, -0.3)), world.q_OI(0.0))
    ins = world.sensors(0.0, q_BI, (0.01, -0.02, 0.005))
    ins["css_I"] = (0.0,) * 6
    B_I = world.env(0.0)[2]
    return ins, lambda t: tuple(dcm(qmul(quat_from_axis_angle((0.0, 0.0, 1.0), 0.05 * t), q_BI)) @ B_I)


def test_commands_held_between_cycles():
    """fsw_period 0.5, h = 0.1: cycles at 0, 0.5, 1.0, ...; the dipole changes only there,
    and each value is the B-dot of the field inputs at that cycle and the one before."""
    ins, field = _bdot_inputs()
    fsw = FswCore({"mode_initial": 1, "fsw_period": 0.5, "acq_law": 0}, inputs=ins)   # the paper's B-dot
    seq = []
    for k in range(20):
        fsw.put({"mag_B_B": field(0.1 * k)})
        fsw.step(0.1)
        seq.append(fsw.vec("m_cmd_B"))
    for k in range(20):
        assert seq[k] == seq[5 * (k // 5)]
    assert seq[0] == (0.0, 0.0, 0.0)                  # no previous field at the first cycle
    for j in (5, 10, 15):
        b, b_prev = np.array(field(0.1 * j)), np.array(field(0.1 * (j - 5)))
        m = -5.0 * (b - b_prev) / 0.5 / np.linalg.norm(b)        # eqs. 31-32
        # mag_clip 1 (default): each axis clipped to +-0.07 A.m2 on its own
        assert seq[j] == pytest.approx(tuple(np.clip(m, -0.07, 0.07)), rel=1e-12)


@pytest.mark.parametrize("h", [1.0, 0.3, 0.05])
def test_one_long_step_equals_many_short_ones(h):
    """h = 1.0 runs the ten cycles at t, t + 0.1, ..., t + 0.9 with the inputs held: the same
    outputs, bit for bit, as ten steps of 0.1 with the same inputs; so do 0.3 (three cycles a
    step) and 0.05 (a cycle every other step) where their steps meet."""
    ins, field = _bdot_inputs()
    ins["css_I"] = World().sensors(0.0, (0.0, 0.0, 0.0, 1.0), (0, 0, 0))["css_I"]   # sunlit: PD + FD rate
    res = []
    for step in (h, 0.1):
        fsw = FswCore({"mode_initial": 1}, inputs=ins)
        out = []
        for k in range(6):
            fsw.put({"mag_B_B": field(3.0 * k)})
            for _ in range(round(3.0 / step)):
                fsw.step(step)
            out.append(tuple(fsw.vec(n) for n in OUTS))
        res.append(out)
    assert res[0] == res[1]


def test_standby_outputs_no_commands_then_acquisition_at_separation_delay():
    world = World()
    ins = world.sensors(0.0, world.q_OI(0.0), (0.05, 0.02, -0.03))
    fsw = FswCore({"separation_delay": 2.0}, inputs=ins)
    modes = []
    for k in range(30):
        fsw.put({"mag_B_B": tuple(dcm(quat_from_axis_angle((0, 0, 1.0), 0.01 * k)) @ ins["mag_B_B"])})
        fsw.step(0.1)
        modes.append(fsw.get("mode"))
        if modes[-1] == 0:
            assert fsw.vec("tau_w_cmd") == (0.0,) * 4 and fsw.vec("m_cmd_B") == (0.0,) * 3
    assert modes.index(1) == 20                      # the cycle at t = 2.0 s


def test_outputs_before_the_first_cycle():
    fsw = FswCore({"mode_initial": 2, "fdir_wheels": False})   # prescribed attitude, tachometers at 0
    assert fsw.get("mode") == 2 and fsw.vec("q_BI_est") == (0.0, 0.0, 0.0, 1.0)
    assert fsw.vec("tau_w_cmd") == (0.0,) * 4 and fsw.vec("P_att_diag") == (0.0,) * 3
    assert not fsw.get("sun_valid") and not fsw.get("eclipse") and not fsw.get("filter_converged")


def test_fmu_state_restores_the_continuation():
    """An FMU state (a byte copy) taken mid-run gives the same continuation, bit for bit,
    restored into the same instance or another one."""
    world = World()
    q_BO = quat_from_euler123((0.3, -0.2, 0.1))
    inputs = [world.sensors(0.1 * k, qmul(q_BO, world.q_OI(0.1 * k)), dcm(q_BO) @ world.w_OI_O())
              for k in range(80)]
    fsw = FswCore({"mode_initial": 1, "acq_persistence": 2.0, "fdir_wheels": False,   # tachometers at 0
                   "mekf_tuning": 0, **MARGIN})   # converged within 2 s
    for u in inputs[:40]:
        fsw.put(u)
        fsw.step(0.1)
    state, t_state = fsw.core.get_state(), fsw.time

    def rest(core):
        out = []
        for u in inputs[40:]:
            core.put(u)
            core.step(0.1)
            out.append(tuple(core.vec(n) for n in OUTS) + (core.get("mode"),))
        return out

    first = rest(fsw)
    fsw.core.set_state(state)
    fsw.time = t_state
    again = rest(fsw)
    other = FswCore()
    other.core.set_state(state)
    other.time = t_state
    assert first == again == rest(other)
    assert {r[-1] for r in first} == {2}            # NOMINAL reached before the state was taken


def test_mode_changes_are_logged_as_events():
    world = World()
    ins = world.sensors(0.0, world.q_OI(0.0), (0.05, 0.02, -0.03))
    fsw = FswCore({"separation_delay": 0.2}, inputs=ins, logging_on=True)
    for _ in range(4):
        fsw.step(0.1)
    fsw.put({"mode_request": 0})
    fsw.step(0.1)
    events = [m for s, c, m in fsw.core.messages if c == "logEvents"]
    assert any("t = 0.2 s: mode STANDBY -> ACQUISITION (separation delay elapsed)" in m for m in events), events
    assert any("t = 0.4 s: mode ACQUISITION -> STANDBY (telecommand)" in m for m in events), events
    assert len(events) == 2


# ---------------------------------------------------------------- errors
def _init_error(params=None, inputs=None) -> str:
    with pytest.raises(CoreError) as err:
        FswCore(params, inputs)
    return err.value.message


BAD_PARAMS = [
    ({"epoch_utc": "9999-12-31T23:59:59.999Z"}, "epoch_utc", "'9999-12-31T23:59:59.999Z'",
     "a date within the onboard field model's range 1900 to 2035"),
    ({"fsw_period": 0.0}, "fsw_period", "0", "1e-6 s <= fsw_period <= 10 s"),
    ({"fsw_period": 5e-324}, "fsw_period", "4.94065646e-324", "1e-6 s <= fsw_period <= 10 s"),
    ({"fsw_period": -0.1}, "fsw_period", "-0.1", "1e-6 s <= fsw_period <= 10 s"),
    ({"bdot_gain": -5.0}, "bdot_gain", "-5", ">= 0 (a gain)"),
    ({"mag_kp": -1e-3}, "mag_kp", "-0.001", ">= 0 (a gain)"),
    ({"pid_kp": -0.006}, "pid_kp", "-0.006", ">= 0 (a gain)"),
    ({"pid_kd": -0.08}, "pid_kd", "-0.08", ">= 0 (a gain)"),
    ({"pid_ki": -4e-5}, "pid_ki", "-4e-05", ">= 0 (a gain)"),
    ({"dump_gain": -1.0}, "dump_gain", "-1", ">= 0 (a gain)"),
    ({"attitude_method": 2}, "attitude_method", "2", "0 (TRIAD) or 1 (QUEST)"),
    ({"triad_primary": 5}, "triad_primary", "5", "0 (sun) or 1 (magnetic field)"),
    ({"mode_initial": 4}, "mode_initial", "4", "0 .. 3 (STANDBY, ACQUISITION, NOMINAL, TWO_AXIS)"),
    ({"mode_initial": -1}, "mode_initial", "-1", "0 .. 3 (STANDBY, ACQUISITION, NOMINAL, TWO_AXIS)"),
    ({"epoch_utc": "2026-13-01T00:00:00Z"}, "epoch_utc", "'2026-13-01T00:00:00Z'",
     "an ISO 8601 UTC time 'YYYY-MM-DDTHH:MM:SS[.fff]Z'"),
    ({"epoch_utc": "yesterday"}, "epoch_utc", "'yesterday'", "an ISO 8601 UTC time 'YYYY-MM-DDTHH:MM:SS[.fff]Z'"),
    ({"target_frame": 1}, "target_frame", "1", "0 (orbit frame) or 2 (LVLH)"),
    ({"field_model": 3}, "field_model", "3", "0 (IGRF) or 1 (tilted dipole)"),
    ({"igrf_degree": 0}, "igrf_degree", "0", "1 .. 13"),
    ({"ref_model_period": -1.0}, "ref_model_period", "-1", "0 to 86400 s"),
    ({"n_wheels": 5}, "n_wheels", "5", "0 .. 4"),
    ({"wheel_axis_B[2,2]": 0.0}, "wheel_axis_B", "((1, 0, 0), (0, 0, 0), (0, 0, 1), (0.577350269, 0.577350269, "
     "0.577350269))", "non-zero axes for the 3 fitted wheels"),
    ({"wheel_torque_max[2]": 0.0}, "wheel_torque_max", "(0.000625, 0, 0.000625, 0.000625)", "positive values"),
    ({"wheel_J[1]": -1.0}, "wheel_J", "(-1, 1.88e-05, 1.88e-05, 1.88e-05)", "positive values"),
    ({"mtq_dipole_max[3]": -0.07}, "mtq_dipole_max", "(0.07, 0.07, -0.07)",
     "three positive values, or three zeros (no magnetorquers fitted)"),
    ({"J_B[1,2]": 0.01}, "J_B", "((0.0547, 0.01, 0), (0, 0.0519, 0), (0, 0, 0.0574))",
     "a symmetric positive-definite matrix"),
    ({"J_B[2,2]": -0.05}, "J_B", "((0.0547, 0, 0), (0, -0.05, 0), (0, 0, 0.0574))",
     "a symmetric positive-definite matrix"),
    ({"dump_threshold": 1.5}, "dump_threshold", "1.5", "0 < x <= 1"),
    ({"wheel_sat_fraction": 0.0}, "wheel_sat_fraction", "0", "0 < x <= 1"),
    ({"mag_projection": 2}, "mag_projection", "2", "0 (B x u / |B|^2) or 1 (B x u / |B|)"),
    ({"mag_deadzone_deg": -1.0}, "mag_deadzone_deg", "-1", "0 <= x < 180 deg"),
    ({"acq_rate_threshold_rpm": 0.0}, "acq_rate_threshold_rpm", "0", "> 0 rpm"),
    ({"safe_persistence": -1.0}, "safe_persistence", "-1", "0 to 1e9 s"),
    ({"separation_delay": 2e9}, "separation_delay", "2e+09", "0 to 1e9 s"),
    ({"mtq_dipole_max[2]": 0.0}, "mtq_dipole_max", "(0.07, 0, 0.07)",
     "three positive values, or three zeros (no magnetorquers fitted)"),
    ({"mag_clip": 2}, "mag_clip", "2", "0 (scale the dipole) or 1 (clip each axis)"),
    ({"mag_ki_dipole": -1e-4}, "mag_ki_dipole", "-0.0001", ">= 0 1/s (a gain)"),
    ({"acq_bdot_rate_rpm": -1.0}, "acq_bdot_rate_rpm", "-1", ">= 0 rpm (0: never in sunlight)"),
    ({"acq_eclipse_bdot_rpm": -1.0}, "acq_eclipse_bdot_rpm", "-1", ">= 0 rpm (0: B-dot throughout)"),
    ({"m_residual_comp_B": (0.08, 0.0, 0.0)}, "m_residual_comp_B", "(0.08, 0, 0)",
     "|m_i| <= mtq_dipole_max_i (the coils must be able to cancel it)"),
    ({"acq_point_kd": -1.0}, "acq_point_kd", "-1", ">= 0 (a gain)"),
    ({"two_axis_kp_z": -1.0}, "two_axis_kp_z", "-1", ">= 0 (a gain)"),
    ({"two_axis_safe_error_deg": 0.0}, "two_axis_safe_error_deg", "0", "0 < x <= 180 deg"),
    ({"two_axis_safe_persistence": -1.0}, "two_axis_safe_persistence", "-1", "0 to 1e9 s"),
    ({"safe_error_deg": 181.0}, "safe_error_deg", "181", "0 < x <= 180 deg"),
    ({"mekf_R": 0.0}, "mekf_R", "0", "> 0"),
    ({"mekf_Q_b": -1e-10}, "mekf_Q_b", "-1e-10", ">= 0"),
    ({"mekf_converged_deg": 0.0}, "mekf_converged_deg", "0", "> 0 deg"),
    ({"mekf_tuning": 2}, "mekf_tuning", "2", "0 (mekf_Q_q, mekf_Q_b, mekf_R) or 1 (from the sensor specifications)"),
    ({"spec_css_noise": 0.0}, "spec_css_noise", "0", "> 0"),
    ({"spec_gyro_rrw": -1.0}, "spec_gyro_rrw", "-1", ">= 0 rad/s/sqrt(s)"),
    ({"mag_cal_prior_nT": 0.0}, "mag_cal_prior_nT", "0", "> 0 nT"),
    ({"mekf_diverge_deg": 181.0}, "mekf_diverge_deg", "181", "0 < x <= 180 deg"),
    ({"fd_dtheta_deg": 1e-323}, "fd_dtheta_deg", "9.88131292e-324", "> 0 deg"),
    ({"quest_sigma_sun_deg": 1e-7}, "quest_sigma_sun_deg", "1e-07", "1e-6 to 180 deg"),
    ({"css_min_current": -0.1}, "css_min_current", "-0.1", ">= 0"),
    ({"mag_min_field": -1e-6}, "mag_min_field", "-1e-06", ">= 0 T"),
    ({"pid_int_torque_max": -1.0}, "pid_int_torque_max", "-1", ">= 0 N.m"),
    ({"css_normals_B[1,1]": 0.5}, "css_normals_B", "((0.5, 0, 0), (-1, 0, 0)", "six unit vectors"),
    # the planner's own check only where it runs: no magnetorquers, J_B diagonal, two wheels
    ({"mtq_dipole_max": (0.0, 0.0, 0.0), "two_axis_replan_deg": 0.0}, "two_axis_replan_deg", "0", "> 0 deg"),
]


@pytest.mark.parametrize("params, name, value, valid", BAD_PARAMS,
                         ids=[f"{b[1]}={list(b[0].values())[-1]}" for b in BAD_PARAMS])
def test_invalid_parameter_is_an_error_naming_it(params, name, value, valid):
    message = _init_error(params)
    assert message.startswith(f"core: parameter {name} = {value}"), message
    assert message.endswith(f"is invalid: valid range is {valid}"), message


def test_planner_check_only_where_the_planner_runs():
    """two_axis_replan_deg is the planner's: with magnetorquers it is not used, nor checked."""
    FswCore({"two_axis_replan_deg": 0.0})


@pytest.mark.parametrize("params", [{"pid_kp": math.nan}, {"J_B[3,3]": math.inf}])
def test_non_finite_parameter_is_an_error(params):
    message = _init_error(params)
    assert f"parameter {next(iter(params)).split('[')[0]} =" in message and "finite numbers" in message


def test_start_position_must_be_an_orbit():
    message = _init_error(inputs={"gnss_r_I": (1.0, 0.0, 0.0), "gnss_valid": False})
    assert message == ("core: input gnss_r_I = (1, 0, 0) is invalid: must be a position farther than 3189068 m "
                       "from the Earth's centre at initialisation (the onboard orbit needs a start)")


BAD_INPUTS = [
    ({"gyro_w_B[2]": math.nan}, "input gyro_w_B = nan is invalid: must be a finite number"),
    ({"mag_B_B[1]": math.inf}, "input mag_B_B = inf is invalid: must be a finite number"),
    ({"css_I[6]": -math.inf}, "input css_I = -inf is invalid: must be a finite number"),
    ({"gnss_r_I[3]": math.nan}, "input gnss_r_I = nan is invalid: must be a finite number"),
    ({"tach_w_wheel[4]": math.nan}, "input tach_w_wheel = nan is invalid: must be a finite number"),
    ({"mode_request": 7}, "input mode_request = 7 is invalid: must be -1 (automatic) or a mode 0 .. 3"),
    ({"gnss_r_I": (2e9, 0.0, 0.0)},
     "input gnss_r_I = (2e+09, 0, 0) is invalid: must be a position within 1e+09 m of the Earth's centre"),
    ({"gnss_v_I": (0.0, 3e4, 0.0)}, "input gnss_v_I = (0, 30000, 0) is invalid: must be a velocity below 20000 m/s"),
    ({"gnss_v_I": (7000.0, 0.0, 0.0)}, "input gnss_v_I = (7000, 0, 0) is invalid: must be a velocity not "
     "parallel to gnss_r_I (the orbit frame needs the orbit normal r x v)"),
]


@pytest.mark.parametrize("inputs, text", BAD_INPUTS, ids=[b[1][:40] for b in BAD_INPUTS])
def test_invalid_input_is_an_error_naming_it(inputs, text):
    fsw = FswCore()
    fsw.step(0.1)
    fsw.put(inputs)
    with pytest.raises(CoreError) as err:
        fsw.step(0.1)
    assert err.value.message == f"core: {text}"
    # the instance refuses further steps; a new one works
    with pytest.raises(CoreError):
        fsw.step(0.1)
    again = FswCore()
    again.step(0.1)
    assert again.get("mode") == 0


def test_invalid_gnss_fix_at_initialisation():
    message = _init_error(inputs={"gnss_v_I": (0.0, 3e4, 0.0)})
    assert message == "core: input gnss_v_I = (0, 30000, 0) is invalid: must be a velocity below 20000 m/s"


def test_a_zero_star_tracker_quaternion_is_refused_when_the_filter_would_use_it():
    """Valid and all zero, the star-tracker quaternion cannot be normalised for the MEKF."""
    fsw = FswCore({"mode_initial": 2}, inputs={"st_valid": True, "st_q_BI": (0.0, 0.0, 0.0, 0.0)})
    world = World()
    fsw.put(world.sensors(0.0, world.q_OI(0.0), world.w_OI_O()))
    fsw.step(0.1)                 # the MEKF starts from TRIAD at this cycle: no update yet
    with pytest.raises(CoreError) as err:
        fsw.step(0.1)
    assert err.value.message == ("core: input st_q_BI = (0, 0, 0, 0) is invalid: must be a non-zero quaternion "
                                 "while st_valid is true")


def test_a_step_of_too_many_cycles_is_an_error():
    fsw = FswCore()
    with pytest.raises(CoreError) as err:
        fsw.step(1e300)
    assert err.value.message == ("core: communication step size 1e+300 s must be at most 100000 x fsw_period = "
                                 "0.1 s (cycles one doStep may run)")
    fsw = FswCore()
    fsw.step(100000 * 0.1)        # the limit itself is allowed


def test_leaving_the_field_models_range_is_named():
    """A run that crosses the onboard field model's end (2035.0) stops with an error naming
    epoch_utc and the date, not an internal error: at 30 s the date is 2035.0 exactly (inside),
    the next evaluation (ref_model_period 1 s) is outside."""
    fsw = FswCore({"epoch_utc": "2034-12-31T23:59:30Z", "mode_initial": 1})
    with pytest.raises(CoreError) as err:
        for _ in range(1000):
            fsw.step(0.1)
    assert err.value.message == ("core: onboard geomagnetic field at epoch_utc + 31.0 s: date 2035.000 outside "
                                 "the IGRF-14 range 1900 .. 2035")
    assert fsw.time == pytest.approx(31.0)


# ---------------------------------------------------------------- against truth
@pytest.mark.parametrize("method, primary, target", [(0, 0, 0), (0, 1, 0), (1, 0, 0), (0, 0, 2)])
def test_estimate_and_error_outputs_against_truth(method, primary, target):
    """Ideal inputs, body fixed at q_BO: q_BI_est matches the truth q_BI to the IGRF-8/13
    difference (measured 0.056-0.063 deg), and att_err_euler123 is the 1-2-3 Euler set of the
    truth attitude w.r.t. the target frame (orbit frame, or LVLH = orbit frame relabelled:
    x_L = y_O, y_L = -z_O, z_L = -x_O)."""
    world = World()
    q_BO = quat_from_euler123((0.3, -0.2, 0.1))
    params = {"mode_initial": 1, "attitude_method": method, "triad_primary": primary,
              "target_frame": target, "acq_persistence": 1e4}
    C_LO = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
    C_BT = dcm(q_BO) if target == 0 else dcm(q_BO) @ C_LO.T
    expect = euler123(C_BT)
    fsw = FswCore(params)
    for k in range(50):
        t = 0.1 * k
        q_BI = qmul(q_BO, world.q_OI(t))
        fsw.put(world.sensors(t, q_BI, dcm(q_BO) @ world.w_OI_O()))
        fsw.step(0.1)
    q_est, err = fsw.vec("q_BI_est"), fsw.vec("att_err_euler123")
    assert fsw.get("sun_valid") and not fsw.get("eclipse")
    assert math.degrees(rotation_angle(qmul(q_est, qconj(q_BI)))) < 0.1
    assert np.abs(np.array(err) - expect).max() < math.radians(0.1)


def test_onboard_orbit_through_gnss_outage_matches_solve_ivp():
    """The last fix propagated on board (RK4, J2, steps of fsw_period: fsw_propagate_orbit)
    against scipy DOP853 of the same equation written here: r'' = -mu r/|r|^3 + J2 term
    (Vallado eq. 8-36). 600 s of outage in 6000 cycles, as the model runs it; 1e-5 m and
    1e-8 m/s (measured 2.3e-7 m, 8e-10 m/s: RK4's error at 0.1 s)."""
    from scipy.integrate import solve_ivp

    world = World()
    r0, v0 = world.rv(0.0)
    r, v = darr(r0), darr(v0)
    step = fn("fsw_propagate_orbit", ctypes.c_int64, D, D, ctypes.c_double, ctypes.c_double, ctypes.c_int)
    for _ in range(6000):
        assert step(r, v, 0.1, 0.1, 1) == 1
    # the number of RK4 steps: ceil(dt / P - 1e-9), none for a zero interval
    assert step(darr(r0), darr(v0), 0.0, 0.1, 1) == 0 and step(darr(r0), darr(v0), 0.25, 0.1, 1) == 3
    mu, re, j2 = 3.986004418e14, 6378137.0, 1.0826261738522e-3

    def f(_, y):
        p = y[:3]
        rn = np.linalg.norm(p)
        zr2 = (p[2] / rn) ** 2
        k = 1.5 * j2 * mu * re ** 2 / rn ** 5
        a = -mu * p / rn ** 3 + k * np.array([p[0] * (5 * zr2 - 1), p[1] * (5 * zr2 - 1), p[2] * (5 * zr2 - 3)])
        return np.concatenate([y[3:], a])

    sol = solve_ivp(f, (0.0, 600.0), np.concatenate([r0, v0]), method="DOP853", rtol=1e-12, atol=1e-6)
    assert np.linalg.norm(np.array(r[:]) - sol.y[:3, -1]) < 1e-5
    assert np.linalg.norm(np.array(v[:]) - sol.y[3:, -1]) < 1e-8


def test_gnss_outage_keeps_the_estimate_in_nominal():
    """A 600 s outage (no fix, the position input zeroed as the sensors hold it) in NOMINAL:
    the propagated orbit keeps the orbit frame, the attitude error output stays that of the
    truth within 0.1 deg."""
    world = World()
    q_BO = quat_from_euler123((0.01, -0.02, 0.015))
    # prescribed attitude, tachometers at 0; no bias calibration: a body fixed in the orbit frame
    # leaves part of it unobserved
    fsw = FswCore({"mode_initial": 2, "fdir_wheels": False, "mag_cal_on": False})
    for k in range(6100):
        t = 0.1 * k
        u = world.sensors(t, qmul(q_BO, world.q_OI(t)), dcm(q_BO) @ world.w_OI_O())
        if k >= 100:
            u.update(gnss_valid=False, gnss_r_I=(0.0, 0.0, 0.0), gnss_v_I=(0.0, 0.0, 0.0))
        fsw.put(u)
        fsw.step(0.1)
    assert fsw.get("mode") == 2
    assert np.abs(np.array(fsw.vec("att_err_euler123")) - euler123(dcm(q_BO))).max() < math.radians(0.1)


def test_defaults_are_the_interface_tables():
    """The core starts from the interface's start values (the CONASAT set)."""
    fsw = FswCore()
    for name, value in defaults("parameter").items():
        if name != "epoch_utc":
            got = fsw.get(name)
            assert np.array_equal(np.array(got, float), np.array(value, float)), name


def test_two_axis_without_coils_needs_the_planner():
    """TWO_AXIS forced by telecommand without magnetorquers and with a J_B that is not diagonal
    has no slew planner: an error naming why, on its first cycle with an attitude."""
    J = ((0.0547, 1e-4, 0.0), (1e-4, 0.0519, 0.0), (0.0, 0.0, 0.0574))
    fsw = FswCore({"mode_initial": 3, "mtq_dipole_max": (0.0, 0.0, 0.0), "J_B": J}, {"mode_request": 3})
    world = World()
    fsw.put(world.sensors(0.0, world.q_OI(0.0), world.w_OI_O()))
    with pytest.raises(CoreError) as err:
        fsw.step(0.1)
    assert err.value.message == ("core: TWO_AXIS at t = 0.0 s: without magnetorquers it needs the x-y slew "
                                 "planner, which needs a diagonal J_B and n_wheels >= 2")
