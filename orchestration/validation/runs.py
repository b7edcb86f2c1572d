"""What every validation section shares: running a scenario into out/validation/<case>/ (or
reusing a complete earlier run there), the truth-based error signals, a report row and a figure.

Metric definitions (all from recorded truth, never from the flight software's own estimate
unless said so):
- pointing error: rotation angle of q_BO (CONASAT: Carrara et al.'s orbit frame) or q_BL
  (Goliat: Dumitriu and Secară's LVLH frame); nadir error: plant.nadir_angle;
- estimation error: rotation angle of q_BI_est (x) q_BI^-1;
- gyro-bias convergence: |b_est - b_true| settles below 10 % of its initial value (analysis/kpi.py);
- eclipses: plant.illumination below 0.5.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from orchestration.analysis import kpi
from orchestration.analysis.plots import pyplot
from orchestration.engine.recorder import read_signals
from orchestration.paths import ROOT
from orchestration.ssp.parameter_sets import PARAMETER_SETS

OUT = ROOT / "out" / "validation"
DOCS = ROOT / "docs"
FIG = DOCS / "validation"
RPM = 2.0 * math.pi / 60.0
CONASAT, GOLIAT = PARAMETER_SETS["CONASAT"], PARAMETER_SETS["Goliat"]


@dataclass
class Run:
    name: str
    out: Path
    summary: dict
    sig: np.ndarray
    command: str


def run(scenario: str, case: str, *, overrides: dict | None = None, stop_time: float | None = None,
        reuse: bool = False, stop_when=None) -> Run:
    """Run `scenario` into out/validation/<case> (or reuse a complete earlier run there)."""
    from orchestration.api import run_scenario
    out = OUT / case
    overrides = dict(overrides or {})
    cmd = _command(scenario, case, overrides, stop_time)
    if reuse and (out / "summary.json").exists():
        summary = json.loads((out / "summary.json").read_text())
        if summary.get("complete"):
            types = {c["name"]: c["type"] for c in summary["columns"]}
            return Run(case, out, summary, read_signals(out / "signals.csv", types), cmd)
    t0 = time.perf_counter()
    r = run_scenario(scenario, stop_time=stop_time, overrides=overrides,
                     out_dir=out, plots=False, stop_when=stop_when)
    print(f"  {case}: {r.summary['reached_time']:g} s simulated in {time.perf_counter() - t0:.0f} s",
          flush=True)
    return Run(case, out, r.summary, r.signals, cmd)


def _command(scenario, case, overrides, stop_time):
    parts = [f"adcs-cosim run {scenario}"]
    if stop_time is not None:
        parts.append(f"--stop {stop_time:g}")
    for k, v in overrides.items():
        text = ",".join(f"{x:.12g}" for x in v) if isinstance(v, (list, tuple)) else \
            (str(v).lower() if isinstance(v, bool) else str(v))
        parts.append(f"--set {k}={text}")
    parts.append(f"--out out/validation/{case}")
    return " ".join(parts)


def pointing_deg(sig, lvlh=False):
    return np.degrees(kpi.quat_angle(kpi.vec(sig, "plant.q_BL" if lvlh else "plant.q_BO")))


def estimation_deg(sig):
    dq = kpi.qmul(kpi.vec(sig, "adcs_fsw.q_BI_est"), kpi.qconj(kpi.vec(sig, "plant.q_BI")))
    return np.degrees(np.linalg.norm(kpi.rotation_vector(dq), axis=1))


def eclipses(sig):
    return kpi.intervals_below(sig["time"], sig["plant.illumination"], 0.5)


def max_after(t, x, after, before=math.inf):
    sel = (t >= after) & (t <= before)
    return float(np.max(x[sel])) if sel.any() else None


@dataclass
class Row:
    item: str
    paper: str
    ours: str
    margin: str
    ok: bool | None
    command: str


def _fmt(x, unit="", nd=2):
    if x is None:
        return "never"
    return f"{x:.{nd}f}{unit}"


def _save(fig, name: str) -> str:
    FIG.mkdir(parents=True, exist_ok=True)
    path = FIG / name
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    pyplot().close(fig)
    return f"validation/{name}"


def _shade(ax, sig, x):
    dark = np.asarray(sig["plant.illumination"]) < 0.5
    if dark.any():
        ax.fill_between(x, 0, 1, where=dark, color="0.88", transform=ax.get_xaxis_transform(),
                        step="mid", label="eclipse")


def _margin_h(limit_h, t_s):
    return f"{limit_h - t_s / 3600:+.2f} h" if t_s is not None else "-"
