"""The Table 1 manoeuvres of Dumitriu and Secară (Goliat) with the two-axis controller
(fmus/adcs_fsw/two_axis.c), as the paper's Figs. 3-4: x-y-x Euler angles of the body w.r.t. LVLH
and the wheel torques on the body vs time, plus the principal error angle. The closed loop is the
test suite's rigid-body simulation (tests/models/adcs_fsw/test_two_axis.py: full Euler equation with wheel
momenta, RK4, 10 Hz zero-order hold, LVLH turning at the orbit rate).

    .venv/bin/python docs/figures/two_axis_cases.py   ->  docs/figures/two_axis_case{1,2}.png
"""
from __future__ import annotations

import ctypes
import importlib.util
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
from support import clib  # noqa: E402

_spec = importlib.util.spec_from_file_location("sim", ROOT / "tests" / "models" / "adcs_fsw" / "test_two_axis.py")
sim = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sim)


_EULER = clib.fn(clib.common(), "rot_euler_from_quat", None, ctypes.c_int, clib.D4, clib.D3)


def euler121(q) -> list[float]:
    """The x-y-x angles of q (the models' own rot_euler_from_quat, fmus/common/rotation.c)."""
    t = clib.zeros(3)
    _EULER(121, clib.arr(q), t)
    return list(t)


def main(t_end: float = 100.0) -> list[Path]:
    names = list(sim.TABLE1)
    res = sim.simulate(sim.euler_quats(sim.TABLE1.values()), sim.W_LVLH, t_end=t_end, record=True)
    out = []
    for i, name in enumerate(names):
        t = res["t"]
        eul = np.degrees([euler121(q) for q in res["q_BT"][:, i]])
        # near beta = 0 only alpha + gamma is defined (Dumitriu and Secară, §3): draw alpha and
        # gamma while beta > 1 deg, and alpha + gamma (wrapped) throughout
        both = (eul[:, 0] + eul[:, 2] + 180.0) % 360.0 - 180.0
        eul[eul[:, 1] < 1.0, 0] = np.nan
        eul[eul[:, 1] < 1.0, 2] = np.nan
        ctrl = res["ctrls"][i]
        fig, ax = plt.subplots(3, 1, figsize=(7.5, 8.0), sharex=True, constrained_layout=True)
        for k, lab in enumerate(("alpha", "beta", "gamma")):
            ax[0].plot(t, eul[:, k], label=f"$\\{lab}$")
        ax[0].plot(t, both, "k--", lw=0.9, label="$\\alpha + \\gamma$")
        plan = ctrl.plan[:ctrl.n_plan]
        for slew in plan:
            for a in ax:
                a.axvline(slew.t_start, color="0.8", lw=0.8, zorder=0)
        ax[0].set_ylabel("x-y-x Euler angle w.r.t. LVLH (deg)")
        ax[0].legend(loc="upper right")
        slews = ", ".join(f"{'xy'[slew.axis]} {math.degrees(slew.angle):+.1f}" for slew in plan)
        a0, b0, g0 = sim.TABLE1[name]
        ax[0].set_title(f"Dumitriu and Secară (Goliat), Table 1 {name.replace('case', 'case ')}: "
                        f"($\\alpha, \\beta, \\gamma$) = ({a0}, {b0}, {g0}) deg\nslews (deg): {slews}")
        ax[1].plot(t[:-1], 1e3 * res["T"][:-1, i, 0], label="$T_x$")
        ax[1].plot(t[:-1], 1e3 * res["T"][:-1, i, 1], label="$T_y$")
        ax[1].axhline(1e3 * sim.TMAX, color="k", ls=":", lw=0.8)
        ax[1].axhline(-1e3 * sim.TMAX, color="k", ls=":", lw=0.8)
        ax[1].set_ylabel("torque on the body (mN.m)")
        ax[1].legend(loc="upper right")
        ax[2].semilogy(t, np.degrees(res["angle"][:, i]), label="attitude error (deg)")
        ax[2].semilogy(t, np.degrees(res["rate"][:, i]), label="rate error (deg/s)")
        ax[2].axhline(0.5, color="C0", ls=":", lw=0.8)
        ax[2].axhline(0.01, color="C1", ls=":", lw=0.8)
        ax[2].set_ylim(1e-5, 400)
        ax[2].set_xlabel("time (s)")
        ax[2].legend(loc="upper right")
        path = Path(__file__).with_name(f"two_axis_{name}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        out.append(path)
    return out


if __name__ == "__main__":
    for p in main():
        print(p)
