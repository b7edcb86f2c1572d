"""The MEKF's innovation gate (fsw.c, mekf.c; spec tuning): an estimate that every measurement
contradicts restarts from the single-frame attitude after GATE_RESTART_S (10 s). Ideal inputs of
a body at rest in the orbit frame; at 60 s the measured vectors jump to a body turned 20 deg
while the gyro notices nothing (an estimate 20 deg off, as after a fault the FDIR missed). The
FDIR is off, so only the gate's own restart can recover."""
from __future__ import annotations

import math

import numpy as np

from support.adcs_fsw import FswCore, World, dcm, qmul, quat_from_axis_angle

H, T_JUMP = 0.1, 60.0
TURN = quat_from_axis_angle(np.array([1.0, 2.0, 2.0]) / 3.0, math.radians(20.0))


def _errors(gate):
    world = World()
    fsw = FswCore({"fdir_wheels": False, "fdir_sensors": False, "acq_eclipse_margin": 0.0, "mag_cal_on": False,
                   "mode_initial": 2, "spec_innovation_gate": gate})
    out = {}
    for k in range(round((T_JUMP + 20.0) / H)):
        t = k * H
        q_BO = TURN if t >= T_JUMP else np.array([0.0, 0.0, 0.0, 1.0])
        q_BI = qmul(q_BO, world.q_OI(t))
        fsw.put(world.sensors(t, q_BI, dcm(q_BO) @ world.w_OI_O()))
        fsw.step(H)
        q = np.array(fsw.vec("q_BI_est"))
        out[round(t - T_JUMP, 1)] = math.degrees(2.0 * math.acos(min(1.0, abs(float(q @ q_BI)))))
    return out


def test_an_estimate_every_update_contradicts_restarts_after_10_s():
    err = _errors(25.0)
    print({k: round(err[k], 2) for k in (-1.0, 0.0, 9.8, 10.0, 10.2, 19.9)})
    assert err[-1.0] < 0.5                              # converged before the jump
    assert min(err[k] for k in np.round(np.arange(0.0, 9.85, 0.1), 1)) > 19.0   # gated: untouched
    assert err[10.2] < 1.0 and err[19.9] < 0.5          # restarted from the single-frame attitude


def test_without_the_gate_the_updates_pull_it_back_slowly():
    """The comparison: every update taken, the filter's tight covariance brings it back only by
    about 0.2 deg/s after the first second (13.5 deg off still at 10 s, 11.2 at 20 s)."""
    err = _errors(0.0)
    assert err[10.2] > 10.0 and err[19.9] > 10.0
