"""Determinism of the Sensors FMU: same seed, same bits; another seed, other noise; the
sample sequence does not depend on the communication step when it divides the periods."""
from __future__ import annotations

import math

import pytest

from test_sensors_support import SensorsFmu

OUTS = ("gyro_w_B", "mag_B_B", "css_I", "gnss_r_I", "gnss_v_I", "gnss_valid", "tach_w_wheel",
        "st_q_BI", "st_valid")
# default periods: 0.1 s (gyro, mag, css, tach), 1 s (GNSS); star tracker on at 0.5 s
PARAMS = {"st_on": True, "gyro_rrw": 1e-6, "gyro_arw": 1e-4}


def truth(j: int) -> dict:
    """Truth held over [0.1 j, 0.1 (j + 1)): the plant's outputs at the communication points."""
    t = 0.1 * j
    half = 0.5 * 0.3 * math.sin(0.05 * t)
    return {"w_BI_B": (0.01 * math.sin(t), 0.02, -0.01 * math.cos(t)),
            "B_B": (2e-5 * math.cos(0.01 * t), 1e-5, -3e-5),
            "sun_B": (math.cos(0.1 * t), math.sin(0.1 * t), 0.0),
            "illumination": 1.0 if j < 50 else 0.5,
            "r_I": (7e6, 1e3 * t, 0.0), "v_I": (0.0, 7.5e3, 1.0),
            "q_BI": (math.sin(half), 0.0, 0.0, math.cos(half)),
            "w_wheel": (10.0 * t, -20.0, 0.0, 5.0),
            "gnss_outage": 30 <= j < 45}


def run(seed: int, substeps: int, n: int = 100, params=None) -> list:
    """Outputs at t = 0.1 j (j = 1..n), reached with communication steps 0.1 / substeps."""
    rows = []
    with SensorsFmu({**PARAMS, "seed": seed, **(params or {})}, inputs=truth(0)) as fmu:
        for j in range(n):
            for _ in range(substeps):
                fmu.put(**truth(j))
                fmu.step(0.1 / substeps)
            rows.append(fmu.read(*OUTS))
    return rows


@pytest.fixture(scope="module")
def reference():
    return run(42, 1)


def test_same_seed_gives_identical_outputs(reference):
    assert run(42, 1) == reference


def test_different_seed_changes_every_noisy_output(reference):
    other = run(43, 1)
    for name in OUTS:
        if name not in ("gnss_valid", "st_valid"):
            assert all(a[name] != b[name] for a, b in zip(reference, other)), name
    assert [r["gnss_valid"] for r in other] == [r["gnss_valid"] for r in reference]


@pytest.mark.parametrize("substeps", [2, 5])  # 0.05 s and 0.02 s against 0.1 s
def test_independent_of_the_communication_step(reference, substeps):
    assert run(42, substeps) == reference


def test_steps_longer_than_the_periods_skip_samples_without_shifting_the_noise():
    """Constant truth: after a 0.5 s step the outputs are those of the fifth 0.1 s step
    (the last instant in [t, t + 0.5)), since sample k always uses noise row k."""
    fine, coarse = [], []
    with SensorsFmu({**PARAMS, "seed": 9}, inputs=truth(0)) as fmu:
        for j in range(40):
            fmu.step(0.1)
            fine.append(fmu.read(*OUTS))
    with SensorsFmu({**PARAMS, "seed": 9}, inputs=truth(0)) as fmu:
        for j in range(8):
            fmu.step(0.5)
            coarse.append(fmu.read(*OUTS))
    assert coarse == fine[4::5]


def test_gnss_holds_between_fixes_and_gyro_between_samples():
    """Default GNSS period 1 s: ten 0.1 s steps see one fix; a 0.2 s gyro period holds
    its output over two 0.1 s steps."""
    with SensorsFmu({"seed": 1, "gyro_period": 0.2}, inputs=truth(0)) as fmu:
        rows = []
        for j in range(30):
            fmu.put(**truth(j))
            fmu.step(0.1)
            rows.append(fmu.read("gnss_r_I", "gyro_w_B"))
    r = [row["gnss_r_I"] for row in rows]
    assert all(r[i] == r[0] for i in range(10)) and r[10] != r[9] and r[20] != r[19]
    assert all(r[i] == r[10] for i in range(10, 20))
    g = [row["gyro_w_B"] for row in rows]
    assert all(g[i] == g[i + 1] and g[i + 1] != g[i + 2] for i in range(0, 28, 2))
