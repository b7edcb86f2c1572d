"""Validation against the two source papers (issue 6): run the closed loop (plant, sensors and
flight-software FMUs through the SSP) for each paper case, put the paper's number next to
ours, and write docs/validation.md with its figures in docs/validation/.

    python -m orchestration.validation.paper                 # the full set (make validate)
    python -m orchestration.validation.paper --runs 10       # a smaller acquisition campaign
    python -m orchestration.validation.paper --reuse         # rebuild the report from earlier runs

Runs go to out/validation/<case>/ (signals.csv, summary.json); --reuse takes a complete run
found there instead of running it again. Metric definitions (all from recorded truth, never
from the flight software's own estimate unless said so):
- pointing error: rotation angle of q_BO (CONASAT, seed 001's orbit frame) or q_BL (Goliat,
  seed 000's LVLH frame); nadir error: plant.nadir_angle;
- estimation error: rotation angle of q_BI_est (x) q_BI^-1;
- gyro-bias convergence: |b_est - b_true| settles below 10 % of its initial value (kpi.py);
- eclipses: plant.illumination below 0.5.
"""
from __future__ import annotations

import argparse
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

# seed 001 (CONASAT) and seed 000 (Goliat), as /work/shared/seeds/README.md lists them
PAPER_ECLIPSES = ((2240.0, 2130.0), (8065.0, 2130.0), (13890.0, 2130.0))
_CONASAT, _GOLIAT = PARAMETER_SETS["CONASAT"], PARAMETER_SETS["Goliat"]
WHEEL_TORQUE_MAX = _CONASAT["wheel_torque_max"][0]   # N.m
WHEEL_H_MAX = _CONASAT["wheel_h_max"][0]             # N.m.s
GOLIAT_TORQUE_MAX = _GOLIAT["wheel_torque_max"][0]   # N.m
GOLIAT_CASES = {"goliat-case1": (-117.74, 172.71, -82.29), "goliat-case2": (131.62, -96.35, 109.76)}


# ---------------------------------------------------------------------------- running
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


# ---------------------------------------------------------------------------- signals
def pointing_deg(sig, lvlh=False):
    return np.degrees(kpi.quat_angle(kpi.vec(sig, "plant.q_BL" if lvlh else "plant.q_BO")))


def estimation_deg(sig):
    dq = kpi.qmul(kpi.vec(sig, "fsw.q_BI_est"), kpi.qconj(kpi.vec(sig, "plant.q_BI")))
    return np.degrees(np.linalg.norm(kpi.rotation_vector(dq), axis=1))


def eclipses(sig):
    return kpi.intervals_below(sig["time"], sig["plant.illumination"], 0.5)


def max_after(t, x, after, before=math.inf):
    sel = (t >= after) & (t <= before)
    return float(np.max(x[sel])) if sel.any() else None


# ---------------------------------------------------------------------------- report rows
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


# ---------------------------------------------------------------------------- 1. nominal
def validate_nominal(reuse=False):
    on = run("conasat-nominal", "conasat-nominal", reuse=reuse)
    off = run("conasat-nominal", "conasat-nominal-nodump", overrides={"fsw.dump_on": False}, reuse=reuse)
    s, t = on.sig, on.sig["time"]
    rows, figs = [], []
    ecl = eclipses(s)
    measured = ", ".join(f"{e['start_s']:.0f} s for {e['duration_s']:.0f} s" if e["duration_s"]
                         else f"{e['start_s']:.0f} s (open)" for e in ecl if e["start_s"] is not None)
    dev = [abs(e["start_s"] - p[0]) for e, p in zip(ecl, PAPER_ECLIPSES) if e["start_s"] is not None]
    durs = [abs(e["duration_s"] - p[1]) for e, p in zip(ecl, PAPER_ECLIPSES) if e["duration_s"]]
    rows.append(Row("eclipses (begin, length)", "2240, 8065, 13890 s; ~2130 s", measured,
                    f"begin within {max(dev):.1f} s, length within {max(durs):.0f} s" if dev and durs else "-",
                    bool(dev) and max(dev) < 10.0 and max(durs) < 30.0, on.command))
    tau = np.max(np.abs(kpi.vec(s, "plant.tau_wheel")[:, :3]), axis=1)
    at_limit = t[tau >= 0.99 * WHEEL_TORQUE_MAX]
    t_sat = float(at_limit[-1]) if len(at_limit) else None
    t_half = kpi.settle_time(t, tau, 0.5 * WHEEL_TORQUE_MAX)
    rows.append(Row("wheel torque at start", "at the 0.625 mN.m limit, decays after ~20 s",
                    f"peak {tau.max() * 1e3:.3f} mN.m; last at the limit {_fmt(t_sat, ' s', 0)}; "
                    f"below half the limit from {_fmt(t_half, ' s', 0)}",
                    f"{20 - t_sat:+.0f} s" if t_sat is not None else "-",
                    t_sat is not None and t_sat <= 25.0, on.command))
    err = pointing_deg(s)
    nadir = np.degrees(s["plant.nadir_angle"])
    dark = np.asarray(s["plant.illumination"]) < 0.5
    e_ss = max_after(t, err, 300.0)
    e_dark = float(np.max(err[dark & (t >= 300.0)])) if (dark & (t >= 300.0)).any() else None
    rows.append(Row("pointing error, steady state (t >= 300 s)", "< 2 deg, eclipses included",
                    f"max {e_ss:.2f} deg (in eclipse {_fmt(e_dark, ' deg')}); nadir max "
                    f"{max_after(t, nadir, 300.0):.2f} deg", f"{2.0 - e_ss:+.2f} deg",
                    e_ss < 2.0, on.command))
    est = estimation_deg(s)
    t2 = ecl[1]["end_s"] if len(ecl) > 1 and ecl[1]["end_s"] else None
    e_est = max_after(t, est, t2) if t2 else None
    rows.append(Row("estimation error after the 2nd eclipse", "< 2 deg",
                    f"max {_fmt(e_est, ' deg')} after {_fmt(t2, ' s', 0)} (whole run after 300 s: "
                    f"max {max_after(t, est, 300.0):.2f} deg)",
                    f"{2.0 - e_est:+.2f} deg" if e_est is not None else "-",
                    e_est is not None and e_est < 2.0, on.command))
    gb = on.summary["kpis"]["gyro_bias"]
    tb = gb.get("time_to_converge_s")
    rows.append(Row("gyro bias 90 % converged", "within 37 min",
                    f"{_fmt(tb / 60 if tb is not None else None, ' min', 1)} (error {gb['initial_error_deg_h']:.0f} "
                    f"-> {gb['final_error_deg_h']:.1f} deg/h)",
                    f"{37 - tb / 60:+.1f} min" if tb is not None else "-",
                    tb is not None and tb <= 37 * 60, on.command))
    late_on, late_off = t >= 600.0, off.sig["time"] >= 600.0     # after the initial slew
    h_on = np.max(np.abs(kpi.vec(s, "plant.h_wheel")[late_on, :3]), axis=0)
    h_off = np.max(np.abs(kpi.vec(off.sig, "plant.h_wheel")[late_off, :3]), axis=0)
    h0 = np.max(np.abs(kpi.vec(s, "plant.h_wheel")[:, :3]))
    rows.append(Row("wheel momentum over 3 orbits, t >= 600 s (beyond the paper)",
                    "no dumping in the paper: wheels spin up from the residual dipole",
                    f"peak per wheel with dumping {', '.join(f'{h * 1e3:.2f}' for h in h_on)} mN.m.s; "
                    f"without {', '.join(f'{h * 1e3:.2f}' for h in h_off)} mN.m.s (limit 11.8; "
                    f"{h0 * 1e3:.2f} during the initial slew)",
                    f"{(1 - h_on.max() / WHEEL_H_MAX) * 100:.0f} % below the limit",
                    bool(h_on.max() < WHEEL_H_MAX and h0 < WHEEL_H_MAX), off.command))
    # figures
    x = t / 3600.0
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    _shade(ax[0], s, x)
    ax[0].semilogy(x, np.maximum(est, 1e-3), lw=0.6, color="C1", label="estimation error")
    ax[0].semilogy(x, np.maximum(err, 1e-3), lw=0.6, color="C0", alpha=0.7,
                   label="pointing error (truth, vs orbit frame)")
    ax[0].axhline(2.0, color="r", ls="--", lw=0.8, label="seed 001: 2 deg")
    ax[0].set_ylabel("deg")
    ax[0].legend(fontsize=8, loc="upper right")
    ax[0].set_ylim(1e-2, 100)
    bias = np.linalg.norm(kpi.vec(s, "fsw.gyro_bias_est") - np.radians(50.0) / 3600.0, axis=1)
    _shade(ax[1], s, x)
    ax[1].semilogy(x, np.degrees(bias) * 3600.0, lw=0.8, label="|b_est - b_true|")
    ax[1].axhline(0.1 * 50.0 * math.sqrt(3.0), color="0.4", ls=":", lw=0.8, label="10 % of the initial error")
    ax[1].axvline(37 / 60, color="r", ls="--", lw=0.8, label="seed 001: 90 % at 37 min")
    ax[1].set_ylabel("gyro-bias error (deg/h)")
    ax[1].set_xlabel("time (h)")
    ax[1].legend(fontsize=8)
    figs.append(("Pointing and estimation error, gyro-bias error (eclipses shaded)", _save(fig, "nominal_errors.png")))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    first = t <= 120.0
    for k in range(3):
        ax[0].plot(t[first], kpi.vec(s, "plant.tau_wheel")[first, k] * 1e3, label=f"wheel {k + 1}")
    ax[0].axhline(WHEEL_TORQUE_MAX * 1e3, color="r", ls="--", lw=0.8)
    ax[0].axhline(-WHEEL_TORQUE_MAX * 1e3, color="r", ls="--", lw=0.8)
    ax[0].set_xlabel("time (s)")
    ax[0].set_ylabel("wheel torque (mN.m)")
    ax[0].legend(fontsize=8)
    ax[1].plot(t[first], err[first])
    ax[1].set_xlabel("time (s)")
    ax[1].set_ylabel("pointing error (deg)")
    figs.append(("The first 120 s: wheel torques at their limit, then the error decays", _save(fig, "nominal_start.png")))
    fig, ax = plt.subplots(1, 1, figsize=(9, 3.6))
    for k in range(3):
        ax.plot(x, kpi.vec(s, "plant.h_wheel")[:, k] * 1e3, lw=0.8, color=f"C{k}",
                label=f"wheel {k + 1}, dumping on")
        ax.plot(off.sig["time"] / 3600.0, kpi.vec(off.sig, "plant.h_wheel")[:, k] * 1e3, lw=0.8, ls="--",
                color=f"C{k}",
                label=f"wheel {k + 1}, no dumping")
    ax.axhline(WHEEL_H_MAX * 1e3, color="r", lw=0.8)
    ax.axhline(-WHEEL_H_MAX * 1e3, color="r", lw=0.8)
    ax.set_xlabel("time (h)")
    ax.set_ylabel("wheel momentum (mN.m.s)")
    ax.legend(fontsize=7, ncol=3)
    figs.append(("Wheel momentum with and without magnetic dumping (limits 11.8 mN.m.s)", _save(fig, "nominal_wheel_momentum.png")))
    return rows, figs


# ---------------------------------------------------------------------------- 2. acquisition
class AcquisitionStop:
    """stop_when for acquisition runs: NOMINAL with the true pointing error below 5 deg for
    `hold` s (checked every 100 steps, 10 s at h = 0.1 s)."""

    def __init__(self, hold: float = 600.0, threshold_deg: float = 5.0):
        self.hold, self.threshold = hold, threshold_deg
        self.since = None

    def __call__(self, master) -> bool:
        q = [master.value("plant", f"q_BO[{k}]") for k in (1, 2, 3, 4)]
        ok = master.value("fsw", "mode") == 2 and math.degrees(float(kpi.quat_angle(q))) < self.threshold
        t = master.time
        self.since = (self.since if self.since is not None else t) if ok else None
        return self.since is not None and t - self.since >= self.hold


def acquisition_metrics(sig) -> dict:
    t = sig["time"]
    w = np.max(np.abs(kpi.vec(sig, "plant.w_BI_B")), axis=1) / RPM
    mode = np.asarray(sig["fsw.mode"]).astype(int)
    err = pointing_deg(sig)
    t_nom = kpi.first_time(t, mode == 2)
    after = t >= (t_nom if t_nom is not None else math.inf)
    t5 = None
    if t_nom is not None:
        t5 = kpi.settle_time(t[after], err[after], 5.0)
    t10_first = kpi.first_time(t, err < 10.0)
    return {"t_rates_low_s": kpi.settle_time(t, w, 1.0), "t_nominal_s": t_nom,
            "t_within_5deg_s": t5, "t_within_10deg_s": kpi.settle_time(t, err, 10.0),
            "t_first_10deg_s": t10_first,
            "max_error_after_first_10deg_deg": float(err[t >= t10_first].max()) if t10_first is not None else None,
            "switches": int(np.count_nonzero(np.diff(mode))), "final_mode": int(mode[-1]),
            "final_error_deg": float(err[-1]), "reached_s": float(t[-1])}


def detumble_budget(sig, t_end: float, J_B=(0.0547, 0.0519, 0.0574)) -> dict:
    """Momentum removed up to t_end against the magnetic torque spent: |H| = |J w|; the time
    the removal would take at the mean torque 2 h needs, for comparison."""
    t = sig["time"]
    sel = t <= t_end
    H = np.linalg.norm(kpi.vec(sig, "plant.w_BI_B")[sel] * np.asarray(J_B), axis=1)
    tau = np.linalg.norm(kpi.vec(sig, "plant.tau_mtq_B")[sel], axis=1)
    m = np.abs(kpi.vec(sig, "plant.m_B")[sel])
    dH = float(H[0] - H[-1])
    return {"dH_Nms": dH, "efficiency": dH / float(np.trapezoid(tau, t[sel])),
            "mean_torque_Nm": float(tau.mean()), "torque_for_2h_Nm": dH / 7200.0,
            "saturated_fraction": float(np.mean(m.max(axis=1) >= 0.0699))}


def acquisition_run(scenario, overrides, out_dir, *, stop_time=None, ssp=None) -> dict:
    """A campaign run (montecarlo run_fn): one acquisition with the early stop, in-process
    (the campaigns' engine; the same bits as through FMI)."""
    from orchestration.api import run_scenario
    from orchestration.campaign.montecarlo import apply_event_overrides
    from orchestration.scenario.definition import load_scenario
    sc, fmu = apply_event_overrides(load_scenario(scenario), overrides)
    kw = {"ssp": Path(ssp)} if ssp else {}
    r = run_scenario(sc, stop_time=stop_time, overrides=fmu, out_dir=out_dir, plots=False,
                     stop_when=AcquisitionStop(), engine="inprocess", **kw)
    return {**r.kpis, "acq": acquisition_metrics(r.signals)}


def acquisition_campaign(runs: int, workers: int):
    """The campaign scenarios/conasat-acquisition.toml declares, its runs stopped early."""
    from orchestration.campaign.montecarlo import run_campaign
    res = run_campaign("conasat-acquisition", runs, out_dir=OUT / "acquisition-campaign",
                       workers=workers, run_fn=acquisition_run, progress=True)
    return [(k, res.records[k]) for k in sorted(res.records)]


def validate_acquisition(reuse=False, runs=50, workers=2):
    auto = run("conasat-acquisition", "conasat-acquisition", reuse=reuse, stop_when=AcquisitionStop())
    held = run("conasat-acquisition", "conasat-acquisition-held", overrides={"fsw.mode_request": 1},
               reuse=reuse)
    a, h = acquisition_metrics(auto.sig), acquisition_metrics(held.sig)
    hours = lambda x: x / 3600.0 if x is not None else None  # noqa: E731
    b = detumble_budget(held.sig, h["t_rates_low_s"] or held.sig["time"][-1])
    rows = [
        Row("rates below 1 rpm (each axis), magnetic only", "after about 2 h",
            f"{_fmt(hours(h['t_rates_low_s']), ' h')}: a dipole component at its 0.07 A.m2 limit "
            f"{b['saturated_fraction'] * 100:.1f} % of the time, mean torque {b['mean_torque_Nm'] * 1e6:.2f} uN.m, "
            f"{b['efficiency'] * 100:.0f} % of it removing momentum "
            f"({b['mean_torque_Nm'] * b['efficiency'] * 1e6:.2f} uN.m); 2 h would need "
            f"{b['torque_for_2h_Nm'] * 1e6:.2f} uN.m", _margin_h(2.0, h["t_rates_low_s"]),
            h["t_rates_low_s"] is not None and h["t_rates_low_s"] <= 2.0 * 3600, held.command),
        Row("attitude within 10 deg, magnetic only (mode held)", "after about 8 h",
            f"{_fmt(hours(h['t_within_10deg_s']), ' h')} ({_first_10deg(h)})",
            _margin_h(8.0, h["t_within_10deg_s"]),
            h["t_within_10deg_s"] is not None and h["t_within_10deg_s"] <= 8.0 * 3600, held.command),
        Row("automatic switch to NOMINAL (beyond the paper)", "NOMINAL only after the filter has converged",
            f"at {_fmt(hours(a['t_nominal_s']), ' h')}; {a['switches']} mode switch(es)",
            "-", a["t_nominal_s"] is not None and a["switches"] == 1, auto.command),
        Row("pointing within 5 deg after NOMINAL", "(5 deg nominal requirement)",
            f"from {_fmt(hours(a['t_within_5deg_s']), ' h')} (run stopped at {a['reached_s'] / 3600:.2f} h, "
            f"600 s after 5 deg was reached)", "-", a["t_within_5deg_s"] is not None, auto.command),
    ]
    camp = []
    if runs:
        camp = acquisition_campaign(runs, workers)
        ok = [r for _, r in camp if r["status"] == "ok"]
        tn = [r["kpis"]["acq"]["t_nominal_s"] for r in ok]
        reached = [x for x in tn if x is not None]
        dist = (f"median {np.median(reached) / 3600:.2f} h, min {min(reached) / 3600:.2f} h, "
                f"max {max(reached) / 3600:.2f} h" if reached else "none reached NOMINAL")
        rows.append(Row(f"Monte Carlo: {runs} runs, random attitude, 5 rpm axis, inertia, residual dipole, "
                        "magnetometer bias", "every run NOMINAL within 10 h",
                        f"{len(reached)}/{runs} reached NOMINAL ({len(camp) - len(ok)} failed runs); {dist}",
                        _margin_h(10.0, max(reached) if reached else None),
                        len(reached) == runs, f"python -m orchestration.validation.paper --only acquisition --runs {runs}"))
    figs = [_acq_figure(auto, held)]
    if camp:
        figs.append(_campaign_figure(camp))
    return rows, figs


def _first_10deg(m) -> str:
    """When the error first dipped below 10 deg (maybe in passing, while tumbling), the worst
    error from then on and the error at the end."""
    end = f"{m['final_error_deg']:.1f} deg at {m['reached_s'] / 3600:.1f} h"
    if m["t_first_10deg_s"] is None:
        return f"never below 10 deg; {end}"
    return (f"first below 10 deg at {m['t_first_10deg_s'] / 3600:.2f} h, max "
            f"{m['max_error_after_first_10deg_deg']:.1f} deg after that; {end}")


def _margin_h(limit_h, t_s):
    return f"{limit_h - t_s / 3600:+.2f} h" if t_s is not None else "-"


def _acq_figure(auto, held):
    plt = pyplot()
    fig, ax = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    for r, style, label in ((held, "-", "mode held in ACQUISITION"), (auto, "--", "automatic modes")):
        s = r.sig
        x = s["time"] / 3600.0
        ax[0].plot(x, np.max(np.abs(kpi.vec(s, "plant.w_BI_B")), axis=1) / RPM, style, lw=0.8, label=label)
        ax[1].plot(x, pointing_deg(s), style, lw=0.6, label=label)
        ax[2].plot(x, s["fsw.mode"], style, lw=0.8, label=label)
    _shade(ax[0], held.sig, held.sig["time"] / 3600.0)
    ax[0].axhline(1.0, color="r", ls=":", lw=0.8)
    ax[0].axvline(2.0, color="r", ls="--", lw=0.8, label="seed 001: ~2 h")
    ax[0].set_ylabel("max |w_i| (rpm)")
    ax[1].axhline(10.0, color="r", ls=":", lw=0.8)
    ax[1].axvline(8.0, color="r", ls="--", lw=0.8, label="seed 001: 10 deg at ~8 h")
    ax[1].set_ylabel("pointing error (deg)")
    ax[2].set_yticks([1, 2, 3], ["ACQ", "NOMINAL", "TWO_AXIS"])
    ax[2].set_xlabel("time (h)")
    for a in ax:
        a.legend(fontsize=7)
    return ("Acquisition from 5 rpm: rates, pointing error and mode", _save(fig, "acquisition.png"))


def _campaign_figure(camp):
    ok = [r["kpis"]["acq"] for _, r in camp if r["status"] == "ok"]
    plt = pyplot()
    fig, ax = plt.subplots(1, 1, figsize=(7, 3.6))
    for key, label in (("t_nominal_s", "NOMINAL entered"), ("t_within_5deg_s", "within 5 deg")):
        v = sorted(x[key] / 3600.0 for x in ok if x[key] is not None)
        if v:
            ax.step(v, np.arange(1, len(v) + 1) / len(camp), where="post", label=label)
    ax.axvline(10.0, color="r", ls="--", lw=0.8, label="10 h")
    ax.set_xlabel("time (h)")
    ax.set_ylabel("fraction of runs")
    ax.legend(fontsize=8)
    return (f"Acquisition campaign ({len(camp)} runs): cumulative distribution of the times",
            _save(fig, "acquisition_campaign.png"))


# ---------------------------------------------------------------------------- 3. Goliat
def goliat_metrics(sig) -> dict:
    t = sig["time"]
    err = pointing_deg(sig, lvlh=True)
    w = np.degrees(np.linalg.norm(kpi.vec(sig, "plant.w_BO_B"), axis=1))
    tau = np.max(np.abs(kpi.vec(sig, "plant.tau_wheel")[:, :2]), axis=1)
    return {"final_error_deg": float(err[-1]), "final_rate_deg_s": float(w[-1]),
            "t_within_0.5deg_s": kpi.settle_time(t, err, 0.5), "peak_torque_Nm": float(tau.max()),
            "initial_rate_deg_s": float(w[0]),
            "peak_dipole_Am2": float(np.max(np.abs(kpi.vec(sig, "plant.m_B"))))}


def goliat_random(n: int, seed: int = 0):
    """n attitudes q_BL uniform on SO(3) (Haar: normalised 4-D Gaussians); goliat-case1 starts
    each at rest relative to LVLH (w0_relative_to_att0_frame)."""
    from orchestration.campaign.dispersions import uniform_so3
    return [[float(c) for c in q] for q in uniform_so3(np.random.default_rng(seed), n)]


def validate_goliat(reuse=False, n_random=20):
    rows, figs, results = [], [], {}
    for case, eul in GOLIAT_CASES.items():
        r = run(case, case, reuse=reuse)
        m = results[case] = goliat_metrics(r.sig)
        rows.append(Row(f"{case}: final error / rate at 100 s", "(0, 0, 0) and zero rate in 100 s; |T| <= 0.12 mN.m",
                        f"{m['final_error_deg']:.3f} deg, {m['final_rate_deg_s']:.4f} deg/s; within 0.5 deg from "
                        f"{_fmt(m['t_within_0.5deg_s'], ' s', 1)}; peak |T| {m['peak_torque_Nm'] * 1e3:.3f} mN.m; "
                        f"peak dipole {m['peak_dipole_Am2']:.3g} A.m2",
                        f"{0.5 - m['final_error_deg']:+.3f} deg, {0.01 - m['final_rate_deg_s']:+.4f} deg/s",
                        m["final_error_deg"] < 0.5 and m["final_rate_deg_s"] < 0.01
                        and m["peak_torque_Nm"] <= GOLIAT_TORQUE_MAX * (1 + 1e-9), r.command))
        figs.append(_goliat_figure(case, r.sig))
        sens = run(case, f"{case}-css-mag", overrides={"sensors.st_on": False}, reuse=reuse)
        ms = goliat_metrics(sens.sig)
        rows.append(Row(f"{case} with the CONASAT suite instead of the star tracker", "(the paper assumes perfect knowledge)",
                        f"{ms['final_error_deg']:.3f} deg, {ms['final_rate_deg_s']:.4f} deg/s", "-", None, sens.command))
    rand = []
    for k, q in enumerate(goliat_random(n_random)):
        r = run("goliat-case1", f"goliat-random/{k:03d}", reuse=reuse,
                overrides={"plant.att0_euler_seq": 0, "plant.q0": q})
        rand.append(goliat_metrics(r.sig))
    if rand:
        worst_e = max(m["final_error_deg"] for m in rand)
        worst_w = max(m["final_rate_deg_s"] for m in rand)
        ok = sum(m["final_error_deg"] < 0.5 and m["final_rate_deg_s"] < 0.01 for m in rand)
        rows.append(Row(f"{n_random} random attitudes (uniform on SO(3)) through the FMUs",
                        "\"there are still cases where the manoeuvre is not converging\"",
                        f"{ok}/{n_random} below 0.5 deg and 0.01 deg/s at 100 s; worst {worst_e:.3f} deg, "
                        f"{worst_w:.4f} deg/s", f"{0.5 - worst_e:+.3f} deg", ok == n_random,
                        f"python -m orchestration.validation.paper --only goliat --goliat-random {n_random}"))
    return rows, figs


def _goliat_figure(case, sig):
    t = sig["time"]
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    e = np.degrees(kpi.vec(sig, "plant.euler121_BL"))
    for k, name in enumerate(("alpha", "beta", "gamma")):
        ax[0].plot(t, e[:, k], lw=0.9, label=name)
    # at the target beta = 0, where x-y-x is singular: only alpha + gamma is defined there
    ax[0].plot(t, (e[:, 0] + e[:, 2] + 180.0) % 360.0 - 180.0, "k--", lw=0.9, label="alpha + gamma")
    ax[0].set_xlabel("time (s)")
    ax[0].set_ylabel("x-y-x Euler angles vs LVLH (deg)")
    ax[0].legend(fontsize=8)
    tau = kpi.vec(sig, "plant.tau_wheel")
    for k, name in enumerate(("T_x", "T_y")):  # torque on the body is minus the wheel motor torque
        ax[1].plot(t, -tau[:, k] * 1e3, label=name)
    ax[1].axhline(GOLIAT_TORQUE_MAX * 1e3, color="r", ls="--", lw=0.8)
    ax[1].axhline(-GOLIAT_TORQUE_MAX * 1e3, color="r", ls="--", lw=0.8)
    ax[1].set_xlabel("time (s)")
    ax[1].set_ylabel("control torque on the body (mN.m)")
    ax[1].legend(fontsize=8)
    return (f"{case}: x-y-x Euler angles and control torques (as seed 000 Figs. 3-4); at the target "
            "beta = 0 the sequence is singular and only alpha + gamma is defined", _save(fig, f"{case}.png"))


# ---------------------------------------------------------------------------- 4. wheel failure
def validate_wheel_failure(reuse=False):
    r = run("conasat-wheel-failure", "conasat-wheel-failure", reuse=reuse)
    m = wheel_failure_metrics(r.sig, 6000.0)
    rows = [
        Row("z wheel fails at 6000 s: mode", "(beyond the papers) TWO_AXIS, no chattering",
            f"{' -> '.join(m['modes'])}; switch at {_fmt(m['t_switch_s'], ' s', 1)} (telecommand)",
            f"{m['switches']} switch(es)", m["modes"] == ["NOMINAL", "TWO_AXIS"], r.command),
        Row("nadir pointing error after the failure", "< 10 deg",
            f"max {m['max_nadir_deg']:.2f} deg (attitude error vs orbit frame max {m['max_error_deg']:.2f} deg; "
            f"after 6600 s {m['max_error_late_deg']:.2f} deg)",
            f"{10 - m['max_nadir_deg']:+.2f} deg", m["max_nadir_deg"] < 10.0, r.command),
    ]
    s, t = r.sig, r.sig["time"]
    plt = pyplot()
    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    x = t / 3600.0
    _shade(ax[0], s, x)
    ax[0].plot(x, np.degrees(s["plant.nadir_angle"]), lw=0.7, label="nadir error")
    ax[0].plot(x, pointing_deg(s), lw=0.7, label="attitude error vs orbit frame")
    ax[0].axhline(10.0, color="r", ls="--", lw=0.8)
    ax[0].axvline(6000 / 3600, color="k", ls=":", lw=0.8, label="wheel 3 fails")
    ax[0].set_ylabel("deg")
    ax[0].set_yscale("log")
    ax[0].legend(fontsize=7)
    for k in range(3):
        ax[1].plot(x, kpi.vec(s, "plant.h_wheel")[:, k] * 1e3, lw=0.8, label=f"wheel {k + 1}")
    ax[1].set_ylabel("wheel momentum (mN.m.s)")
    ax[1].legend(fontsize=7)
    ax[2].plot(x, s["fsw.mode"], lw=0.8)
    ax[2].set_yticks([1, 2, 3], ["ACQ", "NOMINAL", "TWO_AXIS"])
    ax[2].set_xlabel("time (h)")
    return rows, [("z-wheel failure at 6000 s: errors, wheel momentum, mode", _save(fig, "wheel_failure.png"))]


def wheel_failure_metrics(sig, t_fail: float) -> dict:
    t = sig["time"]
    mode = np.asarray(sig["fsw.mode"]).astype(int)
    segs = kpi.mode_segments(t, mode)
    nadir = np.degrees(sig["plant.nadir_angle"])
    err = pointing_deg(sig)
    sw = kpi.first_time(t, mode == 3)
    return {"modes": [sg["name"] for sg in segs], "switches": len(segs) - 1, "t_switch_s": sw,
            "max_nadir_deg": max_after(t, nadir, t_fail), "max_error_deg": max_after(t, err, t_fail),
            "max_error_late_deg": max_after(t, err, t_fail + 600.0)}


# ---------------------------------------------------------------------------- report
SECTIONS = {
    "nominal": ("1. conasat-nominal (seed 001 §5)", validate_nominal),
    "acquisition": ("2. conasat-acquisition (seed 001 §6)", validate_acquisition),
    "goliat": ("3. goliat-case1, goliat-case2 (seed 000 Table 1)", validate_goliat),
    "wheel_failure": ("4. conasat-wheel-failure (beyond the papers)", validate_wheel_failure),
}

NOTES = {
    "nominal": "NOMINAL from t = 0 with the seed's initial state; realistic sensors (gyro bias "
               "(50, 50, 50) deg/h and 5 deg/h noise, magnetometer bias and 100 nT noise, six sun "
               "sensors), MEKF on TRIAD with the seed's tuning, no filter update in eclipse, IGRF-13 "
               "truth against the onboard IGRF-8. Epoch and RAAN are fitted to the paper's eclipse "
               "times (orchestration/validation/eclipse_fit.py). Momentum dumping is on in the main run (the "
               "paper has none) and off in the comparison run.",
    "acquisition": "From the 1-2-3 attitude (60, 30, 40) deg and 5 rpm about (1, -1, 1)/sqrt(3): "
                   "B-dot in eclipse, magnetic PD on TRIAD and the finite-difference rate in "
                   "sunlight (seed eqs. 26-32) until every rate is below 1 rpm, then (the MEKF "
                   "running) the safe-mode pointing PD on the filter's attitude and the gyro, with the "
                   "residual dipole estimated from the gyro and cancelled (fmus/adcs_fsw/README.md); "
                   "no wheels. Two runs: the "
                   "mode held in ACQUISITION by telecommand for the paper's comparison, and the "
                   "automatic mode logic (NOMINAL once every rate is below 1 rpm for 300 s and the "
                   "MEKF has converged), stopped 600 s after the error has stayed below 5 deg in "
                   "NOMINAL. The campaign is the one scenarios/conasat-acquisition.toml declares: "
                   "the attitude uniform on SO(3), the 5 rpm rate axis uniform on the sphere, the "
                   "truth inertia (3 % per axis), the residual dipole (5 mA.m2 per axis), the "
                   "magnetometer bias (100 nT per axis) and the sensor noise seed.",
    "goliat": "Goliat 1U (seed 000): two wheels on body x and y (|T| <= 0.12 mN.m), x-y-x Euler "
              "angles relative to LVLH. **'From rest' is taken relative to LVLH**: the body starts "
              "with w_BI = C_BL w_LI (the paper's rates are relative to LVLH and its dynamics treat "
              "LVLH as inertial); scenarios/goliat-case*.toml hold these rates, checked in "
              "tests/orchestration/validation/test_goliat.py against the plant's own w_BO_B(0) = 0. The paper "
              "assumes perfect attitude knowledge; ours estimates it (MEKF) from a star tracker "
              "(20/200 arcsec) and the gyro; a second row shows the CONASAT suite (sun sensors and "
              "magnetometer) instead. Disturbance torques are off as in the paper; the rows give the "
              "magnetorquer dipole used. The controller itself is checked against an ideal "
              "rigid body from 1000 random attitudes in tests/models/adcs_fsw/test_two_axis.py (all converge "
              "in < 35 s); here the two paper cases and a random set run through the FMUs.",
    "wheel_failure": "As conasat-nominal; at t = 6000 s wheel 3 (z) fails in the plant and the "
                     "failure is **telecommanded** to the flight software at the same time "
                     "(fsw.wheel_failed_tc[3]): the flight software does not detect a wheel "
                     "failure by itself. It then controls x and y with the wheels and z with the "
                     "magnetorquers (TWO_AXIS).",
}


# Findings that the numbers alone do not say (evidence: the runs named, out/validation/).
DISCUSSION = {
    "nominal": "The pointing error and the estimation error lie on top of each other: the wheel PID "
               "follows the estimate closely, and what is left is the determination error of "
               "TRIAD + MEKF with the seed's tuning (R = 1e-4, 1.15 deg per axis; Q_q = 1e-4 /s), which "
               "in eclipse grows with the residual gyro-bias error while the filter only propagates. "
               "The margin to 2 deg is therefore set by the determination, not by the control.",
    "acquisition": "**Finite-difference rate noise (fixed here by a scenario parameter; the flight "
                   "software's default is affected).** fmus/adcs_fsw/model.py forms `rates_low` from "
                   "the bias-corrected gyro AND the finite-difference rate of eq. 28, and the mode logic "
                   "needs it on every cycle for acq_persistence (300 s = 3000 cycles). With the seed's "
                   "fd_dtheta_deg = 0.6 deg and TRIAD errors of about 1 deg the finite-difference rate "
                   "is as noisy as the rate itself: from a 0.3 rpm tumble its error exceeded 1 rpm on "
                   "2 % of the samples (p99 1.37 rpm), so the switch to NOMINAL came at 2224 s instead of "
                   "300 s, and from 5 rpm at 5.25 h although every rate was below 1 rpm from 3.3 h. The "
                   "same noise, times kd = 5 N.m.s/rad, saturates the magnetic PD on noise. The scenario "
                   "sets fd_dtheta_deg = 6 deg (then the switch comes at exactly 300 s from a slow "
                   "tumble, tests/orchestration/validation/test_acquisition.py). Suggested fix in the flight software: "
                   "judge `rates_low` by the bias-corrected gyro alone (its 50 deg/h bias is 1/400 of "
                   "1 rpm), or low-pass the finite-difference rate.\n\n"
                   "**Magnetic-only pointing (mode held) does not reach the seed's 10 deg after 8 h.** "
                   "The seed's law (kp = 0.0008 N.m/rad, kd = 5 N.m.s/rad as printed, with B-dot in "
                   "every eclipse) never settles: after 10 h the body still turns at ~4 times the orbit "
                   "rate relative to the orbit frame and the error wanders over 20-180 deg (B-dot damps "
                   "the rate relative to the field, which turns at ~2n). The safe-mode pointing law "
                   "damps the rate relative to the orbit frame to ~1e-4 rad/s, but a magnetic PD is "
                   "stable in this field only with wn below the orbit rate (0.85 n here: diverging at "
                   "2-3 n in the rigid-body study of fmus/adcs_fsw/README.md), and the residual dipole "
                   "(4.5e-7 N.m, ten times kp x 1 rad) has to be cancelled to ~1 % (its estimate gets "
                   "within 2 %). So after the authority-limited detumble (next paragraph) the slow PD "
                   "needs another 5-7 h to turn a large error: the held run's row above, and two more "
                   "starts in fmus/adcs_fsw/README.md (within 10 deg from 9.5 h in one, 20 deg at 10 h in "
                   "the other). The automatic mode logic does better by handing over to the wheels once "
                   "the rates are low (the rows above). Untried: periodic LQR on the field along the "
                   "orbit (Psiaki 2001).\n\n"
                   "**Detumbling is slower than the paper's 2 h because it is actuator-bound.** The first "
                   "row's budget: a dipole component is at its 0.07 A.m2 limit nearly all the time (B-dot "
                   "in eclipse and the PD in sunlight both ask for far more at these rates), and the "
                   "paper's 2 h would need a mean momentum-removing torque (the row's last figure) above "
                   "what the saturated coils deliver in the IGRF-13 field along this orbit (the row's "
                   "figure in brackets: the mean torque times the share of it removing momentum). No "
                   "gain change can close that; the paper's field or coil model must have been stronger, "
                   "or its \"low enough\" looser than every axis below 1 rpm.",
    "goliat": "With the CONASAT suite (sun sensors and magnetometer) instead of the star tracker the "
              "attitude estimate is a few tenths of a degree off: the final error stays below 0.5 deg, but "
              "the residual rate at 100 s follows the estimation noise and exceeds 0.01 deg/s. The star "
              "tracker stands in for the paper's perfect knowledge.",
}

REDUCED = (
    "`make validate` (`python -m orchestration.validation.paper`, or `adcs-cosim validate`) runs everything "
    "above: conasat-nominal for 18000 s with and without dumping, conasat-wheel-failure for 18000 s, "
    "the two acquisition runs (10 h held in ACQUISITION; automatic, stopped 600 s after 5 deg in "
    "NOMINAL), the acquisition campaign (default 50 runs on 2 workers, `--runs N`), both Goliat cases "
    "and 20 random Goliat attitudes (`--goliat-random N`); `--reuse` rebuilds this page from the runs "
    "in out/validation/. The default tests run a reduced set through the same FMUs and SSP "
    "(tests/orchestration/validation/test_*.py): conasat-nominal for 2400 s (wheel torque at the start, errors "
    "below 2 deg after 300 s, gyro bias within 37 min, the first eclipse's start), the acquisition "
    "hand-over from a 0.3 rpm tumble (switch at the 300 s persistence, once, then 5 deg), both Goliat "
    "cases (100 s each, from rest relative to LVLH), and the wheel failure moved to 600 s, run to "
    "1600 s (one switch to TWO_AXIS, nadir error below 10 deg)."
)

def write_report(sections: dict, meta: dict) -> Path:
    lines = ["# Validation against the source papers", "",
             "Generated by `make validate` (`python -m orchestration.validation.paper`); do not edit by hand. "
             "Every number comes from the closed loop of the three FMUs (plant, sensors, flight software) "
             "coupled through the SSP (build/ssp/CubeSatADCS.ssp), step 0.1 s. Paper numbers: "
             "seed 001 (Carrara et al., CONASAT) and seed 000 (Dumitriu and Secara, Goliat).", "",
             f"Run: {meta['date']}; {meta['scope']}; "
             + ("report rebuilt from the runs already in out/validation (`--reuse`)." if meta["reuse"]
                else f"{meta['wall_min']:.0f} min of wall time."), "",
             "| item | paper | ours | margin | met | reproduce |", "|---|---|---|---|---|---|"]
    for key, (rows, _figs) in sections.items():
        for r in rows:
            lines.append(_cells(r.item, r.paper, r.ours, r.margin, _ok(r.ok), f"`{r.command}`"))
    for key, (rows, figs) in sections.items():
        title = SECTIONS[key][0]
        lines += ["", f"## {title}", "", NOTES[key], "", "| item | paper | ours | margin | met |",
                  "|---|---|---|---|---|"]
        lines += [_cells(r.item, r.paper, r.ours, r.margin, _ok(r.ok)) for r in rows]
        lines.append("")
        for caption, path in figs:
            lines += [f"![{caption}]({path})", "", f"*{caption}*", ""]
        if key in DISCUSSION:
            lines += [DISCUSSION[key], ""]
    lines += ["", "## What runs where", "", REDUCED]
    path = DOCS / "validation.md"
    path.write_text("\n".join(lines).rstrip() + "\n")
    return path


def _cells(*cells) -> str:
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def _ok(ok):
    return "-" if ok is None else ("yes" if ok else "**no**")


def add_arguments(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    ap.add_argument("--only", action="append", choices=list(SECTIONS), help="run only these sections")
    ap.add_argument("--reuse", action="store_true", help="reuse complete runs in out/validation")
    ap.add_argument("--runs", type=int, default=50, help="acquisition campaign runs (0: none)")
    ap.add_argument("--workers", type=int, default=2, help="campaign worker processes")
    ap.add_argument("--goliat-random", type=int, default=20, help="random Goliat attitudes")
    return ap


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m orchestration.validation.paper",
                                 description="Validation against the source papers (issue 6).")
    return validate(add_arguments(ap).parse_args(argv))


def validate(args) -> int:
    t0 = time.perf_counter()
    chosen = args.only or list(SECTIONS)
    sections = {}
    for key in SECTIONS:
        if key not in chosen:
            continue
        print(SECTIONS[key][0], flush=True)
        fn = SECTIONS[key][1]
        if key == "acquisition":
            sections[key] = fn(reuse=args.reuse, runs=args.runs, workers=args.workers)
        elif key == "goliat":
            sections[key] = fn(reuse=args.reuse, n_random=args.goliat_random)
        else:
            sections[key] = fn(reuse=args.reuse)
    scope = (f"acquisition campaign {args.runs} runs" if "acquisition" in chosen else "no acquisition campaign") + \
        (f", {args.goliat_random} random Goliat attitudes" if "goliat" in chosen else "")
    meta = {"date": time.strftime("%Y-%m-%d"), "wall_min": (time.perf_counter() - t0) / 60.0,
            "scope": scope, "reuse": args.reuse}
    path = write_report(sections, meta)
    print(f"wrote {path}")
    return 0

