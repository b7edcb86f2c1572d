"""The Sensors model's reference result: `python -m fmus.sensors.reference.make_reference`
writes sensors_reference.csv and sensors_reference.png beside this file, from the model's C
core (fmus.core.Core, the binary every FMU flavour runs).

60 s at a 0.1 s communication step, star tracker on, seed 1, prescribed truth: a slow
tumble, the field and sun turning in body axes, an eclipse entry (illumination ramp from
1 to 0 between 30 and 40 s), a GNSS outage (20-25 s), a stuck gyro (45-50 s) and a
magnetometer bias jump (50-55 s). The core is deterministic, so tests/models/sensors/test_reference.py
reruns this and demands bit-identical values.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
CSV = HERE / "sensors_reference.csv"
PNG = HERE / "sensors_reference.png"
H, N = 0.1, 600
PARAMS = {"seed": 1, "st_on": True}
OUTS = ("gyro_w_B", "mag_B_B", "css_I", "gnss_r_I", "gnss_v_I", "gnss_valid", "tach_w_wheel",
        "st_q_BI", "st_valid")


def truth(t: float) -> dict:
    a = 0.05 * t  # sun and field turn at 0.05 rad/s in body axes
    half = 0.5 * 0.02 * t
    return {"w_BI_B": (0.02 * math.sin(0.1 * t), 0.01, 0.05),
            "B_B": (3e-5 * math.cos(a), -3e-5 * math.sin(a), 1.5e-5),
            "sun_B": (math.cos(a) * math.cos(0.3), math.sin(a) * math.cos(0.3), math.sin(0.3)),
            "illumination": min(1.0, max(0.0, (40.0 - t) / 10.0)),
            "r_I": (7008137.0 * math.cos(1.07e-3 * t), 7008137.0 * math.sin(1.07e-3 * t), 0.0),
            "v_I": (-7541.0 * math.sin(1.07e-3 * t), 7541.0 * math.cos(1.07e-3 * t), 0.0),
            "q_BI": (0.0, 0.0, math.sin(half), math.cos(half)),
            "w_wheel": (50.0 + t, -30.0, 10.0 * math.sin(0.2 * t), 0.0),
            "gnss_outage": 20.0 <= t < 25.0,
            "gyro_fault": 1 if 45.0 <= t < 50.0 else 0,
            "mag_fault": 3 if 50.0 <= t < 55.0 else 0}


def simulate() -> tuple[list[str], list[list[float]]]:
    """Header and rows (time at the end of each step, then every output scalar)."""
    from fmus.core import Core

    core = Core.load("Sensors")
    core.initialize(0.0, {**PARAMS, **truth(0.0)})
    itf = core.interface
    names = [n for o in OUTS for n in itf.by_name[o].scalar_names()]
    rows = []
    for j in range(N):
        core.set(truth(j * H))
        core.step(j * H, H)
        rows.append([round((j + 1) * H, 10)] + [float(core.get_scalar(n)) for n in names])
    return ["time"] + names, rows


def write_csv(header, rows, path=CSV):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows([[repr(x) for x in r] for r in rows])  # repr: exact round trip


def read_csv(path=CSV) -> tuple[list[str], list[list[float]]]:
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        return header, [[float(x) for x in row] for row in r]


def plot(header, rows, path=PNG):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    d = np.array(rows)
    col = {n: i for i, n in enumerate(header)}
    t = d[:, 0]
    tt = [truth(x - H) for x in t]  # each output is the sample taken at the step's start
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    for k in range(3):
        ax[0].plot(t, np.degrees(d[:, col[f"gyro_w_B[{k + 1}]"]]), label=f"gyro {k + 1}")
        ax[0].plot(t, np.degrees([u["w_BI_B"][k] for u in tt]), "k:", lw=0.8)
        ax[1].plot(t, 1e6 * d[:, col[f"mag_B_B[{k + 1}]"]], label=f"mag {k + 1}")
        ax[1].plot(t, 1e6 * np.array([u["B_B"][k] for u in tt]), "k:", lw=0.8)
    ax[0].set_ylabel("rate [deg/s]")
    ax[0].set_title("measured (colour) and true (dotted); gyro stuck 45-50 s")
    ax[1].set_ylabel("B [uT]")
    ax[1].set_title("magnetometer; bias jump 50-55 s")
    for k in range(6):
        ax[2].plot(t, d[:, col[f"css_I[{k + 1}]"]], label=["+x", "-x", "+y", "-y", "+z", "-z"][k])
    ax[2].set_ylabel("current [-]")
    ax[2].set_title("sun sensors; eclipse entry 30-40 s")
    fix = np.isclose((t - H) % 1.0, 0.0, atol=1e-6) & (d[:, col["gnss_valid"]] == 1.0)  # new fixes
    for k in range(3):
        err = d[fix, col[f"gnss_r_I[{k + 1}]"]] - np.array([u["r_I"][k] for u in tt])[fix]
        ax[3].plot(t[fix], err, "o-", ms=3, label=f"GNSS fix error {k + 1} [m]")
    ax[3].plot(t, 10 * d[:, col["gnss_valid"]], "k", label="10 x gnss_valid")
    ax[3].set_title("GNSS (1 s fixes, sigma 10 m); outage 20-25 s")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.legend(loc="upper right", fontsize=7, ncol=3)
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


if __name__ == "__main__":
    h, r = simulate()
    write_csv(h, r)
    plot(h, r)
    print(CSV, PNG)
