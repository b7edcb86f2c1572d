"""Page load of the reports in headless Chromium: `python benchmarks/report_load.py [--loads 5]
[--screenshots DIR]` (after `make build`, with chromium installed: tools/system-deps --test).

Writes a 5-hour run at 1 s (conasat-nominal, 18000 s, 18001 samples of ~80 signals), the
same with dumping off, their comparison and a small campaign, then opens each page --loads
times in a fresh tab (tests/support/browser.py) and prints the medians of:
  load        navigation start to the load event: HTML, plotly.min.js and the data parsed
              (the first row, a page with plotly.min.js alone, is Plotly's own share)
  first plots ... to every plot on the first screen drawn, the page opened at its plots
  cpu         CPU time of all Chromium processes until then (steady when the machine is busy)
  all plots   ... to every plot drawn, the page scrolled through from top to bottom
  zoom        a zoom on the first time panel until every time panel has followed it
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from support import browser  # noqa: E402


def pages(work: Path) -> dict[str, tuple[Path, str]]:
    from distributed import Client, LocalCluster

    from orchestration.api import compare_runs, run_scenario
    from orchestration.campaign.montecarlo import run_campaign
    nominal = run_scenario("conasat-nominal", out_dir=work / "nominal", engine="inprocess").out_dir
    nodump = run_scenario("conasat-nominal", out_dir=work / "nodump", engine="inprocess",
                          overrides={"adcs_fsw.dump_on": False}).out_dir
    compare = compare_runs([nominal, nodump], out_dir=work / "compare").page
    table = {"runs": 20, "seed": 3, "stop_time": 40.0, "dispersions": {"attitude": {"kind": "uniform_so3"}}}
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, Client(cluster) as c:
        campaign = run_campaign("goliat-case1", out_dir=work / "campaign", client=c, table=table,
                                progress=False).report
    blank = work / "blank.html"   # Plotly's own cost in this browser: its script and nothing else
    blank.write_text("<!DOCTYPE html><html><head><script src='nominal/plotly.min.js'></script></head>"
                     "<body><div id='plots'></div></body></html>")
    return {"plotly.min.js alone": (blank, ""),
            "run report, 5 h at 1 s": (nominal / "report.html", "#plots"),
            "comparison, 2 x 5 h at 1 s": (compare, "#signals"),
            "campaign report, 20 runs": (campaign, "#distributions")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--loads", type=int, default=5)
    ap.add_argument("--screenshots", type=Path, help="save a screenshot of each page here")
    args = ap.parse_args(argv)
    reason = browser.unavailable()
    if reason:
        print(f"skipped: {reason}")
        return 1
    with tempfile.TemporaryDirectory() as tmp, browser.launched() as chromium:
        print(f"{'page':30} {'MB':>5} {'load':>8} {'first plots':>12} {'cpu':>8} {'all plots':>10} {'zoom':>8}")
        for name, (path, anchor) in pages(Path(tmp)).items():
            rows = []
            for k in range(args.loads):
                loaded = browser.open_report(chromium, path, anchor=anchor, timeout_s=300)
                timed = "report, 5 h" in name or "comparison" in name
                if timed:   # back at the page's first plots, every one of them drawn by now
                    loaded.page.eval_on_selector(".plot[data-panel]", "e => e.scrollIntoView()")
                zoom = browser.zoom_ms(loaded, 0.5, 0.8) if timed else float("nan")
                rows.append((loaded.load_ms, loaded.first_plots_ms, loaded.first_plots_cpu_ms, loaded.all_plots_ms, zoom))
                if k == 0 and args.screenshots and anchor:
                    args.screenshots.mkdir(parents=True, exist_ok=True)
                    loaded.page.evaluate(f"document.querySelector('{anchor}').scrollIntoView()")
                    loaded.page.screenshot(path=str(args.screenshots / (name.split(",")[0].replace(" ", "_") + ".png")))
                loaded.page.close()
            med = [statistics.median(col) for col in zip(*rows)]
            js = next(p for p in (path.parent / "plotly.min.js", path.parent / "nominal" / "plotly.min.js") if p.exists())
            size = (path.stat().st_size + js.stat().st_size) / 1e6
            print(f"{name:30} {size:5.1f} {med[0]:7.0f}ms {med[1]:10.0f}ms {med[2]:6.0f}ms {med[3]:8.0f}ms "
                  f"{med[4]:6.0f}ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
