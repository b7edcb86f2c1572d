"""The nominal campaign's validation row (orchestration/validation/nominal.py): the goal of 99 %
within 2 deg after 300 s, the paper's determination for the "before" runs. The campaigns
themselves run in `python -m orchestration.validation` (docs/validation.md)."""
import numpy as np

from orchestration.campaign import montecarlo
from orchestration.validation import nominal


def test_row_meets_the_goal_at_99_percent_and_not_below():
    before = np.linspace(1.0, 3.0, 100)
    ok = nominal.campaign_row({"before": before, "after": np.r_[np.full(99, 0.5), 2.5]}, 100)
    assert ok.ok and "99/100 within 2 deg" in ok.ours and "+0 %" == ok.margin
    low = nominal.campaign_row({"before": before, "after": np.r_[np.full(98, 0.5), 2.5, 2.5]}, 100)
    assert not low.ok and low.margin == "-1 %"
    failed = nominal.campaign_row({"before": before, "after": np.full(99, 0.5)}, 100)   # a run failed
    assert not failed.ok


def test_before_runs_use_the_papers_determination(monkeypatch):
    seen = {}
    monkeypatch.setattr(montecarlo, "run_one", lambda sc, ov, out, **kw: seen.update(ov) or {})
    nominal.paper_determination_run("conasat-nominal", {"sensors.seed": 3, "adcs_fsw.mekf_tuning": 1}, None)
    assert seen == {"sensors.seed": 3, "adcs_fsw.mag_cal_on": False, "adcs_fsw.mekf_tuning": 0}
