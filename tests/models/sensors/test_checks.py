"""The Sensors core's checks: a bad parameter fails initialisation, a bad input fails the
initialisation or the step, each with its whole message (the variable, its value as the
interface table groups it, the valid range) as the reference worded it; a step spanning too
many samples is refused."""
from __future__ import annotations

import math

import pytest

from fmus.core import CoreError
from support.sensors import DEG_H, SensorsCore, init_failure

UNIT = "a unit vector (| |n| - 1 | <= 1e-06)"
FAULTS = "0 (nominal), 1 (stuck), 2 (zero output), 3 (bias jump) or 4 (noise increase)"

BAD_PARAMS = [
    ({"gyro_noise_deg_h": -1.0}, "gyro_noise_deg_h = -1", ">= 0"),
    ({"mag_noise_nT": -5.0}, "mag_noise_nT = -5", ">= 0"),
    ({"css_noise": -0.01}, "css_noise = -0.01", ">= 0"),
    ({"gnss_pos_noise": -10.0}, "gnss_pos_noise = -10", ">= 0"),
    ({"gnss_vel_noise": -0.1}, "gnss_vel_noise = -0.1", ">= 0"),
    ({"tach_noise": -0.1}, "tach_noise = -0.1", ">= 0"),
    ({"st_noise_cross_arcsec": -2.0}, "st_noise_cross_arcsec = -2", ">= 0"),
    ({"st_noise_about_arcsec": -1.0}, "st_noise_about_arcsec = -1", ">= 0"),
    ({"gyro_arw": -1e-4}, "gyro_arw = -0.0001", ">= 0"),
    ({"gyro_rrw": -1e-6}, "gyro_rrw = -1e-06", ">= 0"),
    ({"gyro_period": 0.0}, "gyro_period = 0", "> 0"),
    ({"mag_period": -0.1}, "mag_period = -0.1", "> 0"),
    ({"css_period": 0.0}, "css_period = 0", "> 0"),
    ({"gnss_period": -1.0}, "gnss_period = -1", "> 0"),
    ({"tach_period": 0.0}, "tach_period = 0", "> 0"),
    ({"st_period": 0.0}, "st_period = 0", "> 0"),
    ({"gyro_range": 0.0}, "gyro_range = 0", "> 0"),
    ({"gyro_quantum": -1e-3}, "gyro_quantum = -0.001", ">= 0"),
    ({"mag_quantum": -1e-9}, "mag_quantum = -1e-09", ">= 0"),
    ({"tach_quantum": -1.0}, "tach_quantum = -1", ">= 0"),
    *[({f"{s}_fault_noise_factor": -2.0}, f"{s}_fault_noise_factor = -2", ">= 0")
      for s in ("gyro", "mag", "css", "gnss", "tach", "st")],
    ({"gyro_scale_factor[2]": -1.0}, "gyro_scale_factor[2] = -1", "> -1"),
    ({"mag_scale_factor[3]": -1.5}, "mag_scale_factor[3] = -1.5", "> -1"),
    ({"mag_misalignment[3]": 4.0}, "mag_misalignment = (0, 0, 4)", "a rotation vector of norm <= pi rad"),
    ({"gyro_misalignment": (2.0, 2.5, 0.0)}, "gyro_misalignment = (2, 2.5, 0)", "a rotation vector of norm <= pi rad"),
    ({"css_normals_B[2,1]": -1.00001}, "css_normals_B[2,:] = (-1.00001, 0, 0)", UNIT),
    ({"css_normals_B[5,1]": 0.01}, "css_normals_B[5,:] = (0.01, 0, 1)", UNIT),
    ({"css_fov_deg": 0.0}, "css_fov_deg = 0", "(0, 180] deg"),
    ({"css_fov_deg": 180.5}, "css_fov_deg = 180.5", "(0, 180] deg"),
    ({"css_fov_deg": -10.0}, "css_fov_deg = -10", "(0, 180] deg"),
    ({"st_boresight_B[3]": 0.9}, "st_boresight_B = (0, 0, 0.9)", UNIT),
    ({"seed": -1}, "seed = -1", "0 to 2147483647"),
    # several bad: the first checked is reported (seed, then the sensors in order)
    ({"gyro_noise_deg_h": -1.0, "mag_noise_nT": -5.0, "seed": -3}, "seed = -3", "0 to 2147483647"),
    ({"tach_noise": -1.0, "mag_quantum": -5.0}, "mag_quantum = -5", ">= 0"),
    # non-finite Reals: the wrapper's check, the variable's whole value
    ({"gyro_noise_deg_h": math.nan}, "gyro_noise_deg_h = nan", "finite numbers"),
    ({"mag_bias_nT[1]": math.inf}, "mag_bias_nT = (inf, -300, 200)", "finite numbers"),
]


@pytest.mark.parametrize("params, value, valid", BAD_PARAMS, ids=[b[1] for b in BAD_PARAMS])
def test_invalid_parameter_is_an_error_naming_it(params, value, valid):
    err = init_failure(params)
    assert err.status == 3  # ERROR
    assert err.message == f"sensors: parameter {value} is invalid: valid range is {valid}"


def test_the_star_tracker_parameters_are_checked_even_when_it_is_not_fitted():
    err = init_failure({"st_on": False, "st_boresight_B": (1.0, 1.0, 0.0)})
    assert err.message == f"sensors: parameter st_boresight_B = (1, 1, 0) is invalid: valid range is {UNIT}"


BAD_INPUTS = [
    ({"gyro_fault": 5}, "gyro_fault = 5", FAULTS),
    ({"mag_fault": -1}, "mag_fault = -1", FAULTS),
    ({"css_fault": 7}, "css_fault = 7", FAULTS),
    ({"gnss_fault": 99}, "gnss_fault = 99", FAULTS),
    ({"tach_fault": 5}, "tach_fault = 5", FAULTS),
    ({"st_fault": 6}, "st_fault = 6", FAULTS),  # checked even with the star tracker off
    ({"sun_B[1]": 0.5}, "sun_B = (0.5, 0, 0)", "a unit vector (| |s| - 1 | <= 1e-06)"),
    ({"sun_B": (0.6, 0.8, 1.45e-3)}, "sun_B = (0.6, 0.8, 0.00145)", "a unit vector (| |s| - 1 | <= 1e-06)"),
    ({"illumination": 1.5}, "illumination = 1.5", "in [0, 1]"),
    ({"illumination": -0.1}, "illumination = -0.1", "in [0, 1]"),
    # non-finite Reals: the wrapper's check, the offending scalar
    ({"w_BI_B[2]": math.nan}, "w_BI_B = nan", "a finite number"),
    ({"B_B[1]": math.inf}, "B_B = inf", "a finite number"),
    ({"w_wheel[4]": -math.inf}, "w_wheel = -inf", "a finite number"),
    ({"r_I[3]": math.nan}, "r_I = nan", "a finite number"),
]


@pytest.mark.parametrize("inputs, value, valid", BAD_INPUTS, ids=[b[1] for b in BAD_INPUTS])
def test_bad_input_in_a_step_is_an_error_naming_it(inputs, value, valid):
    s = SensorsCore()
    s.step(0.1)
    s.set(inputs)
    with pytest.raises(CoreError) as err:
        s.step(0.1)
    assert err.value.status == 3
    assert err.value.message == f"sensors: input {value} is invalid: must be {valid}"


@pytest.mark.parametrize("inputs, value, valid", BAD_INPUTS, ids=[b[1] for b in BAD_INPUTS])
def test_bad_input_at_initialisation_is_an_error(inputs, value, valid):
    err = init_failure(inputs=inputs)
    assert err.message == f"sensors: input {value} is invalid: must be {valid}"


def test_unit_checks_allow_their_tolerance():
    """| |s|^2 - 1 | <= 2e-6 (|s| within 1e-6 of 1) is accepted: 1.88e-6 and 1.92e-6 here, where
    2.10e-6 (above) and 2.08e-6 (below) are refused."""
    s = SensorsCore({"st_on": True}, {"sun_B": (0.6, 0.8, 1.37e-3), "q_BI": (0.0, 0.0, 0.6, 0.8 + 1.2e-6)})
    s.step(0.1)


def test_non_unit_quaternion_checked_only_when_the_star_tracker_is_fitted():
    s = SensorsCore()  # st_on false: q_BI unused
    s.set({"q_BI[4]": 0.5})
    s.step(0.1)
    for q, text in (((0.0, 0.0, 0.0, 0.5), "(0, 0, 0, 0.5)"), ((0.0, 0.0, 0.6, 0.8 + 1.3e-6), "(0, 0, 0.6, 0.8000013)")):
        s = SensorsCore({"st_on": True})
        s.set({"q_BI": q})
        with pytest.raises(CoreError) as err:
            s.step(0.1)
        assert err.value.message == (f"sensors: input q_BI = {text} is invalid: must be a unit quaternion "
                                     "(| |q| - 1 | <= 1e-06)")


@pytest.mark.parametrize("params, before, h, prefix", [
    ({}, 0.1, 1e300, "gyro"), ({"tach_period": 1e-300}, 0.0, 0.1, "tach"),
    ({"st_on": True, "st_period": 1e-8}, 0.1, 0.2, "st")])
def test_a_step_spanning_too_many_samples_is_refused(params, before, h, prefix):
    """At most 10^7 samples per step (the first step of the st case takes exactly 10^7): an
    absurd step or period is an error, not a hang."""
    s = SensorsCore(params)
    if before:
        s.step(before)
    period = params.get(f"{prefix}_period", 0.1)
    taken = math.ceil(before / period - 1e-6) if before else 0
    t_end = before + h
    span = t_end / period - 1e-6 - taken
    with pytest.raises(CoreError) as err:
        s.step(h)
    assert err.value.message == (f"sensors: communication step size must be at most 10000000 x {prefix}_period = "
                                 f"{period!r} s: the step ending at t = {t_end!r} s spans {span:.3g} samples")


def test_a_step_of_almost_the_most_samples_runs():
    """9 x 10^6 gyro samples in one step: only the last is measured (the true rate + bias)."""
    s = SensorsCore({"gyro_period": 1e-7, "gyro_noise_deg_h": 0.0}, {"w_BI_B": (0.1, 0.0, 0.0)})
    s.step(0.9)
    b = 50.0 * DEG_H
    assert s.read("gyro_w_B")["gyro_w_B"] == [0.1 + b, b, b]
