"""PNG plots of a run (matplotlib, Agg): attitude error, body rates, wheels, magnetorquer
dipoles, mode timeline, estimation error with its +-3 sigma bounds. A plot whose signals were
not recorded is skipped. Each file is written under a temporary name, then renamed."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestration.analysis.kpi import (
    MODE_NAMES,
    RPM,
    qconj,
    qmul,
    quat_angle,
    rotation_vector,
    vec,
)
from orchestration.analysis.time_panels import has as _has
from orchestration.analysis.webpage import time_axis


def pyplot():
    """matplotlib.pyplot on the Agg backend, imported when a figure is drawn: a run without
    plots (and the command line's start) does not pay its 0.5 s import."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt

PLOT_SIGNALS = ["plant.q_BO", "plant.q_BL", "plant.euler123_BO", "plant.euler121_BL",
                "plant.q_BI", "plant.w_BI_B", "plant.w_wheel", "plant.h_wheel", "plant.m_B",
                "plant.illumination", "adcs_fsw.mode", "adcs_fsw.q_BI_est", "adcs_fsw.P_att_diag",
                "adcs_fsw.w_BI_B_est", "adcs_fsw.m_cmd_B", "adcs_fsw.filter_converged"]


def _time_axis(t):
    divisor, label = time_axis(t)
    return t / divisor, label


def _save(fig, path: Path) -> Path:
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    pyplot().close(fig)
    tmp.replace(path)
    return path


def _shade_eclipses(ax, sig, x):
    if "plant.illumination" in sig.dtype.names:
        dark = np.asarray(sig["plant.illumination"]) < 0.5
        if dark.any():
            ax.fill_between(x, 0, 1, where=dark, color="0.85", transform=ax.get_xaxis_transform(),
                            label="eclipse", step="mid")


def attitude(sig, out, ctx):
    lvlh = int(ctx.get("adcs_fsw.target_frame", 0)) == 2
    qname, ename, seq = (("plant.q_BL", "plant.euler121_BL", "x-y-x vs LVLH") if lvlh
                         else ("plant.q_BO", "plant.euler123_BO", "1-2-3 vs orbit frame"))
    if not _has(sig, qname):
        return None
    x, xl = _time_axis(sig["time"])
    fig, axes = pyplot().subplots(2, 1, figsize=(9, 6), sharex=True)
    err = np.degrees(quat_angle(vec(sig, qname)))
    axes[0].semilogy(x, np.maximum(err, 1e-4), "k", lw=1)
    thr = float(ctx.get("pointing_threshold_deg", 5.0))
    axes[0].axhline(thr, color="r", ls="--", lw=0.8, label=f"{thr:g} deg")
    axes[0].set_ylabel("pointing error (deg)")
    axes[0].legend(loc="upper right")
    _shade_eclipses(axes[0], sig, x)
    if _has(sig, ename):
        e = np.degrees(vec(sig, ename))
        for k in range(3):
            axes[1].plot(x, e[:, k], lw=1, label=f"angle {k + 1}")
        tail = np.abs(e[len(e) // 10:])   # past the initial transient: the steady state sets the scale
        lim = 1.2 * float(np.max(tail)) if tail.size else 0.0
        if 0.0 < lim < 0.5 * float(np.max(np.abs(e))):
            axes[1].set_ylim(-lim, lim)
            axes[1].set_title("initial transient clipped: the interactive report shows all of it", fontsize=8)
        axes[1].set_ylabel(f"Euler angles {seq} (deg)")
        axes[1].legend(loc="upper right")
    axes[1].set_xlabel(xl)
    fig.suptitle("Attitude error (truth)")
    fig.tight_layout()
    return _save(fig, out / "attitude_error.png")


def rates(sig, out, ctx):
    if not _has(sig, "plant.w_BI_B"):
        return None
    x, xl = _time_axis(sig["time"])
    fig, ax = pyplot().subplots(figsize=(9, 4))
    w = np.degrees(vec(sig, "plant.w_BI_B"))
    for k in range(3):
        ax.plot(x, w[:, k], lw=1, label=f"w{k + 1} truth")
    if _has(sig, "adcs_fsw.w_BI_B_est"):
        we = np.degrees(vec(sig, "adcs_fsw.w_BI_B_est"))
        for k in range(3):
            ax.plot(x, we[:, k], lw=0.6, ls="--", color=f"C{k}")
    ax.set_ylabel("body rate w_BI_B (deg/s); dashed: estimate")
    ax.set_xlabel(xl)
    ax.legend(loc="upper right")
    fig.tight_layout()
    return _save(fig, out / "body_rates.png")


def wheels(sig, out, ctx):
    if not _has(sig, "plant.w_wheel", "plant.h_wheel"):
        return None
    n = int(ctx.get("plant.n_wheels", 4))
    x, xl = _time_axis(sig["time"])
    fig, axes = pyplot().subplots(2, 1, figsize=(9, 6), sharex=True)
    w = vec(sig, "plant.w_wheel") / RPM
    h = vec(sig, "plant.h_wheel") * 1e3
    for k in range(n):
        axes[0].plot(x, w[:, k], lw=1, label=f"wheel {k + 1}")
        axes[1].plot(x, h[:, k], lw=1, label=f"wheel {k + 1}")
    hmax = ctx.get("plant.wheel_h_max[1]")
    if hmax:
        for s in (1, -1):
            axes[1].axhline(s * hmax * 1e3, color="r", ls="--", lw=0.8)
    axes[0].set_ylabel("wheel speed (rpm)")
    axes[1].set_ylabel("wheel momentum (mN.m.s)")
    axes[0].legend(loc="upper right")
    axes[1].set_xlabel(xl)
    fig.tight_layout()
    return _save(fig, out / "wheels.png")


def dipoles(sig, out, ctx):
    if not _has(sig, "plant.m_B"):
        return None
    x, xl = _time_axis(sig["time"])
    fig, ax = pyplot().subplots(figsize=(9, 4))
    m = vec(sig, "plant.m_B")
    for k in range(3):
        ax.plot(x, m[:, k], lw=1, label=f"m{k + 1} applied")
    mmax = ctx.get("plant.mtq_dipole_max[1]")
    if mmax:
        for s in (1, -1):
            ax.axhline(s * mmax, color="r", ls="--", lw=0.8)
    ax.set_ylabel("magnetorquer dipole (A.m2)")
    ax.set_xlabel(xl)
    ax.legend(loc="upper right")
    fig.tight_layout()
    return _save(fig, out / "dipoles.png")


def modes(sig, out, ctx):
    if not _has(sig, "adcs_fsw.mode"):
        return None
    x, xl = _time_axis(sig["time"])
    fig, ax = pyplot().subplots(figsize=(9, 3))
    _shade_eclipses(ax, sig, x)
    mode = np.asarray(sig["adcs_fsw.mode"], int)
    ax.step(x, mode, where="post", color="k", lw=1.2)
    ax.set_yticks(sorted(MODE_NAMES), [MODE_NAMES[k] for k in sorted(MODE_NAMES)])
    ax.set_ylim(-0.5, max(MODE_NAMES) + 0.5)
    if _has(sig, "adcs_fsw.filter_converged"):
        ax.plot(x, np.asarray(sig["adcs_fsw.filter_converged"], float) * 0.3 - 0.4, color="C2", lw=1,
                label="filter converged")
        ax.legend(loc="upper right")
    ax.set_xlabel(xl)
    ax.set_title("Operating mode (grey: eclipse)")
    fig.tight_layout()
    return _save(fig, out / "modes.png")


def estimation(sig, out, ctx):
    if not _has(sig, "plant.q_BI", "adcs_fsw.q_BI_est"):
        return None
    x, xl = _time_axis(sig["time"])
    dtheta = np.degrees(rotation_vector(qmul(vec(sig, "adcs_fsw.q_BI_est"), qconj(vec(sig, "plant.q_BI")))))
    fig, axes = pyplot().subplots(4, 1, figsize=(9, 9), sharex=True)
    sigma3 = (3.0 * np.degrees(np.sqrt(np.maximum(vec(sig, "adcs_fsw.P_att_diag"), 0.0)))
              if _has(sig, "adcs_fsw.P_att_diag") else None)
    for k in range(3):
        axes[k].plot(x, dtheta[:, k], lw=0.8, color=f"C{k}")
        if sigma3 is not None:
            axes[k].plot(x, sigma3[:, k], "k--", lw=0.6)
            axes[k].plot(x, -sigma3[:, k], "k--", lw=0.6)
            tail = slice(len(x) // 10, None)  # past the initial transient
            lim = max(2.0 * np.percentile(np.abs(dtheta[tail, k]), 99),
                      1.2 * np.median(sigma3[tail, k]), 0.1)
            axes[k].set_ylim(-lim, lim)
        axes[k].set_ylabel(f"d theta {k + 1} (deg)")
    angle = np.linalg.norm(dtheta, axis=1)
    axes[3].semilogy(x, np.maximum(angle, 1e-4), "k", lw=0.8)
    _shade_eclipses(axes[3], sig, x)
    axes[3].set_ylabel("estimation error (deg)")
    axes[3].set_xlabel(xl)
    fig.suptitle("Estimation error q_BI_est vs truth (dashed: +-3 sigma from P_att_diag)")
    fig.tight_layout()
    return _save(fig, out / "estimation_error.png")


PLOTS = (attitude, rates, wheels, dipoles, modes, estimation)


def make_plots(sig, out: Path, ctx: dict) -> list[Path]:
    return [p for p in (f(sig, Path(out), ctx) for f in PLOTS) if p is not None]
