"""report.html: one page with the run's status, KPI table, timing and plots."""
from __future__ import annotations

import html
from pathlib import Path


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        if v and isinstance(v[0], dict):
            return "<br>".join(_fmt(x) for x in v)
        return ", ".join(_fmt(x) for x in v)
    if isinstance(v, dict):
        return "; ".join(f"{html.escape(str(k))} {_fmt(x)}" for k, x in v.items())
    return html.escape(str(v))


def _rows(prefix: str, data: dict):
    for key, value in data.items():
        if isinstance(value, dict) and not {"start_s", "name"} & set(value):
            yield from _rows(f"{prefix}{key}.", value)
        else:
            yield f"{prefix}{key}", value


def write_report(out: Path, summary: dict, pngs: list[Path]) -> Path:
    status = ("complete" if summary["complete"] else
              f"INCOMPLETE: {html.escape(summary.get('error') or '')}")
    kpi_rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{_fmt(v)}</td></tr>"
                       for k, v in _rows("", summary.get("kpis", {})))
    timing = summary.get("timing", {})
    t_rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{_fmt(v)}</td></tr>" for k, v in timing.items())
    ev_rows = "".join(f"<tr><td>{_fmt(e['time'])}</td><td>{_fmt(e['applied_at'])}</td>"
                      f"<td>{html.escape(e['label'])}</td></tr>" for e in summary.get("events", []))
    imgs = "".join(f"<figure><img src='{html.escape(p.name)}' alt='{html.escape(p.stem)}'>"
                   f"<figcaption>{html.escape(p.stem.replace('_', ' '))}</figcaption></figure>"
                   for p in pngs)
    overrides = "".join(f"<tr><td><code>{html.escape(k)}</code></td><td>{_fmt(v)}</td></tr>"
                        for k, v in summary.get("overrides", {}).items())
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(summary['scenario'])}</title>
<style>body{{font-family:sans-serif;max-width:75em;margin:1em auto;padding:0 1em}}
table{{border-collapse:collapse;margin:0.5em 0}}td,th{{border:1px solid #ccc;padding:2px 8px;
text-align:left;vertical-align:top}}img{{max-width:100%}}figure{{margin:1em 0}}
.bad{{color:#b00;font-weight:bold}}</style></head><body>
<h1>{html.escape(summary['scenario'])}</h1>
<p>{html.escape(summary.get('description', ''))}</p>
<p class="{'ok' if summary['complete'] else 'bad'}">Run {status}; parameter set
{html.escape(summary['parameter_set'])}; {summary['start_time']:g} to {summary['stop_time']:g} s
(reached {summary['reached_time']:g} s), step {summary['step']:g} s.</p>
<h2>KPIs</h2><table><tr><th>KPI</th><th>value</th></tr>{kpi_rows}</table>
<h2>Events</h2><table><tr><th>requested (s)</th><th>applied (s)</th><th>event</th></tr>{ev_rows}</table>
<h2>Overrides</h2><table>{overrides}</table>
<h2>Timing</h2><table>{t_rows}</table>
<h2>Plots</h2>{imgs}
</body></html>
"""
    path = Path(out) / "report.html"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(page)
    tmp.replace(path)
    return path
