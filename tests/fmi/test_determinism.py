"""Determinism across processes: the same FMU, parameters and inputs run in two separate
child processes (with different PYTHONHASHSEED, so no result may depend on set or dict
hashing order) give bit-identical Real outputs (compared as float.hex) at every step.

Each case has inputs that change every step and switches the model through several regimes
(plant: four wheels, gravity gradient and drag; sensors: star tracker, rate random walk and a
fault sequence; flight software: STANDBY -> ACQUISITION -> NOMINAL with the MEKF), and the
test checks that the outputs do vary, so the comparison is not of constants.
"""
from __future__ import annotations

import math

import pytest

from support.fmu_harness import FMU_DIR
from support.reliability import ChildFailure, run_one

N_STEPS = 300
H = 0.1


def _body(t):
    """A prescribed tumbling truth: rate, unit quaternion, field and sun in body axes."""
    w = (0.02 * math.cos(0.3 * t), -0.015, 0.01 * math.sin(0.2 * t))
    a = 0.4 * t
    q = (math.sin(a / 2) / math.sqrt(3),) * 3 + (math.cos(a / 2),)
    B = (3e-5 * math.cos(0.05 * t), 2e-5 * math.sin(0.05 * t), -1.5e-5)
    sun = (math.cos(0.1 * t) * 0.8, math.sin(0.1 * t) * 0.8, 0.6)
    return w, q, B, sun


def _vec(name, values):
    return {f"{name}[{k + 1}]": float(x) for k, x in enumerate(values)}


def plant_case():
    steps = [{"h": H, "inputs": {**_vec("tau_w_cmd", (2e-4 * math.sin(0.1 * k), -1e-4, 1.5e-4 * math.cos(0.07 * k), 5e-5)),
                                 **_vec("m_cmd_B", (0.05 * math.sin(0.03 * k), 0.02, -0.03)),
                                 "wheel_failed[2]": k > 200}}
             for k in range(N_STEPS)]
    return {"params": {"n_wheels": 4, "aero_on": True, "wheel_viscous[1]": 1e-7, "wheel_coulomb[3]": 1e-5},
            "inputs": {}, "steps": steps}


def sensors_case():
    steps = []
    for k in range(N_STEPS):
        w, q, B, sun = _body(k * H)
        r = (7008137.0 * math.cos(1e-3 * k), 7008137.0 * math.sin(1e-3 * k), 0.0)
        steps.append({"h": H, "inputs": {**_vec("w_BI_B", w), **_vec("q_BI", q), **_vec("B_B", B), **_vec("sun_B", sun),
                                         **_vec("r_I", r), **_vec("w_wheel", (100.0, -50.0, 20.0 + k, 0.0)),
                                         "gyro_fault": 3 if 100 <= k < 150 else 4 if 150 <= k < 200 else 0,
                                         "mag_fault": 1 if k >= 250 else 0, "gnss_outage": 120 <= k < 140}})
    return {"params": {"seed": 20260320, "st_on": True, "gyro_rrw": 1e-6, "gyro_arw": 1e-4,
                       "gyro_quantum": 1e-6, "mag_scale_factor[2]": 0.01},
            "inputs": {}, "steps": steps}


def fsw_case():
    steps = []
    normals = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
    for k in range(N_STEPS):
        w, q, B, sun = _body(k * H)
        css = [max(0.0, sum(n_i * s_i for n_i, s_i in zip(n, sun))) for n in normals]
        steps.append({"h": H, "inputs": {**_vec("gyro_w_B", w), **_vec("mag_B_B", B), **_vec("css_I", css),
                                         **_vec("st_q_BI", q), "st_valid": k % 5 == 0,
                                         "mode_request": 2 if k >= 200 else -1}})
    return {"params": {"separation_delay": 5.0}, "inputs": {}, "steps": steps}


CASES = {"Plant": plant_case, "Sensors": sensors_case, "AdcsFsw": fsw_case}


@pytest.mark.parametrize("fmu", sorted(CASES))
def test_two_processes_give_bit_identical_outputs(fmu):
    if not (FMU_DIR / f"{fmu}.fmu").exists():
        pytest.skip(f"{fmu}.fmu not built")
    case = CASES[fmu]()
    runs = [run_one({"fmu": fmu, "record": case}, env={"PYTHONHASHSEED": seed}) for seed in ("1", "2")]
    for r in runs:
        assert not isinstance(r, ChildFailure) and "driver_error" not in r, r
    a, b = runs
    assert a["names"] == b["names"] and len(a["rows"]) == N_STEPS + 1
    diff = [(k, n) for k, (ra, rb) in enumerate(zip(a["rows"], b["rows"]))
            for n, xa, xb in zip(a["names"], ra, rb) if xa != xb]
    assert not diff, f"{len(diff)} output values differ between processes, first: {diff[:5]}"
    # the outputs are not constants: most of them take many distinct values over the run
    distinct = [len({row[i] for row in a["rows"]}) for i in range(len(a["names"]))]
    assert sum(d > N_STEPS // 10 for d in distinct) >= len(distinct) // 2, dict(zip(a["names"], distinct))


def test_a_different_sensor_seed_changes_the_noise():
    """The sensors' identity across processes is the seed's, not a constant stream."""
    if not (FMU_DIR / "Sensors.fmu").exists():
        pytest.skip("Sensors.fmu not built")
    case = sensors_case()
    case["steps"] = case["steps"][:20]
    a = run_one({"fmu": "Sensors", "record": case})
    case["params"] = {**case["params"], "seed": 20260321}
    b = run_one({"fmu": "Sensors", "record": case})
    gyro = [i for i, n in enumerate(a["names"]) if n.startswith("gyro_w_B")]
    assert all(ra[i] != rb[i] for ra, rb in zip(a["rows"][1:], b["rows"][1:]) for i in gyro)
