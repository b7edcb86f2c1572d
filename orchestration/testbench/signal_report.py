"""The open-loop comparison as a report: per output variable an overlay of the candidate's
output on the trace's and its error plot, and report.html with the table of checks."""
from __future__ import annotations

import html
import json
from dataclasses import asdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from orchestration.analysis.plots import _save, _time_axis  # noqa: E402

_COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def plot(cmp, out: Path) -> Path:
    """Overlay (candidate solid, trace dashed) above the error: the difference to the trace
    with its tolerance, or for a noisy output the error to the truth, ours in grey, with the
    declared mean +- 3 sigma."""
    x, xl = _time_axis(cmp.time)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for k, name in enumerate(cmp.names):
        c = _COLORS[k % len(_COLORS)]
        top.plot(x, cmp.candidate[:, k], color=c, lw=1.0, label=name)
        top.plot(x, cmp.reference[:, k], color=c, lw=1.0, ls="--")
    top.set_ylabel(cmp.base)
    top.set_title(f"{cmp.base}: candidate (solid) and trace (dashed)")
    top.legend(fontsize=7, ncol=4, loc="upper right")
    ex, _ = _time_axis(cmp.error_time) if len(cmp.error_time) else (cmp.error_time, xl)
    for k in range(cmp.error.shape[1]):
        c = _COLORS[k % len(_COLORS)]
        if cmp.kind == "noise":
            bottom.plot(ex, cmp.reference_error[:, k], ".", color="0.7", ms=2)
            bottom.plot(ex, cmp.error[:, k], ".", color=c, ms=2, label=cmp.columns[k])
            mean, sigma = cmp.band[0][k], cmp.band[1][k]
            for y, ls in ((mean, "-"), (mean - 3 * sigma, ":"), (mean + 3 * sigma, ":")):
                bottom.axhline(y, color=c, ls=ls, lw=0.8)
        else:
            bottom.plot(x, cmp.error[:, k], color=c, lw=1.0, label=cmp.columns[k])
            if cmp.band is not None:
                lo, hi = cmp.band
                bottom.plot(x, lo[:, k] if lo.ndim > 1 else lo, color=c, ls=":", lw=0.8)
                bottom.plot(x, hi[:, k] if hi.ndim > 1 else hi, color=c, ls=":", lw=0.8)
    bottom.set_ylabel(cmp.error_label)
    bottom.set_title("error to the truth (candidate colour, ours grey; declared mean, mean +- 3 sigma)"
                     if cmp.kind == "noise" else "difference to the trace (dotted: the tolerance)")
    bottom.set_xlabel(xl)
    fig.subplots_adjust(left=0.11, right=0.98, top=0.95, bottom=0.08, hspace=0.25)  # not tight_layout: a third of the time
    return _save(fig, out / f"{cmp.base}.png")


def write_report(out: Path, title: str, lines: list[str], comparisons, plots: bool = True) -> Path:
    """report.html (and checks.json) in `out`; `lines` are the header's sentences."""
    out.mkdir(parents=True, exist_ok=True)
    pngs = [plot(c, out) for c in comparisons] if plots else []
    rows = "".join(
        f"<tr class='{ch.verdict.replace('/', '')}'><td><code>{html.escape(ch.signal)}</code></td>"
        f"<td>{ch.kind}</td><td>{ch.verdict.upper()}</td><td>{html.escape(ch.measured)}</td>"
        f"<td>{html.escape(ch.tolerance)}</td><td>{html.escape(ch.reason)}</td></tr>"
        for c in comparisons for ch in c.checks)
    imgs = "".join(f"<figure><img src='{html.escape(p.name)}' alt='{html.escape(p.stem)}'></figure>"
                   for p in pngs)
    head = "".join(f"<p>{html.escape(line)}</p>" for line in lines)
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:90em;margin:1em auto;padding:0 1em}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;text-align:left;
vertical-align:top;font-size:90%}}.fail td{{background:#fdd}}.na td{{color:#777}}
img{{max-width:100%}}</style></head><body>
<h1>{html.escape(title)}</h1>{head}
<table><tr><th>signal</th><th>check</th><th>verdict</th><th>measured</th><th>tolerance</th>
<th>reason</th></tr>{rows}</table>
<h2>Overlay and error plots</h2>{imgs}
</body></html>
"""
    (out / "checks.json").write_text(json.dumps(
        [asdict(ch) for c in comparisons for ch in c.checks], indent=1) + "\n")
    path = out / "report.html"
    path.write_text(page)
    return path
