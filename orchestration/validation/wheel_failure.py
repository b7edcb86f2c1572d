"""Section 4 (beyond the papers): conasat-wheel-failure, the z wheel failing at 6000 s.
"""
from __future__ import annotations

import numpy as np

from orchestration.analysis import kpi
from orchestration.analysis.plots import pyplot
from orchestration.validation.runs import (
    Row,
    _fmt,
    _save,
    _shade,
    max_after,
    pointing_deg,
    run,
)


def validate(reuse=False):
    r = run("conasat-wheel-failure", "conasat-wheel-failure", reuse=reuse)
    m = wheel_failure_metrics(r.sig, 6000.0)
    rows = [
        Row("z wheel fails at 6000 s: mode", "(beyond the papers) TWO_AXIS, no chattering",
            f"{' -> '.join(m['modes'])}; switch at {_fmt(m['t_switch_s'], ' s', 1)} (detected on board, "
            "no telecommand)",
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
    ax[2].plot(x, s["adcs_fsw.mode"], lw=0.8)
    ax[2].set_yticks([1, 2, 3], ["ACQ", "NOMINAL", "TWO_AXIS"])
    ax[2].set_xlabel("time (h)")
    return rows, [("z-wheel failure at 6000 s: errors, wheel momentum, mode", _save(fig, "wheel_failure.png"))]


def wheel_failure_metrics(sig, t_fail: float) -> dict:
    t = sig["time"]
    mode = np.asarray(sig["adcs_fsw.mode"]).astype(int)
    segs = kpi.mode_segments(t, mode)
    nadir = np.degrees(sig["plant.nadir_angle"])
    err = pointing_deg(sig)
    sw = kpi.first_time(t, mode == 3)
    return {"modes": [sg["name"] for sg in segs], "switches": len(segs) - 1, "t_switch_s": sw,
            "max_nadir_deg": max_after(t, nadir, t_fail), "max_error_deg": max_after(t, err, t_fail),
            "max_error_late_deg": max_after(t, err, t_fail + 600.0)}
