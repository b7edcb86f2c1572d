"""Both engines on random scenarios: the in-process engine (the model cores' adcs_* functions)
and FMI (the FMUs' fmi2 functions through fmpy), both swept by the C loop, must give the same
bytes and the same failures, whatever mix of faults, outages, wheel failures,
telecommands and settings a run goes through. Drawn by hypothesis: a few fixed cases in the
default run, many random ones behind `-m slow`."""
from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from orchestration.api import run_scenario
from orchestration.errors import FmuCallError
from orchestration.scenario.definition import Event, load_scenario
from orchestration.ssp.package import build_ssp
from support.builds import needs_fmus

pytestmark = needs_fmus

SENSORS = ("gyro", "mag", "css", "gnss", "tach", "st")
WHEELS = (1, 2, 3)


def _event_sets():
    fault = st.builds(lambda s, code: {f"sensors.{s}_fault": code},
                      st.sampled_from(SENSORS), st.sampled_from((0, 1, 2, 3, 4, 4, 5)))   # 5: refused
    outage = st.builds(lambda on: {"sensors.gnss_outage": on}, st.booleans())
    wheel = st.builds(lambda k, on, told: {f"plant.wheel_failed[{k}]": on, **({f"adcs_fsw.wheel_failed_tc[{k}]": on}
                                                                              if told else {})},
                      st.sampled_from(WHEELS), st.booleans(), st.booleans())
    request = st.builds(lambda m: {"adcs_fsw.mode_request": m}, st.sampled_from((-1, -1, 0, 1, 2, 3, 4)))  # 4: refused
    return st.one_of(fault, outage, wheel, request)


CASES = st.fixed_dictionaries({
    "scenario": st.sampled_from(("conasat-nominal", "conasat-acquisition", "conasat-wheel-failure")),
    "stop": st.sampled_from((20.0, 45.0)),
    "overrides": st.fixed_dictionaries({}, optional={
        "adcs_fsw.ref_model_period": st.sampled_from((0.0, 0.3, 1.0)),
        "adcs_fsw.field_model": st.sampled_from((0, 1)),
        "adcs_fsw.mode_initial": st.sampled_from((1, 2)),
        "sensors.st_on": st.booleans(),
        "plant.att0_euler_deg": st.lists(st.floats(-40.0, 40.0), min_size=3, max_size=3),
    }),
    "events": st.lists(st.tuples(st.floats(0.0, 40.0), _event_sets(),
                                 st.one_of(st.none(), st.floats(0.5, 10.0))), max_size=5),
})


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    return build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")


def _outcome(case, engine, ssp, out):
    sc = load_scenario(case["scenario"])
    sc.events = [Event(round(t, 3), sets, duration=None if d is None else round(d, 3))
                 for t, sets, d in case["events"]]
    try:
        r = run_scenario(sc, stop_time=case["stop"], overrides=case["overrides"], ssp=ssp, plots=False,
                         out_dir=out, engine=engine)
        result = ("complete", json.dumps(r.kpis, sort_keys=True), r.summary["timing"]["loop"])
    except FmuCallError as err:
        result = ("failed", (err.component, err.time, err.function, err.status, str(err), err.messages[0]), None)
    return result, (out / "signals.csv").read_bytes()


def check(case, ssp, tmp_path):
    (fmi, fmi_csv), (inproc, inproc_csv) = (_outcome(case, e, ssp, tmp_path / e) for e in ("fmi", "inprocess"))
    assert fmi[:2] == inproc[:2], case
    assert fmi_csv == inproc_csv, case
    if inproc[0] == "complete":
        assert fmi[2] == inproc[2] == "c"     # both through the C loop


def _cases(n, derandomize):
    drawn = []

    @settings(max_examples=n, deadline=None, database=None, derandomize=derandomize,
              phases=(Phase.explicit, Phase.generate), suppress_health_check=tuple(HealthCheck))
    @given(CASES)
    def collect(case):
        drawn.append(case)
    collect()
    return drawn


def test_engines_agree_on_a_few_drawn_scenarios(ssp, tmp_path):
    for k, case in enumerate(_cases(4, derandomize=True)):
        check(case, ssp, tmp_path / str(k))


@pytest.mark.slow
def test_engines_agree_on_many_random_scenarios(ssp, tmp_path):
    for k, case in enumerate(_cases(60, derandomize=False)):
        check(case, ssp, tmp_path / str(k))
