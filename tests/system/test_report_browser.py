"""The reports in a real browser: headless Chromium (Debian's chromium, driven by Playwright;
tests/support/browser.py) opens a run report and a campaign report from disk; the DOM shows that every
plot was drawn, the page asked nothing of the network, and a screenshot is taken. Without
Chromium (or Playwright) the module is skipped with the reason; `tools/system-deps --test` installs it.
"""
from __future__ import annotations

import re

import pytest

from orchestration.ssp.package import SSP_FILE
from support import browser

REASON = browser.unavailable() or (None if SSP_FILE.exists() else f"{SSP_FILE} is missing: run `make build`")
pytestmark = pytest.mark.skipif(REASON is not None, reason=REASON or "")


@pytest.fixture(scope="module")
def chromium():
    with browser.launched() as b:
        yield b


@pytest.fixture(scope="module")
def run_report(tmp_path_factory):
    from orchestration.api import run_scenario
    result = run_scenario("goliat-case1", out_dir=tmp_path_factory.mktemp("goliat"), engine="inprocess")
    return result.out_dir / "report.html"


@pytest.fixture(scope="module")
def campaign_report(tmp_path_factory):
    """Four runs of goliat-case1 from random attitudes, stopped at 30 s: some miss the 0.5 deg
    requirement (at 40 s all four meet it), so the report links failed runs as well as the
    worst ones."""
    from distributed import Client, LocalCluster

    from orchestration.campaign.montecarlo import run_campaign
    table = {"runs": 4, "seed": 11, "stop_time": 30.0, "dispersions": {"attitude": {"kind": "uniform_so3"}}}
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        result = run_campaign("goliat-case1", out_dir=tmp_path_factory.mktemp("campaign"), client=client,
                              table=table, progress=False)
    return result


def check_page(chromium, path, screenshot, expected: set[str], at: str):
    loaded = browser.open_report(chromium, path)
    plots = loaded.plots()
    assert {p["id"] for p in plots} >= expected
    for p in plots:
        assert p["rendered"] and p["error"] is None, p
        assert p["svg"] > 0, p
        assert p["traces"] > 0 or (p["id"] == "attitude" and p["gl"] > 0), p
    assert loaded.network() == [], "the page reached for the network"
    assert loaded.errors == [] or all("GL Driver" in e or "willReadFrequently" in e for e in loaded.errors), loaded.errors
    loaded.page.eval_on_selector(at, "e => e.scrollIntoView()")
    loaded.page.wait_for_timeout(500)
    loaded.page.screenshot(path=str(screenshot), full_page=False)
    assert screenshot.stat().st_size > 10_000
    return loaded


def test_run_report_draws_every_plot_offline(chromium, run_report, tmp_path):
    loaded = check_page(chromium, run_report, tmp_path / "run_report.png",
                        {"pointing", "euler", "estimation", "rates", "wheel_torque", "modes", "attitude"}, "#plots")
    # the time axes are linked: zooming one panel zooms those on screen, and the others as they come into view
    loaded.page.eval_on_selector(".plot[data-panel='pointing']", "e => e.scrollIntoView()")
    assert browser.zoom_ms(loaded, 10.0, 20.0) > 0.0
    browser.follows(loaded, ".plot[data-panel='modes']", 10.0, 20.0)
    # the attitude slider moves the view and the cursor on the time panels
    loaded.page.eval_on_selector(".slider input", "s => { s.value = '500'; s.dispatchEvent(new Event('input')); }")
    assert "t (s) = 50" in loaded.page.inner_text(".slider .readout")
    loaded.page.eval_on_selector(".plot[data-panel='pointing']", "e => e.scrollIntoView()")
    loaded.page.wait_for_function("""() => (document.querySelector(".plot[data-panel='pointing']").layout.shapes || [])
        .some(s => s.name === 'cursor' && Math.abs(s.x0 - 50.0) < 1e-9)""")
    print(f"run report: load {loaded.load_ms:.0f} ms, all plots {loaded.all_plots_ms:.0f} ms; "
          f"screenshot {tmp_path / 'run_report.png'}")


def test_campaign_report_draws_every_plot_and_links_the_failed_and_worst_runs(chromium, campaign_report, tmp_path):
    out = campaign_report.out_dir
    page = (out / "report.html").read_text()
    links = sorted(set(re.findall(r"href='(runs/run_\d+/report\.html)'", page)))
    unsuccessful = [k for k, ok in zip(campaign_report.table["run"], campaign_report.table["success"]) if not ok]
    worst = {c["worst_run"] for c in campaign_report.statistics["criteria"].values()}
    assert unsuccessful, "the campaign was meant to hold failed runs"
    assert links == sorted(f"runs/run_{k:05d}/report.html" for k in set(unsuccessful) | worst)
    check_page(chromium, out / "report.html", tmp_path / "campaign_report.png", {"dist0", "dist1", "dist2"},
               "#distributions")
    # a linked run report loads Plotly from the campaign's copy and draws offline too
    check_page(chromium, out / links[0], tmp_path / "campaign_run.png", {"pointing", "attitude"}, "#requirements")
