"""Monte Carlo campaigns on Dask (orchestration/campaign/montecarlo.py, campaign_report.py).

One LocalCluster of two single-threaded worker processes serves the module. Most campaigns
run a fake run function (injected through run_campaign's run_fn, as the seam allows) whose
KPIs are a known function of the overrides, so every recorded number can be checked; flag
files in the campaign folder make chosen runs raise or kill their worker (os._exit). The
last test runs a real three-run campaign of goliat-case1 and reproduces one run in-process,
bit for bit.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import binom

from orchestration.campaign import report as cr
from orchestration.campaign import montecarlo as mc
from orchestration.errors import ScenarioError

SCENARIO = """\
name = "mc-fake"
parameter_set = "CONASAT"
stop_time = 100.0

[[events]]
time = 50.0
set = { "plant.wheel_failed[3]" = true }

[kpis.pointing]
threshold_deg = 5.0
after = 40.0

[montecarlo]
runs = 8
seed = 1234

[montecarlo.dispersions.attitude]
kind = "uniform_so3"

[montecarlo.dispersions.rate]
kind = "rate"
magnitude = { uniform = [0.0, 3.0] }

[montecarlo.dispersions.noise]
kind = "uniform"
target = "sensors.gyro_noise_deg_h"
low = 2.0
high = 8.0

[montecarlo.dispersions.seed]
kind = "seed"

[montecarlo.dispersions.wheel]
kind = "event_time"
event = 1
time = { uniform = [10.0, 90.0] }

[montecarlo.report]
scatter = [["draw.rate.magnitude", "pointing.final_deg"]]
"""
RATE_LIMIT = 1.5   # rpm: the fake settles (by 20 s per rpm) below this initial rate


def fake_run(scenario, overrides, out_dir, *, stop_time=None):
    out = Path(out_dir)
    k = int(out.name.split("_")[1])
    flags = out.parent.parent
    if (flags / f"raise_{k}").exists():
        raise RuntimeError(f"deliberate failure in run {k}")
    if (flags / f"die_{k}").exists():
        os._exit(3)
    out.mkdir(parents=True, exist_ok=True)
    return fake_kpis(overrides)


def fake_kpis(overrides):
    w = math.sqrt(sum(x * x for x in overrides["plant.w0_BI_B_rpm"]))
    q = overrides["plant.q0"]
    theta = math.degrees(2.0 * math.atan2(math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2), abs(q[3])))
    return {"pointing": {"settles_at_s": 20.0 * w if w < RATE_LIMIT else None,
                         "final_deg": theta / 100.0 + w, "samples": 11},
            "actuators": {"peak_wheel_torque_Nm": [w * 1e-4, overrides["sensors.gyro_noise_deg_h"] * 1e-5]},
            "modes": {"final": "NOMINAL", "segments": [{"mode": 2, "start_s": 0.0, "end_s": 100.0}]}}


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_kwargs={"allowed_failures": 0}) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture
def scenario(tmp_path):
    path = tmp_path / "mc-fake.toml"
    path.write_text(SCENARIO)
    return path


def campaign(scenario, client, out, **kw):
    kw.setdefault("report", False)
    return mc.run_campaign(scenario, out_dir=out, client=client, run_fn=fake_run, progress=False, **kw)


@pytest.fixture(scope="module")
def failing(client, tmp_path_factory):
    """8 runs: run 3 raises, run 5 kills its worker."""
    tmp = tmp_path_factory.mktemp("failing")
    path = tmp / "mc-fake.toml"
    path.write_text(SCENARIO)
    out = tmp / "out"
    out.mkdir()
    (out / "raise_3").touch()
    (out / "die_5").touch()
    return path, out, campaign(path, client, out, report=True)


# ---------------------------------------------------------------------------- fault tolerance
def test_failed_runs_are_recorded_and_the_campaign_goes_on(failing, client):
    path, out, result = failing
    assert sorted(result.executed) == list(range(8))
    status = {k: r["status"] for k, r in result.records.items()}
    assert status == {k: "failed" if k in (3, 5) else "ok" for k in range(8)}
    assert result.records[3]["error"] == "RuntimeError: deliberate failure in run 3"
    assert "fake_run" in result.records[3]["traceback"]
    assert "worker process died" in result.records[5]["error"]
    for k, rec in result.records.items():
        assert rec["seed"] == 1234
        assert rec["overrides"] == mc.overrides_for(path, k, 1234)      # drawn from (seed, k) alone
        if rec["status"] == "ok":
            assert rec["kpis"] == json.loads(json.dumps(fake_kpis(rec["overrides"])))
    lines = (out / mc.LEDGER).read_text().splitlines()
    assert sorted(json.loads(line)["run"] for line in lines) == list(range(8))
    # the nanny restarted the dead worker: the cluster is whole again for the next tests
    client.wait_for_workers(2, timeout=30)


def test_resume_skips_recorded_runs_and_runs_only_the_missing(scenario, client, tmp_path):
    out = tmp_path / "out"
    first = campaign(scenario, client, out, runs=5)
    assert sorted(first.executed) == [0, 1, 2, 3, 4]
    ledger = (out / mc.LEDGER).read_bytes()
    again = campaign(scenario, client, out, runs=5)
    assert again.executed == [] and (out / mc.LEDGER).read_bytes() == ledger
    # a crash mid-line leaves a partial last line: it is dropped, the runs go on
    with open(out / mc.LEDGER, "a") as f:
        f.write('{"run": 5, "status": "o')
    more = campaign(scenario, client, out, runs=8)
    assert sorted(more.executed) == [5, 6, 7]
    lines = (out / mc.LEDGER).read_text().splitlines()
    assert sorted(json.loads(line)["run"] for line in lines) == list(range(8))
    # the same draws whatever the split of the campaign into invocations
    assert {k: r["overrides"] for k, r in more.records.items()} == \
        {k: mc.overrides_for(scenario, k, 1234) for k in range(8)}


def test_retry_failed_reruns_only_the_failed(scenario, client, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "raise_2").touch()
    first = campaign(scenario, client, out, runs=4)
    assert first.records[2]["status"] == "failed"
    (out / "raise_2").unlink()
    assert campaign(scenario, client, out, runs=4).executed == []
    retried = campaign(scenario, client, out, runs=4, retry_failed=True)
    assert retried.executed == [2] and retried.records[2]["status"] == "ok"
    assert retried.records[2]["overrides"] == first.records[2]["overrides"]


def test_another_campaign_in_the_same_folder_is_refused(scenario, client, tmp_path):
    out = tmp_path / "out"
    campaign(scenario, client, out, runs=2)
    with pytest.raises(mc.CampaignError, match="seed"):
        campaign(scenario, client, out, runs=2, seed=99)
    scenario.write_text(SCENARIO.replace("low = 2.0", "low = 3.0"))
    with pytest.raises(mc.CampaignError, match="definition"):
        campaign(scenario, client, out, runs=2)


def test_one_campaign_process_per_folder(scenario, client, tmp_path):
    out = tmp_path / "out"
    campaign(scenario, client, out, runs=1)
    with mc.Ledger(out / mc.LEDGER):               # as if another process were running it
        with pytest.raises(mc.CampaignError, match="another campaign process"):
            campaign(scenario, client, out, runs=2)
    assert campaign(scenario, client, out, runs=2).executed == [1]


# ---------------------------------------------------------------------------- table and statistics
def test_table_success_and_statistics(failing):
    path, out, result = failing
    tab, stats = result.table, result.statistics
    assert tab["run"] == list(range(8))
    rate = np.array(tab["draw.rate.magnitude"])
    # default criterion: settles by `after` = 40 s; the fake settles at 20 s/rpm below 1.5 rpm
    expected = [st == "ok" and w < RATE_LIMIT for st, w in zip(tab["status"], rate)]
    assert tab["success"] == expected
    assert result.campaign.success == {"pointing.settles_at_s": {"max": 40.0}}
    assert stats["success"]["count"] == sum(expected) and stats["recorded"] == 8
    assert stats["failed"] == 2 and stats["completed"] == 6
    ok = np.array([s == "ok" for s in tab["status"]])
    final = np.array(tab["pointing.final_deg"], dtype=float)[ok]
    col = stats["columns"]["pointing.final_deg"]
    assert col["n"] == 6 and col["mean"] == pytest.approx(final.mean(), rel=1e-15)
    assert col["max"] == final.max() and col["p50"] == pytest.approx(np.median(final), rel=1e-15)
    assert tab["actuators.peak_wheel_torque_Nm[1]"][0] == pytest.approx(rate[0] * 1e-4, rel=1e-15)
    assert tab["modes.final"][0] == "NOMINAL" and "modes.segments" not in tab
    worst = stats["criteria"]["pointing.settles_at_s"]
    settle = [v for v, k in zip(tab["pointing.settles_at_s"], ok) if k]
    if None in settle:
        assert worst["worst_value"] is None
    else:
        assert worst["worst_value"] == max(settle)
    assert tab["failed_criteria"][3] == "run failed"


def test_tables_on_disk_round_trip(failing):
    path, out, result = failing
    assert cr.read_parquet(out / "runs.parquet") == {
        c: [None if v is None else v for v in vals] for c, vals in result.table.items()}
    header = (out / "runs.csv").read_text().splitlines()[0].split(",")
    assert header == list(result.table)
    assert json.loads((out / "statistics.json").read_text()) == result.statistics
    page = (out / "report.html").read_text()
    assert "2 of them did not complete" in page
    assert f"adcs-cosim run {path} --mc-run 5 --mc-seed 1234" in page
    assert (out / "mc_scatter_00.png").stat().st_size > 1000 and (out / "mc_hist_00.png").exists()


def test_reproduce_command_carries_the_campaign_stop_time(scenario):
    camp = mc.load_campaign(scenario)
    assert cr.reproduce_command(camp, 3) == f"adcs-cosim run {camp.path} --mc-run 3 --mc-seed 1234"
    camp.stop_time = 60.5                                   # --stop given to the campaign
    assert cr.reproduce_command(camp, 3).endswith("--mc-seed 1234 --stop 60.5")
    assert cr.reproduce_command(mc.load_campaign("goliat-case1", {"seed": 2}), 0) == \
        "adcs-cosim run goliat-case1 --mc-run 0 --mc-seed 2"


@pytest.mark.parametrize("x, n", [(0, 8), (5, 8), (8, 8), (97, 100)])
def test_clopper_pearson_interval(x, n):
    """The bounds are where the binomial tail probabilities equal 2.5 %."""
    lo, hi = cr.clopper_pearson(x, n)
    if x > 0:
        assert binom.sf(x - 1, n, lo) == pytest.approx(0.025, rel=1e-9)
    else:
        assert lo == 0.0
    if x < n:
        assert binom.cdf(x, n, hi) == pytest.approx(0.025, rel=1e-9)
    else:
        assert hi == 1.0


def test_criteria_semantics():
    crit = {"a.x": {"max": 1.0}, "a.y": {"min": 2.0}, "a.z": {}}
    assert cr.failed_criteria({"status": "ok", "a.x": 1.0, "a.y": 2.0, "a.z": 0.0}, crit) == []
    assert cr.failed_criteria({"status": "ok", "a.x": 1.5, "a.y": 1.0, "a.z": None}, crit) == [
        "a.x = 1.5 > 1", "a.y = 1 < 2", "a.z missing"]
    assert cr.failed_criteria({"status": "ok", "a.x": math.nan, "a.y": 3.0, "a.z": 1.0}, crit) == ["a.x missing"]
    assert cr.failed_criteria({"status": "failed"}, crit) == ["run failed"]
    assert mc.default_criteria({"pointing": {"threshold_deg": 2.0}, "detumble": {}, "modes": {}}) == {
        "pointing.settles_at_s": {}, "detumble.time_to_detumble_s": {}}


def test_default_pointing_criterion_is_the_kpi_threshold_after_the_window_start():
    """settles_at_s <= after  <=>  the pointing error stays below threshold from `after` on,
    with the orchestrator's own KPI definition."""
    from orchestration.analysis import kpi
    t = np.arange(0.0, 101.0, 1.0)
    for settle_time, expect in ((30.0, True), (40.0, True), (41.0, False), (1e9, False)):
        err = np.where(t < settle_time, 10.0, 1.0)                 # deg
        half = np.radians(err) / 2.0
        sig = np.zeros(len(t), dtype=[("time", float)] + [(f"plant.q_BO[{k}]", float) for k in (1, 2, 3, 4)])
        sig["time"], sig["plant.q_BO[1]"], sig["plant.q_BO[4]"] = t, np.sin(half), np.cos(half)
        result = kpi.pointing(sig, {"threshold_deg": 5.0, "after": 40.0}, {})
        row = {"status": "ok", **cr.flatten({"pointing": result})}
        ok = not cr.failed_criteria(row, mc.default_criteria({"pointing": {"after": 40.0}}))
        assert ok == expect == (result["max_deg"] < 5.0)


def test_malformed_campaigns_are_rejected(tmp_path):
    path = tmp_path / "s.toml"
    for table, match in (("runs = -1", "runs"), ("seeds = 3", "unknown keys"), ("stop_time = 0", "stop_time"),
                         ('success = { "pointing.max_deg" = 5.0 }', "success")):
        path.write_text(SCENARIO.split("[montecarlo]")[0] + "[montecarlo]\n" + table + "\n")
        with pytest.raises(mc.CampaignError, match=match):
            mc.load_campaign(path)
    path.write_text(SCENARIO.split("[montecarlo]")[0])
    with pytest.raises(mc.CampaignError, match="no \\[montecarlo\\]"):
        mc.load_campaign(path)


# ---------------------------------------------------------------------------- a real campaign
REAL = {"runs": 3, "seed": 5, "stop_time": 20.0, "dispersions": {
    "attitude": {"kind": "uniform_so3"},
    "rate": {"kind": "rate", "magnitude": {"uniform": [0.0, 0.5]}},
    "inertia": {"kind": "scale", "target": "plant.J_B", "factor": {"normal": [1.0, 0.03]}},
    "gyro_bias": {"kind": "normal", "target": "sensors.gyro_bias_deg_h", "sigma": 10.0},
    "seed": {"kind": "seed"}}}


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    from orchestration.ssp.package import build_ssp
    from support.builds import HAVE_FMUS
    if not HAVE_FMUS:
        pytest.skip("build/fmus lacks an FMU: run `make build`")
    return build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")


def test_real_campaign_run_reproduces_bit_for_bit(client, ssp, tmp_path):
    from orchestration.api import run_scenario
    result = mc.run_campaign("goliat-case1", out_dir=tmp_path / "mc", client=client, table=REAL,
                             ssp=ssp, progress=False, report=False)
    assert [r["status"] for r in result.records.values()] == ["ok"] * 3, \
        [r.get("error") for r in result.records.values()]
    nominal = mc.nominal_values(result.campaign, ["plant.J_B"], ssp)["plant.J_B"]
    assert nominal == [[1.651e-3, 0.0, 0.0], [0.0, 1.651e-3, 0.0], [0.0, 0.0, 1.680e-3]]  # Goliat set
    k = 1
    sc, overrides = mc.prepare_run("goliat-case1", k, 5, table=REAL, ssp=ssp)
    assert sc.stop_time == 20.0 and overrides == result.records[k]["overrides"]
    again = run_scenario(sc, overrides=overrides, out_dir=tmp_path / "again", ssp=ssp, plots=False)
    campaign_csv = (mc.run_dir(result.out_dir, k) / "signals.csv").read_bytes()
    assert (tmp_path / "again" / "signals.csv").read_bytes() == campaign_csv
    assert json.loads(json.dumps(again.kpis)) == result.records[k]["kpis"]
    # the draws reached the FMUs: the initial attitude relative to LVLH is the drawn q0
    q_bl = np.array([again.signals[f"plant.q_BL[{i}]"][0] for i in (1, 2, 3, 4)])
    q0 = np.array(overrides["plant.q0"])
    assert min(np.abs(q_bl - q0).max(), np.abs(q_bl + q0).max()) < 1e-12
    other = (mc.run_dir(result.out_dir, 2) / "signals.csv").read_bytes()
    assert other != campaign_csv


def test_a_campaign_runs_in_process_by_default_and_through_fmi_alike(client, ssp, tmp_path):
    runs = {}
    for engine in ("inprocess", "fmi"):
        result = mc.run_campaign("goliat-case1", 2, out_dir=tmp_path / engine, client=client, table=REAL,
                                 ssp=ssp, progress=False, report=False, engine=engine)
        assert [r["status"] for r in result.records.values()] == ["ok"] * 2
        runs[engine] = [(mc.run_dir(result.out_dir, k) / "summary.json", mc.run_dir(result.out_dir, k) / "signals.csv")
                        for k in (0, 1)]
    for (s_in, csv_in), (s_fmi, csv_fmi) in zip(runs["inprocess"], runs["fmi"]):
        assert csv_in.read_bytes() == csv_fmi.read_bytes()
        assert [json.loads(s.read_text())["engine"] for s in (s_in, s_fmi)] == ["inprocess", "fmi"]
    with pytest.raises(ScenarioError, match="unknown engine 'jit'"):
        mc.run_campaign("goliat-case1", 1, out_dir=tmp_path / "jit", client=client, table=REAL, ssp=ssp,
                        progress=False, report=False, engine="jit")


def test_command_line_on_a_scheduler_and_resume(client, ssp, tmp_path, capsys):
    from orchestration.cli import main
    from orchestration.scenario.definition import scenario_paths
    path = tmp_path / "g1-mc.toml"   # goliat-case1 with a small campaign of its own instead of the file's
    path.write_text(scenario_paths()["goliat-case1"].read_text().split("\n[montecarlo]")[0] + """
[montecarlo]
runs = 2
seed = 8
stop_time = 10.0

[montecarlo.dispersions.attitude]
kind = "uniform_so3"

[montecarlo.dispersions.seed]
kind = "seed"
""")
    argv = ["montecarlo", str(path), "--scheduler", client.scheduler.address, "--out", str(tmp_path / "out"),
            "--ssp", str(ssp), "--quiet"]
    assert main(argv) == 0
    assert "2 of 2 runs recorded (2 run now), 2 completed, 0 failed" in capsys.readouterr().out
    assert main(argv + ["--runs", "3"]) == 0
    assert "3 of 3 runs recorded (1 run now)" in capsys.readouterr().out
    table = cr.read_parquet(tmp_path / "out" / "runs.parquet")
    assert table["run"] == [0, 1, 2] and table["status"] == ["ok"] * 3
    assert main(argv + ["--seed", "9"]) == 1
    assert "holds another campaign" in capsys.readouterr().err
