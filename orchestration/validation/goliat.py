"""Section 3: goliat-case1 and goliat-case2 against Dumitriu and Secară (Goliat), Table 1, and
random attitudes through the FMUs.
"""
from __future__ import annotations

import numpy as np

from orchestration.analysis import kpi
from orchestration.analysis.plots import pyplot
from orchestration.validation.runs import GOLIAT, Row, _fmt, _save, pointing_deg, run

# Dumitriu and Secară (Goliat), Table 1: the two cases' initial x-y-x Euler angles (deg)
GOLIAT_CASES = {"goliat-case1": (-117.74, 172.71, -82.29), "goliat-case2": (131.62, -96.35, 109.76)}
GOLIAT_TORQUE_MAX = GOLIAT["wheel_torque_max"][0]   # N.m

# the old star-tracker handling, kept selectable: the MEKF takes the tracker's held sample again
# on every cycle between its samples (fmus/adcs_fsw/README.md, "Star tracker"), with the paper's
# tuning, whose gain (Q_q = 1e-4 /s) lets each held sample pull the estimate back
HELD_SAMPLES = {"adcs_fsw.st_new_samples_only": False, "adcs_fsw.mekf_tuning": 0}


def limit_switches(x, limit: float, fraction: float = 0.9) -> int:
    """How often x goes from <= -fraction limit to >= +fraction limit or back (samples between
    the two levels neither count nor reset)."""
    level = np.where(x >= fraction * limit, 1, np.where(x <= -fraction * limit, -1, 0))
    level = level[level != 0]
    return int(np.count_nonzero(np.diff(level)))


def goliat_metrics(sig) -> dict:
    t = sig["time"]
    err = pointing_deg(sig, lvlh=True)
    w = np.degrees(np.linalg.norm(kpi.vec(sig, "plant.w_BO_B"), axis=1))
    tau_xy = kpi.vec(sig, "plant.tau_wheel")[:, :2]
    tau = np.max(np.abs(tau_xy), axis=1)
    return {"final_error_deg": float(err[-1]), "final_rate_deg_s": float(w[-1]),
            "t_within_0.5deg_s": kpi.settle_time(t, err, 0.5), "peak_torque_Nm": float(tau.max()),
            "initial_rate_deg_s": float(w[0]),
            "peak_dipole_Am2": float(np.max(np.abs(kpi.vec(sig, "plant.m_B")))),
            "switches": tuple(limit_switches(tau_xy[:, k], GOLIAT_TORQUE_MAX) for k in range(2)),
            "saturated_samples": int(np.count_nonzero(tau >= 0.9 * GOLIAT_TORQUE_MAX))}


def goliat_random(n: int, seed: int = 0):
    """n attitudes q_BL uniform on SO(3) (Haar: normalised 4-D Gaussians); goliat-case1 starts
    each at rest relative to LVLH (w0_relative_to_att0_frame)."""
    from orchestration.campaign.dispersions import uniform_so3
    return [[float(c) for c in q] for q in uniform_so3(np.random.default_rng(seed), n)]


def validate(reuse=False, n_random=20):
    rows, figs, results, held = [], [], {}, {}
    for case, eul in GOLIAT_CASES.items():
        r = run(case, case, reuse=reuse)
        m = results[case] = goliat_metrics(r.sig)
        held[case] = goliat_metrics(run(case, f"{case}-held-st", overrides=HELD_SAMPLES, reuse=reuse).sig)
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
    rand, rand_held = [], []
    for k, q in enumerate(goliat_random(n_random)):
        start = {"plant.att0_euler_seq": 0, "plant.q0": q}
        r = run("goliat-case1", f"goliat-random/{k:03d}", reuse=reuse, overrides=start)
        rand.append(goliat_metrics(r.sig))
        rand_held.append(goliat_metrics(run("goliat-case1", f"goliat-random-held-st/{k:03d}", reuse=reuse,
                                            overrides={**start, **HELD_SAMPLES}).sig))
    if rand:
        worst_e = max(m["final_error_deg"] for m in rand)
        worst_w = max(m["final_rate_deg_s"] for m in rand)
        ok = sum(m["final_error_deg"] < 0.5 and m["final_rate_deg_s"] < 0.01 for m in rand)
        rows.append(Row(f"{n_random} random attitudes (uniform on SO(3)) through the FMUs",
                        "\"there are still cases where the manoeuvre is not converging\"",
                        f"{ok}/{n_random} below 0.5 deg and 0.01 deg/s at 100 s; worst {worst_e:.3f} deg, "
                        f"{worst_w:.4f} deg/s", f"{0.5 - worst_e:+.3f} deg", ok == n_random,
                        f"python -m orchestration.validation --only goliat --goliat-random {n_random}"))
    rows.append(_switch_row(results, held, rand, rand_held, n_random))
    return rows, figs


def _switch_row(results, held, rand, rand_held, n_random):
    """Limit-to-limit switches of the x and y wheel torques: the star tracker's held samples
    taken again (the old handling) against each sample once (the default)."""
    def counts(by_case, rnd):
        cases = "; ".join(f"{c.removeprefix('goliat-')} {m['switches'][0]}/{m['switches'][1]}"
                          for c, m in by_case.items())
        total = sum(sum(m["switches"]) for m in rnd)
        most = max((sum(m["switches"]) for m in rnd), default=0)
        sat = sum(m["saturated_samples"] for m in [*by_case.values(), *rnd])
        return f"{cases}; {n_random} random: {total} in all (at most {most} in a run); {sat} samples at >= 0.9 limit"
    after = sum(sum(m["switches"]) for m in [*results.values(), *rand])
    return Row("limit-to-limit switches of the wheel torques (x/y; from <= -0.9 to >= +0.9 of 0.12 mN.m)",
               "smooth torques (Figs. 3-4)",
               f"each star-tracker sample once (default): {counts(results, rand)}. The held sample taken "
               f"again every cycle with the paper's MEKF tuning (st_new_samples_only false, mekf_tuning 0): "
               f"{counts(held, rand_held)}",
               f"{after} switches", after == 0,
               "python -m orchestration.validation --only goliat")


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
    return (f"{case}: x-y-x Euler angles and control torques (as Dumitriu and Secară's Figs. 3-4); at the target "
            "beta = 0 the sequence is singular and only alpha + gamma is defined", _save(fig, f"{case}.png"))
