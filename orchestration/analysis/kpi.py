"""Key performance indicators computed from the recorded signals (vectorised numpy).

Quaternions are scalar-last, q_BA (README conventions); the product is Shuster's, ordered
like DCMs, as fmus/common/rotation.qmul. Definitions:
- attitude (pointing) error: the rotation angle of q_BO (the orbit-frame target of Carrara et al.)
  or q_BL (the LVLH target of Dumitriu and Secară, when adcs_fsw.target_frame = 2):
  2 atan2(|e|, |eta|);
- estimation error: the rotation vector of dq = q_BI_est (x) q_BI^-1 (from the true to the
  estimated body frame, body axes), compared with +-3 sqrt(adcs_fsw.P_att_diag);
- "settles at" t_k: the first sample after which the quantity stays below the threshold to the
  end of the run (None if it ends above);
- time to detumble: when every body-rate component settles below the threshold (Carrara et al.:
  each rate below 1 rpm, adcs_fsw.acq_rate_threshold_rpm);
- gyro-bias convergence: when |b_est - b_true| settles below (1 - fraction) of its initial
  value (fraction 0.9: the "90 % converged" of Carrara et al.); b_true is the sensors' constant
  bias.
Statistics over a window: mean, rms, 95th percentile, max.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

MODE_NAMES = {0: "STANDBY", 1: "ACQUISITION", 2: "NOMINAL", 3: "TWO_AXIS"}
RPM = 2.0 * math.pi / 60.0
DEG_H = math.pi / 180.0 / 3600.0


# ---------------------------------------------------------------------------- primitives
def vec(sig: np.ndarray, base: str) -> np.ndarray:
    """(N, n) array of the fields base[1], base[2], ... (a scalar field gives (N,))."""
    names = sig.dtype.names
    if base in names:
        return np.asarray(sig[base], float)
    cols = sorted((n for n in names if n.startswith(base + "[")),
                  key=lambda n: [int(i) for i in n[len(base) + 1:-1].split(",")])
    if not cols:
        raise KeyError(base)
    return np.column_stack([np.asarray(sig[c], float) for c in cols])


def qmul(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    q1, q2, q3, q4 = np.moveaxis(np.asarray(q, float), -1, 0)
    p1, p2, p3, p4 = np.moveaxis(np.asarray(p, float), -1, 0)
    return np.stack([q4 * p1 + p4 * q1 - (q2 * p3 - q3 * p2),
                     q4 * p2 + p4 * q2 - (q3 * p1 - q1 * p3),
                     q4 * p3 + p4 * q3 - (q1 * p2 - q2 * p1),
                     q4 * p4 - (q1 * p1 + q2 * p2 + q3 * p3)], axis=-1)


def qconj(q: np.ndarray) -> np.ndarray:
    q = np.array(q, float)
    q[..., :3] *= -1.0
    return q


def dcm(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) direction cosine matrices C(q), v_B = C(q_BA) v_A (Carrara et al., eq. 3)."""
    q = np.asarray(q, float)
    e, eta = q[..., :3], q[..., 3]
    ex = np.zeros(q.shape[:-1] + (3, 3))
    ex[..., 0, 1], ex[..., 0, 2], ex[..., 1, 2] = -e[..., 2], e[..., 1], -e[..., 0]
    ex -= np.swapaxes(ex, -1, -2)
    scalar = (eta * eta - np.sum(e * e, axis=-1))[..., None, None]
    return scalar * np.eye(3) + 2.0 * e[..., :, None] * e[..., None, :] - 2.0 * eta[..., None, None] * ex


def quat_angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle (rad, in [0, pi]) of each quaternion row."""
    q = np.asarray(q, float)
    return 2.0 * np.arctan2(np.linalg.norm(q[..., :3], axis=-1), np.abs(q[..., 3]))


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """Rotation vector (rad) of each quaternion row, shortest rotation."""
    q = np.asarray(q, float)
    q = np.where(q[..., 3:4] < 0.0, -q, q)
    s = np.linalg.norm(q[..., :3], axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 3])
    k = np.where(s > 1e-300, angle / np.where(s > 1e-300, s, 1.0), 2.0)
    return q[..., :3] * k[..., None]


def settle_time(t: np.ndarray, x: np.ndarray, threshold: float):
    """First t_k with x[j] < threshold for every j >= k; None if x ends at or above it."""
    above = np.nonzero(~(np.asarray(x) < threshold))[0]
    if len(above) == 0:
        return float(t[0])
    k = above[-1] + 1
    return float(t[k]) if k < len(t) else None


def first_time(t: np.ndarray, cond: np.ndarray):
    k = np.nonzero(cond)[0]
    return float(t[k[0]]) if len(k) else None


def stats(x: np.ndarray) -> dict:
    x = np.asarray(x, float)
    if len(x) == 0:
        return {"mean": None, "rms": None, "p95": None, "max": None, "samples": 0}
    return {"mean": float(np.mean(x)), "rms": float(np.sqrt(np.mean(x * x))),
            "p95": float(np.percentile(x, 95.0)), "max": float(np.max(x)), "samples": int(len(x))}


def _scaled(d: dict, k: float, suffix: str) -> dict:
    return {(f"{key}_{suffix}" if key != "samples" else key):
            (v * k if v is not None and key != "samples" else v) for key, v in d.items()}


def mode_segments(t: np.ndarray, mode: np.ndarray, t_end: float | None = None) -> list[dict]:
    """Consecutive runs of one mode: [{mode, name, start_s, end_s}]."""
    mode = np.asarray(mode).astype(int)
    if len(mode) == 0:
        return []
    change = np.nonzero(np.diff(mode))[0] + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(mode)]])
    t_last = float(t[-1]) if t_end is None else float(t_end)
    return [{"mode": int(mode[a]), "name": MODE_NAMES.get(int(mode[a]), f"MODE {int(mode[a])}"),
             "start_s": float(t[a]), "end_s": float(t[b]) if b < len(t) else t_last}
            for a, b in zip(starts, ends)]


def intervals_below(t: np.ndarray, x: np.ndarray, level: float) -> list[dict]:
    """Intervals where x < level, with their start, end and duration (linear interpolation
    of the crossing times)."""
    x = np.asarray(x, float)
    below = x < level
    out = []
    k, n = 0, len(x)
    while k < n:
        if not below[k]:
            k += 1
            continue
        a = k
        while k < n and below[k]:
            k += 1
        start = _crossing(t, x, a - 1, a, level) if a > 0 else None
        end = _crossing(t, x, k - 1, k, level) if k < n else None
        out.append({"start_s": start, "end_s": end,
                    "duration_s": (end - start) if start is not None and end is not None else None})
    return out


def _crossing(t, x, i, j, level):
    if x[j] == x[i]:
        return float(t[j])
    return float(t[i] + (level - x[i]) * (t[j] - t[i]) / (x[j] - x[i]))


def _window(t, after):
    return t >= (after if after is not None else -math.inf)


# ---------------------------------------------------------------------------- KPIs
def pointing(sig, opts, ctx) -> dict:
    lvlh = int(ctx.get("adcs_fsw.target_frame", 0)) == 2
    name = opts.get("signal", "plant.q_BL" if lvlh else "plant.q_BO")
    t = sig["time"]
    err = np.degrees(quat_angle(vec(sig, name)))
    threshold = float(opts.get("threshold_deg", 5.0))
    settled = settle_time(t, err, threshold)
    after = opts.get("after", settled)
    window = err[_window(t, after)] if after is not None else err[:0]
    out = {"signal": name, "threshold_deg": threshold, "settles_at_s": settled,
           "after_s": after, **_scaled(stats(window), 1.0, "deg"), "final_deg": float(err[-1]),
           "initial_deg": float(err[0])}
    if "plant.w_BO_B[1]" in sig.dtype.names:  # the orbit frame and LVLH turn alike: one rate for both
        out["final_rate_deg_s"] = float(np.degrees(np.linalg.norm(vec(sig, "plant.w_BO_B")[-1])))
    return out


def estimation(sig, opts, ctx) -> dict:
    t = sig["time"]
    dq = qmul(vec(sig, "adcs_fsw.q_BI_est"), qconj(vec(sig, "plant.q_BI")))
    dtheta = rotation_vector(dq)
    angle = np.degrees(np.linalg.norm(dtheta, axis=1))
    after = opts.get("after")
    if after is None and "adcs_fsw.filter_converged" in sig.dtype.names:
        after = first_time(t, np.asarray(sig["adcs_fsw.filter_converged"]) != 0)
    sel = _window(t, after) if after is not None else np.zeros(len(t), bool)
    out = {"after_s": after, **_scaled(stats(angle[sel]), 1.0, "deg"), "final_deg": float(angle[-1])}
    if "adcs_fsw.P_att_diag[1]" in sig.dtype.names:
        sigma3 = 3.0 * np.sqrt(np.maximum(vec(sig, "adcs_fsw.P_att_diag"), 0.0))
        inside = np.abs(dtheta) <= sigma3
        out["within_3sigma"] = [float(np.mean(inside[sel, k])) if sel.any() else None for k in range(3)]
    return out


def modes(sig, opts, ctx) -> dict:
    t = sig["time"]
    segs = mode_segments(t, sig["adcs_fsw.mode"], opts.get("end", ctx.get("t_end")))
    time_in, entered = {}, {}
    for s in segs:
        time_in[s["name"]] = time_in.get(s["name"], 0.0) + s["end_s"] - s["start_s"]
        entered.setdefault(s["name"], s["start_s"])
    return {"segments": segs, "time_in_mode_s": time_in, "entered_s": entered,
            "switches": max(len(segs) - 1, 0), "final": segs[-1]["name"] if segs else None}


def detumble(sig, opts, ctx) -> dict:
    t = sig["time"]
    thr_rpm = float(opts.get("threshold_rpm", ctx.get("adcs_fsw.acq_rate_threshold_rpm", 1.0)))
    wmax = np.max(np.abs(vec(sig, "plant.w_BI_B")), axis=1)
    thr = thr_rpm * RPM
    return {"threshold_rpm": thr_rpm, "first_below_s": first_time(t, wmax < thr),
            "time_to_detumble_s": settle_time(t, wmax, thr),
            "initial_rate_rpm": float(wmax[0] / RPM), "final_rate_rpm": float(wmax[-1] / RPM)}


def gyro_bias(sig, opts, ctx) -> dict:
    t = sig["time"]
    keys = [f"sensors.gyro_bias_deg_h[{k}]" for k in (1, 2, 3)]
    if "bias_deg_h" in opts:
        b_true = np.asarray(opts["bias_deg_h"], float) * DEG_H
    elif all(k in ctx for k in keys):
        b_true = np.array([ctx[k] for k in keys], float) * DEG_H
    else:
        raise KeyError("sensors.gyro_bias_deg_h")
    err = np.linalg.norm(vec(sig, "adcs_fsw.gyro_bias_est") - b_true, axis=1)
    fraction = float(opts.get("fraction", 0.9))
    level = (1.0 - fraction) * err[0]
    return {"fraction": fraction, "time_to_converge_s": settle_time(t, err, level),
            "initial_error_deg_h": float(err[0] / DEG_H), "final_error_deg_h": float(err[-1] / DEG_H)}


def actuators(sig, opts, ctx) -> dict:
    t = sig["time"]
    sel = _window(t, opts.get("after"))
    out = {}
    for key, name in (("peak_wheel_momentum_Nms", "plant.h_wheel"),
                      ("peak_wheel_torque_Nm", "plant.tau_wheel"),
                      ("peak_dipole_Am2", "plant.m_B"), ("peak_mtq_torque_Nm", "plant.tau_mtq_B")):
        try:
            out[key] = np.max(np.abs(vec(sig, name)[sel]), axis=0).tolist()
        except KeyError:
            continue
    h_max = [ctx.get(f"plant.wheel_h_max[{k}]") for k in range(1, 5)]
    if "peak_wheel_momentum_Nms" in out and all(h is not None and h > 0 for h in h_max):
        out["peak_wheel_momentum_fraction"] = [p / h for p, h in zip(out["peak_wheel_momentum_Nms"], h_max)]
    return out


def eclipses(sig, opts, ctx) -> dict:
    """Shadow intervals: illumination below `level` (0.5: the middle of the penumbra)."""
    level = float(opts.get("level", 0.5))
    return {"level": level, "intervals": intervals_below(sig["time"], sig["plant.illumination"], level)}


HEALTH = ("wheel_health", "gyro_health", "mag_health", "css_health")


def health(sig, opts, ctx) -> dict:
    """The flight software's health flags (adcs_fsw.<item>_health: 0 ok, else the cause): when each
    was first raised, its final code, and how many were raised that the scenario does not expect
    (`expected`, e.g. ["wheel_health[3]"]: the faults its events inject)."""
    t, names = sig["time"], sig.dtype.names
    expected = set(opts.get("expected", []))
    out, flagged = {}, []
    for base in HEALTH:
        cols = [n for n in names if n == f"adcs_fsw.{base}" or n.startswith(f"adcs_fsw.{base}[")]
        if not cols:
            continue
        key = base.removesuffix("_health")
        out[f"{key}_declared_s"] = [first_time(t, np.asarray(sig[c]) != 0) for c in cols]
        out[f"{key}_code"] = [int(sig[c][-1]) for c in cols]
        flagged += [c.removeprefix("adcs_fsw.") for c in cols if np.any(np.asarray(sig[c]) != 0)]
    return {**out, "flagged": flagged, "flags": len(flagged),
            "flags_other": len([f for f in flagged if f not in expected])}


@dataclass(frozen=True)
class Kpi:
    func: object
    signals: list[str] = field(default_factory=list)


KPIS = {
    "pointing": Kpi(pointing, ["plant.q_BO", "plant.q_BL", "plant.w_BO_B"]),
    "estimation": Kpi(estimation, ["plant.q_BI", "adcs_fsw.q_BI_est", "adcs_fsw.P_att_diag", "adcs_fsw.filter_converged"]),
    "modes": Kpi(modes, ["adcs_fsw.mode"]),
    "detumble": Kpi(detumble, ["plant.w_BI_B"]),
    "gyro_bias": Kpi(gyro_bias, ["adcs_fsw.gyro_bias_est"]),
    "actuators": Kpi(actuators, ["plant.h_wheel", "plant.tau_wheel", "plant.m_B", "plant.tau_mtq_B"]),
    "eclipses": Kpi(eclipses, ["plant.illumination"]),
    "health": Kpi(health, [f"adcs_fsw.{h}" for h in HEALTH]),
}

# Parameters the KPIs read from the initialised FMUs.
CONTEXT = ["adcs_fsw.target_frame", "adcs_fsw.acq_rate_threshold_rpm", "plant.n_wheels",
           *[f"sensors.gyro_bias_deg_h[{k}]" for k in (1, 2, 3)],
           *[f"plant.wheel_h_max[{k}]" for k in range(1, 5)],
           *[f"plant.mtq_dipole_max[{k}]" for k in (1, 2, 3)]]


def flatten(kpis: dict, prefix: str = "") -> dict:
    """{"pointing.final_deg": x, "actuators.peak_wheel_torque_Nm[2]": y, ...}: the names by which
    requirements and campaign criteria refer to KPI values; lists of records (mode segments,
    eclipse intervals) are left out."""
    out = {}
    for key, value in kpis.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif isinstance(value, (list, tuple)):
            if all(v is None or isinstance(v, (int, float, str)) for v in value):
                out.update({f"{name}[{k}]": v for k, v in enumerate(value, 1)})
        else:
            out[name] = value
    return out


def evaluate(sig: np.ndarray, spec: dict, ctx: dict) -> dict:
    """{kpi name: result} for the KPIs named in `spec` (name -> options)."""
    out = {}
    for name, opts in spec.items():
        try:
            out[name] = KPIS[name].func(sig, opts, ctx)
        except KeyError as err:
            out[name] = {"error": f"signal or parameter {err.args[0]} not recorded"}
    return out
