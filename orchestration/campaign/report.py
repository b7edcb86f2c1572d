"""A campaign's per-run table, aggregate statistics and HTML report, built from its ledger.

Table: one row per recorded run; the columns are run, status, success, failed_criteria,
wall_s, cpu_s (the worker's CPU time in the run), error, the draws (`draw.rate.magnitude`, ...) and the KPIs flattened
(`pointing.final_deg`, `actuators.peak_wheel_torque_Nm[2]`; lists of records such as mode
segments are left to each run's summary.json). Written as runs.csv and runs.parquet.

Success: a run succeeds when it completed and every criterion holds: {max = x} means
value <= x, {min = x} value >= x, and a missing value (a KPI that never settled, a run that
failed) fails. The success rate comes with its exact (Clopper-Pearson) 95 % interval.
Statistics of each numeric column over the completed runs: mean, standard deviation, min,
5/50/95th percentiles, max; the worst case of each criterion names its run. A scenario's
requirements add one column each, `requirement.<id>`: the value the requirement judges (a
vector KPI's worst element); they are the default criteria (orchestration.campaign.montecarlo).

Report (report.html, in the style of a run's report): the criteria with their pass counts and
worst runs, each criterion's distribution against its limit (interactive Plotly, PNGs beside
it for documents; a click on a run's point opens its report), scatter plots of draws against
KPIs, and the failed and worst runs, each linked to its own report, written on the spot from
its folder's summary.json and signals.csv (orchestration.analysis.report.rebuild_report).
"""
from __future__ import annotations

import csv
import html
import io
import json
import math
import os
from pathlib import Path

import numpy as np

from orchestration.analysis import kpi_labels
from orchestration.analysis.kpi import flatten
from orchestration.analysis.webpage import fmt, page, plotly_js, write
from orchestration.analysis.webpage import table as html_table
from orchestration.scenario import requirements as reqs

_FIXED = ["run", "status", "success", "failed_criteria", "wall_s", "cpu_s", "error"]
_MAX_PLOTS = 12


# ---------------------------------------------------------------------------- table
def failed_criteria(row: dict, criteria: dict) -> list[str]:
    if row["status"] != "ok":
        return ["run failed"]
    return [why for column, rule in criteria.items()
            if (why := violation(column, row.get(column), rule)) is not None]


def violation(column: str, v, rule: dict) -> str | None:
    """Why the value `v` of a KPI column breaks `rule` ({max = x}, {min = x}, {}: the value
    must exist), or None if it holds: the one rule of the Monte Carlo success criteria and of
    the closed-loop acceptance (orchestration/testbench/acceptance.py)."""
    if not _is_number(v):
        return f"{column} missing"
    if "max" in rule and not v <= rule["max"]:
        return f"{column} = {v:.6g} > {rule['max']:g}"
    if "min" in rule and not v >= rule["min"]:
        return f"{column} = {v:.6g} < {rule['min']:g}"
    return None


def build_table(records: dict[int, dict], criteria: dict, requirements=()) -> dict[str, list]:
    rows = []
    for k in sorted(records):
        rec = records[k]
        row = {"run": k, "status": rec["status"], "wall_s": rec.get("wall_s"), "cpu_s": rec.get("cpu_s"),
               "error": rec.get("error")}
        row.update({f"draw.{n}": v for n, v in rec.get("draws", {}).items()})
        row.update(flatten(rec.get("kpis") or {}))
        row.update({f"requirement.{r['id']}": r["value"] for r in reqs.evaluate(requirements, rec.get("kpis") or {})})
        bad = failed_criteria(row, criteria)
        row["success"], row["failed_criteria"] = not bad, "; ".join(bad)
        rows.append(row)
    columns = list(_FIXED)
    for row in rows:
        columns += [c for c in row if c not in columns]
    return {c: [row.get(c) for row in rows] for c in columns}


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def numeric(values) -> np.ndarray | None:
    """The column as floats (None -> nan), or None if it holds text."""
    if any(isinstance(v, str) for v in values):
        return None
    return np.array([float(v) if v is not None else math.nan for v in values], float)


# ---------------------------------------------------------------------------- statistics
def clopper_pearson(x: int, n: int, level: float = 0.95) -> tuple[float, float]:
    from scipy.stats import beta
    if n == 0:
        return 0.0, 1.0
    a = 1.0 - level
    lo = 0.0 if x == 0 else float(beta.ppf(a / 2.0, x, n - x + 1))
    hi = 1.0 if x == n else float(beta.ppf(1.0 - a / 2.0, x + 1, n - x))
    return lo, hi


def statistics(table: dict, criteria: dict, runs: int) -> dict:
    n = len(table["run"])
    ok = [s == "ok" for s in table["status"]]
    successes = int(sum(table["success"]))
    out = {"runs": runs, "recorded": n, "completed": int(sum(ok)), "failed": n - int(sum(ok)),
           "missing": runs - n,
           "success": {"count": successes, "rate": successes / n if n else None,
                       "ci95": list(clopper_pearson(successes, n))},
           "criteria": {}, "columns": {}}
    runs_col = table["run"]
    for column, rule in criteria.items():
        values = table.get(column, [None] * n)
        passed = sum(1 for row_ok, v in zip(ok, values) if row_ok
                     and not failed_criteria({"status": "ok", column: v}, {column: rule}))
        worst = _worst(runs_col, ok, values, rule)
        out["criteria"][column] = {**rule, "passed": passed, "worst_run": worst[0], "worst_value": worst[1]}
    for column, values in table.items():
        if column in ("run", "status", "success", "failed_criteria", "error"):
            continue
        x = numeric([v for v, row_ok in zip(values, ok) if row_ok])
        if x is None or not np.isfinite(x).any():
            continue
        f = x[np.isfinite(x)]
        p5, p50, p95 = np.percentile(f, [5.0, 50.0, 95.0])
        out["columns"][column] = {"n": int(len(f)), "missing": int(len(x) - len(f)),
                                  "mean": float(np.mean(f)), "std": float(np.std(f, ddof=1)) if len(f) > 1 else None,
                                  "min": float(np.min(f)), "p5": float(p5), "p50": float(p50),
                                  "p95": float(p95), "max": float(np.max(f))}
    return out


def _worst(runs, ok, values, rule):
    """(run, value) of the worst completed run under a criterion; a missing value is worst."""
    cands = [(k, v) for k, row_ok, v in zip(runs, ok, values) if row_ok]
    if not cands:
        return None, None
    missing = [k for k, v in cands if not _is_number(v)]
    if missing:
        return missing[0], None
    if "min" in rule and "max" not in rule:
        return min(cands, key=lambda kv: kv[1])
    return max(cands, key=lambda kv: kv[1])


# ---------------------------------------------------------------------------- files
def _atomic_write(path: Path, data: bytes):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


def write_tables(table: dict, stats: dict, out: Path):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(table)
    for row in zip(*table.values()):
        w.writerow(["" if v is None else repr(v) if isinstance(v, float) else v for v in row])
    _atomic_write(out / "runs.csv", buf.getvalue().encode())
    _atomic_write(out / "runs.parquet", _parquet_bytes(table))
    _atomic_write(out / "statistics.json", (json.dumps(stats, indent=2) + "\n").encode())


def _parquet_bytes(table: dict) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq
    arrays = {}
    for column, values in table.items():
        if column == "run":
            arrays[column] = pa.array(values, pa.int64())
        elif column == "success":
            arrays[column] = pa.array(values, pa.bool_())
        elif numeric(values) is not None:
            arrays[column] = pa.array([None if v is None else float(v) for v in values], pa.float64())
        else:
            arrays[column] = pa.array([None if v is None else str(v) for v in values], pa.string())
    sink = pa.BufferOutputStream()
    pq.write_table(pa.table(arrays), sink)
    return sink.getvalue().to_pybytes()


def read_parquet(path: Path) -> dict[str, list]:
    import pyarrow.parquet as pq
    return pq.read_table(path).to_pydict()


# ---------------------------------------------------------------------------- plots
def _plot_columns(table: dict, camp) -> tuple[list[str], list[tuple[str, str]]]:
    """Histograms: the criteria's columns, then [montecarlo.report] histograms; scatter: the
    declared pairs, else each criterion column against each varying scalar draw."""
    hist = [c for c in list(camp.success) + list(camp.report.get("histograms", [])) if c in table]
    pairs = [tuple(p) for p in camp.report.get("scatter", [])]
    if not pairs:
        seeds = {f"draw.{d.name}" for d in camp.dispersions if d.kind == "seed"}
        draws = [c for c in table if c.startswith("draw.") and c not in seeds and _varies(table[c])]
        pairs = [(d, c) for c in hist for d in draws]
    pairs = [(x, y) for x, y in pairs if x in table and y in table]
    return list(dict.fromkeys(hist))[:_MAX_PLOTS], pairs[:_MAX_PLOTS]


def _varies(values) -> bool:
    x = numeric(values)
    return x is not None and np.isfinite(x).sum() > 1 and np.nanmax(x) > np.nanmin(x)


def make_plots(table: dict, camp, out: Path) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    hist, pairs = _plot_columns(table, camp)
    ok = np.array([s == "ok" for s in table["status"]], bool)
    success = np.array(table["success"], bool)
    paths = []
    for k, column in enumerate(hist):
        x = numeric(table[column])
        if x is None:
            continue
        x = x[ok]
        finite = x[np.isfinite(x)]
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        if len(finite):
            ax.hist(finite, bins=max(5, min(40, int(math.sqrt(len(finite))) * 2)), color="#4477aa")
        rule = camp.success.get(column, {})
        for key in ("max", "min"):
            if key in rule:
                ax.axvline(rule[key], color="#cc3311", ls="--", label=f"{key} {rule[key]:g}")
        missing = int(len(x) - len(finite))
        ax.set_title(column + (f"  ({missing} completed runs without a value)" if missing else ""), fontsize=9)
        ax.set_xlabel(column)
        ax.set_ylabel("runs")
        if rule:
            ax.legend(fontsize=8)
        paths.append(_save(fig, out / f"mc_hist_{k:02d}.png"))
    for k, (xc, yc) in enumerate(pairs):
        x, y = numeric(table[xc]), numeric(table[yc])
        if x is None or y is None:
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        good, bad = ok & success, ok & ~success
        ax.scatter(x[good], y[good], s=12, color="#4477aa", label="success")
        ax.scatter(x[bad], y[bad], s=16, color="#cc3311", marker="x", label="criterion failed")
        ax.set_xlabel(xc)
        ax.set_ylabel(yc)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        paths.append(_save(fig, out / f"mc_scatter_{k:02d}.png"))
    return paths


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt
    fig.tight_layout()
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    tmp.replace(path)
    return path


# ---------------------------------------------------------------------------- HTML
def reproduce_command(camp, k: int) -> str:
    from orchestration.scenario.definition import scenario_paths
    name = camp.path.stem if scenario_paths().get(camp.path.stem) == camp.path else str(camp.path)
    stop = f" --stop {camp.stop_time!r}" if camp.stop_time != camp.table.get("stop_time") else ""
    return f"adcs-cosim run {name} --mc-run {k} --mc-seed {camp.seed}{stop}"


_RUN_COLUMNS = {"wall_s": ("Wall time of the run", "s"), "cpu_s": ("CPU time of the run", "s")}


def _label(camp, column: str) -> tuple[str, str]:
    """(readable name, unit) of a table column: a requirement's text, a KPI's name, a draw."""
    if column in _RUN_COLUMNS:
        return _RUN_COLUMNS[column]
    req = next((r for r in camp.requirements if f"requirement.{r.id}" == column), None)
    if req is not None:
        return req.text, kpi_labels.unit(req.kpi)
    if column.startswith("draw."):
        return column[len("draw."):], ""
    return kpi_labels.name(column), kpi_labels.unit(column)


def _rule(rule: dict, unit: str = "") -> str:
    text = [f"&le; {fmt(rule['max'], unit)}" if "max" in rule else "",
            f"&ge; {fmt(rule['min'], unit)}" if "min" in rule else ""]
    return " and ".join(t for t in text if t) or "has a value"


def run_dir(out: Path, k: int) -> Path:
    """Run k's folder in the campaign's folder `out`."""
    return out / "runs" / f"run_{k:05d}"


def run_reports(out: Path, runs) -> dict[int, str]:
    """Write the report of each run in `runs` whose folder holds a finished summary and its
    signals (a worker that died leaves none), unless it is already newer than the summary;
    {run: link relative to the campaign's page}."""
    from orchestration.analysis.report import rebuild_report
    links = {}
    shared = out / plotly_js(out)
    for k in sorted(set(runs)):
        d = run_dir(out, k)
        summary, page_path = d / "summary.json", d / "report.html"
        if not (summary.exists() and (d / "signals.csv").exists()):
            continue
        if not page_path.exists() or page_path.stat().st_mtime < summary.stat().st_mtime:
            if "columns" not in json.loads(summary.read_text()):
                continue
            rebuild_report(d, plotly_src=os.path.relpath(shared, d))
        links[k] = os.path.relpath(page_path, out)
    return links


def _run_link(k, links: dict) -> str:
    if k is None:
        return "&ndash;"
    return f"<a href='{html.escape(links[k])}'>run {k}</a>" if k in links else f"run {k}"


def _distribution(camp, table: dict, column: str, rule: dict, links: dict) -> dict:
    """A histogram of the completed runs' values with the limits and the failing side shaded,
    and below it one point per run (click: its report)."""
    name, unit = _label(camp, column)
    ok = [st == "ok" for st in table["status"]]
    runs = [k for k, o in zip(table["run"], ok) if o]
    values = [v for v, o in zip(table.get(column, [None] * len(ok)), ok) if o]
    good = [_is_number(v) and not failed_criteria({"status": "ok", column: v}, {column: rule}) for v in values]
    x = [v if _is_number(v) else None for v in values]
    finite = [v for v in x if v is not None]
    lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
    for key in ("max", "min"):
        if key in rule:
            lo, hi = min(lo, rule[key]), max(hi, rule[key])
    pad = 0.05 * (hi - lo or abs(hi) or 1.0)
    jitter = np.random.default_rng(0).uniform(-0.35, 0.35, len(x)).tolist()   # fixed: the page is reproducible
    bins = max(5, min(40, int(math.sqrt(len(finite))) * 2))
    data = [{"type": "histogram", "x": finite, "name": "runs", "marker": {"color": "#4477aa"}, "yaxis": "y",
             "nbinsx": bins,
             "hovertemplate": "%{x}: %{y} runs<extra></extra>"}]
    for passed, color, label in ((True, "#228833", "meets"), (False, "#cc3311", "fails")):
        sel = [i for i, g in enumerate(good) if g == passed and x[i] is not None]
        data.append({"type": "scatter", "mode": "markers", "name": f"run {label}", "yaxis": "y2",
                     "x": [x[i] for i in sel], "y": [jitter[i] for i in sel],
                     "customdata": [links.get(runs[i], "") for i in sel],
                     "text": [f"run {runs[i]}" + (" (report: click)" if runs[i] in links else "") for i in sel],
                     "marker": {"color": color, "size": 7, "symbol": "circle" if passed else "x"},
                     "hovertemplate": "%{text}: %{x:.4g}" + (f" {unit}" if unit else "") + "<extra></extra>"})
    shapes = []
    for key in ("max", "min"):
        if key in rule:
            edge = (rule[key], hi + pad) if key == "max" else (lo - pad, rule[key])
            shapes += [{"type": "line", "xref": "x", "yref": "paper", "x0": rule[key], "x1": rule[key], "y0": 0,
                        "y1": 1, "line": {"color": "#cc3311", "dash": "dash", "width": 1.5}},
                       {"type": "rect", "xref": "x", "yref": "paper", "x0": edge[0], "x1": edge[1], "y0": 0,
                        "y1": 1, "fillcolor": "rgba(204,51,17,0.08)", "line": {"width": 0}, "layer": "below"}]
    missing = sum(v is None for v in x)
    title = name + (f" ({missing} completed runs without a value)" if missing else "")
    layout = {"height": 300, "margin": {"l": 60, "r": 20, "t": 40, "b": 45}, "bargap": 0.05, "shapes": shapes,
              "title": {"text": html.escape(title), "font": {"size": 13}, "x": 0, "xanchor": "left"},
              "xaxis": {"title": {"text": unit or column}, "range": [lo - pad, hi + pad], "anchor": "y2"},
              "yaxis": {"title": {"text": "runs"}, "domain": [0.3, 1.0]},
              "yaxis2": {"domain": [0.0, 0.2], "showticklabels": False, "zeroline": False, "range": [-0.5, 0.5]},
              "legend": {"orientation": "h", "x": 1, "xanchor": "right", "y": 1.12}, "hovermode": "closest"}
    return {"data": data, "layout": layout}


def _scatter(camp, table: dict, xc: str, yc: str, links: dict) -> dict | None:
    xv, yv = numeric(table[xc]), numeric(table[yc])
    if xv is None or yv is None:
        return None
    ok = np.array([s == "ok" for s in table["status"]], bool)
    success = np.array(table["success"], bool)
    (xn, xu), (yn, yu) = _label(camp, xc), _label(camp, yc)
    data = []
    for sel, color, symbol, label in ((ok & success, "#4477aa", "circle", "success"),
                                      (ok & ~success, "#cc3311", "x", "criterion failed")):
        idx = np.nonzero(sel & np.isfinite(xv) & np.isfinite(yv))[0]
        runs = [table["run"][i] for i in idx]
        data.append({"type": "scatter", "mode": "markers", "name": label, "x": xv[idx].tolist(),
                     "y": yv[idx].tolist(), "customdata": [links.get(k, "") for k in runs],
                     "text": [f"run {k}" for k in runs], "marker": {"color": color, "symbol": symbol, "size": 7},
                     "hovertemplate": "%{text}: (%{x:.4g}, %{y:.4g})<extra></extra>"})
    return {"data": data, "layout": {
        "height": 320, "margin": {"l": 70, "r": 20, "t": 30, "b": 50}, "hovermode": "closest",
        "xaxis": {"title": {"text": f"{xn} ({xu})" if xu else xn}},
        "yaxis": {"title": {"text": f"{yn} ({yu})" if yu else yn}},
        "legend": {"orientation": "h", "x": 1, "xanchor": "right", "y": 1.1}}}


def write_report(out: Path, camp, table: dict, stats: dict) -> Path:
    pngs = make_plots(table, camp, out)
    hist, pairs = _plot_columns(table, camp)
    s = stats["success"]
    failed_runs = [k for k, ok in zip(table["run"], table["success"]) if not ok]
    worst = {c: r["worst_run"] for c, r in stats["criteria"].items() if r["worst_run"] is not None}
    links = run_reports(out, failed_runs + list(worst.values()))
    figures = {}
    for k, column in enumerate(hist):
        figures[f"dist{k}"] = _distribution(camp, table, column, camp.success.get(column, {}), links)
    for k, (xc, yc) in enumerate(pairs):
        fig = _scatter(camp, table, xc, yc, links)
        if fig is not None:
            figures[f"scatter{k}"] = fig
    rate = f"{100 * s['rate']:.1f} %" if s["rate"] is not None else "&ndash;"
    criteria_rows, classes = [], []
    for c, r in stats["criteria"].items():
        name, unit = _label(camp, c)
        rule = {k: r[k] for k in ("max", "min") if k in r}
        criteria_rows.append([html.escape(name), f"<code>{html.escape(c)}</code>", _rule(rule, unit),
                              f"{r['passed']} / {stats['completed']}", _run_link(r["worst_run"], links),
                              fmt(r["worst_value"], unit),
                              f"<code>{html.escape(reproduce_command(camp, r['worst_run']))}</code>"
                              if r["worst_run"] is not None else "&ndash;"])
        classes.append("ok" if r["passed"] == stats["completed"] and stats["completed"] else "bad")
    listed = sorted(set(failed_runs) | set(worst.values()))
    why = {k: [c for c, w in worst.items() if w == k] for k in listed}
    by_run = {k: i for i, k in enumerate(table["run"])}
    run_rows = [[_run_link(k, links), html.escape(table["status"][by_run[k]]),
                 html.escape(table["failed_criteria"][by_run[k]]) or "&ndash;", ", ".join(f"worst in <code>{html.escape(c)}</code>" for c in why[k]) or "&ndash;",
                 f"<pre>{html.escape(str(table['error'][by_run[k]]))}</pre>" if table["error"][by_run[k]] else "&ndash;",
                 f"<code>{html.escape(reproduce_command(camp, k))}</code>"] for k in listed]
    keys = ("mean", "std", "min", "p5", "p50", "p95", "max")
    stat_rows = [[f"{html.escape(_label(camp, c)[0])} <code>{html.escape(c)}</code>", v["n"],
                  *(fmt(v[k], _label(camp, c)[1]) for k in keys)] for c, v in stats["columns"].items()]
    body = f"""<header><h1>Monte Carlo campaign: {html.escape(camp.name)}</h1>
<p class='description'>{stats['recorded']} of {stats['runs']} runs recorded ({stats['completed']} completed,
{stats['failed']} failed, {stats['missing']} not run); campaign seed {camp.seed}; stop time
{fmt(camp.stop_time, 's') if camp.stop_time else 'as the scenario'}. Scenario file <code>{html.escape(str(camp.path))}</code>.</p>
<p class='verdict {"pass" if s["count"] == stats["recorded"] and stats["recorded"] else "fail"}'>Success: {s['count']} of
{stats['recorded']} runs = {rate} (95 % interval, Clopper-Pearson: {100 * s['ci95'][0]:.1f} % to {100 * s['ci95'][1]:.1f} %)</p>
<p class='note'>A run succeeds when it completes and meets every criterion (a missing value fails).</p></header>
<nav><a href='#criteria'>Criteria</a> <a href='#distributions'>Distributions</a> <a href='#runs'>Failed and worst runs</a>
<a href='#statistics'>Statistics</a> <a href='runs.csv'>runs.csv</a> <a href='runs.parquet'>runs.parquet</a>
<a href='statistics.json'>statistics.json</a> <a href='runs.jsonl'>runs.jsonl</a></nav>
<h2 id='criteria'>Criteria</h2>
{html_table(["criterion", "column", "limit", "met", "worst run", "worst value", "reproduce the worst"],
            criteria_rows, cls="requirements", row_classes=classes) if criteria_rows else "<p class='note'>Completion only.</p>"}
<h2 id='distributions'>Distributions</h2>
<p class='note'>Each criterion over the completed runs: histogram above, one point per run below (red crosses fail;
click a point that has a report to open it). Dashed red: the limit; shaded: the failing side.</p>
{"".join(f"<div class='plot' data-figure='{f}'></div>" for f in figures)}
{"<h3>PNG figures (for documents)</h3><div class='figures'>" + "".join(
    f"<a href='{p.name}'><img src='{p.name}' alt='{p.stem}' loading='lazy'></a>" for p in pngs) + "</div>" if pngs else ""}
<h2 id='runs'>Failed and worst runs ({len(listed)}; {len(failed_runs)} unsuccessful, {stats['failed']} of them did not complete)</h2>
{html_table(["run", "status", "failed criteria", "worst of", "error", "reproduce"], run_rows) if run_rows else "<p class='note'>None.</p>"}
<h2 id='statistics'>Statistics over the completed runs</h2>
{html_table(["column", "n", *keys], stat_rows)}"""
    return write(out / "report.html", page(f"{camp.name} Monte Carlo", body, {"arrays": {}, "figures": figures},
                                           plotly_js(out)))
