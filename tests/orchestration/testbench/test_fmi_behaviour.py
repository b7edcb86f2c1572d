"""FMI error behaviour checks (issue 19, item 3): a NaN input must give fmi2Error, not
fmi2Fatal, and no crash; calls in the wrong state must be refused; each case in a child
process, so that a crash fails only its case."""
import os

from orchestration.engine.child import Crash, run_cases
from orchestration.testbench.fmi_behaviour import WRONG_ORDER, nan_inputs, wrong_order
from support.fmu_harness import fmu_path


def test_our_sensors_reject_a_nan_on_every_input_with_fmi2error():
    checks = nan_inputs(fmu_path("Sensors"))
    assert [c.case for c in checks] == [f"NaN on {n}" for n in (
        "w_BI_B[1]", "B_B[1]", "sun_B[1]", "illumination", "r_I[1]", "v_I[1]", "q_BI[1]", "w_wheel[1]", "m_cmd_B[1]")]
    assert all(c.ok for c in checks), checks
    assert "fmi2DoStep fmi2Error" in checks[0].found and "w_BI_B = nan is invalid" in checks[0].found


def test_an_fmu_that_accepts_nan_fails_the_check(ideal_sensors):
    checks = nan_inputs(ideal_sensors, inputs=["w_BI_B[2]", "illumination"])
    assert [(c.ok, c.found) for c in checks] == [
        (False, "fmi2SetReal fmi2OK, fmi2DoStep fmi2OK: the NaN was accepted")] * 2


def test_wrong_order_calls(ideal_sensors):
    """IdealSensors refuses fmi2DoStep outside the stepping phase and nothing else."""
    refused = {c.case: c.ok for c in wrong_order(ideal_sensors)}
    assert list(refused) == list(WRONG_ORDER)
    assert {case for case, ok in refused.items() if ok} == {
        "fmi2DoStep right after fmi2Instantiate", "fmi2DoStep in initialisation mode",
        "fmi2DoStep after fmi2Terminate"}
    # our FMUs refuse every one of them, each with a message naming the call and the state
    ours = {c.case: c for c in wrong_order(fmu_path("AdcsFsw"))}
    assert all(c.ok for c in ours.values()), [c for c in ours.values() if not c.ok]
    assert "doStep is not allowed in initialisation mode" in ours["fmi2DoStep in initialisation mode"].found


def test_a_crash_fails_its_case_and_the_next_cases_run(tmp_path, monkeypatch):
    (tmp_path / "crashing.py").write_text(
        "import ctypes\n\n\ndef case(x, workdir):\n"
        "    if x == 'crash':\n        ctypes.string_at(0)   # reads address 0: SIGSEGV\n"
        "    return x * 2\n")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    results = run_cases("crashing:case", ["a", "crash", "b"])
    assert results[0] == "aa" and results[2] == "bb"
    assert isinstance(results[1], Crash) and "killed by signal 11" in results[1].message
