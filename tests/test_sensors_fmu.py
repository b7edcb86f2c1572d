"""The Sensors FMU as a component: fmpy validation, bad parameters and inputs give an FMI
error with a message naming the variable, its value and the valid range, instances share
no state, the FMU state can be saved and restored."""
from __future__ import annotations

import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmu_harness import fmu_path
from test_sensors_support import SensorsFmu, init_failure

OUTS = ("gyro_w_B", "mag_B_B", "css_I", "gnss_r_I", "gnss_v_I", "gnss_valid", "tach_w_wheel",
        "st_q_BI", "st_valid")


def test_fmpy_validate_reports_no_problems():
    assert validate_fmu(str(fmu_path("Sensors"))) == []


def assert_names(messages, *parts):
    text = "\n".join(messages)
    for p in parts:
        assert p in text, f"{p!r} not in the log:\n{text}"


BAD_PARAMS = [
    ({"gyro_noise_deg_h": -1.0}, "gyro_noise_deg_h", "-1", ">= 0"),
    ({"mag_noise_nT": -5.0}, "mag_noise_nT", "-5", ">= 0"),
    ({"css_noise": -0.01}, "css_noise", "-0.01", ">= 0"),
    ({"gnss_pos_noise": -10.0}, "gnss_pos_noise", "-10", ">= 0"),
    ({"gnss_vel_noise": -0.1}, "gnss_vel_noise", "-0.1", ">= 0"),
    ({"tach_noise": -0.1}, "tach_noise", "-0.1", ">= 0"),
    ({"st_noise_about_arcsec": -1.0}, "st_noise_about_arcsec", "-1", ">= 0"),
    ({"gyro_arw": -1e-4}, "gyro_arw", "-0.0001", ">= 0"),
    ({"gyro_rrw": -1e-6}, "gyro_rrw", "-1e-06", ">= 0"),
    ({"gyro_period": 0.0}, "gyro_period", "= 0 ", "> 0"),
    ({"mag_period": -0.1}, "mag_period", "-0.1", "> 0"),
    ({"css_period": 0.0}, "css_period", "= 0 ", "> 0"),
    ({"gnss_period": -1.0}, "gnss_period", "-1", "> 0"),
    ({"tach_period": 0.0}, "tach_period", "= 0 ", "> 0"),
    ({"st_period": 0.0}, "st_period", "= 0 ", "> 0"),
    ({"gyro_range": 0.0}, "gyro_range", "= 0 ", "> 0"),
    ({"gyro_quantum": -1e-3}, "gyro_quantum", "-0.001", ">= 0"),
    ({"mag_quantum": -1e-9}, "mag_quantum", "-1e-09", ">= 0"),
    ({"tach_quantum": -1.0}, "tach_quantum", "-1", ">= 0"),
    ({"gyro_fault_noise_factor": -2.0}, "gyro_fault_noise_factor", "-2", ">= 0"),
    ({"gyro_scale_factor[2]": -1.0}, "gyro_scale_factor[2]", "-1", "> -1"),
    ({"mag_misalignment[3]": 4.0}, "mag_misalignment", "(0, 0, 4)", "norm <= pi"),
    ({"css_normals_B[2,1]": -1.00001}, "css_normals_B[2,:]", "(-1.00001, 0, 0)", "unit vector"),
    ({"css_normals_B[5,1]": 0.01}, "css_normals_B[5,:]", "(0.01, 0, 1)", "unit vector"),
    ({"css_fov_deg": 0.0}, "css_fov_deg", "= 0 ", "(0, 180] deg"),
    ({"css_fov_deg": 180.5}, "css_fov_deg", "180.5", "(0, 180] deg"),
    ({"css_fov_deg": -10.0}, "css_fov_deg", "-10", "(0, 180] deg"),
    ({"st_boresight_B[3]": 0.9}, "st_boresight_B", "(0, 0, 0.9)", "unit vector"),
    ({"seed": -1}, "seed", "-1", "0 to 2147483647"),
]


@pytest.mark.parametrize("params, name, value, valid", BAD_PARAMS, ids=[b[1] for b in BAD_PARAMS])
def test_invalid_parameter_is_an_error_naming_it(params, name, value, valid):
    err, messages = init_failure(params)
    assert err.status == 3  # fmi2Error
    assert_names(messages, f"parameter {name} = {value.strip(' =')}", valid)


@pytest.mark.parametrize("params", [{"gyro_noise_deg_h": math.nan}, {"mag_bias_nT[1]": math.inf}])
def test_non_finite_parameter_is_an_error(params):
    err, messages = init_failure(params)
    assert err.status == 3  # fmi2Error
    name = next(iter(params)).split("[")[0]
    assert_names(messages, f"parameter {name} =", "finite numbers")


BAD_INPUTS = [
    ({"w_BI_B[2]": math.nan}, "input w_BI_B = nan", "a finite number"),
    ({"B_B[1]": math.inf}, "input B_B = inf", "a finite number"),
    ({"w_wheel[4]": -math.inf}, "input w_wheel = -inf", "a finite number"),
    ({"r_I[3]": math.nan}, "input r_I = nan", "a finite number"),
    ({"gyro_fault": 5}, "input gyro_fault = 5", "0 (nominal), 1 (stuck), 2 (zero output), 3 (bias jump) or 4"),
    ({"mag_fault": -1}, "input mag_fault = -1", "0 (nominal)"),
    ({"css_fault": 7}, "input css_fault = 7", "4 (noise increase)"),
    ({"gnss_fault": 99}, "input gnss_fault = 99", "3 (bias jump)"),
    ({"tach_fault": 5}, "input tach_fault = 5", "1 (stuck)"),
    ({"st_fault": 6}, "input st_fault = 6", "2 (zero output)"),
    ({"sun_B[1]": 0.5}, "input sun_B = (0.5, 0, 0)", "a unit vector"),
    ({"illumination": 1.5}, "input illumination = 1.5", "in [0, 1]"),
    ({"illumination": -0.1}, "input illumination = -0.1", "in [0, 1]"),
]


@pytest.mark.parametrize("inputs, text, valid", BAD_INPUTS, ids=[b[1] for b in BAD_INPUTS])
def test_bad_input_in_a_step_is_an_error_naming_it(inputs, text, valid):
    with SensorsFmu() as fmu:
        fmu.step(0.1)
        fmu.set(inputs)
        with pytest.raises(FMICallException) as err:
            fmu.step(0.1)
        assert err.value.status == 3  # fmi2Error
        assert_names(fmu.messages, text, valid)


def test_bad_input_at_initialisation_is_an_error():
    err, messages = init_failure(inputs={"gyro_fault": 9})
    assert err.status == 3  # fmi2Error
    assert_names(messages, "input gyro_fault = 9", "0 (nominal)")


def test_non_unit_quaternion_checked_only_when_the_star_tracker_is_fitted():
    with SensorsFmu() as fmu:  # st_on false: q_BI unused
        fmu.set({"q_BI[4]": 0.5})
        fmu.step(0.1)
    with SensorsFmu({"st_on": True}) as fmu:
        fmu.set({"q_BI[4]": 0.5})
        with pytest.raises(FMICallException) as err:
            fmu.step(0.1)
        assert err.value.status == 3  # fmi2Error
        assert_names(fmu.messages, "input q_BI = (0, 0, 0, 0.5)", "a unit quaternion")


def record(fmu, n, inputs=None):
    rows = []
    for j in range(n):
        if inputs:
            fmu.put(**inputs(j))
        fmu.step(0.1)
        rows.append(fmu.read(*OUTS))
    return rows


def wobble(j):
    return {"w_BI_B": (0.01 * j, 0.0, -0.02), "B_B": (2e-5, 1e-5 * math.sin(j), 0.0)}


def test_two_instances_share_no_state():
    """Interleaved with a second instance (other seed, faults, other inputs), an instance
    gives exactly what it gives alone."""
    with SensorsFmu({"seed": 11, "st_on": True}, instance_name="alone") as fmu:
        alone = record(fmu, 30, wobble)
    a = SensorsFmu({"seed": 11, "st_on": True}, instance_name="a")
    b = SensorsFmu({"seed": 12, "gyro_noise_deg_h": 500.0}, instance_name="b")
    try:
        rows = []
        for j in range(30):
            b.put(gyro_fault=j % 5, w_BI_B=(1.0, 2.0, 3.0), gnss_outage=True)
            b.step(0.1)
            a.put(**wobble(j))
            a.step(0.1)
            rows.append(a.read(*OUTS))
        assert rows == alone
        assert b.read("gyro_w_B") != a.read("gyro_w_B")
    finally:
        a.close()
        b.close()


def test_fmu_state_get_and_set_replays_exactly():
    with SensorsFmu({"seed": 5, "gyro_rrw": 1e-5, "st_on": True}) as fmu:
        record(fmu, 7, wobble)
        state = fmu.slave.getFMUstate()
        t = fmu.time
        first = record(fmu, 20, wobble)
        fmu.slave.setFMUstate(state)
        fmu.time = t
        assert record(fmu, 20, wobble) == first
        fmu.slave.freeFMUstate(state)
