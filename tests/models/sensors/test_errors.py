"""Deterministic sensor errors of the Sensors core, noise off: scale factor and misalignment
(against scipy's rotation), range saturation, quantisation, magnetorquer coupling."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from support.sensors import SensorsCore

QUIET = {"gyro_noise_deg_h": 0.0, "gyro_bias_deg_h": (0.0,) * 3, "mag_noise_nT": 0.0,
         "mag_bias_nT": (0.0,) * 3, "tach_noise": 0.0}


def measure(params: dict, inputs: dict, *outs) -> dict:
    s = SensorsCore({**QUIET, **params}, inputs=inputs)
    s.step(0.1)
    return {k: np.array(v) for k, v in s.read(*outs).items()}


def sensor_matrix(scale, rotvec):
    """diag(1 + s) C_SB with C_SB the frame rotation by rotvec: scipy's active matrix transposed."""
    return np.diag(1.0 + np.array(scale)) @ Rotation.from_rotvec(rotvec).as_matrix().T


@pytest.mark.parametrize("prefix, out, inp, x", [
    ("gyro", "gyro_w_B", "w_BI_B", (0.03, -0.2, 0.11)),
    ("mag", "mag_B_B", "B_B", (2e-5, -3e-5, 1e-5))])
def test_scale_factor_and_misalignment(prefix, out, inp, x):
    s, d = (0.01, -0.02, 0.005), (0.02, -0.01, 0.03)
    y = measure({f"{prefix}_scale_factor": s, f"{prefix}_misalignment": d}, {inp: x}, out)[out]
    assert np.allclose(y, sensor_matrix(s, d) @ np.array(x), rtol=1e-14, atol=0)
    # first-order check of the sign: C_SB = I - [delta x]
    small = (0.0, 0.0, 1e-6)
    y = measure({f"{prefix}_misalignment": small}, {inp: (1.0, 0.0, 0.0) if prefix == "gyro" else (1e-5, 0, 0)}, out)[out]
    assert y[1] / y[0] == pytest.approx(-1e-6, rel=1e-6)


def test_gyro_saturation_and_quantisation():
    w = (12.0, -0.123456, -15.0)
    y = measure({"gyro_range": 10.0, "gyro_quantum": 0.01, "gyro_bias_deg_h": (36.0, 0.0, 0.0)},
                {"w_BI_B": w}, "gyro_w_B")["gyro_w_B"]
    assert y.tolist() == [10.0, -0.12, -10.0]
    y = measure({"gyro_quantum": 1e-3}, {"w_BI_B": (0.0004999, 0.0005001, -0.0015001)}, "gyro_w_B")["gyro_w_B"]
    assert np.allclose(y, [0.0, 1e-3, -2e-3], rtol=0, atol=1e-18)


def test_magnetometer_quantisation_and_torquer_coupling():
    k = ((1e-6, 0.0, 2e-7), (0.0, -5e-7, 0.0), (3e-7, 0.0, 1e-6))  # T per A.m2
    b, m = np.array((2e-5, -1e-5, 3e-5)), np.array((0.07, -0.05, 0.02))
    y = measure({"mag_mtq_coupling": k}, {"B_B": tuple(b), "m_cmd_B": tuple(m)}, "mag_B_B")["mag_B_B"]
    assert np.allclose(y, b + np.array(k) @ m, rtol=1e-15, atol=0)
    y = measure({"mag_quantum": 5e-9}, {"B_B": (2.0012e-5, -1.0026e-5, 0.0)}, "mag_B_B")["mag_B_B"]
    assert np.allclose(y, [2.0010e-5, -1.0025e-5, 0.0], rtol=0, atol=1e-20)


def test_tachometer_quantisation():
    y = measure({"tach_quantum": 0.5}, {"w_wheel": (100.2, -3.3, 0.26, 7.0)}, "tach_w_wheel")["tach_w_wheel"]
    assert y.tolist() == [100.0, -3.5, 0.5, 7.0]
