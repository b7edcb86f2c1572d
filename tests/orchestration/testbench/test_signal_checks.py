"""Signal checks under the sockets' tolerance tables (issue 19, item 2): deterministic outputs
tight, noisy ones statistical, so that our sensors with other random numbers still pass and a
model without the declared noise or bias fails with the reason."""
import math

import numpy as np
import pytest

from orchestration.ssp.contract import socket
from orchestration.testbench.open_loop import replay
from orchestration.testbench.signal_checks import MIN_SAMPLES, compare, failures, tolerance_table
from orchestration.engine.socket_trace import Trace
from support.fmu_harness import fmu_path


def _verdicts(comparisons):
    return {(c.signal, c.kind): c for cmp in comparisons for c in cmp.checks}


@pytest.mark.parametrize("name", ["plant", "sensors", "adcs_fsw"])
def test_each_table_covers_its_interface_outputs(name):
    assert list(tolerance_table(name)) == [v.name for v in socket(name).of("output")]


def test_our_sensors_with_other_random_numbers_pass(nominal_traces):
    """The noise generator's replacement draws other numbers: another seed stands in for it."""
    tr = Trace.read(nominal_traces["sensors"])
    for p in tr.meta["parameters"]:
        if p["name"] == "seed":
            p["value"] = 2026
    rep = replay(fmu_path("Sensors"), tr)
    assert rep.outputs["gyro_w_B[1]"][5] != tr.outputs["gyro_w_B[1]"][5]
    comparisons = compare("sensors", tr, rep.outputs)
    assert failures(comparisons) == []
    checks = _verdicts(comparisons)
    assert checks[("gyro_w_B[2]", "error mean")].samples == 1000       # one sample per 0.1 s step
    assert checks[("gnss_r_I[1]", "error sigma")].samples == 100       # one fix per second
    assert checks[("st_q_BI (about z)", "error sigma")].verdict == "n/a"   # no star tracker fitted
    assert "never true" in checks[("st_q_BI (about z)", "error sigma")].reason


def test_a_model_without_the_declared_noise_fails_with_the_reason(nominal_traces, ideal_sensors):
    tr = Trace.read(nominal_traces["sensors"])
    checks = _verdicts(compare("sensors", tr, replay(ideal_sensors, tr).outputs))
    gyro_mean, gyro_sigma = checks[("gyro_w_B[1]", "error mean")], checks[("gyro_w_B[1]", "error sigma")]
    assert gyro_mean.verdict == gyro_sigma.verdict == "fail"
    assert "no bias" in gyro_mean.reason and "gyro_bias_deg_h" in gyro_mean.reason
    assert "carries no noise" in gyro_sigma.reason and "gyro_noise_deg_h" in gyro_sigma.reason
    # what applies to an ideal model passes: zero-mean errors and the flags
    assert checks[("gnss_r_I[1]", "error mean")].verdict == checks[("tach_w_wheel[4]", "error mean")].verdict == "pass"
    assert checks[("gnss_valid", "exact")].verdict == checks[("st_valid", "exact")].verdict == "pass"


def test_a_wrong_noise_level_or_bias_is_caught(nominal_traces):
    tr = Trace.read(nominal_traces["sensors"])
    rng = np.random.default_rng(5)
    out = {n: c.astype(float) for n, c in tr.outputs.items()}
    sigma = 5.0 * math.pi / 180 / 3600
    out["gyro_w_B[1]"] = out["gyro_w_B[1]"] + rng.normal(0.0, sigma, len(tr.time))   # sqrt(2) sigma
    out["mag_B_B[3]"] = out["mag_B_B[3]"] + 50e-9                                         # half a sigma of bias
    checks = _verdicts(compare("sensors", tr, out))
    assert checks[("gyro_w_B[1]", "error sigma")].verdict == "fail"
    assert checks[("gyro_w_B[1]", "error mean")].verdict == "pass"
    assert checks[("mag_B_B[3]", "error mean")].verdict == "fail"
    assert checks[("mag_B_B[3]", "error sigma")].verdict == "pass"


def test_deterministic_outputs_are_tight(nominal_traces):
    tr = Trace.read(nominal_traces["plant"])
    out = {n: c.astype(float) for n, c in tr.outputs.items()}
    for k in range(1, 5):
        out[f"q_BI[{k}]"] = -out[f"q_BI[{k}]"]              # the same attitude
    out["euler123_BO[1]"] = np.where(out["euler123_BO[1]"] > 0, out["euler123_BO[1]"] - 2 * np.pi,
                                     out["euler123_BO[1]"] + 2 * np.pi)   # the same angle
    out["w_BI_B[3]"] = out["w_BI_B[3]"] * (1 + 1e-10)      # inside rel 1e-9
    out["r_I[2]"] = out["r_I[2]"] + np.where(tr.time > 50, 0.1, 0.0)   # 10 cm off from t = 50 s
    del out["E_kin"]
    checks = _verdicts(compare("plant", tr, out))
    assert checks[("q_BI", "rotation")].verdict == "pass"
    assert checks[("euler123_BO[1]", "angle")].verdict == "pass"
    assert checks[("w_BI_B[3]", "close")].verdict == "pass"
    bad = checks[("r_I[2]", "close")]
    assert bad.verdict == "fail" and "first at t = 50.1 s" in bad.reason
    assert checks[("E_kin", "close")].verdict == "fail" and "no output E_kin" in checks[("E_kin", "close")].reason
    assert {c.signal for c in failures(compare("plant", tr, out))} == {"r_I[2]", "E_kin"}


def test_modes_and_flags_are_exact(nominal_traces):
    tr = Trace.read(nominal_traces["adcs_fsw"])
    out = {n: c.astype(float) for n, c in tr.outputs.items()}
    out["mode"] = np.where(tr.time >= 20.0, 1.0, out["mode"])
    check = _verdicts(compare("adcs_fsw", tr, out, signals={"mode"}))[("mode", "exact")]
    assert check.verdict == "fail" and "first at t = 20 s: 1 where the trace has 2" in check.reason


def test_too_few_samples_do_not_make_a_verdict(nominal_traces):
    tr = Trace.read(nominal_traces["sensors"])
    checks = _verdicts(compare("sensors", tr, tr.outputs, rows=MIN_SAMPLES - 5, signals={"gnss_v_I"}))
    assert {c.verdict for c in checks.values()} == {"n/a"}
