"""What the HTML reports (run, comparison, campaign) share: the page shell with its style and
script (orchestration/analysis/web/), Plotly's JavaScript saved beside the page, arrays packed for the
script, number formatting and tables.

A page needs no network: plotly.min.js (from the plotly package) is written next to it, or a
page names a copy further up (a campaign's run reports use the campaign's). Arrays travel as
base64 of little-endian float32/float64 in one JSON block, decoded once by the script: a
5-hour run at 1 s is a few MB instead of tens as JSON text.
"""
from __future__ import annotations

import base64
import html
import json
import math
import shutil
from pathlib import Path

import numpy as np

PLOTLY_JS = "plotly.min.js"
_WEB = Path(__file__).resolve().parent / "web"

# display units of the recorded SI values: angles in degrees, the field in nT
DISPLAY_UNITS = {"rad": (180.0 / math.pi, "deg"), "rad/s": (180.0 / math.pi, "deg/s"), "T": (1e9, "nT")}

MODE_COLORS = {"STANDBY": "#bbbbbb", "ACQUISITION": "#ee7733", "NOMINAL": "#33bb55", "TWO_AXIS": "#3377cc"}


def plotly_js(out_dir: Path) -> str:
    """Write plotly.min.js into `out_dir` (unless an identical copy is there); its name."""
    import plotly
    src = Path(plotly.__file__).resolve().parent / "package_data" / PLOTLY_JS
    dst = Path(out_dir) / PLOTLY_JS
    if not dst.exists() or dst.stat().st_size != src.stat().st_size:
        tmp = dst.with_name(dst.name + ".tmp")
        shutil.copyfile(src, tmp)
        tmp.replace(dst)
    return PLOTLY_JS


def pack(x, dtype: str = "f4") -> dict:
    """An array for the page's script: {"dtype": "f4"|"f8", "b64": ...}."""
    a = np.ascontiguousarray(np.asarray(x, dtype="<" + dtype))
    return {"dtype": dtype, "b64": base64.b64encode(a.tobytes()).decode("ascii")}


def time_axis(t: np.ndarray) -> tuple[float, str]:
    """(divisor, label) for a time axis: hours beyond 3 h, minutes beyond 20 min."""
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    if span > 3 * 3600:
        return 3600.0, "time (h)"
    if span > 1200:
        return 60.0, "time (min)"
    return 1.0, "time (s)"


_PREFIXED = ("N.m", "N.m.s", "A.m2")


def fmt(v, unit: str = "") -> str:
    """A value as a person reads it, HTML-escaped: 4 significant digits, small torques and
    momenta with an SI prefix (0.625 mN.m), seconds beyond 10^4 without an exponent."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "&ndash;"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return html.escape(str(v)) + (f" {html.escape(unit)}" if unit else "")
    if unit in _PREFIXED and v != 0 and abs(v) < 0.1:
        for scale, prefix in ((1e-3, "m"), (1e-6, "&micro;"), (1e-9, "n")):
            if abs(v) >= scale or prefix == "n":
                return f"{v / scale:.4g} {prefix}{html.escape(unit)}"
    text = f"{v:.0f}" if unit == "s" and 1e4 <= abs(v) < 1e7 else f"{v:.4g}"
    return text + (f" {html.escape(unit)}" if unit else "")


def table(header, rows, cls: str = "", row_classes=None) -> str:
    """An HTML table; cells are HTML already (escape text with html.escape or fmt)."""
    head = "".join(f"<th>{h}</th>" for h in header)
    classes = row_classes or [""] * len(rows)
    body = "".join(f"<tr class='{c}'>" + "".join(f"<td>{cell}</td>" for cell in r) + "</tr>"
                   for r, c in zip(rows, classes))
    return f"<table class='{cls}'><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def verdict_cell(passed: bool) -> str:
    return "<span class='pass'>PASS</span>" if passed else "<span class='fail'>FAIL</span>"


def _finite(obj):
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def page(title: str, body: str, data: dict, plotly_src: str = PLOTLY_JS) -> str:
    """The whole page: `body` (HTML) and `data` (what web/report.js draws: time panels,
    static Plotly figures, the attitude view), Plotly loaded from `plotly_src`."""
    blob = json.dumps(_finite(data), separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    return (f"<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{html.escape(title)}</title>\n<style>{(_WEB / 'report.css').read_text()}</style>\n"
            f"<script src='{html.escape(plotly_src)}'></script></head>\n<body>\n{body}\n"
            f"<script type='application/json' id='report-data'>{blob}</script>\n"
            f"<script>{(_WEB / 'report.js').read_text()}</script>\n</body></html>\n")


def write(path: Path, text: str) -> Path:
    """Write under a temporary name, then rename: a reader never sees half a page."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path
