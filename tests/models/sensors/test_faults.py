"""Fault injection of the Sensors core: each `*_fault` code on each sensor, against a
nominal twin with the same seed (same noise rows), before, during and after the fault.
Codes: 1 stuck at the last value, 2 zero output, 3 bias jump (+ *_fault_bias), 4 noise
increase (sigma x *_fault_noise_factor)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from support.sensors import DEG_H, SensorsCore

PARAMS = {"seed": 17, "st_on": True, "gnss_period": 0.1, "st_period": 0.1,
          "gyro_fault_bias": (0.01, -0.02, 0.03), "mag_fault_bias": (5e-6, -1e-6, 2e-6)}
SENSOR_OUT = {"gyro": ["gyro_w_B"], "mag": ["mag_B_B"], "css": ["css_I"],
              "gnss": ["gnss_r_I", "gnss_v_I"], "tach": ["tach_w_wheel"], "st": ["st_q_BI"]}
ALL_OUTS = [o for outs in SENSOR_OUT.values() for o in outs] + ["gnss_valid", "st_valid"]
ON, OFF = 10, 20  # the fault acts on samples ON..OFF-1


def truth(j: int) -> dict:
    t = 0.1 * j
    s = np.array([0.6, -0.5 + 0.01 * j, 0.4])
    return {"w_BI_B": (0.01 * math.sin(t), 0.02, -0.01), "B_B": (2e-5, -1e-5 * math.cos(t), 3e-5),
            "sun_B": tuple(s / np.linalg.norm(s)), "illumination": 0.8,
            "r_I": (7e6, 7.5e3 * t, 0.0), "v_I": (0.0, 7.5e3, 0.0),
            "q_BI": tuple(Rotation.from_rotvec([0.1 * t, 0.2, -0.3]).as_quat()),
            "w_wheel": (100.0, -50.0 + t, 3.0, 0.0)}


def twin_run(sensor: str, code: int):
    """Rows of (truth, nominal outputs, faulted outputs) for 30 samples of 0.1 s."""
    rows = []
    nom, bad = SensorsCore(PARAMS, inputs=truth(0)), SensorsCore(PARAMS, inputs=truth(0))
    for j in range(30):
        u = truth(j)
        for s in (nom, bad):
            s.put(**u)
        bad.put(**{f"{sensor}_fault": code if ON <= j < OFF else 0})
        nom.step(0.1)
        bad.step(0.1)
        rows.append((u, nom.read(*ALL_OUTS), bad.read(*ALL_OUTS)))
    return rows


def during(rows):
    return rows[ON:OFF]


@pytest.mark.parametrize("sensor", SENSOR_OUT)
@pytest.mark.parametrize("code", [1, 2, 3, 4])
def test_fault_acts_only_while_set_and_other_sensors_are_untouched(sensor, code):
    rows = twin_run(sensor, code)
    for j, (_, n, b) in enumerate(rows):
        assert b["gnss_valid"] == n["gnss_valid"] == 1 and b["st_valid"] == n["st_valid"] == 1
        for s, outs in SENSOR_OUT.items():
            for o in outs:
                if s == sensor and ON <= j < OFF and not (o == "gnss_v_I" and code == 3):
                    assert b[o] != n[o], (o, j)  # (the GNSS bias jump is on position only)
                else:
                    assert b[o] == n[o], (o, j)  # before, after, and the other sensors


@pytest.mark.parametrize("sensor", SENSOR_OUT)
def test_stuck_holds_the_last_value_before_the_fault(sensor):
    rows = twin_run(sensor, 1)
    for o in SENSOR_OUT[sensor]:
        last = rows[ON - 1][2][o]
        assert all(b[o] == last for _, _, b in during(rows))


@pytest.mark.parametrize("sensor", SENSOR_OUT)
def test_zero_output(sensor):
    zero = {"st_q_BI": [0.0, 0.0, 0.0, 1.0]}  # identity: the zero rotation, still a unit quaternion
    for _, _, b in during(twin_run(sensor, 2)):
        for o in SENSOR_OUT[sensor]:
            assert b[o] == zero.get(o, [0.0] * len(b[o]))


def rotvec_error(q_meas, q_true):
    """Rotation vector theta of dq = q_meas (x) q_true^-1, body axes. scipy reads the same
    scalar-last components as active rotations, R(q) = C(q)^T, so C(q_meas) = C(dq) C(q_true)
    gives R(q_meas) = R(q_true) R(dq)."""
    return (Rotation.from_quat(q_true).inv() * Rotation.from_quat(q_meas)).as_rotvec()


BIAS = {"gyro_w_B": (0.01, -0.02, 0.03), "mag_B_B": (5e-6, -1e-6, 2e-6), "css_I": (0.1,) * 6,
        "gnss_r_I": (1000.0,) * 3, "gnss_v_I": (0.0,) * 3, "tach_w_wheel": (50.0,) * 4}


@pytest.mark.parametrize("sensor", SENSOR_OUT)
def test_bias_jump_adds_the_fault_bias(sensor):
    for u, n, b in during(twin_run(sensor, 3)):
        if sensor == "st":  # rotation vector (b, b, b), b = st_fault_bias = 1e-3 rad
            d = rotvec_error(b["st_q_BI"], u["q_BI"]) - rotvec_error(n["st_q_BI"], u["q_BI"])
            assert np.allclose(d, 1e-3, rtol=0, atol=1e-12)
            continue
        for o in SENSOR_OUT[sensor]:
            scale = max(1.0, np.max(np.abs(n[o])))
            assert np.allclose(np.subtract(b[o], n[o]), BIAS[o], rtol=1e-12, atol=4e-16 * scale), o


TRUTH = {"gyro_w_B": "w_BI_B", "mag_B_B": "B_B", "gnss_r_I": "r_I", "gnss_v_I": "v_I",
         "tach_w_wheel": "w_wheel"}
NOMINAL_BIAS = {"gyro_w_B": (50.0 * DEG_H,) * 3, "mag_B_B": (400e-9, -300e-9, 200e-9)}


@pytest.mark.parametrize("sensor", SENSOR_OUT)
def test_noise_increase_multiplies_the_noise(sensor):
    """The noise of sample k is the nominal noise of sample k times the factor (10)."""
    for u, n, b in during(twin_run(sensor, 4)):
        if sensor == "st":
            en, ef = rotvec_error(n["st_q_BI"], u["q_BI"]), rotvec_error(b["st_q_BI"], u["q_BI"])
            assert np.allclose(ef, 10.0 * en, rtol=1e-9, atol=0)
        elif sensor == "css":
            c = np.maximum(np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
                           @ np.array(u["sun_B"]), 0.0) * u["illumination"]
            lit = c > 0
            tn, tf = np.array(n["css_I"])[lit] / c[lit] - 1, np.array(b["css_I"])[lit] / c[lit] - 1
            assert np.allclose(tf, 10.0 * tn, rtol=1e-9, atol=1e-15)
            assert np.all(np.array(b["css_I"])[~lit] == 0.0)
        else:
            for o in SENSOR_OUT[sensor]:
                bias = np.array(NOMINAL_BIAS.get(o, 0.0))
                en = np.subtract(n[o], u[TRUTH[o]]) - bias
                ef = np.subtract(b[o], u[TRUTH[o]]) - bias
                scale = max(1.0, np.max(np.abs(u[TRUTH[o]])))
                assert np.allclose(ef, 10.0 * en, rtol=1e-9, atol=1e-15 * scale), o


def test_gnss_outage_clears_valid_and_holds_the_last_fix():
    s = SensorsCore(PARAMS, inputs=truth(0))
    rows = []
    for j in range(30):
        s.put(**truth(j), gnss_outage=ON <= j < OFF)
        s.step(0.1)
        rows.append(s.read("gnss_r_I", "gnss_v_I", "gnss_valid"))
    assert [r["gnss_valid"] for r in rows] == [j < ON or j >= OFF for j in range(30)]
    for r in rows[ON:OFF]:
        assert r["gnss_r_I"] == rows[ON - 1]["gnss_r_I"] and r["gnss_v_I"] == rows[ON - 1]["gnss_v_I"]
    assert rows[OFF]["gnss_r_I"] != rows[ON - 1]["gnss_r_I"]


def test_star_tracker_off_gives_identity_and_invalid():
    s = SensorsCore({"seed": 1}, inputs=truth(3))
    for _ in range(5):
        s.step(0.1)
        assert s.read("st_q_BI", "st_valid") == {"st_q_BI": [0.0, 0.0, 0.0, 1.0], "st_valid": False}


@pytest.mark.parametrize("code", [1, 2])
def test_stuck_or_zero_at_initialisation_leaves_the_outputs_before_any_sample(code):
    """Sample 0 at initialisation obeys the fault codes too: stuck keeps, zero writes, the
    outputs before any sample (zeros; the identity quaternion)."""
    codes = {f"{s}_fault": code for s in SENSOR_OUT}
    s = SensorsCore(PARAMS, inputs={**truth(0), **codes})
    out = s.read(*ALL_OUTS)
    for o in ALL_OUTS[:-2]:
        assert out[o] == ([0.0, 0.0, 0.0, 1.0] if o == "st_q_BI" else [0.0] * len(out[o])), o
    assert out["gnss_valid"] and out["st_valid"]
