"""Issue-6 validation of the seed-000 manoeuvres (Table 1) through the three FMUs and the SSP:
100 s from rest relative to LVLH to (0, 0, 0), wheels on x and y only, |T| <= 0.12 mN.m;
ours must end within 0.5 deg and 0.01 deg/s."""
import numpy as np
import pytest

from orchestration.analysis import kpi
from orchestration.api import run_scenario
from orchestration.scenario.definition import load_scenario
from orchestration.validation.goliat import GOLIAT_CASES, GOLIAT_TORQUE_MAX, goliat_metrics, limit_switches


@pytest.fixture(scope="module", params=sorted(GOLIAT_CASES))
def case(request, tmp_path_factory):
    r = run_scenario(request.param, plots=False, out_dir=tmp_path_factory.mktemp(request.param))
    assert r.complete
    return request.param, r


def test_scenarios_start_at_rest_in_lvlh():
    for name, euler in GOLIAT_CASES.items():
        sc = load_scenario(name)
        assert sc.parameters["plant.att0_euler_deg"] == list(euler)
        assert sc.parameters["plant.w0_relative_to_att0_frame"] is True
        assert sc.parameters["plant.w0_BI_B_rpm"] == [0.0, 0.0, 0.0]


def test_starts_at_rest_relative_to_lvlh(case):
    _, r = case
    w0 = kpi.vec(r.signals, "plant.w_BO_B")[0]     # the plant's own rate w.r.t. the orbit frame
    assert np.linalg.norm(w0) < 1e-9               # rad/s; 1.2e-3 if "at rest" were inertial


def test_reaches_the_target_within_100_s_with_the_torque_limit(case):
    name, r = case
    m = goliat_metrics(r.signals)
    assert m["final_error_deg"] < 0.5, name
    assert m["final_rate_deg_s"] < 0.01, name
    assert m["peak_torque_Nm"] <= GOLIAT_TORQUE_MAX * (1.0 + 1e-9)
    assert np.all(kpi.vec(r.signals, "plant.tau_wheel")[:, 2:] == 0.0)    # x and y wheels only
    assert set(np.asarray(r.signals["adcs_fsw.mode"]).astype(int)) == {3}       # TWO_AXIS throughout
    assert m["t_within_0.5deg_s"] is not None and m["t_within_0.5deg_s"] < 100.0
    # each star-tracker sample taken once: the bang-bang profiles at 0.8 of the limit, no chatter
    assert m["switches"] == (0, 0) and m["saturated_samples"] == 0, name


def test_limit_switches_counts_limit_to_limit_changes_only():
    x = np.array([0.0, 0.95, 0.5, 0.99, 0.0, -0.8, -0.91, -1.0, 0.3, 0.92, -0.95, 0.0])
    assert limit_switches(x, 1.0) == 3                     # +lim -> -lim -> +lim -> -lim
    assert limit_switches(0.85 * np.sin(np.arange(200.0)), 1.0) == 0    # never at the limits
