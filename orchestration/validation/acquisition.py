"""Section 2: conasat-acquisition against Carrara et al. (CONASAT), §6: detumbling and magnetic-only
pointing with the mode held, the automatic hand-over to NOMINAL, and the acquisition campaign.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fmus.adcs_fsw.interface import ADCS_FSW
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


class DetumbleStop:
    """stop_when for detumbling runs: every body rate below 1 rpm (checked every 100 steps, 10 s
    at h = 0.1 s); `time` the instant it first held."""

    time = None

    def __call__(self, master) -> bool:
        done = max(abs(master.value("plant", f"w_BI_B[{k}]")) for k in (1, 2, 3)) < RPM
        if done:
            self.time = master.time
        return done


def detumble_run(scenario, overrides, out_dir, *, stop_time=None, law=0, ssp=None) -> dict:
    """A campaign run (montecarlo run_fn): the mode held in ACQUISITION with detumbling law `law`
    (adcs_fsw.acq_law), stopped once every body rate is below 1 rpm; in-process."""
    from orchestration.api import run_scenario
    from orchestration.campaign.montecarlo import apply_event_overrides
    from orchestration.scenario.definition import load_scenario
    sc, fmu = apply_event_overrides(load_scenario(scenario), overrides)
    kw = {"ssp": Path(ssp)} if ssp else {}
    stop = DetumbleStop()
    r = run_scenario(sc, stop_time=stop_time, overrides={**fmu, "adcs_fsw.mode_request": 1, "adcs_fsw.acq_law": law},
                     out_dir=out_dir, plots=False, stop_when=stop, engine="inprocess", **kw)
    s = r.signals
    w = np.max(np.abs(kpi.vec(s, "plant.w_BI_B")), axis=1)
    t = kpi.first_time(s["time"], w < RPM)      # the records (every 2 s) may all precede the stop
    return {"t_detumble_s": t if t is not None else stop.time, "reached_s": float(s["time"][-1])}


# the detumbling laws compared (adcs_fsw.acq_law) and the sensors each needs
DETUMBLE_LAWS = {0: ("Carrara et al.: B-dot in eclipse, PD on TRIAD + FD rate in sunlight", "magnetometer, sun sensors"),
                 1: ("bang-bang B-dot on the low-passed field rate, m_i = -m_max sign(Bdot_i)", "magnetometer"),
                 2: ("gyro, m = k (w x B)/|B|, k = 5 A.m2.s", "magnetometer, gyro"),
                 3: ("gyro, box-optimal m_i = -m_max sign((B x J w)_i)", "magnetometer, gyro")}


def detumble_campaigns(runs: int, workers: int, laws=tuple(DETUMBLE_LAWS)) -> dict:
    """{law: [t_detumble_s or None per draw]} on the same draws of the acquisition campaign."""
    import functools

    from orchestration.campaign.montecarlo import run_campaign
    out = {}
    for law in laws:
        res = run_campaign("conasat-acquisition", runs, out_dir=OUT / f"detumble-law{law}", workers=workers,
                           run_fn=functools.partial(detumble_run, law=law), progress=True, report=False)
        out[law] = [res.records[k]["kpis"].get("t_detumble_s") if res.records[k]["status"] == "ok" else None
                    for k in sorted(res.records)]
    return out


def euler_error_deg(sig) -> np.ndarray:
    """The largest of |roll|, |pitch|, |yaw| (1-2-3 Euler angles of the body w.r.t. the orbit
    frame), deg: the 10 deg safe-mode requirement per axis."""
    return np.degrees(np.max(np.abs(kpi.vec(sig, "plant.euler123_BO")), axis=1))


# rad/s, about 3 n: every rate relative to the orbit frame below it ends the rate damping that
# follows the detumbling (1 rpm is 35 n) and starts the slew to the orbit frame
DAMPED = 3e-3


def pointing_run(scenario, overrides, out_dir, *, stop_time=None, extra=None, ssp=None) -> dict:
    """A campaign run (montecarlo run_fn): the mode held in ACQUISITION for the scenario's 10 h,
    `extra` FMU overrides on top (a law's parameters); the per-axis error's settle times."""
    from orchestration.api import run_scenario
    from orchestration.campaign.montecarlo import apply_event_overrides
    from orchestration.scenario.definition import load_scenario
    sc, fmu = apply_event_overrides(load_scenario(scenario), overrides)
    kw = {"ssp": Path(ssp)} if ssp else {}
    r = run_scenario(sc, stop_time=stop_time, overrides={**fmu, "adcs_fsw.mode_request": 1, **(extra or {})},
                     out_dir=out_dir, plots=False, engine="inprocess", **kw)
    s = r.signals
    t, err = s["time"], euler_error_deg(s)
    w = np.max(np.abs(kpi.vec(s, "plant.w_BI_B")), axis=1)
    w_BO = np.max(np.abs(kpi.vec(s, "plant.w_BO_B")), axis=1)
    late = t >= 8 * 3600.0
    return {"t_detumble_s": kpi.first_time(t, w < RPM), "t_damped_s": kpi.first_time(t, w_BO < DAMPED),
            "t_within_10deg_s": kpi.settle_time(t, err, 10.0),
            "max_error_after_8h_deg": float(err[late].max()) if late.any() else None,
            "final_error_deg": float(err[-1]), "reached_s": float(t[-1])}


def pointing_campaign(runs: int, workers: int, name: str, extra: dict) -> list:
    """pointing_run on the acquisition campaign's draws: the records' KPIs in run order."""
    import functools

    from orchestration.campaign.montecarlo import run_campaign
    res = run_campaign("conasat-acquisition", runs, out_dir=OUT / f"pointing-{name}", workers=workers,
                       run_fn=functools.partial(pointing_run, extra=extra), progress=True, report=False)
    return [res.records[k]["kpis"] if res.records[k]["status"] == "ok" else {} for k in sorted(res.records)]


# the pointing laws compared with the mode held (name: label, FMU overrides)
POINTING_LAWS = {
    "paper": ("Carrara et al.: TRIAD + FD rate PD in sunlight, B-dot in eclipse (no gyro)",
              {"adcs_fsw.acq_law": 0, "adcs_fsw.acq_point_mekf": False}),
    "mekf": ("safe-mode PD on the MEKF, wn = 0.85 n (gyro)", {"adcs_fsw.acq_point_law": 0}),
    "mekf-wn1.2": ("the same, wn = 1.2 n, zeta = 1 (kp 9.2e-8, kd 1.43e-4)",
                   {"adcs_fsw.acq_point_law": 0, "adcs_fsw.acq_point_kp": 9.2e-8, "adcs_fsw.acq_point_kd": 1.43e-4}),
    "lqr": ("periodic LQR on the predicted field within 30 deg, the PD beyond (gyro)",
            {"adcs_fsw.acq_point_law": 1, "adcs_fsw.acq_lqr_angle_deg": 30.0}),
    "mpc": ("the same LQR within 8 deg, the large-angle MPC beyond once the rates are low, the PD before "
            "(gyro; the default)", {}),
}


# the linear regime: each draw started 20 deg off the orbit frame (1-2-3 Euler (20, 10, -15) deg),
# at rest in it, so that the laws are compared without the detumbling and the large-angle phase
SMALL_START = {"plant.att0_euler_seq": 123, "plant.att0_euler_deg": (20.0, 10.0, -15.0),
               "plant.w0_BI_B_rpm": (0.0, 0.0, 0.0), "plant.w0_relative_to_att0_frame": True}
SMALL_START_LAWS = ("mekf", "lqr", "mpc")


def _pointing_row(rs, runs: int, what: str, label: str, cmd: str) -> Row:
    t10 = [r.get("t_within_10deg_s") for r in rs]
    ok = sum(1 for x in t10 if x is not None and x <= 8 * 3600.0)
    late = [r["max_error_after_8h_deg"] for r in rs if r.get("max_error_after_8h_deg") is not None]
    reached = [x for x in t10 if x is not None]
    return Row(f"within 10 deg per axis by 8 h and after ({what}, {runs} draws): {label}",
               "after about 8 h (goal: 95 % of the draws)",
               f"{ok}/{runs} ({100.0 * ok / runs:.0f} %); {len(reached)}/{runs} within 10 deg by 10 h; "
               f"worst error after 8 h: median {np.median(late):.1f} deg, p90 {np.percentile(late, 90):.1f} deg", "-",
               ok >= 0.95 * runs, cmd)


def _phases_row(rs, runs: int, label: str, cmd: str) -> Row:
    """Where a campaign's 8 h go: detumbling (every rate below 1 rpm), rate damping (every rate
    relative to the orbit frame below DAMPED) and the slew (to within 10 deg for good), each
    phase's duration over the draws that completed it."""
    def phase(a, b):
        v = [(r[b] - (r[a] if a else 0.0)) / 3600.0 for r in rs if r.get(b) is not None and (not a or r.get(a) is not None)]
        return f"median {np.median(v):.2f} h, p90 {np.percentile(v, 90):.2f} h ({len(v)}/{runs})" if v else "none"
    damped = [r["t_damped_s"] / 3600.0 for r in rs if r.get("t_damped_s") is not None]
    left = 8.0 - np.percentile(damped, 95) if damped else float("nan")
    return Row(f"where the 8 h go, mode held ({runs} draws): {label}", "(about 8 h in all)",
               f"detumbling to 1 rpm {phase(None, 't_detumble_s')}; rate damping to {DAMPED:g} rad/s "
               f"(~3 n) relative to the orbit frame {phase('t_detumble_s', 't_damped_s')}; slew to within 10 deg "
               f"{phase('t_damped_s', 't_within_10deg_s')}; left for the slew by 8 h at the 95th "
               f"percentile of the damping's end: {left:.2f} h", "-", None, cmd)


def _dist_h(x) -> str:
    v = np.asarray([np.inf if a is None else a for a in x], float) / 3600.0
    return f"median {np.median(v):.2f} h, p95 {np.percentile(v, 95):.2f} h, max {v.max():.2f} h"


def _finish_distribution(ax, paper_h: float, xlabel: str, below: bool = False):
    """A cumulative distribution over the draws: the paper's time, the labels, the legend."""
    ax.axvline(paper_h, color="r", ls=":", lw=0.8, label=f"Carrara et al.: ~{paper_h:g} h")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("fraction of draws")
    if below:   # long labels: under the axes, clear of the curves
        ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.16))
    else:
        ax.legend(fontsize=6.5)


def detumble_section(runs: int, workers: int):
    """Rows and the figure of the detumbling comparison (issue section 1): each law's times on
    the campaign's draws against T_box and the lower bound T2 of detumble_bound."""
    from orchestration.validation import detumble_bound as db
    times = detumble_campaigns(runs, workers)
    bounds = db.campaign_bounds(runs)
    T1 = np.array([b["T1_s"] for b in bounds])
    T2 = np.array([b["T2_s"] for b in bounds])
    T_box = np.array([b["T_box_s"] for b in bounds])
    cmd = f"python -m orchestration.validation --only acquisition --runs {runs}"
    rows = [Row(f"shortest possible detumbling, 5 rpm to every rate below 1 rpm ({runs} draws; "
                "orchestration/validation/detumble_bound.py)", "(2 h)",
                f"the box optimum followed (T_box) {_dist_h(T_box)}, min {T_box.min() / 3600:.2f} h; "
                f"lower bound for any law: T2 (reachable set) {_dist_h(T2)}, above 2 h in "
                f"{int(np.sum(T2 > 7200))} draws; T1 (norm) median {np.median(T1) / 3600:.2f} h",
                _margin_h(2.0, float(np.median(T_box))), None, cmd)]
    for law, (label, sensors) in DETUMBLE_LAWS.items():
        v = np.asarray([np.inf if a is None else a for a in times[law]], float)
        ratio = float(np.median(v) / np.median(T_box))
        rows.append(Row(f"detumbling, acq_law {law}: {label} [{sensors}]",
                        "after about 2 h (goal: median <= 2 h, or within 5 % of the bound)",
                        f"{_dist_h(v)}; median {100.0 * (ratio - 1.0):+.1f} % of T_box's; per draw "
                        f"{np.median(v / T_box):.3f} x T_box, {np.median(v / T2):.2f} x T2 (medians)",
                        _margin_h(2.0, float(np.median(v))),
                        bool(np.median(v) <= 7200.0 or ratio <= 1.05), cmd))
    plt = pyplot()
    fig, ax = plt.subplots(1, 1, figsize=(7.5, 5.0))
    n = len(T2)
    for law, (label, _) in DETUMBLE_LAWS.items():
        v = sorted(a / 3600.0 for a in times[law] if a is not None)
        ax.step(v, np.arange(1, len(v) + 1) / n, where="post", label=f"{law}: {label}")
    ax.step(sorted(T_box / 3600.0), np.arange(1, n + 1) / n, where="post", color="k", label="box optimum followed, T_box")
    ax.step(sorted(T2 / 3600.0), np.arange(1, n + 1) / n, where="post", color="k", ls="--", label="lower bound T2")
    _finish_distribution(ax, 2.0, "time to every rate below 1 rpm (h)", below=True)
    return rows, (f"Detumbling from 5 rpm, {runs} draws, mode held: cumulative distribution per law and the bound",
                  _save(fig, "acquisition_detumble.png"))


def pointing_section(runs: int, workers: int):
    """Rows and the figure of the held-mode pointing (issue section 2): the share of draws
    within 10 deg per axis by 8 h and staying within it to the end (10 h)."""
    cmd = f"python -m orchestration.validation --only acquisition --runs {runs}"
    rows, res = [], {}
    for name, (label, extra) in POINTING_LAWS.items():
        res[name] = pointing_campaign(runs, workers, name, extra)
        rows.append(_pointing_row(res[name], runs, "mode held", label, cmd))
    rows.append(_phases_row(res["mpc"], runs, POINTING_LAWS["mpc"][0], cmd))
    for name in SMALL_START_LAWS:
        label, extra = POINTING_LAWS[name]
        rs = pointing_campaign(runs, workers, f"{name}-from-20deg", {**extra, **SMALL_START})
        rows.append(_pointing_row(rs, runs, "mode held, from 20 deg at rest", label, cmd))
    plt = pyplot()
    fig, ax = plt.subplots(1, 1, figsize=(7.5, 5.2))
    for name, (label, _) in POINTING_LAWS.items():
        v = sorted(r["t_within_10deg_s"] / 3600.0 for r in res[name] if r.get("t_within_10deg_s") is not None)
        ax.step([0.0, *v, 10.0], np.arange(len(v) + 2).clip(max=len(v)) / runs, where="post",
                label=label if v else f"{label}: none")
    ax.axhline(0.95, color="r", ls="--", lw=0.8, label="goal: 95 %")
    ax.set_xlim(0.0, 10.0)
    _finish_distribution(ax, 8.0, "time from which every axis stays within 10 deg (h)", below=True)
    return rows, (f"Magnetic-only pointing, mode held, {runs} draws: cumulative distribution of the settle time",
                  _save(fig, "acquisition_pointing.png"))


def acquisition_campaign(runs: int, workers: int):
    """The campaign scenarios/conasat-acquisition.toml declares, its runs stopped early."""
    from orchestration.campaign.montecarlo import run_campaign
    res = run_campaign("conasat-acquisition", runs, out_dir=OUT / "acquisition-campaign",
                       workers=workers, run_fn=acquisition_run, progress=True)
    return [(k, res.records[k]) for k in sorted(res.records)]


ECLIPSE_MARGIN = ADCS_FSW.by_name["acq_eclipse_margin"].start   # s, the flight software's default


def _no_lookahead_run(scenario, overrides, out_dir, *, stop_time=None, ssp=None) -> dict:
    """acquisition_run with Carrara et al.'s NOMINAL entry: no look at the coming eclipse."""
    return acquisition_run(scenario, {**overrides, "adcs_fsw.acq_eclipse_margin": 0.0}, out_dir,
                           stop_time=stop_time, ssp=ssp)


def entry_metrics(record) -> dict | None:
    """NOMINAL entry against the eclipses of a campaign run: the time from the entry to 5 deg
    for good (None: not within the run) and to the next eclipse's start (from the eclipses the
    run saw: the one after the entry, else the last one before it plus the spacing of the last
    two)."""
    a = record["kpis"]["acq"]
    t_nom = a["t_nominal_s"]
    if t_nom is None:
        return None
    starts = [e["start_s"] for e in record["kpis"]["eclipses"]["intervals"]]
    ahead = [t - t_nom for t in starts if t >= t_nom]
    before = [t for t in starts if t < t_nom]
    if ahead:
        to_eclipse = ahead[0]
    elif len(before) >= 2:
        to_eclipse = before[-1] + (before[-1] - before[-2]) - t_nom
    else:
        to_eclipse = None
    to_5 = a["t_within_5deg_s"] - t_nom if a["t_within_5deg_s"] is not None else None
    return {"t_nominal_s": t_nom, "to_5deg_s": to_5, "to_eclipse_s": to_eclipse}


def _entry_summary(camp) -> tuple[str, float]:
    """(text, worst time to 5 deg) of a campaign's NOMINAL entries."""
    m = {k: entry_metrics(r) for k, r in camp if r["status"] == "ok"}
    m = {k: x for k, x in m.items() if x is not None}
    if not m:
        return "no run reached NOMINAL", math.inf
    worst = max(m, key=lambda k: math.inf if m[k]["to_5deg_s"] is None else m[k]["to_5deg_s"])
    closest = min((k for k in m if m[k]["to_eclipse_s"] is not None), key=lambda k: m[k]["to_eclipse_s"],
                  default=None)
    w = m[worst]
    t5 = math.inf if w["to_5deg_s"] is None else w["to_5deg_s"]
    text = (f"worst {_fmt(w['to_5deg_s'], ' s', 0)} (run {worst}, NOMINAL {_fmt(w['to_eclipse_s'], ' s', 0)} "
            f"before an eclipse)")
    if closest is not None:
        text += f", closest entry {m[closest]['to_eclipse_s']:.0f} s before an eclipse (run {closest})"
    t = [x["t_nominal_s"] / 3600.0 for x in m.values()]
    return f"{text}; NOMINAL at median {np.median(t):.2f} h, latest {max(t):.2f} h", t5


def entry_row(after, runs: int, workers: int) -> Row:
    """Worst time to 5 deg after the NOMINAL entry across the campaign `after` (the defaults)
    and the same campaign with Carrara et al.'s entry (acq_eclipse_margin 0)."""
    from orchestration.campaign.montecarlo import run_campaign
    res = run_campaign("conasat-acquisition", runs, out_dir=OUT / "acquisition-campaign-no-lookahead",
                       workers=workers, run_fn=_no_lookahead_run, progress=True)
    before_text, _ = _entry_summary([(k, res.records[k]) for k in sorted(res.records)])
    after_text, worst = _entry_summary(after)
    return Row(f"Monte Carlo ({runs} runs): time to 5 deg after the NOMINAL entry, which waits while an "
               f"eclipse is due within acq_eclipse_margin = {ECLIPSE_MARGIN:.0f} s",
               "(not in the paper: NOMINAL once the rates are low and the filter has converged)",
               f"{after_text}. Without the look-ahead (margin 0): {before_text}",
               f"{600.0 - worst:+.0f} s", worst <= 600.0,
               f"python -m orchestration.validation --only acquisition --runs {runs}")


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
        rows.append(entry_row(camp, runs, workers))
    figs = [_acq_figure(auto, held)]
    if camp:
        figs.append(_campaign_figure(camp))
    if runs:
        for section in (detumble_section, pointing_section):
            more, fig = section(runs, workers)
            rows += more
            figs.append(fig)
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
