"""The campaigns the scenario files declare (scenarios/*.toml [montecarlo], docs/montecarlo.md):
every scenario has one, run 0 of each is accepted by the FMUs, Goliat's leave the initial
attitude and rate alone, and the validation report runs conasat-acquisition's own table."""
from __future__ import annotations

import pytest

from orchestration.campaign import montecarlo as mc
from orchestration.validation import acquisition
from orchestration.api import run_scenario
from orchestration.scenario.definition import scenario_paths

SCENARIOS = sorted(scenario_paths())


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_declares_a_campaign_whose_first_run_starts(name, tmp_path):
    camp = mc.load_campaign(name)
    assert camp.runs >= 50 and camp.dispersions and camp.success
    sc, overrides = mc.prepare_run(name, 0)
    r = run_scenario(sc, stop_time=sc.start_time + 1.0, overrides=overrides, out_dir=tmp_path,
                     plots=False, engine="inprocess")
    applied = {k.split("[")[0] for k in r.summary["overrides"]}
    assert r.complete and set(overrides) <= applied


@pytest.mark.parametrize("name", ["goliat-case1", "goliat-case2"])
def test_goliat_campaigns_turn_the_paper_attitude_and_keep_it_at_rest_relative_to_lvlh(name, tmp_path):
    """The attitude is dispersed by the plant's att0_offset_deg about the paper's case; the rate
    is never dispersed, so w0_relative_to_att0_frame keeps every run at rest relative to LVLH
    (w_BO = 0 at t0), where a dispersed attitude with a fixed inertial rate would tumble."""
    camp = mc.load_campaign(name)
    targets = {d.target for d in camp.dispersions}
    assert "plant.att0_offset_deg" in targets
    assert not targets & {"plant.q0", "plant.att0_euler_deg", "plant.att0_euler_seq", "plant.w0_BI_B_rpm"}
    for k in (1, 2):
        sc, overrides = mc.prepare_run(name, k)
        assert any(abs(x) > 0.1 for x in overrides["plant.att0_offset_deg"])
        r = run_scenario(sc, stop_time=0.1, overrides=overrides, out_dir=tmp_path / str(k), plots=False,
                         engine="inprocess")
        w = [r.signals[f"plant.w_BO_B[{i}]"][0] for i in (1, 2, 3)]
        assert max(map(abs, w)) < 1e-15


def test_the_validation_campaign_is_the_scenario_table(monkeypatch):
    seen = {}

    def fake(scenario, runs=None, **kw):
        seen.update(scenario=scenario, runs=runs, **kw)
        return mc.CampaignResult(mc.load_campaign(scenario), kw["out_dir"], {}, {}, {}, None, [])
    monkeypatch.setattr(mc, "run_campaign", fake)
    assert acquisition.acquisition_campaign(3, 1) == []
    assert seen["scenario"] == "conasat-acquisition" and seen["runs"] == 3
    assert "table" not in seen and seen["run_fn"] is acquisition.acquisition_run
