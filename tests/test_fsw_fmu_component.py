"""The AdcsFsw FMU as a component: fmpy validation, determinism, the cycle/communication-step
semantics, invalid parameters and inputs give an FMI error whose log names the variable, its
value and the valid range, and the host survives."""
from __future__ import annotations

import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmu_harness import fmu_path
from fmus.common import rotation as rot
from test_fsw_fmu_support import FswFmu, World, init_failure

OUTS = ("tau_w_cmd", "m_cmd_B", "q_BI_est", "w_BI_B_est", "gyro_bias_est", "att_err_euler123",
        "P_att_diag", "P_bias_diag", "sun_B_est")


def assert_names(messages, *parts):
    text = "\n".join(messages)
    for p in parts:
        assert p in text, f"{p!r} not in the log:\n{text}"


def test_fmpy_validate_reports_no_problems():
    assert validate_fmu(str(fmu_path("AdcsFsw"))) == []


def _scenario(params, t_end, h, q_BO=None):
    """Prescribed ideal inputs for a body fixed in the orbit frame at q_BO; all outputs."""
    world = World()
    q_BO = q_BO or rot.quat_from_euler(123, (0.3, -0.2, 0.1))
    w_OI_O = (0.0, 0.0, rot.norm(rot.cross(*world.rv(0.0))) / rot.norm(world.rv(0.0)[0]) ** 2)
    rows = []
    with FswFmu(params) as fsw:
        for k in range(round(t_end / h)):
            t = k * h
            q_BI = rot.qmul(q_BO, world.q_OI(t))
            fsw.put(world.sensors(t, q_BI, rot.rotate(q_BO, w_OI_O)))
            fsw.step(h)
            rows.append(tuple(fsw.vec(n) for n in OUTS) + (fsw.get("mode"), fsw.get("filter_converged")))
    return rows


def test_two_runs_are_bit_identical():
    params = {"mode_initial": 1, "acq_persistence": 20.0}
    a = _scenario(params, 60.0, 0.5)
    b = _scenario(params, 60.0, 0.5)
    assert a == b
    assert {r[-2] for r in a} == {1, 2}          # both modes exercised


def _bdot_inputs():
    """Eclipse (no sun): ACQUISITION runs B-dot on the measured field change."""
    world = World()
    q_BI = rot.qmul(rot.quat_from_euler(123, (0.5, 0.2, -0.3)), world.q_OI(0.0))
    ins = world.sensors(0.0, q_BI, (0.01, -0.02, 0.005))
    ins["css_I"] = (0.0,) * 6
    B_I = world.env(0.0)[2]
    return ins, lambda t: rot.rotate(rot.qmul(rot.quat_from_axis_angle((0.0, 0.0, 1.0), 0.05 * t), q_BI), B_I)


def test_commands_held_between_cycles():
    """fsw_period 0.5, h = 0.1: cycles at 0, 0.5, 1.0, ...; the dipole changes only there,
    and each value is the B-dot of the field inputs at that cycle and the one before."""
    ins, field = _bdot_inputs()
    with FswFmu({"mode_initial": 1, "fsw_period": 0.5}, inputs=ins) as fsw:
        seq = []
        for k in range(20):
            fsw.put({"mag_B_B": field(0.1 * k)})
            fsw.step(0.1)
            seq.append(fsw.vec("m_cmd_B"))
    for k in range(20):
        assert seq[k] == seq[5 * (k // 5)]
    assert seq[0] == (0.0, 0.0, 0.0)                  # no previous field at the first cycle
    for j in (5, 10, 15):
        b, b_prev = field(0.1 * j), field(0.1 * (j - 5))
        nb = rot.norm(b)
        m = tuple(-5.0 * (b[i] - b_prev[i]) / 0.5 / nb for i in range(3))   # eqs. 31-32
        # mag_clip 1 (default): each axis clipped to +-0.07 A.m2 on its own
        assert seq[j] == pytest.approx(tuple(max(-0.07, min(0.07, x)) for x in m), rel=1e-12)


def test_one_long_step_equals_many_short_ones():
    """h = 1.0 runs the ten cycles at t, t + 0.1, ..., t + 0.9 with the inputs held: the same
    outputs, bit for bit, as ten steps of 0.1 with the same inputs."""
    ins, field = _bdot_inputs()
    ins["css_I"] = World().sensors(0.0, rot.IDENTITY_Q, (0, 0, 0))["css_I"]   # sunlit: PD + FD rate
    res = []
    for h in (1.0, 0.1):
        with FswFmu({"mode_initial": 1}, inputs=ins) as fsw:
            out = []
            for k in range(5):
                fsw.put({"mag_B_B": field(float(k))})
                for _ in range(round(1.0 / h)):
                    fsw.step(h)
                out.append(tuple(fsw.vec(n) for n in OUTS))
            res.append(out)
    assert res[0] == res[1]


def test_standby_outputs_no_commands_then_acquisition_at_separation_delay():
    world = World()
    ins = world.sensors(0.0, world.q_OI(0.0), (0.05, 0.02, -0.03))
    with FswFmu({"separation_delay": 2.0}, inputs=ins) as fsw:
        modes = []
        for k in range(30):
            fsw.put({"mag_B_B": rot.rotate(rot.quat_from_axis_angle((0, 0, 1.0), 0.01 * k), ins["mag_B_B"])})
            fsw.step(0.1)
            modes.append(fsw.get("mode"))
            if modes[-1] == 0:
                assert fsw.vec("tau_w_cmd") == (0.0,) * 4 and fsw.vec("m_cmd_B") == (0.0,) * 3
    assert modes.index(1) == 20                      # the cycle at t = 2.0 s


BAD_PARAMS = [
    ({"epoch_utc": "9999-12-31T23:59:59.999Z"}, "epoch_utc", "'9999-12-31T23:59:59.999Z'",
     "a date within the onboard field model's range 1900 to 2035"),
    ({"fsw_period": 0.0}, "fsw_period", "0", "1e-6 s <= fsw_period <= 10 s"),
    ({"fsw_period": 5e-324}, "fsw_period", "4.94065646e-324", "1e-6 s <= fsw_period <= 10 s"),
    ({"fsw_period": -0.1}, "fsw_period", "-0.1", "1e-6 s <= fsw_period <= 10 s"),
    ({"bdot_gain": -5.0}, "bdot_gain", "-5", ">= 0"),
    ({"mag_kp": -1e-3}, "mag_kp", "-0.001", ">= 0"),
    ({"pid_kp": -0.006}, "pid_kp", "-0.006", ">= 0"),
    ({"pid_kd": -0.08}, "pid_kd", "-0.08", ">= 0"),
    ({"pid_ki": -4e-5}, "pid_ki", "-4e-05", ">= 0"),
    ({"dump_gain": -1.0}, "dump_gain", "-1", ">= 0"),
    ({"attitude_method": 2}, "attitude_method", "2", "0 (TRIAD) or 1 (QUEST)"),
    ({"triad_primary": 5}, "triad_primary", "5", "0 (sun) or 1 (magnetic field)"),
    ({"mode_initial": 4}, "mode_initial", "4", "0 .. 3"),
    ({"mode_initial": -1}, "mode_initial", "-1", "0 .. 3"),
    ({"epoch_utc": "2026-13-01T00:00:00Z"}, "epoch_utc", "'2026-13-01T00:00:00Z'", "ISO 8601 UTC"),
    ({"epoch_utc": "yesterday"}, "epoch_utc", "'yesterday'", "ISO 8601 UTC"),
    ({"target_frame": 1}, "target_frame", "1", "0 (orbit frame) or 2 (LVLH)"),
    ({"field_model": 3}, "field_model", "3", "0 (IGRF) or 1 (tilted dipole)"),
    ({"igrf_degree": 0}, "igrf_degree", "0", "1 .. 13"),
    ({"n_wheels": 5}, "n_wheels", "5", "0 .. 4"),
    ({"wheel_torque_max[2]": 0.0}, "wheel_torque_max", "(0.000625, 0, 0.000625, 0.000625)", "positive"),
    ({"mtq_dipole_max[3]": -0.07}, "mtq_dipole_max", "(0.07, 0.07, -0.07)", "positive"),
    ({"J_B[1,2]": 0.01}, "J_B", "((0.0547, 0.01, 0)", "symmetric positive-definite"),
    ({"J_B[2,2]": -0.05}, "J_B", "((0.0547, 0, 0), (0, -0.05, 0), (0, 0, 0.0574))", "symmetric positive-definite"),
    ({"dump_threshold": 1.5}, "dump_threshold", "1.5", "0 < x <= 1"),
    ({"mag_projection": 2}, "mag_projection", "2", "0 (B x u / |B|^2) or 1"),
    ({"mag_deadzone_deg": -1.0}, "mag_deadzone_deg", "-1", "0 <= x < 180 deg"),
    ({"acq_rate_threshold_rpm": 0.0}, "acq_rate_threshold_rpm", "0", "> 0 rpm"),
    ({"safe_persistence": -1.0}, "safe_persistence", "-1", "0 to 1e9 s"),
    ({"mtq_dipole_max[2]": 0.0}, "mtq_dipole_max", "(0.07, 0, 0.07)", "three positive values, or three zeros"),
    ({"mag_clip": 2}, "mag_clip", "2", "0 (scale the dipole) or 1 (clip each axis)"),
    ({"mag_ki_dipole": -1e-4}, "mag_ki_dipole", "-0.0001", ">= 0"),
    ({"acq_bdot_rate_rpm": -1.0}, "acq_bdot_rate_rpm", "-1", ">= 0 rpm"),
    ({"two_axis_safe_error_deg": 0.0}, "two_axis_safe_error_deg", "0", "0 < x <= 180 deg"),
    ({"two_axis_safe_persistence": -1.0}, "two_axis_safe_persistence", "-1", "0 to 1e9 s"),
    ({"mekf_R": 0.0}, "mekf_R", "0", "> 0"),
    ({"css_normals_B[1,1]": 0.5}, "css_normals_B", "((0.5, 0, 0)", "six unit vectors"),
]


@pytest.mark.parametrize("params, name, value, valid", BAD_PARAMS,
                         ids=[f"{b[1]}={list(b[0].values())[0]}" for b in BAD_PARAMS])
def test_invalid_parameter_is_an_error_naming_it(params, name, value, valid):
    err, messages = init_failure(params)
    assert err.status == 3  # fmi2Error
    assert_names(messages, f"parameter {name} = {value}", valid)


@pytest.mark.parametrize("params", [{"pid_kp": math.nan}, {"J_B[3,3]": math.inf}])
def test_non_finite_parameter_is_an_error(params):
    err, messages = init_failure(params)
    assert err.status == 3  # fmi2Error
    assert_names(messages, f"parameter {next(iter(params)).split('[')[0]} =", "finite numbers")


BAD_INPUTS = [
    ({"gyro_w_B[2]": math.nan}, "input gyro_w_B = nan", "a finite number"),
    ({"mag_B_B[1]": math.inf}, "input mag_B_B = inf", "a finite number"),
    ({"css_I[6]": -math.inf}, "input css_I = -inf", "a finite number"),
    ({"gnss_r_I[3]": math.nan}, "input gnss_r_I = nan", "a finite number"),
    ({"tach_w_wheel[4]": math.nan}, "input tach_w_wheel = nan", "a finite number"),
    ({"mode_request": 7}, "input mode_request = 7", "-1 (automatic) or a mode 0 .. 3"),
]


@pytest.mark.parametrize("inputs, text, valid", BAD_INPUTS, ids=[b[1] for b in BAD_INPUTS])
def test_invalid_input_is_an_error_naming_it(inputs, text, valid):
    fsw = FswFmu()
    try:
        fsw.step(0.1)
        fsw.set(inputs)
        with pytest.raises(FMICallException) as exc:
            fsw.step(0.1)
        assert exc.value.status == 3  # fmi2Error
        assert_names(fsw.messages, text, valid)
    finally:
        fsw.close()
    # the host is alive and a new instance works
    with FswFmu() as again:
        again.step(0.1)
        assert again.get("mode") == 0


@pytest.mark.parametrize("method, primary, target", [(0, 0, 0), (0, 1, 0), (1, 0, 0), (0, 0, 2)])
def test_estimate_and_error_outputs_against_truth(method, primary, target):
    """Ideal inputs, body fixed at q_BO: q_BI_est matches the truth q_BI to the IGRF-8/13
    difference, and att_err_euler123 is the 1-2-3 Euler set of the truth attitude w.r.t. the
    target frame (orbit frame, or LVLH = orbit frame relabelled: x_L = y_O, y_L = -z_O,
    z_L = -x_O)."""
    world = World()
    q_BO = rot.quat_from_euler(123, (0.3, -0.2, 0.1))
    params = {"mode_initial": 1, "attitude_method": method, "triad_primary": primary,
              "target_frame": target, "acq_persistence": 1e4}
    C_LO = ((0.0, 1.0, 0.0), (0.0, 0.0, -1.0), (-1.0, 0.0, 0.0))
    C_BT = rot.dcm(q_BO) if target == 0 else rot.mm(rot.dcm(q_BO), rot.transpose(C_LO))
    expect = rot.euler_from_dcm(123, C_BT)
    with FswFmu(params) as fsw:
        w_OI_O = (0.0, 0.0, rot.norm(rot.cross(*world.rv(0.0))) / rot.norm(world.rv(0.0)[0]) ** 2)
        for k in range(50):
            t = 0.1 * k
            q_BI = rot.qmul(q_BO, world.q_OI(t))
            fsw.put(world.sensors(t, q_BI, rot.rotate(q_BO, w_OI_O)))
            fsw.step(0.1)
        q_est = fsw.vec("q_BI_est")
        err = fsw.vec("att_err_euler123")
        assert fsw.get("sun_valid") and not fsw.get("eclipse")
    assert math.degrees(rot.rotation_angle(rot.qmul(q_est, rot.qconj(q_BI)))) < 0.1   # measured 0.056-0.063
    assert max(abs(a - b) for a, b in zip(err, expect)) < math.radians(0.1)


def test_onboard_orbit_through_gnss_outage_matches_solve_ivp():
    """The last fix propagated on board (RK4, J2) against scipy DOP853 of the same equation,
    written here: r'' = -mu r/|r|^3 + J2 term (Vallado eq. 8-36). 600 s of outage."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from fmus.adcs_fsw.interface import ADCS_FSW
    from fmus.adcs_fsw.model import FswModel
    from fmus.common import orbit

    world = World()
    params = {v.name: v.start for v in ADCS_FSW.of("parameter")}
    ins = {v.name: v.start for v in ADCS_FSW.of("input")}
    r0, v0 = world.rv(0.0)
    ins.update(gnss_r_I=r0, gnss_v_I=v0)
    model = FswModel(params, 0.0, ins)
    model.step(0.0, 0.1, ins)
    outage = dict(ins, gnss_valid=False, gnss_r_I=(0.0, 0.0, 0.0))
    for k in range(1, 6001):
        model.step(0.1 * k, 0.1, outage)
    mu, re, j2 = orbit.MU_EARTH, orbit.R_EARTH, orbit.J2

    def f(_, y):
        r = y[:3]
        rn = np.linalg.norm(r)
        zr2 = (r[2] / rn) ** 2
        k = 1.5 * j2 * mu * re ** 2 / rn ** 5
        a = -mu * r / rn ** 3 + k * np.array([r[0] * (5 * zr2 - 1), r[1] * (5 * zr2 - 1), r[2] * (5 * zr2 - 3)])
        return np.concatenate([y[3:], a])

    sol = solve_ivp(f, (0.0, 600.0), np.array(r0 + v0), method="DOP853", rtol=1e-12, atol=1e-6)
    # the last cycle ran at t = 600.0
    assert np.linalg.norm(np.array(model.r) - sol.y[:3, -1]) < 1e-5       # m, measured 2.3e-7
    assert np.linalg.norm(np.array(model.v) - sol.y[3:, -1]) < 1e-8       # m/s, measured 8e-10


def test_leaving_the_field_models_range_is_named():
    """A run that crosses the onboard field model's end (2035.0) stops with an error naming
    epoch_utc, not an internal error."""
    from fmus.adcs_fsw.interface import ADCS_FSW
    from fmus.adcs_fsw.model import FswModel
    from fmus.common.interface import FmuError
    params = {v.name: v.start for v in ADCS_FSW.of("parameter")}
    params["epoch_utc"] = "2034-12-31T23:59:30Z"
    inputs = {v.name: v.start for v in ADCS_FSW.of("input")}
    model = FswModel(params, 0.0, inputs)
    with pytest.raises(FmuError, match="epoch_utc"):
        for k in range(1000):
            model.step(0.1 * k, 0.1, inputs)
