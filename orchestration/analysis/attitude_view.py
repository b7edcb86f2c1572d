"""The report's attitude view: the body axes, the sun direction, nadir and the field direction
at each recorded time, as unit vectors in the target frame (the orbit frame O of Carrara et al.,
or the LVLH frame L of Dumitriu and Secară when the flight software points at LVLH), from the
plant's truth signals:

    body axis k:  row k of C(q_BF)            (v_B = C(q_BF) v_F)
    sun, field:   C(q_BF)^T sun_B, C(q_BF)^T B_B / |B_B|
    nadir:        C(q_BF)^T C(q_BI) (-r_I / |r_I|)

plus the path of the body axis that should point at nadir (plant.nadir_axis_B) over the run.
web/report.js draws it in 3-D with a time slider.
"""
from __future__ import annotations

import numpy as np

from orchestration.analysis.kpi import dcm, vec

SIGNALS = ["plant.q_BO", "plant.q_BL", "plant.q_BI", "plant.r_I", "plant.sun_B", "plant.B_B"]
CONTEXT = [f"plant.nadir_axis_B[{k}]" for k in (1, 2, 3)]
FRAMES = {False: ("plant.q_BO", "orbit frame O", ["x_O zenith", "y_O along-track", "z_O orbit normal"]),
          True: ("plant.q_BL", "LVLH frame L", ["x_L", "y_L -orbit normal", "z_L nadir"])}
_TRAIL_POINTS = 3000


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0.0, n, 1.0)


def attitude_view(sig, ctx: dict, plots) -> dict | None:
    """The view's description for the page, its arrays added to `plots` (time_panels.Plots);
    None when the target frame's attitude was not recorded."""
    qname, frame, axes = FRAMES[int(ctx.get("adcs_fsw.target_frame", 0)) == 2]
    names = sig.dtype.names
    if f"{qname}[1]" not in names:
        return None
    c = dcm(vec(sig, qname))                       # C_BF, (N, 3, 3)
    to_frame = np.swapaxes(c, 1, 2)                # C_FB
    vectors = [{"name": f"body {a}", "color": col, "key": plots.array(f"att_body_{a}", c[:, k, :].ravel())}
               for k, (a, col) in enumerate(zip("xyz", ("#d62728", "#2ca02c", "#1f77b4")))]

    def add(name, key, color, v_b):
        v_f = np.einsum("nij,nj->ni", to_frame, _unit(v_b))
        vectors.append({"name": name, "color": color, "key": plots.array(key, v_f.ravel())})

    if "plant.sun_B[1]" in names:
        add("sun", "att_sun", "#e6a800", vec(sig, "plant.sun_B"))
    if "plant.q_BI[1]" in names and "plant.r_I[1]" in names:
        add("nadir", "att_nadir", "#000000", np.einsum("nij,nj->ni", dcm(vec(sig, "plant.q_BI")),
                                                       -vec(sig, "plant.r_I")))
    if "plant.B_B[1]" in names:
        add("field", "att_field", "#9933cc", vec(sig, "plant.B_B"))
    out = {"t": "t", "frame": frame, "axes": axes, "vectors": vectors}
    axis = np.array([ctx.get(k) for k in CONTEXT], dtype=float)
    if np.all(np.isfinite(axis)) and np.linalg.norm(axis) > 0:
        every = max(1, len(c) // _TRAIL_POINTS)
        path = np.einsum("nij,j->ni", to_frame[::every], axis / np.linalg.norm(axis))
        out["trail"] = {"name": "path of the nadir-pointing body axis", "key": plots.array("att_trail", path.ravel())}
    if "adcs_fsw.mode" in names:
        out["mode"] = plots.array("att_mode", np.asarray(sig["adcs_fsw.mode"], float))
    if "plant.illumination" in names:
        out["illumination"] = plots.array("att_illum", sig["plant.illumination"])
    return out
