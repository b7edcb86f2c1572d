"""`adcs-cosim test-fmu` (issue 19, items 2 and 4): the contract, the open loop against a trace
with a table per signal and a report, the closed-loop KPI requirements; exit 1 on a failure."""
import json

import pytest

from orchestration.testbench.acceptance import check_requirements, scenario_requirements
from orchestration.cli import main
from orchestration.scenario.definition import load_scenario
from support.fmu_harness import fmu_path

OURS = {"plant": "Plant", "sensors": "Sensors", "adcs_fsw": "AdcsFsw"}


@pytest.mark.parametrize("component", list(OURS))
def test_our_fmus_pass_against_their_own_traces(component, nominal_traces, tmp_path, capsys):
    plots = [] if component == "sensors" else ["--no-plots"]
    assert main(["test-fmu", component, str(fmu_path(OURS[component])), "--trace",
                 str(nominal_traces[component]), "--out", str(tmp_path), *plots]) == 0
    out = capsys.readouterr().out
    assert "== 1. contract: PASS" in out and "== 2. open loop: PASS" in out and " 0 fail" in out
    assert "== 3." not in out
    assert (tmp_path / "open-loop" / "report.html").exists()
    if not plots:
        assert (tmp_path / "open-loop" / "gyro_w_B.png").exists()


def test_the_vendor_passes_what_applies_and_fails_the_noise_checks(nominal_traces, ideal_sensors,
                                                                   tmp_path, capsys):
    assert main(["test-fmu", "sensors", str(ideal_sensors), "--trace", str(nominal_traces["sensors"]),
                 "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "== 1. contract: PASS" in out and "== 2. open loop: FAIL" in out
    rows = {tuple(line.split()[:4]) for line in out.splitlines()}
    assert ("gnss_valid", "exact", "PASS", "0") in rows and ("st_valid", "exact", "PASS", "0") in rows
    assert ("css_I[1]", "error", "mean", "PASS") in rows         # the zero-mean errors pass
    assert "error sigma 0 rad/s, declared 2.42e-05 rad/s: the output carries no noise" in out
    checks = json.loads((tmp_path / "open-loop" / "checks.json").read_text())
    verdicts = {(c["signal"], c["kind"]): c["verdict"] for c in checks}
    assert verdicts[("css_I[1]", "error mean")] == "pass" and verdicts[("css_I[1]", "error sigma")] == "fail"
    assert verdicts[("gyro_w_B[1]", "error mean")] == "fail"     # the declared 50 deg/h bias


def test_closed_loop_misses_are_named(ideal_sensors, tmp_path, capsys):
    """goliat-case1 stopped at 20 s: the pointing error has not settled below 0.5 deg."""
    assert main(["test-fmu", "sensors", str(ideal_sensors), "--closed-loop", "goliat-case1",
                 "--stop", "20", "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "== 2." not in out and "== 3. closed loop: FAIL" in out
    assert "pointing.settles_at_s missing" in out and "st_on skipped" in out
    assert (tmp_path / "closed-loop-goliat-case1" / "report.html").exists()


def test_a_misfit_stops_at_the_contract(ideal_sensors, tmp_path, capsys):
    assert main(["test-fmu", "plant", str(ideal_sensors), "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "== 1. contract: FAIL" in out and "DOES NOT FIT" in out and "== 2." not in out


def test_a_trace_of_another_component_is_refused(nominal_traces, tmp_path, capsys):
    assert main(["test-fmu", "adcs_fsw", str(fmu_path("AdcsFsw")), "--trace", str(nominal_traces["plant"]),
                 "--out", str(tmp_path)]) == 1
    assert "is a trace of plant, not of adcs_fsw" in capsys.readouterr().err


def test_requirements_are_the_scenarios_kpi_thresholds():
    reqs = scenario_requirements(load_scenario("conasat-nominal"))
    assert reqs == {"pointing.settles_at_s": {"max": 300.0}}
    met, = check_requirements({"pointing": {"settles_at_s": 59.0}}, reqs)
    late, = check_requirements({"pointing": {"settles_at_s": 301.0}}, reqs)
    never, = check_requirements({"pointing": {"settles_at_s": None}}, reqs)
    assert met.ok and met.rule_text == "<= 300"
    assert late.failure == "pointing.settles_at_s = 301 > 300"
    assert never.failure == "pointing.settles_at_s missing"
    acquisition = scenario_requirements(load_scenario("conasat-acquisition"))
    assert acquisition == {"detumble.time_to_detumble_s": {}, "pointing.settles_at_s": {}}
    assert [c.rule_text for c in check_requirements({}, acquisition)] == ["reached (exists)"] * 2
