"""Scenario files, their parsing and validation, names and values, and event scheduling."""
from __future__ import annotations

from types import SimpleNamespace

import pytest


from orchestration import api


from orchestration.errors import ScenarioError
from orchestration.engine.events import grid_index, schedule
from orchestration.analysis.kpi import KPIS
from orchestration.ssp.parameter_sets import PARAMETER_SETS
from orchestration.scenario.definition import Event, load_scenario, scenario_paths
from orchestration.ssp.package import build_ssp
from orchestration.ssp.system import load_system
from orchestration.engine.values import coerce, parse_text
from support.builds import needs_fmus



def test_the_scenarios_of_the_brief():
    s = {name: load_scenario(name) for name in scenario_paths()}
    faults = [f"conasat-{d}-{k}" for d in ("css", "gyro", "mag") for k in ("bias", "noise", "stuck", "zero")]
    assert sorted(s) == sorted(["conasat-acquisition", "conasat-nominal", "conasat-wheel-failure", *faults,
                                "conasat-wheel-failure-tc", "conasat-wheel-stuck", "conasat-wheel-degraded",
                                "goliat-case1", "goliat-case2"])
    for sc in s.values():
        assert sc.parameter_set in PARAMETER_SETS and sc.description
        assert set(sc.kpis) <= set(KPIS) and sc.kpis
    nominal = s["conasat-nominal"]
    assert nominal.stop_time == 18000.0 and nominal.parameters["adcs_fsw.mode_initial"] == 2
    assert nominal.parameters["plant.att0_euler_deg"] == [60.0, 30.0, 40.0]
    assert nominal.parameters["plant.w0_BI_B_rpm"] == [0.6, 0.3, 0.9]
    acq = s["conasat-acquisition"]
    assert acq.stop_time >= 8 * 3600.0 and acq.parameters["adcs_fsw.mode_initial"] == 1
    assert sum(w * w for w in acq.parameters["plant.w0_BI_B_rpm"]) == pytest.approx(25.0)  # 5 rpm
    fail = s["conasat-wheel-failure"]         # found on board: no telecommand
    assert [(e.time, e.values) for e in fail.events] == [(6000.0, {"plant.wheel_failed[3]": True})]
    told = s["conasat-wheel-failure-tc"]
    assert [(e.time, e.values) for e in told.events] == [
        (6000.0, {"plant.wheel_failed[3]": True, "adcs_fsw.wheel_failed_tc[3]": True})]
    table1 = {"goliat-case1": [-117.74, 172.71, -82.29], "goliat-case2": [131.62, -96.35, 109.76]}
    for name, angles in table1.items():
        g = s[name]
        assert g.parameter_set == "Goliat" and g.stop_time == 100.0
        assert g.parameters["plant.att0_euler_deg"] == angles
        # from rest relative to LVLH: the body turns with the frame at t = 0
        assert g.parameters["plant.w0_relative_to_att0_frame"] is True
        assert g.parameters["plant.w0_BI_B_rpm"] == [0.0, 0.0, 0.0]


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text('name = "s"\nparameter_set = "CONASAT"\nstop_time = 10.0\n' + text)
    return p


@pytest.mark.parametrize("text, words", [
    ("colour = 3\n", "unknown keys ['colour']"),
    ("[master]\nmultiples = { adcs_fsw = 0 }\n", "multiple of adcs_fsw must be a positive integer"),
    ("start_time = 20.0\n", "stop_time = 10.0: the stop time is not after the start time 20 s"),
    ("[[events]]\ntime = 1.0\n", "events[0]: missing 'set'"),
    ("[master]\nstep = -0.1\n", "step must be positive"),
    ("stop_time = 5\n", "Cannot overwrite a value"),
])
def test_scenario_errors(tmp_path, text, words):
    with pytest.raises(ScenarioError, match=None) as info:
        load_scenario(_write(tmp_path, text))
    assert words in str(info.value) and "\n" not in str(info.value)


def test_unknown_scenario_names_the_known_ones():
    with pytest.raises(ScenarioError, match="unknown scenario 'x'.*goliat-case1"):
        load_scenario("x")


def test_values_by_type():
    real, integer, boolean = (SimpleNamespace(type=t) for t in ("Real", "Integer", "Boolean"))
    assert coerce("a", real, 3) == 3.0 and isinstance(coerce("a", real, 3), float)
    assert coerce("a", integer, 4.0) == 4 and coerce("a", boolean, "TRUE") is True
    assert parse_text("a", boolean, "0") is False and parse_text("a", real, " 1e-3 ") == 1e-3
    for sv, v, words in [(real, True, "is Real"), (real, float("nan"), "not a finite number"),
                         (integer, 2.5, "is Integer"), (boolean, 1, "is Boolean"),
                         (integer, "x", "cannot read 'x'")]:
        with pytest.raises(ScenarioError, match=words):
            coerce("a", sv, v)


def test_grid_index():
    assert grid_index(6000.0, 0.0, 0.1) == 60000
    assert grid_index(0.30000000000000004, 0.0, 0.1) == 3      # float noise is not a step
    assert grid_index(2.03, 0.0, 0.1) == 21 and grid_index(-5.0, 0.0, 0.1) == 0


# ------------------------------------------------------------------ against the real system
@pytest.fixture(scope="module")
def system(tmp_path_factory):
    with load_system(build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")) as s:
        yield s


@needs_fmus
@pytest.mark.parametrize("name", sorted(scenario_paths()))
def test_scenario_resolves_against_the_system(system, name):
    sc = load_scenario(name)
    values, named = api.start_values(system, sc, {})
    assert len(named) >= len(sc.parameters) + len(sc.inputs)
    record = api._record_list(system, sc)
    assert all(system.components[c].variables[n].causality == "output" for c, n in record)
    initial = {(c, n): v for c, n, v in values}
    actions = schedule(sc.events, system, sc.start_time, sc.step, initial)
    assert len(actions) == len(sc.events)


@needs_fmus
def test_goliat_set_reaches_both_plant_and_fsw(system):
    sc = load_scenario("goliat-case1")
    values = {(c, n): v for c, n, v in api.start_values(system, sc, {})[0]}
    for comp in ("plant", "adcs_fsw"):
        assert values[(comp, "J_B[1,1]")] == 1.651e-3 and values[(comp, "n_wheels")] == 2
    assert ("sensors", "J_B[1,1]") not in values
    assert values[("adcs_fsw", "mode_initial")] == 3 and values[("plant", "att0_euler_seq")] == 121
    # the scenario overrides the set, the command line overrides the scenario
    v2 = {(c, n): v for c, n, v in api.start_values(system, sc, {"plant.J_B[1,1]": 2e-3})[0]}
    assert v2[("plant", "J_B[1,1]")] == 2e-3 and v2[("adcs_fsw", "J_B[1,1]")] == 1.651e-3


@needs_fmus
def test_schedule_restores_and_rejects(system):
    initial = {("sensors", "gnss_outage"): False, ("sensors", "gyro_fault"): 0}
    acts = schedule([Event(5.0, {"sensors.gnss_outage": True, "sensors.gyro_fault": 2}, 2.5),
                     Event(1.0, {"sensors.gyro_fault": 1})], system, 0.0, 0.1, initial)
    assert [(a.step, a.sets) for a in acts] == [
        (10, (("sensors", "gyro_fault", 1),)),
        (50, (("sensors", "gnss_outage", True), ("sensors", "gyro_fault", 2))),
        (75, (("sensors", "gnss_outage", False), ("sensors", "gyro_fault", 1)))]  # as before 5 s
    with pytest.raises(ScenarioError, match="sensors.w_BI_B\\[1\\], which a connection feeds"):
        schedule([Event(1.0, {"sensors.w_BI_B[1]": 0.0})], system, 0.0, 0.1, {})
    with pytest.raises(ScenarioError, match="plant.J_B\\[1,1\\] is a parameter; expected input"):
        schedule([Event(1.0, {"plant.J_B[1,1]": 0.1})], system, 0.0, 0.1, {})
