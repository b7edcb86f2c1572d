"""Determinism of the Sensors core: same seed, same bits; another seed, other noise; the sample
sequence does not depend on the communication step when it divides the periods; an FMU state
saved mid-run continues identically; instances share no state."""
from __future__ import annotations

import math

import pytest

from support.sensors import OUTS, SensorsCore

# default periods: 0.1 s (gyro, mag, css, tach), 1 s (GNSS); star tracker on at 0.5 s; the
# gyro's ARW and RRW on, so that the random walk's running sum is part of the state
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
    s = SensorsCore({**PARAMS, "seed": seed, **(params or {})}, inputs=truth(0))
    for j in range(n):
        for _ in range(substeps):
            s.put(**truth(j))
            s.step(0.1 / substeps)
        rows.append(s.read(*OUTS))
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
    """Constant truth: after a 0.5 s step the outputs are those of the fifth 0.1 s step (the
    last instant in [t, t + 0.5)), since sample k always uses noise row k; the random walk
    sums the skipped samples too."""
    fine, coarse = [], []
    s = SensorsCore({**PARAMS, "seed": 9}, inputs=truth(0))
    for _ in range(40):
        s.step(0.1)
        fine.append(s.read(*OUTS))
    s = SensorsCore({**PARAMS, "seed": 9}, inputs=truth(0))
    for _ in range(8):
        s.step(0.5)
        coarse.append(s.read(*OUTS))
    assert coarse == fine[4::5]


def test_gnss_holds_between_fixes_and_gyro_between_samples():
    """Default GNSS period 1 s: ten 0.1 s steps see one fix; a 0.2 s gyro period holds its
    output over two 0.1 s steps."""
    s = SensorsCore({"seed": 1, "gyro_period": 0.2}, inputs=truth(0))
    rows = []
    for j in range(30):
        s.put(**truth(j))
        s.step(0.1)
        rows.append(s.read("gnss_r_I", "gyro_w_B"))
    r = [row["gnss_r_I"] for row in rows]
    assert all(r[i] == r[0] for i in range(10)) and r[10] != r[9] and r[20] != r[19]
    assert all(r[i] == r[10] for i in range(10, 20))
    g = [row["gyro_w_B"] for row in rows]
    assert all(g[i] == g[i + 1] and g[i + 1] != g[i + 2] for i in range(0, 28, 2))


def test_initial_outputs_are_sample_zero_which_the_first_step_takes_again():
    s = SensorsCore({**PARAMS, "seed": 4}, inputs=truth(0))
    at_t0 = s.read(*OUTS)
    s.step(0.1)
    assert s.read(*OUTS) == at_t0


def record(s: SensorsCore, n: int, j0: int = 0) -> list:
    rows = []
    for j in range(j0, j0 + n):
        s.put(**truth(j), gyro_fault=(j // 7) % 5, gnss_fault=(j // 11) % 5)
        s.step(0.1)
        rows.append(s.read(*OUTS))
    return rows


def test_fmu_state_saved_mid_run_continues_identically():
    """A state taken after 7 steps (and an RRW walk mid-way): restored into the same instance
    after it ran on, and into a fresh instance, it gives the same 20 steps as the first time."""
    s = SensorsCore({**PARAMS, "seed": 5, "gyro_rrw": 1e-5})
    record(s, 7)
    state, t = s.core.get_state(), s.time
    first = record(s, 20, 7)
    s.core.set_state(state)
    s.time = t
    assert record(s, 20, 7) == first
    fresh = SensorsCore({"seed": 99})
    fresh.core.set_state(state)
    fresh.time = t
    assert record(fresh, 20, 7) == first


def test_two_instances_share_no_state():
    """Interleaved with a second instance (other seed, faults, other inputs), an instance gives
    exactly what it gives alone."""
    def wobble(j):
        return {"w_BI_B": (0.01 * j, 0.0, -0.02), "B_B": (2e-5, 1e-5 * math.sin(j), 0.0)}

    s = SensorsCore({"seed": 11, "st_on": True}, name="alone")
    alone = []
    for j in range(30):
        s.put(**wobble(j))
        s.step(0.1)
        alone.append(s.read(*OUTS))
    a = SensorsCore({"seed": 11, "st_on": True}, name="a")
    b = SensorsCore({"seed": 12, "gyro_noise_deg_h": 500.0}, name="b")
    rows = []
    for j in range(30):
        b.put(gyro_fault=j % 5, w_BI_B=(1.0, 2.0, 3.0), gnss_outage=True)
        b.step(0.1)
        a.put(**wobble(j))
        a.step(0.1)
        rows.append(a.read(*OUTS))
    assert rows == alone
    assert b.read("gyro_w_B") != a.read("gyro_w_B")
