"""report.html: the page a person reads after a run.

It opens with the requirement table (requirement, value, limit, margin, pass or fail, the
paper's figure), then the KPI details grouped with readable names and units, the interactive
time plots (zoom, pan, hover, time axes linked, eclipses and mode segments shaded, a linear/log
switch on the errors), the attitude view with its time slider, and the run's events,
overrides, warnings, timing and PNG figures. Everything comes from summary.json and
signals.csv, so `rebuild_report(run_dir)` writes the same page for any run folder (a campaign's
runs, which record no plots). Plotly's script is saved beside the page: no network when opened.
"""
from __future__ import annotations

import html
import json
from pathlib import Path

from orchestration.analysis import attitude_view, kpi_labels, time_panels
from orchestration.analysis.kpi import flatten
from orchestration.analysis.plots import PLOT_SIGNALS
from orchestration.analysis.webpage import (
    MODE_COLORS,
    PLOTLY_JS,
    fmt,
    page,
    plotly_js,
    table,
    verdict_cell,
    write,
)
from orchestration.engine.recorder import read_signals

REPORT_FILES = ["report.html", PLOTLY_JS]
REPORT_SIGNALS = list(dict.fromkeys(PLOT_SIGNALS + time_panels.SIGNALS + attitude_view.SIGNALS))
CONTEXT = attitude_view.CONTEXT
_TIMING = [("wall_s", "Wall time", "s"), ("cpu_s", "CPU time", "s"), ("real_time_factor", "Real-time factor", ""),
           ("steps", "Communication steps", ""), ("per_step_us", "Per step", "µs"), ("loop", "Master loop", "")]


def limit_text(row: dict) -> str:
    lo, hi, unit = row["min"], row["max"], row["unit"]
    if lo is not None and hi is not None:
        return f"{fmt(lo, unit)} to {fmt(hi, unit)}"
    return f"&le; {fmt(hi, unit)}" if hi is not None else f"&ge; {fmt(lo, unit)}"


def value_text(row: dict) -> str:
    if row["value"] is None:
        return "<span class='fail'>no value</span>"
    where = (f" <span class='note'>({html.escape(kpi_labels.name(row['kpi'] + row['element']))})</span>"
             if row["element"] else "")
    return fmt(row["value"], row["unit"]) + where


def margin_text(row: dict) -> str:
    if row["margin"] is None:
        return "&ndash;"
    return ("+" if row["margin"] >= 0 else "") + fmt(row["margin"], row["unit"])


def requirement_table(rows: list[dict]) -> str:
    if not rows:
        return "<p class='note'>The scenario declares no requirements ([[requirements]] in its file).</p>"
    return table(["requirement", "value", "limit", "margin", "verdict", "paper", "KPI"],
                 [[html.escape(r["text"]), value_text(r), limit_text(r), margin_text(r), verdict_cell(r["passed"]),
                   html.escape(r["paper"]) or "&ndash;", f"<code>{html.escape(r['kpi'])}</code>"] for r in rows],
                 cls="requirements", row_classes=["ok" if r["passed"] else "bad" for r in rows])


def verdict_line(summary: dict) -> str:
    v = summary.get("verdict") or {}
    if not summary.get("requirements"):
        return ""
    cls = "pass" if v.get("all_met") else "fail"
    return (f"<p class='verdict {cls}'>{v['met']} of {v['met'] + v['failed']} requirements met"
            + (f", {v['failed']} failed" if v["failed"] else "") + "</p>")


def _records(name: str, records: list[dict]) -> str:
    if name == "segments":
        return table(["mode", "from", "to", "duration"],
                     [[f"<span class='chip' style='background:{MODE_COLORS.get(s['name'], '#999')}'></span>"
                       f"{html.escape(s['name'])}", fmt(s["start_s"], "s"), fmt(s["end_s"], "s"),
                       fmt(s["end_s"] - s["start_s"], "s")] for s in records])
    return table(["from", "to", "duration"],
                 [[fmt(r["start_s"], "s"), fmt(r["end_s"], "s"), fmt(r["duration_s"], "s")] for r in records])


def kpi_sections(kpis: dict) -> str:
    """One table per KPI: readable name, value with its unit, and the flattened key that
    requirements and campaign criteria use; lists of records (mode segments, eclipses) as tables."""
    parts = []
    for group, values in kpis.items():
        parts.append(f"<h3>{html.escape(kpi_labels.group(group))}</h3>")
        if "error" in values:
            parts.append(f"<p class='fail'>{html.escape(values['error'])}</p>")
            continue
        flat = flatten({group: values})
        parts.append(table(["quantity", "value", "key"],
                           [[html.escape(kpi_labels.name(k)), fmt(v, kpi_labels.unit(k)), f"<code>{html.escape(k)}</code>"]
                            for k, v in flat.items()], cls="kpis"))
        for name, records in values.items():
            if isinstance(records, list) and records and isinstance(records[0], dict):
                parts.append(f"<h4>{'Mode segments' if name == 'segments' else 'Intervals'}</h4>"
                             + _records(name, records))
    return "\n".join(parts)


def plot_section(data: dict) -> str:
    tp = data["timeplots"]
    if not tp["panels"]:
        return "<p class='note'>No signals to plot.</p>"
    used = list(dict.fromkeys(m["name"] for m in tp["bands"]["modes"]))
    key = "".join(f"<span class='chip' style='background:{MODE_COLORS.get(m, '#999')}'></span>{html.escape(m)} "
                  for m in used)
    return ("<p class='note'>Drag to zoom (every plot follows), double-click to zoom out, shift-drag or the "
            "toolbar to pan; hover for values; click a plot to move the attitude view there. Grey: eclipse "
            f"(illumination below 0.5). Top strip: mode {key}. Dashed red: a requirement's limit.</p>"
            + "".join(f"<div class='plot' data-panel='{p['id']}'></div>" for p in tp["panels"]))


def attitude_section(view: dict | None) -> str:
    if view is None:
        return "<p class='note'>The target frame's attitude was not recorded.</p>"
    return (f"<p class='note'>Unit vectors in the {html.escape(view['frame'])} ({', '.join(map(html.escape, view['axes']))}): "
            "the body axes, the directions to the sun, to nadir and of the geomagnetic field; thin: the path "
            "of the body axis meant to point at nadir over the whole run. Drag to turn the view.</p>"
            "<div id='attitude' class='plot3d'></div>")


def _overrides(summary: dict) -> str:
    rows = [[f"<code>{html.escape(k)}</code>", fmt(v)] for k, v in summary.get("overrides", {}).items()]
    return table(["variable", "value"], rows) if rows else "<p class='note'>None.</p>"


def _events(summary: dict) -> str:
    rows = [[fmt(e["time"], "s"), fmt(e["applied_at"], "s"), html.escape(e["label"])] for e in summary.get("events", [])]
    return table(["requested", "applied", "event"], rows) if rows else "<p class='note'>None.</p>"


def _timing(summary: dict) -> str:
    t = summary.get("timing", {})
    return table(["", ""], [[name, fmt(t[k], unit)] for k, name, unit in _TIMING if k in t])


def _figures(summary: dict) -> str:
    pngs = [f for f in summary.get("files", []) if f.endswith(".png")]
    if not pngs:
        return "<p class='note'>No PNG figures for this run.</p>"
    return "<div class='figures'>" + "".join(
        f"<a href='{html.escape(f)}'><img src='{html.escape(f)}' alt='{html.escape(f)}' loading='lazy'></a>"
        for f in pngs) + "</div>"


def render(summary: dict, signals, plotly_src: str = PLOTLY_JS) -> str:
    """The page's HTML."""
    ctx = summary.get("context", {})
    plots = time_panels.Plots()
    enough = len(signals) > 1
    timeplots = (time_panels.run_plots(signals, ctx, summary.get("requirements", []), summary.get("events", []),
                                       plots) if enough else {"panels": [], "bands": {"modes": []}})
    view = attitude_view.attitude_view(signals, ctx, plots) if enough else None
    data = {"arrays": plots.arrays, "timeplots": timeplots, "attitude": view}
    status = ("<p class='status ok'>Run complete" if summary["complete"] else
              f"<p class='status bad'>Run INCOMPLETE: {html.escape(summary.get('error') or '')}")
    status += (f"; parameter set {html.escape(summary['parameter_set'])}; {fmt(summary['start_time'], 's')} to "
               f"{fmt(summary['stop_time'], 's')} (reached {fmt(summary['reached_time'], 's')}), step "
               f"{fmt(summary['step'], 's')}, recorded every {fmt(summary.get('record_interval'), 's')}; engine "
               f"{html.escape(summary.get('engine', ''))}.</p>")
    warnings = "".join(f"<li>{html.escape(w)}</li>" for w in summary.get("warnings", []))
    body = f"""<header><h1>{html.escape(summary['scenario'])}</h1>
<p class='description'>{html.escape(summary.get('description', ''))}</p>{status}{verdict_line(summary)}</header>
<nav><a href='#requirements'>Requirements</a> <a href='#kpis'>KPIs</a> <a href='#plots'>Plots</a>
<a href='#attitude-view'>Attitude</a> <a href='#run'>Run</a> <a href='#figures'>PNG figures</a>
<a href='summary.json'>summary.json</a> <a href='signals.csv'>signals.csv</a></nav>
<h2 id='requirements'>Requirements</h2>{requirement_table(summary.get('requirements', []))}
<h2 id='kpis'>KPI details</h2>{kpi_sections(summary.get('kpis', {}))}
<h2 id='plots'>Time plots</h2>{plot_section(data)}
<h2 id='attitude-view'>Attitude view</h2>{attitude_section(view)}
<h2 id='run'>The run</h2>{"<h3>Warnings</h3><ul>" + warnings + "</ul>" if warnings else ""}
<h3>Events</h3>{_events(summary)}<h3>Overrides</h3>{_overrides(summary)}<h3>Timing</h3>{_timing(summary)}
<h2 id='figures'>PNG figures (for documents)</h2>{_figures(summary)}"""
    return page(summary["scenario"], body, data, plotly_src)


def write_report(out: Path, summary: dict, signals, plotly_src: str | None = None) -> Path:
    """report.html in `out`, with plotly.min.js beside it (or `plotly_src`, a path relative
    to the page, e.g. a campaign's shared copy)."""
    out = Path(out)
    src = plotly_src if plotly_src is not None else plotly_js(out)
    return write(out / "report.html", render(summary, signals, src))


def rebuild_report(run_dir: Path, plotly_src: str | None = None) -> Path:
    """report.html of a run folder from its summary.json and signals.csv."""
    run_dir = Path(run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    types = {c["name"]: c["type"] for c in summary["columns"]}
    return write_report(run_dir, summary, read_signals(run_dir / "signals.csv", types), plotly_src)
