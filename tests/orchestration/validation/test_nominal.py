"""Reduced issue-6 validation of conasat-nominal (seed 001 §5) through the three FMUs and the
SSP: the first 2400 s (the initial slew, gyro-bias convergence, the start of the first
eclipse). The full 18000 s run is `make validate` (docs/validation.md)."""
import numpy as np
import pytest

from orchestration.analysis import kpi
from orchestration.api import run_scenario
from orchestration.validation.nominal import PAPER_ECLIPSES, WHEEL_TORQUE_MAX
from orchestration.validation.runs import eclipses, estimation_deg, max_after, pointing_deg


@pytest.fixture(scope="module")
def nominal(tmp_path_factory):
    r = run_scenario("conasat-nominal", stop_time=2400.0, plots=False,
                     out_dir=tmp_path_factory.mktemp("nominal"))
    assert r.complete
    return r


def test_wheels_at_their_torque_limit_at_the_start_then_decaying_within_about_20_s(nominal):
    s, t = nominal.signals, nominal.signals["time"]
    tau = np.max(np.abs(kpi.vec(s, "plant.tau_wheel")[:, :3]), axis=1)
    assert tau.max() == pytest.approx(WHEEL_TORQUE_MAX, rel=1e-9)      # the limit is reached
    last_at_limit = t[tau >= 0.99 * WHEEL_TORQUE_MAX][-1]
    assert last_at_limit <= 25.0                                        # seed: ~20 s
    assert kpi.settle_time(t, tau, 0.5 * WHEEL_TORQUE_MAX) <= 30.0


def test_pointing_and_estimation_error_below_2_deg_after_300_s(nominal):
    s, t = nominal.signals, nominal.signals["time"]
    assert max_after(t, pointing_deg(s), 300.0) < 2.0
    assert max_after(t, estimation_deg(s), 300.0) < 2.0


def test_gyro_bias_90_percent_converged_within_37_min(nominal):
    gb = nominal.kpis["gyro_bias"]
    assert gb["time_to_converge_s"] is not None and gb["time_to_converge_s"] <= 37 * 60.0
    assert gb["final_error_deg_h"] < 0.1 * gb["initial_error_deg_h"]


def test_first_eclipse_begins_where_the_paper_reports_it(nominal):
    first = eclipses(nominal.signals)
    assert len(first) == 1 and first[0]["end_s"] is None               # still in it at 2400 s
    assert first[0]["start_s"] == pytest.approx(PAPER_ECLIPSES[0][0], abs=10.0)
