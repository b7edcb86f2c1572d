"""Reduced issue-6 validation of conasat-wheel-failure: the z wheel fails at 600 s instead of
6000 s, after the initial slew, with no telecommand; 1000 s after it the flight software must
have found it and be in TWO_AXIS, never having chattered, with the nadir error below 10 deg. The
full 18000 s run is `make validate`."""
import numpy as np
import pytest

from orchestration.analysis import kpi
from orchestration.api import run_scenario
from orchestration.campaign.montecarlo import apply_event_overrides
from orchestration.scenario.definition import load_scenario
from orchestration.validation.wheel_failure import wheel_failure_metrics

T_FAIL = 600.0


@pytest.fixture(scope="module")
def failure(tmp_path_factory):
    sc, _ = apply_event_overrides(load_scenario("conasat-wheel-failure"), {"events[1].time": T_FAIL})
    r = run_scenario(sc, stop_time=T_FAIL + 1000.0, plots=False, out_dir=tmp_path_factory.mktemp("wf"))
    assert r.complete
    return r


def test_switches_once_to_two_axis_when_the_failure_is_detected(failure):
    m = wheel_failure_metrics(failure.signals, T_FAIL)
    assert m["modes"] == ["NOMINAL", "TWO_AXIS"]
    assert T_FAIL < m["t_switch_s"] <= T_FAIL + 120.0
    assert list(failure.signals["adcs_fsw.wheel_health[3]"][-1:]) == [1]      # no torque


def test_failed_wheel_delivers_no_torque_after_the_failure(failure):
    s, t = failure.signals, failure.signals["time"]
    assert np.all(kpi.vec(s, "plant.tau_wheel")[t > T_FAIL + 1.0, 2] == 0.0)


def test_nadir_error_stays_below_10_deg(failure):
    m = wheel_failure_metrics(failure.signals, T_FAIL)
    assert m["max_nadir_deg"] < 10.0
