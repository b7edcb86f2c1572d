"""The MEKF takes each star-tracker sample once (`st_new_samples_only`, fmus/adcs_fsw/fsw.c).

The tracker samples every 0.5 s and holds its output (fmus/sensors); the flight software runs
every 0.1 s. Taking the held sample again on the four cycles in between pulls the estimate back
towards where the body was up to 0.5 s earlier: at the 0.4 rad/s of a Goliat slew that is a
saw-tooth error of ~1 deg at 2 Hz, which the two-axis controller's 1.5 rad/s PD turns into torque
jumps of ~0.06 mN.m on top of the 0.8-limit bang-bang profile, so the wheel torques saturate and
switch from limit to limit (the chatter of goliat-case1).

Closed loop here: the AdcsFsw core against an ideal rigid body with two wheels (x and y) written
in this file, Goliat's parameter set, a circular orbit, ideal gyro, noise-free star tracker
sampled every 0.5 s and held. The body starts at rest relative to LVLH at Table 1 case 1 of
Dumitriu and Secara; 20 s in ACQUISITION (no magnetorquers: no actuation) let the MEKF converge,
then the telecommand TWO_AXIS starts the manoeuvre; the requirement is judged on truth at 100 s
after it: error < 0.5 deg, rate relative to LVLH < 0.01 deg/s.
"""
from __future__ import annotations

import math
from datetime import datetime, timezone

import numpy as np
import pytest

from fmus.common.goliat import GOLIAT
from support.fsw_truth import CircularOrbit, angle_deg, css_currents, dcm, field_I, fsw_core, quat, sun_direction_I

JD = tuple(row[k] for k, row in enumerate(GOLIAT["J_B"]))   # principal inertia, body axes
TMAX = GOLIAT["wheel_torque_max"][0]
J_W = 1.88e-5                      # the interface's wheel_J
H, SUB = 0.1, 4                    # communication step = fsw_period; RK4 substeps
ST_PERIOD = 0.5
T_ACQ, T_MAN = 20.0, 100.0
EPOCH = "2026-04-15T00:00:00Z"
TABLE1_CASE1 = (-117.74, 172.71, -82.29)     # x-y-x Euler angles of C_BL, deg


def elementary(axis: int, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    m = np.eye(3)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    m[i, i] = m[j, j] = c
    m[i, j], m[j, i] = s, -s
    return m


def deriv(q, w, h, tau):
    """J w' = -A^T tau - w x (J w + A^T h), h' = tau (the body feels -tau), q' = 1/2 Omega(w) q
    (Carrara et al., eq. 5); plain floats, J diagonal, wheels on x and y."""
    e1, e2, e3, n = q
    wx, wy, wz = w
    Hx, Hy, Hz = JD[0] * wx + h[0], JD[1] * wy + h[1], JD[2] * wz
    wdot = ((-tau[0] - (wy * Hz - wz * Hy)) / JD[0], (-tau[1] - (wz * Hx - wx * Hz)) / JD[1],
            -(wx * Hy - wy * Hx) / JD[2])
    qd = (0.5 * (wz * e2 - wy * e3 + wx * n), 0.5 * (-wz * e1 + wx * e3 + wy * n),
          0.5 * (wy * e1 - wx * e2 + wz * n), -0.5 * (wx * e1 + wy * e2 + wz * e3))
    return qd, wdot, tau


def rk4(q, w, h, tau, dt):
    def add(x, k, d):
        return tuple(a + k * b for a, b in zip(x, d))
    k1 = deriv(q, w, h, tau)
    k2 = deriv(add(q, 0.5 * dt, k1[0]), add(w, 0.5 * dt, k1[1]), add(h, 0.5 * dt, k1[2]), tau)
    k3 = deriv(add(q, 0.5 * dt, k2[0]), add(w, 0.5 * dt, k2[1]), add(h, 0.5 * dt, k2[2]), tau)
    k4 = deriv(add(q, dt, k3[0]), add(w, dt, k3[1]), add(h, dt, k3[2]), tau)
    q, w, h = (tuple(x[i] + dt / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]) for i in range(len(x)))
               for x, a, b, c, d in zip((q, w, h), k1, k2, k3, k4))
    nq = math.sqrt(sum(x * x for x in q))
    return tuple(x / nq for x in q), w, h


def limit_switches(x, lim=TMAX, frac=0.9) -> int:
    """Changes from <= -frac lim to >= +frac lim or back."""
    state, n = 0, 0
    for v in x:
        s = 1 if v >= frac * lim else -1 if v <= -frac * lim else 0
        if s:
            n += state != 0 and s != state
            state = s
    return n


def manoeuvre(new_samples_only: bool) -> dict:
    jd0 = datetime.fromisoformat(EPOCH.replace("Z", "+00:00")).timestamp() / 86400.0 + 2440587.5
    orbit = CircularOrbit(GOLIAT["orbit_a"], math.radians(GOLIAT["orbit_i_deg"]), 0.0, 0.0)
    w_LI_L = np.array([0.0, -orbit.n, 0.0])
    C_BL = elementary(0, math.radians(TABLE1_CASE1[2])) @ elementary(1, math.radians(TABLE1_CASE1[1])) \
        @ elementary(0, math.radians(TABLE1_CASE1[0]))
    q = tuple(quat(C_BL @ orbit.C_LI(0.0)))
    w = tuple(C_BL @ w_LI_L)                   # at rest relative to LVLH
    h = (0.0, 0.0)
    st_q = q
    # the field at the start, held: it only gives the MEKF's first (TRIAD) attitude its second
    # vector; the star tracker takes over from the next cycle
    B_I = field_I(orbit.rv(0.0)[0], jd0)

    def inputs(t):
        r, v = orbit.rv(t)
        C = dcm(q)
        s_I = sun_direction_I(jd0 + t / 86400.0)
        return {"gyro_w_B": tuple(w), "mag_B_B": tuple(C @ B_I), "css_I": css_currents(C @ s_I, True),
                "gnss_r_I": tuple(r), "gnss_v_I": tuple(v), "st_q_BI": tuple(st_q), "st_valid": True,
                "tach_w_wheel": (h[0] / J_W - w[0], h[1] / J_W - w[1], 0.0, 0.0),
                "mode_request": 3 if t >= T_ACQ else -1}

    # the paper's MEKF tuning (Q_q = 1e-4 /s), whose gain is high enough for a held sample to
    # pull the estimate back (the spec tuning's is not, which would hide the difference)
    fsw = fsw_core(GOLIAT, {"mode_initial": 1, "epoch_utc": EPOCH, "st_new_samples_only": new_samples_only,
                            "mekf_tuning": 0}, inputs(0.0))
    taus, modes = [], []
    n_steps = round((T_ACQ + T_MAN) / H)
    for k in range(n_steps):
        t = k * H
        if k % round(ST_PERIOD / H) == 0:
            st_q = q                           # a new sample, held until the next
        fsw.set(inputs(t))
        fsw.step(t, H)
        tau = tuple(max(-TMAX, min(TMAX, x)) for x in fsw.get("tau_w_cmd")[:2])
        modes.append(fsw.get("mode"))
        if t >= T_ACQ:
            taus.append(tau)
        for _ in range(SUB):
            q, w, h = rk4(q, w, h, tau, H / SUB)
    t_end = n_steps * H
    C_BL = dcm(q) @ orbit.C_LI(t_end).T
    taus = np.array(taus)
    return {"modes": modes, "error_deg": angle_deg(C_BL),
            "rate_deg_s": math.degrees(np.linalg.norm(np.array(w) - C_BL @ w_LI_L)),
            "switches": [limit_switches(taus[:, k]) for k in range(2)],
            "saturated": int(np.sum(np.abs(taus) >= 0.9 * TMAX)), "peak": float(np.abs(taus).max())}


@pytest.fixture(scope="module")
def runs():
    return {flag: manoeuvre(flag) for flag in (True, False)}


def test_each_sample_once_no_limit_to_limit_switches(runs):
    r = runs[True]
    assert set(r["modes"][round(T_ACQ / H):]) == {3}
    assert r["error_deg"] < 0.5 and r["rate_deg_s"] < 0.01
    assert r["switches"] == [0, 0]
    # the 0.8-limit bang-bang profile plus feedback stays below 0.9 of the limit at every sample
    assert r["saturated"] == 0 and r["peak"] < 0.9 * TMAX


def test_held_samples_again_chatter(runs):
    """The old behaviour (st_new_samples_only false), kept selectable: the same manoeuvre
    converges, but the torques reach the limits and switch between them."""
    r = runs[False]
    assert r["error_deg"] < 0.5 and r["rate_deg_s"] < 0.01
    assert sum(r["switches"]) >= 3 and r["saturated"] > 50
