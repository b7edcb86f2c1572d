"""The run report's interactive time plots, from the recorded signals alone: one panel per
quantity (pointing and estimation errors, Euler angles, rates, gyro bias, wheels, dipoles,
disturbances, modes), each skipped when its signals were not recorded, with the eclipses, the
mode segments and the events as bands and lines shared by every panel.

The result is what web/report.js draws as `data.timeplots` (webpage.page): {"xlabel",
"panels": [...], "bands": {...}}, the panels naming arrays packed into a Plots. Values are in display units
(deg, deg/s, rpm, mN.m.s, ...); the time axis in s, min or h as the run's length suggests.
"""
from __future__ import annotations

import numpy as np

from orchestration.analysis.kpi import (
    DEG_H,
    MODE_NAMES,
    RPM,
    intervals_below,
    mode_segments,
    qconj,
    qmul,
    quat_angle,
    rotation_vector,
    vec,
)
from orchestration.analysis.webpage import MODE_COLORS, pack, time_axis

COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"]
LIMIT = "#cc3311"
SIGNALS = ["plant.q_BO", "plant.q_BL", "plant.euler123_BO", "plant.euler121_BL", "plant.nadir_angle",
           "plant.q_BI", "plant.w_BI_B", "plant.w_BO_B", "plant.w_wheel", "plant.h_wheel",
           "plant.tau_wheel", "plant.m_B", "plant.tau_dist_B", "plant.illumination", "adcs_fsw.mode",
           "adcs_fsw.q_BI_est", "adcs_fsw.P_att_diag", "adcs_fsw.w_BI_B_est", "adcs_fsw.gyro_bias_est",
           "adcs_fsw.filter_converged", "adcs_fsw.eclipse", "adcs_fsw.sun_valid"]


def has(sig, *bases) -> bool:
    names = sig.dtype.names
    return all(b in names or f"{b}[1]" in names for b in bases)


class Plots:
    """Accumulates the packed arrays and the panels of one page."""

    def __init__(self):
        self.arrays: dict[str, dict] = {}
        self.panels: list[dict] = []

    def array(self, key: str, x, dtype: str = "f4") -> str:
        self.arrays[key] = pack(x, dtype)
        return key

    def panel(self, pid: str, title: str, ylabel: str, traces: list[dict], *, log=False,
              log_default=False, hlines=(), yticks=None, height=250) -> None:
        self.panels.append({"id": pid, "title": title, "ylabel": ylabel, "traces": traces,
                            "log": log or log_default, "logDefault": log_default,
                            "hlines": list(hlines), "yticks": yticks, "height": height})

    def trace(self, key: str, name: str, x: str, y, *, color=None, dash="solid", shape="linear",
              width=1.2, legend=True) -> dict:
        return {"name": name, "x": x, "y": self.array(key, y), "color": color, "dash": dash,
                "shape": shape, "width": width, "legend": legend}


def bands(t: np.ndarray, sig, divisor: float, events: list[dict]) -> dict:
    """Eclipses (illumination below 0.5, the middle of the penumbra), mode segments and events,
    in display time units."""
    out = {"eclipses": [], "modes": [], "events": []}
    if "plant.illumination" in sig.dtype.names:
        for iv in intervals_below(t, sig["plant.illumination"], 0.5):
            a = iv["start_s"] if iv["start_s"] is not None else t[0]
            b = iv["end_s"] if iv["end_s"] is not None else t[-1]
            out["eclipses"].append([a / divisor, b / divisor])
    if "adcs_fsw.mode" in sig.dtype.names:
        out["modes"] = [{"x0": s["start_s"] / divisor, "x1": s["end_s"] / divisor, "name": s["name"],
                         "color": MODE_COLORS.get(s["name"], "#999999")}
                        for s in mode_segments(t, sig["adcs_fsw.mode"])]
    out["events"] = [{"x": e["applied_at"] / divisor, "label": e["label"]} for e in events]
    return out


def _limits(requirements: list[dict], prefix: str, unit: str, scale: float = 1.0) -> list[dict]:
    """Horizontal lines at the limits of the requirements on KPIs under `prefix` in `unit`."""
    out = []
    for r in requirements:
        if r["kpi"].startswith(prefix) and r["unit"] == unit:
            out += [{"y": r[k] * scale, "name": f"requirement {r['id']}: {k} {r[k]:g} {r['unit']}".rstrip(),
                     "color": LIMIT} for k in ("max", "min") if r[k] is not None]
    return out


def run_plots(sig, ctx: dict, requirements: list[dict], events: list[dict], p: Plots) -> dict:
    """The run report's panels, from the signals, the context (summary["context"]) and the
    requirement table; their arrays go into `p`."""
    t = np.asarray(sig["time"], float)
    divisor, xlabel = time_axis(t)
    x = p.array("t", t / divisor, "f8")
    lvlh = int(ctx.get("adcs_fsw.target_frame", 0)) == 2
    qname, ename, seq = (("plant.q_BL", "plant.euler121_BL", "x-y-x Euler angles to LVLH") if lvlh
                         else ("plant.q_BO", "plant.euler123_BO", "1-2-3 Euler angles to the orbit frame"))
    if has(sig, qname):
        traces = [p.trace("pointing", "pointing error", x, np.degrees(quat_angle(vec(sig, qname))),
                          color="#000000")]
        if has(sig, "plant.nadir_angle"):
            traces.append(p.trace("nadir", "nadir angle", x, np.degrees(sig["plant.nadir_angle"]),
                                  color=COLORS[0], width=1.0))
        limits = _limits(requirements, "pointing.", "deg") or [
            {"y": ctx.get("pointing_threshold_deg", 5.0), "name": "settling threshold", "color": LIMIT}]
        p.panel("pointing", "Pointing error (truth)", "deg", traces, log_default=True, hlines=limits)
    if has(sig, ename):
        e = np.degrees(vec(sig, ename))
        p.panel("euler", seq[0].upper() + seq[1:], "deg",
                [p.trace(f"euler{k}", f"angle {k + 1}", x, e[:, k], color=COLORS[k]) for k in range(3)])
    if has(sig, "plant.q_BI", "adcs_fsw.q_BI_est"):
        dtheta = np.degrees(rotation_vector(qmul(vec(sig, "adcs_fsw.q_BI_est"), qconj(vec(sig, "plant.q_BI")))))
        p.panel("estimation", "Estimation error (estimate against truth)", "deg",
                [p.trace("est_angle", "estimation error", x, np.linalg.norm(dtheta, axis=1), color="#000000")],
                log_default=True, hlines=_limits(requirements, "estimation.", "deg"))
        traces = [p.trace(f"dtheta{k}", f"axis {k + 1}", x, dtheta[:, k], color=COLORS[k]) for k in range(3)]
        if has(sig, "adcs_fsw.P_att_diag"):
            sigma3 = 3.0 * np.degrees(np.sqrt(np.maximum(vec(sig, "adcs_fsw.P_att_diag"), 0.0)))
            traces += [p.trace(f"sigma{k}{'pm'[j]}", f"±3σ axis {k + 1}", x, sign * sigma3[:, k],
                               color=COLORS[k], dash="dot", width=0.8, legend=j == 0)
                       for k in range(3) for j, sign in enumerate((1.0, -1.0))]
        p.panel("estimation_axes", "Estimation error per axis, dotted: ±3σ of the filter's covariance",
                "deg", traces)
    if has(sig, "plant.w_BI_B"):
        w = np.degrees(vec(sig, "plant.w_BI_B"))
        traces = [p.trace(f"w{k}", f"w{k + 1} truth", x, w[:, k], color=COLORS[k]) for k in range(3)]
        if has(sig, "adcs_fsw.w_BI_B_est"):
            we = np.degrees(vec(sig, "adcs_fsw.w_BI_B_est"))
            traces += [p.trace(f"west{k}", f"w{k + 1} estimate", x, we[:, k], color=COLORS[k], dash="dash",
                               width=0.8) for k in range(3)]
        p.panel("rates", "Body rate relative to inertial", "deg/s", traces)
    if has(sig, "plant.w_BO_B"):
        w = np.degrees(vec(sig, "plant.w_BO_B"))
        p.panel("rates_target", "Body rate relative to the orbit frame (and LVLH)", "deg/s",
                [p.trace("wnorm", "|w_BO|", x, np.linalg.norm(w, axis=1), color="#000000")],
                log_default=True, hlines=_limits(requirements, "pointing.", "deg/s"))
    bias_keys = [f"sensors.gyro_bias_deg_h[{k}]" for k in (1, 2, 3)]
    if has(sig, "adcs_fsw.gyro_bias_est") and all(k in ctx for k in bias_keys):
        err = np.linalg.norm(vec(sig, "adcs_fsw.gyro_bias_est") - np.array([ctx[k] for k in bias_keys]) * DEG_H,
                             axis=1) / DEG_H
        p.panel("gyro_bias", "Gyro-bias estimation error", "deg/h",
                [p.trace("bias_err", "|b_est - b_true|", x, err, color="#000000")], log_default=True)
    n = int(ctx.get("plant.n_wheels", 4))
    if has(sig, "plant.w_wheel"):
        w = vec(sig, "plant.w_wheel") / RPM
        p.panel("wheel_speed", "Wheel speed", "rpm",
                [p.trace(f"ww{k}", f"wheel {k + 1}", x, w[:, k], color=COLORS[k]) for k in range(n)])
    if has(sig, "plant.h_wheel"):
        h = vec(sig, "plant.h_wheel") * 1e3
        hmax = [ctx.get(f"plant.wheel_h_max[{k + 1}]") for k in range(n)]
        lines = [{"y": s * hmax[0] * 1e3, "name": "capacity", "color": LIMIT} for s in (1, -1)] if hmax[0] else []
        p.panel("wheel_momentum", "Wheel momentum", "mN.m.s",
                [p.trace(f"hw{k}", f"wheel {k + 1}", x, h[:, k], color=COLORS[k]) for k in range(n)], hlines=lines)
    if has(sig, "plant.tau_wheel"):
        tau = vec(sig, "plant.tau_wheel") * 1e3
        p.panel("wheel_torque", "Wheel motor torque", "mN.m",
                [p.trace(f"tw{k}", f"wheel {k + 1}", x, tau[:, k], color=COLORS[k]) for k in range(n)],
                hlines=[{**h, "y": s * h["y"]} for s in (1, -1)
                        for h in _limits(requirements, "actuators.peak_wheel_torque", "N.m", 1e3)])
    if has(sig, "plant.m_B"):
        m = vec(sig, "plant.m_B")
        mmax = ctx.get("plant.mtq_dipole_max[1]")
        p.panel("dipole", "Magnetorquer dipole (applied)", "A.m2",
                [p.trace(f"m{k}", f"m{k + 1}", x, m[:, k], color=COLORS[k]) for k in range(3)],
                hlines=[{"y": s * mmax, "name": "limit", "color": LIMIT} for s in (1, -1)] if mmax else [])
    if has(sig, "plant.tau_dist_B"):
        d = vec(sig, "plant.tau_dist_B") * 1e6
        p.panel("disturbance", "Disturbance torque", "µN.m",
                [p.trace(f"d{k}", f"axis {k + 1}", x, d[:, k], color=COLORS[k]) for k in range(3)])
    if has(sig, "adcs_fsw.mode"):
        traces = [p.trace("mode", "mode", x, np.asarray(sig["adcs_fsw.mode"], float), color="#000000", shape="hv",
                          width=1.6)]
        for key, label, offset in (("adcs_fsw.filter_converged", "filter converged", -0.45),
                                   ("adcs_fsw.eclipse", "eclipse flag (FSW)", -0.3),
                                   ("adcs_fsw.sun_valid", "sun valid (FSW)", -0.15)):
            if key in sig.dtype.names:
                traces.append(p.trace(key, label, x, np.asarray(sig[key], float) * 0.1 + offset, shape="hv",
                                      width=1.0, color=COLORS[len(traces) % 4]))
        codes = sorted(MODE_NAMES)
        p.panel("modes", "Operating mode; below: the flight software's flags (raised = true)", "",
                traces, yticks={"vals": codes, "text": [MODE_NAMES[c] for c in codes]})
    return {"xlabel": xlabel, "panels": p.panels, "bands": bands(t, sig, divisor, events)}
