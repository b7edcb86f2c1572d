"""Section 2: conasat-acquisition against Carrara et al. (CONASAT), §6: detumbling and magnetic-only
pointing with the mode held, the automatic hand-over to NOMINAL, and the acquisition campaign.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from orchestration.analysis import kpi
from orchestration.analysis.plots import pyplot
from orchestration.validation.runs import (
    CONASAT,
    OUT,
    RPM,
    Row,
    _fmt,
    _margin_h,
    _save,
    _shade,
    pointing_deg,
    run,
)


class AcquisitionStop:
    """stop_when for acquisition runs: NOMINAL with the true pointing error below 5 deg for
    `hold` s (checked every 100 steps, 10 s at h = 0.1 s)."""

    def __init__(self, hold: float = 600.0, threshold_deg: float = 5.0):
        self.hold, self.threshold = hold, threshold_deg
        self.since = None

    def __call__(self, master) -> bool:
        q = [master.value("plant", f"q_BO[{k}]") for k in (1, 2, 3, 4)]
        ok = master.value("adcs_fsw", "mode") == 2 and math.degrees(float(kpi.quat_angle(q))) < self.threshold
        t = master.time
        self.since = (self.since if self.since is not None else t) if ok else None
        return self.since is not None and t - self.since >= self.hold


def acquisition_metrics(sig) -> dict:
    t = sig["time"]
    w = np.max(np.abs(kpi.vec(sig, "plant.w_BI_B")), axis=1) / RPM
    mode = np.asarray(sig["adcs_fsw.mode"]).astype(int)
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


def detumble_budget(sig, t_end: float, J_B=CONASAT["J_B"]) -> dict:
    """Momentum removed up to t_end against the magnetic torque spent: |H| = |J w|; the time
    the removal would take at the mean torque 2 h needs, for comparison."""
    t = sig["time"]
    sel = t <= t_end
    H = np.linalg.norm(kpi.vec(sig, "plant.w_BI_B")[sel] @ np.asarray(J_B).T, axis=1)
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


def validate(reuse=False, runs=50, workers=2):
    auto = run("conasat-acquisition", "conasat-acquisition", reuse=reuse, stop_when=AcquisitionStop())
    held = run("conasat-acquisition", "conasat-acquisition-held", overrides={"adcs_fsw.mode_request": 1},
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
                        len(reached) == runs, f"python -m orchestration.validation --only acquisition --runs {runs}"))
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


def _acq_figure(auto, held):
    plt = pyplot()
    fig, ax = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    for r, style, label in ((held, "-", "mode held in ACQUISITION"), (auto, "--", "automatic modes")):
        s = r.sig
        x = s["time"] / 3600.0
        ax[0].plot(x, np.max(np.abs(kpi.vec(s, "plant.w_BI_B")), axis=1) / RPM, style, lw=0.8, label=label)
        ax[1].plot(x, pointing_deg(s), style, lw=0.6, label=label)
        ax[2].plot(x, s["adcs_fsw.mode"], style, lw=0.8, label=label)
    _shade(ax[0], held.sig, held.sig["time"] / 3600.0)
    ax[0].axhline(1.0, color="r", ls=":", lw=0.8)
    ax[0].axvline(2.0, color="r", ls="--", lw=0.8, label="Carrara et al.: ~2 h")
    ax[0].set_ylabel("max |w_i| (rpm)")
    ax[1].axhline(10.0, color="r", ls=":", lw=0.8)
    ax[1].axvline(8.0, color="r", ls="--", lw=0.8, label="Carrara et al.: 10 deg at ~8 h")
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
