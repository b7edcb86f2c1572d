"""Reference result of the AdcsFsw core: the nominal-mode start of Carrara et al. (CONASAT), §5, in
closed loop.

    .venv/bin/python fmus/adcs_fsw/reference/make_reference.py

The core (fmus.core.Core, the same binary as the FMUs) in NOMINAL from t = 0 against the ideal
plant of tests/support/adcs_fsw.py (rigid body + three wheels, residual dipole
(0.01, -0.01, 0.005) A.m2, ideal sensors from truth, IGRF-14 degree 13 truth field against the
FSW's degree 8). Start: 1-2-3 Euler (60, 30, 40) deg w.r.t. the orbit frame,
w = (0.6, 0.3, 0.9) rpm; 600 s, h = fsw_period = 0.1 s. Writes nominal_start.csv (every 1 s)
and nominal_start.png. tests/models/adcs_fsw/test_closed_loop.py reruns it and compares with the CSV.
"""
from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from support.adcs_fsw import CLOSED_LOOP_COLUMNS, closed_loop, quat_from_euler123  # noqa: E402

CSV = HERE / "nominal_start.csv"
PNG = HERE / "nominal_start.png"
T_END, DECIMATE = 600.0, 10
EULER0_DEG, W0_RPM = (60.0, 30.0, 40.0), (0.6, 0.3, 0.9)
M_RES = (0.01, -0.01, 0.005)
# the paper's determination (no magnetometer calibration, its MEKF tuning): the baseline
PARAMS = {"mode_initial": 2, "mekf_tuning": 0, "mag_cal_on": False}


def run():
    q0 = quat_from_euler123(tuple(math.radians(a) for a in EULER0_DEG))
    return closed_loop(T_END, q0, W0_RPM, PARAMS, m_res=M_RES)[::DECIMATE]


def main():
    rows = run()
    with CSV.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CLOSED_LOOP_COLUMNS)
        for r in rows:
            w.writerow([repr(float(x)) for x in r])
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = [r[0] for r in rows]
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    ax[0].semilogy(t, [max(r[2], 1e-3) for r in rows], label="pointing error (truth)")
    ax[0].semilogy(t, [max(r[3], 1e-4) for r in rows], label="estimation error")
    ax[0].axhline(2.0, color="k", lw=0.5, ls="--", label="2 deg")
    ax[0].set_ylabel("deg")
    ax[0].legend()
    for j in range(3):
        ax[1].plot(t, [1e3 * r[6 + j] for r in rows], label=f"tau_w_cmd[{j + 1}]")
    ax[1].set_ylabel("mN.m")
    ax[1].legend()
    ax[2].plot(t, [1e3 * r[5] for r in rows], label="|h_wheels|")
    ax[2].set_ylabel("mN.m.s")
    ax[2].set_xlabel("t (s)")
    ax[2].legend()
    fig.suptitle("AdcsFsw NOMINAL, Carrara et al. (CONASAT) initial condition, ideal plant and sensors")
    fig.tight_layout()
    fig.savefig(PNG, dpi=90)
    print(f"wrote {CSV} and {PNG}")


if __name__ == "__main__":
    main()
