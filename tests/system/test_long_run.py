"""Long closed-loop runs of the whole system through FMI (orchestration.api, fmpy, the three
FMUs), each in a child process that samples its own resident memory (VmRSS) at 10 %, 50 %
and 100 % of the run (tests/support/reliability_system.py), side by side:

  * conasat-nominal (wheels, MEKF, PID and momentum dumping, every disturbance of the
    scenario): | |q_BI| - 1 | <= 1e-12 at every recorded row (the plant renormalises after every
    RK4 sub-step), and RSS grows by less than 5 MiB from 10 % to 50 % and to 100 %;
  * the same system without external torque: residual dipole, gravity gradient and drag off,
    the flight software held in STANDBY (mode_request = 0: no wheel or magnetorquer command;
    checked on the recorded mode, dipole and disturbance torque), the wheels spinning
    (h0 = 5 mN.m.s) against viscous friction (1e-7 N.m.s/rad, a 190 s time constant), so that
    momentum moves from the wheels to the body. The total angular momentum H_I (body + wheels,
    inertial) is then constant to the integrator's tolerance: RK4 at the plant's
    integrator_step dt, global error O(dt^4), checked by halving dt (the error must fall by
    16, 12 to 20 allowed) and bounded at dt = 0.05 s by 2e-11 over 1000 s (measured 9.9e-12;
    6.2e-13 at 0.025 s) and by the same 2e-11 over ten orbits (measured 9.9e-12 again: the
    largest error is made during the wheels' spin-down, nothing accumulates after).

Ten orbits (58 390 s, 583 900 steps per run) under -m slow; by default 1000 s (one orbit took
69 s for two runs side by side on the shared 2-core machine, over the 60 s allowed by default).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from orchestration.engine.recorder import read_signals
from support.reliability_system import finish_long_run, needs_ssp, start_long_run

pytestmark = needs_ssp
MU = 3.986004418e14
ORBIT = 2.0 * math.pi * math.sqrt((6378137.0 + 630e3) ** 3 / MU)   # 5838.7 s, conasat orbit
RECORD_INTERVAL = 10.0
RSS_GROWTH_KIB = 5 * 1024
QUIET = {"plant.residual_dipole_on": False, "plant.gravity_gradient_on": False, "plant.aero_on": False,
         "adcs_fsw.mode_initial": 0, "plant.wheel_h0": [5e-3, -4e-3, 3e-3, 0.0],
         "plant.wheel_viscous": [1e-7, 1e-7, 1e-7, 1e-7]}
QUIET_RECORD = ["plant.q_BI", "plant.H_I", "plant.h_wheel", "plant.tau_dist_B", "plant.m_B"]


def _runs(tmp_path, stop: float, quiet_steps=(0.05,)):
    """Run conasat-nominal and the torque-free variant (one per integrator_step) side by side;
    return {name: (child answer, signals)}."""
    base = {"scenario": "conasat-nominal", "stop_time": stop, "record_interval": RECORD_INTERVAL,
            "rss_at": [0.1, 0.5, 1.0]}
    requests = {"nominal": {**base, "record": ["plant.q_BI"]}}
    for dt in quiet_steps:
        requests[f"torque-free dt={dt:g}"] = {**base, "record": QUIET_RECORD, "inputs": {"adcs_fsw.mode_request": 0},
                                               "parameters": {**QUIET, "plant.integrator_step": dt}}
    for k, (name, r) in enumerate(requests.items()):
        r["out"] = str(tmp_path / f"run{k}")
    procs = {k: start_long_run(r) for k, r in requests.items()}
    timeout = 120.0 + 4e-3 * stop / 0.1 * len(procs) / 2      # up to 4 ms a step on each of 2 cores
    answers = {k: finish_long_run(p, timeout) for k, p in procs.items()}
    return {k: (answers[k], read_signals(f"{requests[k]['out']}/signals.csv")) for k in requests}


def _q_err(s) -> float:
    q = np.stack([s[f"plant.q_BI[{k}]"] for k in range(1, 5)], axis=1)
    return float(np.max(np.abs(np.linalg.norm(q, axis=1) - 1.0)))


def _h_err(s) -> float:
    H = np.stack([s[f"plant.H_I[{k}]"] for k in range(1, 4)], axis=1)
    return float(np.max(np.linalg.norm(H - H[0], axis=1)) / np.linalg.norm(H[0]))


def _check(runs: dict, stop: float, dh_max: float) -> dict:
    """The checks common to every run and the torque-free ones; {name: max |dH_I|/|H_I|}."""
    dh = {}
    for name, (a, s) in runs.items():
        assert a["complete"], name
        # rows at t_n = 0, 10, ... before the last step (the master records each t_n mid-sweep)
        assert len(s) == round(stop / RECORD_INTERVAL) and s["time"][-1] == pytest.approx(stop - RECORD_INTERVAL)
        rss = a["rss_kib"]
        print(f"\n{name}: {stop:g} s in {a['wall_s']:.1f} s ({a['per_step_us']:.0f} us/step), "
              f"| |q| - 1 | <= {_q_err(s):.2e}, RSS KiB at 10/50/100 %: {rss['0.1']}/{rss['0.5']}/{rss['1.0']}")
        assert _q_err(s) <= 1e-12, name
        assert rss["0.5"] - rss["0.1"] < RSS_GROWTH_KIB and rss["1.0"] - rss["0.1"] < RSS_GROWTH_KIB, (name, rss)
        if name == "nominal":
            continue
        # no external torque, checked rather than assumed: STANDBY all along, no disturbance, no dipole
        assert np.all(s["adcs_fsw.mode"] == 0)
        assert all(np.all(s[f"plant.{v}[{k}]"] == 0.0) for v in ("tau_dist_B", "m_B") for k in (1, 2, 3))
        moved = abs(s["plant.h_wheel[1]"][-1] - s["plant.h_wheel[1]"][0])
        assert moved > 4e-3                  # the friction did move the momentum (5 mN.m.s at the start)
        dh[name] = _h_err(s)
        print(f"{name}: max |H_I(t) - H_I(0)| / |H_I(0)| = {dh[name]:.2e}; wheel 1 gave {moved:.2e} N.m.s to the body")
        assert dh[name] <= dh_max, name
    return dh


def test_1000_s_closed_loop(tmp_path):
    """RK4's global error is O(dt^4): halving integrator_step divides the momentum error by 16
    (12 to 20 allowed). Measured: 9.9e-12 at 0.05 s, 6.2e-13 at 0.025 s (ratio 16.0)."""
    stop = 1000.0
    dh = _check(_runs(tmp_path, stop, quiet_steps=(0.05, 0.025)), stop, dh_max=2e-11)
    ratio = dh["torque-free dt=0.05"] / dh["torque-free dt=0.025"]
    print(f"error ratio for dt 0.05 s / 0.025 s: {ratio:.2f}")
    assert 12.0 <= ratio <= 20.0


@pytest.mark.slow
def test_ten_orbits_closed_loop(tmp_path):
    stop = math.ceil(10 * ORBIT / RECORD_INTERVAL) * RECORD_INTERVAL
    _check(_runs(tmp_path, stop), stop, dh_max=2e-11)   # measured 9.9e-12: no drift
