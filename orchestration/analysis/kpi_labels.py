"""Readable names and units of the KPI values (orchestration/analysis/kpi.py), for reports and
requirement tables. Keys are the flattened names (kpi.flatten): `pointing.max_deg`,
`actuators.peak_wheel_torque_Nm[2]`, `modes.time_in_mode_s.NOMINAL`. A key without an entry
gets its field name, and the unit its suffix spells (`_deg`, `_s`, `_Nm`, ...)."""
from __future__ import annotations

import re

GROUPS = {
    "pointing": "Pointing: truth attitude against the target frame",
    "estimation": "Attitude estimation: the flight software's estimate against the truth",
    "modes": "Operating modes",
    "detumble": "Detumbling",
    "gyro_bias": "Gyro-bias estimation",
    "actuators": "Actuators",
    "eclipses": "Eclipses",
    "health": "On-board failure detection: the health flags",
}

# field -> (name, unit); "{k}" is a vector's index, "{key}" the last part of a dict's key
_FIELDS = {
    "pointing.signal": ("Error of", ""),
    "pointing.threshold_deg": ("Settling threshold", "deg"),
    "pointing.settles_at_s": ("Below the threshold for good from", "s"),
    "pointing.after_s": ("Statistics from", "s"),
    "pointing.mean_deg": ("Mean error", "deg"),
    "pointing.rms_deg": ("RMS error", "deg"),
    "pointing.p95_deg": ("95th percentile of the error", "deg"),
    "pointing.max_deg": ("Largest error", "deg"),
    "pointing.samples": ("Samples in the statistics", ""),
    "pointing.final_deg": ("Final error", "deg"),
    "pointing.initial_deg": ("Initial error", "deg"),
    "pointing.final_rate_deg_s": ("Final rate relative to the target frame", "deg/s"),
    "estimation.after_s": ("Statistics from (filter converged)", "s"),
    "estimation.mean_deg": ("Mean error", "deg"),
    "estimation.rms_deg": ("RMS error", "deg"),
    "estimation.p95_deg": ("95th percentile of the error", "deg"),
    "estimation.max_deg": ("Largest error", "deg"),
    "estimation.samples": ("Samples in the statistics", ""),
    "estimation.final_deg": ("Final error", "deg"),
    "estimation.within_3sigma": ("Share of samples within the ±3σ bound, axis {k}", ""),
    "modes.switches": ("Mode switches", ""),
    "modes.final": ("Final mode", ""),
    "modes.time_in_mode_s": ("Time in {key}", "s"),
    "modes.entered_s": ("First in {key} at", "s"),
    "detumble.threshold_rpm": ("Rate threshold, each axis", "rpm"),
    "detumble.first_below_s": ("First below the threshold at", "s"),
    "detumble.time_to_detumble_s": ("Below the threshold for good from", "s"),
    "detumble.initial_rate_rpm": ("Initial largest rate component", "rpm"),
    "detumble.final_rate_rpm": ("Final largest rate component", "rpm"),
    "gyro_bias.fraction": ("Convergence fraction", ""),
    "gyro_bias.time_to_converge_s": ("Converged from", "s"),
    "gyro_bias.initial_error_deg_h": ("Initial bias error", "deg/h"),
    "gyro_bias.final_error_deg_h": ("Final bias error", "deg/h"),
    "actuators.peak_wheel_momentum_Nms": ("Peak momentum, wheel {k}", "N.m.s"),
    "actuators.peak_wheel_torque_Nm": ("Peak torque, wheel {k}", "N.m"),
    "actuators.peak_dipole_Am2": ("Peak dipole, axis {k}", "A.m2"),
    "actuators.peak_mtq_torque_Nm": ("Peak magnetorquer torque, axis {k}", "N.m"),
    "actuators.peak_wheel_momentum_fraction": ("Peak momentum over capacity, wheel {k}", ""),
    "eclipses.level": ("Illumination taken as shadow below", ""),
    "health.wheel_declared_s": ("Wheel {k} first flagged at", "s"),
    "health.wheel_code": ("Wheel {k} health at the end (0 ok, 1 no torque, 2 stuck, 3 below half, 4 telecommand)", ""),
    "health.gyro_declared_s": ("Gyro first flagged at", "s"),
    "health.mag_declared_s": ("Magnetometer first flagged at", "s"),
    "health.css_declared_s": ("Sun sensors first flagged at", "s"),
    "health.gyro_code": ("Gyro health at the end (0 ok, 1 stuck, 2 zero, 3 bias jump, 4 noise increase)", ""),
    "health.mag_code": ("Magnetometer health at the end (codes as the gyro's)", ""),
    "health.css_code": ("Sun-sensor health at the end (codes as the gyro's)", ""),
    "health.flags": ("Items flagged", ""),
    "health.flags_other": ("Items flagged that no event made faulty", ""),
}

# longest suffix first: `_deg_h` before `_h`, `_Nms` before `_s`
_SUFFIX_UNITS = [("_deg_s", "deg/s"), ("_deg_h", "deg/h"), ("_deg", "deg"), ("_rpm", "rpm"),
                 ("_Nms", "N.m.s"), ("_Nm", "N.m"), ("_Am2", "A.m2"), ("_s", "s")]
_INDEX = re.compile(r"^(?P<base>.*)\[(?P<k>\d+)\]$")


def _entry(key: str):
    """(field entry or None, vector index, dict key)."""
    m = _INDEX.match(key)
    base, k = (m["base"], m["k"]) if m else (key, "")
    if base in _FIELDS:
        return _FIELDS[base], k, ""
    head, _, last = base.rpartition(".")
    if head in _FIELDS:
        return _FIELDS[head], k, last
    return None, k, ""


def unit(key: str) -> str:
    entry, _k, _last = _entry(key)
    if entry is not None:
        return entry[1]
    field = _INDEX.sub(r"\g<base>", key).rsplit(".", 1)[-1]
    return next((u for suffix, u in _SUFFIX_UNITS if field.endswith(suffix)), "")


def name(key: str) -> str:
    entry, k, last = _entry(key)
    if entry is not None:
        return entry[0].format(k=k, key=last)
    field = _INDEX.sub(r"\g<base>", key).split(".", 1)[-1]
    for suffix, _u in _SUFFIX_UNITS:
        if field.endswith(suffix):
            field = field[:-len(suffix)]
            break
    return (field.replace("_", " ").replace(".", " ").capitalize() + (f" {k}" if k else "")).strip()


def group(kpi: str) -> str:
    return GROUPS.get(kpi, kpi.replace("_", " ").capitalize())
