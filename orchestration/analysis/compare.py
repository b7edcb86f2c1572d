"""Comparing runs: `adcs-cosim compare RUN_DIR RUN_DIR [...]`, `api.compare_runs`.

One page, compare.html: the runs' requirement tables side by side, their KPIs side by side,
every signal the runs have in common with its largest difference to the first run (the
baseline), and per signal (a vector's components together) the runs overlaid with, below,
each run minus the baseline. Where another run's time grid differs from the baseline's, its
samples are interpolated linearly onto the baseline's times (NaN outside its span), so the
difference is taken at the baseline's samples. The table's differences are exact (float64); the
plots carry single precision, and a column equal to the baseline's is stored once. Everything is read from the run folders'
summary.json and signals.csv.
"""
from __future__ import annotations

import html
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orchestration.analysis import kpi_labels
from orchestration.analysis.kpi import flatten
from orchestration.analysis.report import limit_text, value_text
from orchestration.analysis.time_panels import COLORS, Plots, bands
from orchestration.analysis.webpage import (
    DISPLAY_UNITS,
    fmt,
    page,
    plotly_js,
    table,
    time_axis,
    verdict_cell,
    write,
)
from orchestration.engine.recorder import read_signals
from orchestration.errors import CosimError

DASHES = ["solid", "dash", "dot", "dashdot", "longdash"]
_INDEX = re.compile(r"^(?P<base>.+)\[(?P<idx>[0-9,]+)\]$")


@dataclass
class Run:
    dir: Path
    label: str
    summary: dict
    signals: np.ndarray = field(repr=False)

    def unit(self, column: str) -> str:
        return next((c.get("unit", "") for c in self.summary["columns"] if c["name"] == column), "")


@dataclass
class Comparison:
    runs: list[Run]
    common: list[str]                                   # the signals every run recorded
    largest: dict[str, list[float]]                     # signal -> max |run k - baseline| (SI), k = 1..
    page: Path


def load_run(run_dir) -> Run:
    d = Path(run_dir)
    try:
        summary = json.loads((d / "summary.json").read_text())
    except FileNotFoundError:
        raise CosimError(f"{d} is not a run folder: it has no summary.json") from None
    if "columns" not in summary or not (d / "signals.csv").exists():
        raise CosimError(f"{d}: the run has not finished (no signals.csv or columns in summary.json)")
    types = {c["name"]: c["type"] for c in summary["columns"]}
    return Run(d, d.name, summary, read_signals(d / "signals.csv", types))


def _labels(dirs: list[Path]) -> list[str]:
    """The folders' names, with their parents' where two share a name."""
    names = [d.name for d in dirs]
    if len(set(names)) < len(names):
        names = [f"{d.parent.name}/{d.name}" for d in dirs]
    if len(set(names)) < len(names):
        names = [f"{k + 1}: {n}" for k, n in enumerate(names)]
    return names


def on_baseline(base: Run, other: Run, column: str) -> np.ndarray:
    """`other`'s column at the baseline's sample times."""
    tb, to = base.signals["time"], other.signals["time"]
    y = np.asarray(other.signals[column], float)
    if len(tb) == len(to) and np.array_equal(tb, to):
        return y
    out = np.interp(tb, to, y) if len(to) else np.full(len(tb), np.nan)
    out[(tb < to[0]) | (tb > to[-1])] = np.nan
    return out


def groups(columns: list[str]) -> dict[str, list[str]]:
    """Columns by signal: `plant.w_BI_B[1..3]` together, in the baseline's order."""
    out: dict[str, list[str]] = {}
    for c in columns:
        m = _INDEX.match(c)
        out.setdefault(m["base"] if m else c, []).append(c)
    return out


def _requirements_side(runs: list[Run]) -> str:
    ids: dict[str, dict] = {}
    for run in runs:
        for r in run.summary.get("requirements", []):
            ids.setdefault(r["id"], r)
    if not ids:
        return "<p class='note'>None of the runs' scenarios declares requirements.</p>"
    rows = []
    for rid, first in ids.items():
        row = [html.escape(first["text"]), limit_text(first)]
        for run in runs:
            r = next((x for x in run.summary.get("requirements", []) if x["id"] == rid), None)
            row.append("&ndash;" if r is None else f"{value_text(r)} {verdict_cell(r['passed'])}"
                       + ("" if limit_text(r) == limit_text(first) else f" <span class='note'>limit {limit_text(r)}</span>"))
        rows.append(row)
    return table(["requirement", "limit", *map(html.escape, (r.label for r in runs))], rows, cls="side")


def _kpis_side(runs: list[Run]) -> str:
    flats = [flatten(r.summary.get("kpis", {})) for r in runs]
    keys = list(dict.fromkeys(k for f in flats for k in f))
    if not keys:
        return "<p class='note'>No KPIs.</p>"
    rows, classes = [], []
    for k in keys:
        values = [f.get(k) for f in flats]
        u = kpi_labels.unit(k)
        rows.append([f"{html.escape(kpi_labels.name(k))} <code>{html.escape(k)}</code>",
                     *(fmt(v, u) for v in values)])
        classes.append("differ" if len({json.dumps(v) for v in values}) > 1 else "")
    return table(["KPI", *map(html.escape, (r.label for r in runs))], rows, cls="side kpis-side", row_classes=classes)


def compare(run_dirs, out_dir=None) -> Comparison:
    dirs = [Path(d) for d in run_dirs]
    if len(dirs) < 2:
        raise CosimError("compare needs at least two run folders")
    runs = [load_run(d) for d in dirs]
    for run, label in zip(runs, _labels(dirs)):
        run.label = label
    base = runs[0]
    names = [set(r.signals.dtype.names) for r in runs]
    common = [c for c in base.signals.dtype.names if c != "time" and all(c in n for n in names)]
    out = Path(out_dir) if out_dir is not None else base.dir / "compare"
    out.mkdir(parents=True, exist_ok=True)

    t = np.asarray(base.signals["time"], float)
    divisor, xlabel = time_axis(t)
    plots = Plots()
    x = plots.array("t", t / divisor, "f8")
    largest: dict[str, list[float]] = {}
    summary_rows = []
    for gid, (name, cols) in enumerate(groups(common).items()):
        scale, unit = DISPLAY_UNITS.get(base.unit(cols[0]), (1.0, base.unit(cols[0])))
        overlay, diff, worst = [], [], [0.0] * (len(runs) - 1)
        for j, c in enumerate(cols):
            y0 = np.asarray(base.signals[c], float)
            keys = [plots.array(f"s{gid}_0_{j}", y0 * scale)]
            for k, run in enumerate(runs[1:], start=1):
                y = on_baseline(base, run, c)
                d = np.abs(y - y0)
                worst[k - 1] = max(worst[k - 1], float(np.nanmax(d)) if np.isfinite(d).any() else np.nan)
                # an identical column is stored once: the page's size grows with what differs
                keys.append(keys[0] if np.array_equal(y, y0) else plots.array(f"s{gid}_{k}_{j}", y * scale))
            part = c[len(name):]   # "[2]" of a vector, "" of a scalar: the panel's title names the signal
            overlay += [_line(f"{part} {run.label}".strip(), x, key, j, k) for k, (run, key) in enumerate(zip(runs, keys))]
            diff += [{**_line(f"{part} {run.label} − {base.label}".strip(), x, key, j, k), "minus": keys[0]}
                     for k, (run, key) in enumerate(zip(runs, keys)) if k > 0]
        largest[name] = worst
        plots.panel(f"sig{gid}", f"{name}{' [' + str(len(cols)) + ']' if len(cols) > 1 else ''}", unit, overlay,
                    height=230)
        plots.panel(f"dif{gid}", f"{name}: difference to {base.label}", unit, diff, height=190)
        summary_rows.append([f"<a href='#sig{gid}'>{html.escape(name)}</a>", html.escape(unit),
                             *(("<span class='pass'>identical</span>" if w == 0 else fmt(w * scale, unit))
                               for w in worst)])
    timeplots = {"xlabel": xlabel, "panels": plots.panels,
                 "bands": {**bands(t, base.signals, divisor, []), "modes": []}}
    src = plotly_js(out)
    body = f"""<header><h1>Comparison of {len(runs)} runs</h1>
<p class='description'>Baseline: {html.escape(base.label)}. Differences are each run minus the baseline, at the
baseline's sample times{'' if all(len(r.signals) == len(t) for r in runs) else ' (other grids interpolated linearly)'}.</p>
{table(["run", "scenario", "folder", "complete", "requirements met"],
       [[html.escape(r.label), html.escape(r.summary.get("scenario", "")), f"<a href='{html.escape(_rel(r.dir / 'report.html', out))}'>"
         f"<code>{html.escape(str(r.dir))}</code></a>", "yes" if r.summary.get("complete") else "<span class='fail'>no</span>",
         _met(r)] for r in runs])}</header>
<nav><a href='#requirements'>Requirements</a> <a href='#kpis'>KPIs</a> <a href='#signals'>Signals</a></nav>
<h2 id='requirements'>Requirements side by side</h2>{_requirements_side(runs)}
<h2 id='kpis'>KPIs side by side</h2><p class='note'>Highlighted: the runs differ.</p>{_kpis_side(runs)}
<h2 id='signals'>Common signals ({len(common)} columns)</h2>
<p class='note'>Largest absolute difference to the baseline over the run; each name links to its plots: above,
the runs overlaid (line style per run); below, each run minus the baseline. Grey: the baseline's eclipses.
Zooming one plot zooms all.</p>
{table(["signal", "unit", *(f"max |{html.escape(r.label)} − {html.escape(base.label)}|" for r in runs[1:])], summary_rows)}
{"".join(f"<div class='plot' id='{p['id']}' data-panel='{p['id']}'></div>" for p in plots.panels)}"""
    path = write(out / "compare.html", page(f"Comparison: {', '.join(r.label for r in runs)}", body,
                                              {"arrays": plots.arrays, "timeplots": timeplots}, src))
    return Comparison(runs, common, largest, path)


def _line(name: str, x: str, y: str, component: int, run: int) -> dict:
    """A trace of web/report.js: colour by vector component, line style by run."""
    return {"name": name, "x": x, "y": y, "color": COLORS[component % len(COLORS)],
            "dash": DASHES[run % len(DASHES)], "shape": "linear", "width": 1.2, "legend": True}


def _met(run: Run) -> str:
    v = run.summary.get("verdict") or {}
    if not run.summary.get("requirements"):
        return "&ndash;"
    return f"{v['met']} of {v['met'] + v['failed']}"


def _rel(target: Path, start: Path) -> str:
    return os.path.relpath(Path(target).resolve(), Path(start).resolve())
