"""A campaign's per-run table, aggregate statistics and HTML report, built from its ledger.

Table: one row per recorded run; the columns are run, status, success, failed_criteria,
wall_s, cpu_s (the worker's CPU time in the run), error, the draws (`draw.rate.magnitude`, ...) and the KPIs flattened
(`pointing.final_deg`, `actuators.peak_wheel_torque_Nm[2]`; lists of records such as mode
segments are left to each run's summary.json). Written as runs.csv and runs.parquet.

Success: a run succeeds when it completed and every criterion holds: {max = x} means
value <= x, {min = x} value >= x, and a missing value (a KPI that never settled, a run that
failed) fails. The success rate comes with its exact (Clopper-Pearson) 95 % interval.
Statistics of each numeric column over the completed runs: mean, standard deviation, min,
5/50/95th percentiles, max; the worst case of each criterion names its run.
"""
from __future__ import annotations

import csv
import html
import io
import json
import math
from pathlib import Path

import numpy as np

_FIXED = ["run", "status", "success", "failed_criteria", "wall_s", "cpu_s", "error"]
_MAX_PLOTS = 12


# ---------------------------------------------------------------------------- table
def flatten(kpis: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in kpis.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, (list, tuple)):
            if all(v is None or isinstance(v, (int, float, str)) for v in value):
                out.update({f"{name}[{k}]": v for k, v in enumerate(value, 1)})
        else:
            out[name] = value
    return out


def failed_criteria(row: dict, criteria: dict) -> list[str]:
    if row["status"] != "ok":
        return ["run failed"]
    return [why for column, rule in criteria.items()
            if (why := violation(column, row.get(column), rule)) is not None]


def violation(column: str, v, rule: dict) -> str | None:
    """Why the value `v` of a KPI column breaks `rule` ({max = x}, {min = x}, {}: the value
    must exist), or None if it holds: the one rule of the Monte Carlo success criteria and of
    the closed-loop acceptance (orchestration/acceptance.py)."""
    if not _is_number(v):
        return f"{column} missing"
    if "max" in rule and not v <= rule["max"]:
        return f"{column} = {v:.6g} > {rule['max']:g}"
    if "min" in rule and not v >= rule["min"]:
        return f"{column} = {v:.6g} < {rule['min']:g}"
    return None


def build_table(records: dict[int, dict], criteria: dict) -> dict[str, list]:
    rows = []
    for k in sorted(records):
        rec = records[k]
        row = {"run": k, "status": rec["status"], "wall_s": rec.get("wall_s"), "cpu_s": rec.get("cpu_s"),
               "error": rec.get("error")}
        row.update({f"draw.{n}": v for n, v in rec.get("draws", {}).items()})
        row.update(flatten(rec.get("kpis") or {}))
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
def _fmt(v) -> str:
    if v is None:
        return "&ndash;"
    if isinstance(v, float):
        return f"{v:.6g}"
    return html.escape(str(v))


def _html_table(header, rows) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def reproduce_command(camp, k: int) -> str:
    from .scenario import scenario_paths
    name = camp.path.stem if scenario_paths().get(camp.path.stem) == camp.path else str(camp.path)
    stop = f" --stop {camp.stop_time!r}" if camp.stop_time != camp.table.get("stop_time") else ""
    return f"adcs-cosim run {name} --mc-run {k} --mc-seed {camp.seed}{stop}"


def write_report(out: Path, camp, table: dict, stats: dict) -> Path:
    pngs = make_plots(table, camp, out)
    s = stats["success"]
    rate = f"{100 * s['rate']:.1f} %" if s["rate"] is not None else "&ndash;"
    parts = [
        f"<h1>Monte Carlo campaign: {html.escape(camp.name)}</h1>",
        f"<p>{stats['recorded']} of {stats['runs']} runs recorded ({stats['completed']} completed, "
        f"{stats['failed']} failed, {stats['missing']} not run); campaign seed {camp.seed}; "
        f"stop time {_fmt(camp.stop_time) if camp.stop_time else 'as the scenario'} s. "
        f"Scenario file <code>{html.escape(str(camp.path))}</code>. Per-run table: "
        "<a href='runs.csv'>runs.csv</a>, <a href='runs.parquet'>runs.parquet</a>; statistics: "
        "<a href='statistics.json'>statistics.json</a>; ledger: <a href='runs.jsonl'>runs.jsonl</a>.</p>",
        f"<h2>Success: {s['count']} / {stats['recorded']} = {rate}</h2>",
        f"<p>95 % interval (Clopper-Pearson): {100 * s['ci95'][0]:.1f} % to {100 * s['ci95'][1]:.1f} %. "
        "A run succeeds when it completes and every criterion holds (a missing value fails).</p>",
        _html_table(["criterion", "rule", "passed", "worst run", "worst value", "reproduce the worst"],
                    [(html.escape(c), html.escape(_rule(r)), f"{r['passed']} / {stats['completed']}",
                      _fmt(r["worst_run"]), _fmt(r["worst_value"]),
                      f"<code>{html.escape(reproduce_command(camp, r['worst_run']))}</code>"
                      if r["worst_run"] is not None else "&ndash;")
                     for c, r in stats["criteria"].items()]),
    ]
    failed = [(k, e) for k, st, e in zip(table["run"], table["status"], table["error"]) if st != "ok"]
    if failed:
        parts += [f"<h2>Failed runs ({len(failed)})</h2>",
                  _html_table(["run", "error", "reproduce"],
                              [(k, f"<pre>{html.escape(str(e))}</pre>",
                                f"<code>{html.escape(reproduce_command(camp, k))}</code>") for k, e in failed])]
    if pngs:
        parts += ["<h2>Distributions</h2>"] + [f"<img src='{p.name}' alt='{p.stem}'>" for p in pngs]
    keys = ("mean", "std", "min", "p5", "p50", "p95", "max")
    parts += ["<h2>Statistics over the completed runs</h2>",
              _html_table(["column", "n", *keys], [(html.escape(c), v["n"], *(_fmt(v[k]) for k in keys))
                                                  for c, v in stats["columns"].items()])]
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'>"
            f"<title>{html.escape(camp.name)} Monte Carlo</title><style>"
            "body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
            "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px;"
            "font-size:13px;text-align:left}pre{margin:0;white-space:pre-wrap}img{max-width:48%}"
            "</style></head><body>" + "\n".join(parts) + "</body></html>\n")
    path = out / "report.html"
    _atomic_write(path, page.encode())
    return path


def _rule(rule: dict) -> str:
    text = [f"<= {rule['max']:g}" if "max" in rule else "", f">= {rule['min']:g}" if "min" in rule else ""]
    return " and ".join(t for t in text if t) or "has a value"
