"""Section 1: conasat-nominal against Carrara et al. (CONASAT), §5: eclipses, the wheel torque at
the start, pointing and estimation errors, the gyro bias, the wheel momentum with and without dumping.
"""
from __future__ import annotations

import math

import numpy as np

from orchestration.analysis import kpi
from orchestration.analysis.plots import pyplot
from orchestration.validation.runs import (
    CONASAT,
    OUT,
    Row,
    _fmt,
    _save,
    _shade,
    eclipses,
    estimation_deg,
    max_after,
    pointing_deg,
    run,
)

# Carrara et al. (CONASAT): the eclipses' begin and length (s), as the paper gives them
PAPER_ECLIPSES = ((2240.0, 2130.0), (8065.0, 2130.0), (13890.0, 2130.0))
WHEEL_TORQUE_MAX = CONASAT["wheel_torque_max"][0]   # N.m
WHEEL_H_MAX = CONASAT["wheel_h_max"][0]             # N.m.s
# the paper's determination: the raw field into TRIAD, the MEKF tuned as Carrara et al. tune it
PAPER_DETERMINATION = {"adcs_fsw.mag_cal_on": False, "adcs_fsw.mekf_tuning": 0}
GOAL_FRACTION = 0.99                                # of the campaign within 2 deg after 300 s
NEES_BAND = (0.2158, 9.3484)                        # chi-square, 3 dof: the 2.5 % and 97.5 % points
NEES_SEEDS = 30                                     # noise seeds of the ensemble's NEES row

def paper_determination_run(scenario, overrides, out_dir, *, stop_time=None, ssp=None, engine="inprocess"):
    """A campaign run (montecarlo run_fn) with the paper's determination instead of the defaults."""
    from orchestration.campaign.montecarlo import run_one
    return run_one(scenario, {**overrides, **PAPER_DETERMINATION}, out_dir, stop_time=stop_time, ssp=ssp,
                   engine=engine)


def nominal_campaigns(runs: int, workers: int) -> dict:
    """The campaign scenarios/conasat-nominal.toml declares, with the paper's determination
    ("before") and the defaults ("after"): {case: worst pointing errors after 300 s, deg}."""
    from orchestration.campaign.montecarlo import run_campaign, run_one
    out = {}
    for case, fn in (("before", paper_determination_run), ("after", run_one)):
        res = run_campaign("conasat-nominal", runs, out_dir=OUT / f"nominal-campaign-{case}", workers=workers,
                           run_fn=fn, progress=True)
        out[case] = np.array([r["kpis"]["pointing"]["max_deg"] for _, r in sorted(res.records.items())
                              if r["status"] == "ok"])
    return out


def campaign_row(worst: dict, runs: int) -> Row:
    def dist(x):
        return (f"{int(np.sum(x < 2.0))}/{len(x)} within 2 deg; worst error median {np.median(x):.2f}, "
                f"90 % {np.percentile(x, 90):.2f}, max {x.max():.2f} deg")
    after = worst["after"]
    frac = float(np.mean(after < 2.0)) if len(after) else 0.0
    return Row(f"Monte Carlo: {runs} runs of 6000 s, random attitude and rate, inertia, gyro bias and noise, "
               "magnetometer bias", f"(beyond the paper) >= {GOAL_FRACTION * 100:.0f} % within 2 deg after 300 s",
               f"with the magnetometer calibration and the spec tuning {dist(after)}; the paper's "
               f"determination {dist(worst['before'])}", f"{(frac - GOAL_FRACTION) * 100:+.0f} %",
               len(after) == runs and frac >= GOAL_FRACTION,
               f"python -m orchestration.validation --only nominal --nominal-runs {runs}")


def campaign_figure(worst: dict):
    plt = pyplot()
    fig, ax = plt.subplots(1, 1, figsize=(7, 3.6))
    for case, label in (("before", "the paper's determination"), ("after", "magnetometer calibration, spec tuning")):
        v = np.sort(worst[case])
        ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=label)
    ax.axvline(2.0, color="r", ls="--", lw=0.8, label="2 deg")
    ax.set_xlabel("worst pointing error after 300 s (deg)")
    ax.set_ylabel("fraction of runs")
    ax.legend(fontsize=8)
    return ("Nominal campaign: distribution of the worst pointing error after 300 s, before and after",
            _save(fig, "nominal_campaign.png"))


def nees(sig, after: float = 300.0) -> np.ndarray:
    """The MEKF's normalised estimation error squared per sample from `after` on (NaN before):
    e^T P^-1 e, e the rotation vector of q_est q_true^-1 (rad) and P the filter's attitude
    covariance (adcs_fsw.P_att_diag, P_att_offdiag; rad2). 3 on average for a consistent filter."""
    t = np.asarray(sig["time"])
    e = kpi.rotation_vector(kpi.qmul(kpi.vec(sig, "adcs_fsw.q_BI_est"), kpi.qconj(kpi.vec(sig, "plant.q_BI"))))
    d, o = kpi.vec(sig, "adcs_fsw.P_att_diag"), kpi.vec(sig, "adcs_fsw.P_att_offdiag")
    P = np.zeros((len(t), 3, 3))
    P[:, [0, 1, 2], [0, 1, 2]] = d
    for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
        P[:, i, j] = P[:, j, i] = o[:, k]
    out = np.full(len(t), np.nan)
    sel = t >= after
    out[sel] = np.einsum("ni,ni->n", e[sel], np.linalg.solve(P[sel], e[sel][..., None])[..., 0])
    return out


def tuning_row(runs: dict) -> Row:
    """The filter's consistency and errors with each tuning: {label: Run} of conasat-nominal."""
    parts, fractions = [], []
    for label, r in runs.items():
        t, n = r.sig["time"], nees(r.sig)
        sel, dark = t >= 300.0, np.asarray(r.sig["plant.illumination"]) < 0.5
        inside = (n[sel] >= NEES_BAND[0]) & (n[sel] <= NEES_BAND[1])
        fractions.append(float(inside.mean()))
        est = estimation_deg(r.sig)[sel]
        parts.append(f"{label}: NEES mean {np.mean(n[sel]):.2f} (sunlight {np.mean(n[sel & ~dark]):.2f}, eclipse "
                     f"{np.mean(n[sel & dark]):.3f}), {100 * fractions[-1]:.1f} % in band; pointing max "
                     f"{max_after(t, pointing_deg(r.sig), 300.0):.2f} deg, estimation max {est.max():.2f} "
                     f"(rms {np.sqrt(np.mean(est ** 2)):.2f}) deg")
    return Row("MEKF consistency over conasat-nominal, t >= 300 s (NEES, 3 degrees of freedom)",
               f"(beyond the paper) NEES inside its 95 % band {NEES_BAND[0]:.3f}-{NEES_BAND[1]:.2f} at >= 95 % of "
               "the samples", "; ".join(parts), f"{100 * (fractions[0] - 0.95):+.1f} %", fractions[0] >= 0.95,
               " / ".join(r.command for r in runs.values()))


def nees_shares(reuse: bool) -> np.ndarray:
    """Each noise seed's share of NEES samples in the band, conasat-nominal with sensors.seed 1..NEES_SEEDS"""
    shares = []
    for seed in range(1, NEES_SEEDS + 1):
        r = run("conasat-nominal", f"nees-seeds/seed-{seed}", overrides={"sensors.seed": seed}, reuse=reuse)
        n = nees(r.sig)[r.sig["time"] >= 300.0]
        shares.append(np.mean((n >= NEES_BAND[0]) & (n <= NEES_BAND[1])))
    return np.array(shares)


def nees_seeds_row(shares: np.ndarray) -> Row:
    """One run's share scatters, its samples correlated over an orbit; the samples of every run
    together (as many per run) show whether the filter is consistent."""
    pooled = float(shares.mean())
    return Row(f"MEKF consistency over {NEES_SEEDS} noise seeds of conasat-nominal, t >= 300 s",
               f"(beyond the paper) NEES inside its 95 % band {NEES_BAND[0]:.3f}-{NEES_BAND[1]:.2f} at >= 95 % of "
               "the samples of all runs",
               f"{100 * pooled:.1f} % of all samples; one run's share {100 * shares.min():.1f}-"
               f"{100 * shares.max():.1f} %, median {100 * np.median(shares):.1f} %",
               f"{100 * (pooled - 0.95):+.1f} %", pooled >= 0.95,
               f"adcs-cosim run conasat-nominal --set sensors.seed=<k> --out out/validation/nees-seeds/seed-<k>, "
               f"k = 1..{NEES_SEEDS}")


def nees_seeds_figure(shares: np.ndarray):
    plt = pyplot()
    fig, ax = plt.subplots(1, 1, figsize=(9, 3.2))
    seeds = np.arange(1, len(shares) + 1)
    ax.bar(seeds, 100.0 * shares, color="C0", label="one run's share")
    ax.axhline(100.0 * shares.mean(), color="C1", lw=1.2, label=f"all samples: {100 * shares.mean():.1f} %")
    ax.axhline(95.0, color="g", ls="--", lw=0.8, label="95 %, a consistent filter's")
    ax.set_ylim(85.0, 100.0)
    ax.set_xlabel("noise seed (sensors.seed)")
    ax.set_ylabel("NEES samples in the band (%)")
    ax.legend(fontsize=7, loc="lower center", ncol=3, bbox_to_anchor=(0.5, 1.0))
    return (f"The NEES share in its 95 % band over {NEES_SEEDS} noise seeds of conasat-nominal",
            _save(fig, "nominal_nees_seeds.png"))


def tuning_figure(runs: dict):
    plt = pyplot()
    fig, ax = plt.subplots(1, 1, figsize=(9, 3.6))
    first = next(iter(runs.values())).sig
    _shade(ax, first, first["time"] / 3600.0)
    for label, r in runs.items():
        ax.semilogy(r.sig["time"] / 3600.0, nees(r.sig), lw=0.5, label=label)
    ax.axhspan(*NEES_BAND, color="g", alpha=0.12, label="95 % band (chi-square, 3 dof)")
    ax.axhline(3.0, color="g", lw=0.8, ls="--", label="3, the expected mean")
    ax.set_ylim(1e-4, 1e3)
    ax.set_xlabel("time (h)")
    ax.set_ylabel("NEES")
    ax.legend(fontsize=7, loc="lower right")
    return ("MEKF consistency: NEES with each tuning against its 95 % band (eclipses shaded)",
            _save(fig, "nominal_nees.png"))


def validate(reuse=False, runs=100, workers=2):
    on = run("conasat-nominal", "conasat-nominal", reuse=reuse)
    off = run("conasat-nominal", "conasat-nominal-nodump", overrides={"adcs_fsw.dump_on": False}, reuse=reuse)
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
    ax[0].axhline(2.0, color="r", ls="--", lw=0.8, label="Carrara et al.: 2 deg")
    ax[0].set_ylabel("deg")
    ax[0].legend(fontsize=8, loc="upper right")
    ax[0].set_ylim(1e-2, 100)
    bias = np.linalg.norm(kpi.vec(s, "adcs_fsw.gyro_bias_est") - np.radians(50.0) / 3600.0, axis=1)
    _shade(ax[1], s, x)
    ax[1].semilogy(x, np.degrees(bias) * 3600.0, lw=0.8, label="|b_est - b_true|")
    ax[1].axhline(0.1 * 50.0 * math.sqrt(3.0), color="0.4", ls=":", lw=0.8, label="10 % of the initial error")
    ax[1].axvline(37 / 60, color="r", ls="--", lw=0.8, label="Carrara et al.: 90 % at 37 min")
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
    paper = run("conasat-nominal", "conasat-nominal-paper-determination", overrides=PAPER_DETERMINATION, reuse=reuse)
    tunings = {"spec tuning, calibration (default)": on, "the paper's tuning, no calibration": paper}
    rows.append(tuning_row(tunings))
    figs.append(tuning_figure(tunings))
    shares = nees_shares(reuse)
    rows.append(nees_seeds_row(shares))
    figs.append(nees_seeds_figure(shares))
    if runs:
        worst = nominal_campaigns(runs, workers)
        rows.append(campaign_row(worst, runs))
        figs.append(campaign_figure(worst))
    return rows, figs
