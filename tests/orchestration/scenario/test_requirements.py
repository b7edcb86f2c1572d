"""The requirement table (orchestration/scenario/requirements.py): parsing a scenario's
[[requirements]], value, margin and verdict on hand-made KPIs, the table in summary.json and
the report, `adcs-cosim run --strict`, and requirements as a campaign's default criteria."""
from __future__ import annotations

import json

import pytest

from orchestration.campaign import report as cr
from orchestration.campaign import montecarlo as mc
from orchestration.scenario import requirements as req
from orchestration.cli import EXIT_REQUIREMENT_FAILED, main
from orchestration.errors import ScenarioError
from orchestration.scenario.definition import SCENARIO_DIR, load_scenario

KPIS = {"pointing": {"max_deg": 1.5, "settles_at_s": None, "final_deg": 0.2},
        "actuators": {"peak_wheel_torque_Nm": [6.25e-4, 4.0e-4, 6.3e-4, 0.0]},
        "modes": {"entered_s": {"NOMINAL": 120.0}, "switches": 2}}


def _req(kpi, **limits):
    return req.Requirement(id=kpi, text=kpi, kpi=kpi, max=limits.get("max"), min=limits.get("min"))


def _one(requirement, kpis=KPIS):
    return req.evaluate([requirement], kpis)[0]


def test_a_met_maximum_has_a_positive_margin_in_the_kpis_unit():
    row = _one(_req("pointing.max_deg", max=2.0))
    assert row["value"] == 1.5 and row["margin"] == 0.5 and row["passed"] and row["unit"] == "deg"
    assert row["element"] is None


def test_a_missed_minimum_fails_with_a_negative_margin():
    row = _one(_req("modes.entered_s.NOMINAL", min=300.0))
    assert row["value"] == 120.0 and row["margin"] == -180.0 and not row["passed"] and row["unit"] == "s"


def test_a_range_takes_the_nearer_limit():
    row = _one(_req("pointing.final_deg", min=0.1, max=1.0))
    assert row["margin"] == pytest.approx(0.1) and row["passed"]


def test_the_limit_itself_passes():
    assert _one(_req("modes.switches", max=2))["passed"]


def test_a_vector_is_judged_by_its_worst_element():
    row = _one(_req("actuators.peak_wheel_torque_Nm", max=6.25e-4))
    assert row["element"] == "[3]" and row["value"] == 6.3e-4 and not row["passed"]
    assert row["margin"] == pytest.approx(-5e-6) and row["unit"] == "N.m"
    low = _one(_req("actuators.peak_wheel_torque_Nm", min=1e-4))
    assert low["element"] == "[4]" and low["value"] == 0.0 and not low["passed"]


@pytest.mark.parametrize("kpi", ["pointing.settles_at_s", "pointing.p95_deg", "detumble.time_to_detumble_s"])
def test_a_value_the_run_did_not_produce_fails(kpi):
    row = _one(_req(kpi, max=1e9))
    assert row["value"] is None and row["margin"] is None and not row["passed"]


def test_verdict_counts():
    rows = req.evaluate([_req("pointing.max_deg", max=2.0), _req("modes.switches", max=1)], KPIS)
    assert req.verdict(rows) == {"met": 1, "failed": 1, "all_met": False}
    assert req.verdict([]) == {"met": 0, "failed": 0, "all_met": None}


@pytest.mark.parametrize("table, message", [
    ({"id": "a", "text": "t", "kpi": "pointing.max_deg"}, "give max, min or both"),
    ({"id": "a", "text": "t", "kpi": "detumble.time_to_detumble_s", "max": 1.0}, "needs [kpis.detumble]"),
    ({"id": "a", "text": "t", "kpi": "pointing.max_deg", "max": "2"}, "is not a finite number"),
    ({"id": "a", "text": "t", "kpi": "pointing.max_deg", "max": 2.0, "unit": "deg"}, "unknown keys ['unit']"),
    ({"id": "", "text": "t", "kpi": "pointing.max_deg", "max": 2.0}, "id must be a non-empty string"),
])
def test_malformed_requirements_are_refused_naming_the_entry(table, message):
    with pytest.raises(ScenarioError, match=f"f.toml: requirements\\[0\\].*{message.replace('[', '.').replace(']', '.')}"):
        req.parse([table], "f.toml", {"pointing": {}})


def test_an_id_used_twice_is_refused():
    t = {"id": "a", "text": "t", "kpi": "pointing.max_deg", "max": 2.0}
    with pytest.raises(ScenarioError, match="id 'a' is used twice"):
        req.parse([t, t], "f.toml", {"pointing": {}})


def test_every_shipped_scenario_declares_requirements_with_the_papers_figure():
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        sc = load_scenario(path)
        assert sc.requirements, path.name
        assert all(r.paper for r in sc.requirements), path.name


# ---------------------------------------------------------------------------- through a run
STRICT = """\
name = "strict-check"
parameter_set = "Goliat"
stop_time = 5.0

[parameters]
"plant.att0_euler_deg" = [-117.74, 172.71, -82.29]

[kpis.pointing]
threshold_deg = 0.5

[[requirements]]
id = "impossible"
text = "Attitude error at 5 s below a micro-degree"
kpi = "pointing.final_deg"
max = 1e-6
paper = "none: a requirement made to fail"

[[requirements]]
id = "easy"
text = "Attitude error at 5 s below 180 deg"
kpi = "pointing.final_deg"
max = 180.0
"""


@pytest.fixture(scope="module")
def strict_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("strict")
    (tmp / "strict.toml").write_text(STRICT)
    return tmp


def test_strict_exits_non_zero_on_a_failed_requirement_and_summary_carries_the_table(strict_run, capsys):
    out = strict_run / "run"
    args = ["run", str(strict_run / "strict.toml"), "--engine", "inprocess", "--quiet", "--out", str(out)]
    assert main(args + ["--strict"]) == EXIT_REQUIREMENT_FAILED
    text = capsys.readouterr().out
    assert "requirements: 1 of 2 met" in text and "FAILED impossible" in text
    summary = json.loads((out / "summary.json").read_text())
    rows = {r["id"]: r for r in summary["requirements"]}
    assert not rows["impossible"]["passed"] and rows["easy"]["passed"]
    assert rows["easy"]["value"] == summary["kpis"]["pointing"]["final_deg"]
    assert rows["easy"]["margin"] == pytest.approx(180.0 - rows["easy"]["value"])
    assert summary["verdict"] == {"met": 1, "failed": 1, "all_met": False}
    page = (out / "report.html").read_text()
    assert page.index("Attitude error at 5 s below a micro-degree") < page.index("KPI details")
    assert "1 of 2 requirements met" in page and "FAIL" in page and "none: a requirement made to fail" in page
    assert main(args) == 0                                    # without --strict the run itself succeeded


# ---------------------------------------------------------------------------- campaigns
def test_requirements_are_a_campaigns_default_criteria(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(STRICT + "\n[montecarlo]\nruns = 2\n")
    camp = mc.load_campaign(path)
    assert camp.success == {"requirement.impossible": {"max": 1e-6}, "requirement.easy": {"max": 180.0}}
    records = {0: {"status": "ok", "kpis": {"pointing": {"final_deg": 3.0}}},
               1: {"status": "failed", "kpis": {}, "error": "boom"}}
    table = cr.build_table(records, camp.success, camp.requirements)
    assert table["requirement.easy"] == [3.0, None] and table["requirement.impossible"] == [3.0, None]
    assert table["success"] == [False, False]
    assert table["failed_criteria"][0] == "requirement.impossible = 3 > 1e-06"
