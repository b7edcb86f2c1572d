"""Reference result of the plant: the default tumbling case (the initial state of Carrara et al.,
CONASAT, all inputs zero, default disturbances: residual dipole and gravity gradient) over 600 s,
run through the plant's C core (fmus.core.Core, the same binary as the FMUs) at a 1 s communication
step. Writes tumbling.csv and tumbling.png beside this file.

    .venv/bin/python fmus/plant/reference/make_reference.py
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from fmpy.util import write_csv

from fmus.core import Core

HERE = Path(__file__).resolve().parent
STOP_TIME, STEP = 600.0, 1.0
# in the interface's order (the CSV's columns)
OUTPUTS = [f"{n}[{k}]" for n, size in (("q_BI", 4), ("w_BI_B", 3), ("tau_dist_B", 3), ("H_I", 3))
           for k in range(1, size + 1)] + ["E_kin"] + [f"euler123_BO[{k}]" for k in (1, 2, 3)] + ["nadir_angle"]


def simulate() -> np.ndarray:
    """The run as a structured array: time, then OUTPUTS."""
    core = Core.load("Plant")
    core.initialize(0.0)
    rows = []
    n = int(round(STOP_TIME / STEP))
    for k in range(n + 1):
        if k:
            core.step((k - 1) * STEP, STEP)
        rows.append((k * STEP, *[core.get(name) for name in OUTPUTS]))
    return np.array(rows, dtype=[("time", float)] + [(name, float) for name in OUTPUTS])


def plot(result: np.ndarray, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = result["time"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for k, name in enumerate(("roll (1)", "pitch (2)", "yaw (3)")):
        ax[0].plot(t, np.degrees(result[f"euler123_BO[{k + 1}]"]), label=name)
    ax[0].set_ylabel("1-2-3 Euler angles\nto orbit frame (deg)")
    for k in range(3):
        ax[1].plot(t, result[f"w_BI_B[{k + 1}]"] * 60 / (2 * np.pi), label=f"w{k + 1}")
    ax[1].set_ylabel("w_BI_B (rpm)")
    ax[2].plot(t, np.degrees(result["nadir_angle"]), label="nadir angle of -x_B (deg)")
    tau = np.stack([result[f"tau_dist_B[{k}]"] for k in (1, 2, 3)], axis=1)
    ax2 = ax[2].twinx()
    ax2.plot(t, np.linalg.norm(tau, axis=1) * 1e6, "C3", label="|tau_dist_B| (uN.m)")
    ax2.set_ylabel("|tau_dist_B| (uN.m)")
    ax2.legend(loc="lower right", fontsize=8)
    ax[2].set_ylabel("nadir angle (deg)")
    ax[2].set_xlabel("time (s)")
    for a in ax:
        a.grid(True)
        a.legend(loc="best", fontsize=8)
    fig.suptitle("Plant reference (C core): default tumbling, 600 s")
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main() -> int:
    result = simulate()
    write_csv(str(HERE / "tumbling.csv"), result)
    plot(result, HERE / "tumbling.png")
    print(HERE / "tumbling.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
