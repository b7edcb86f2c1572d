"""Truth orbit of the plant's C core (grid.c, fmus/common/orbit.c): Kepler periods of the two
papers' orbits, agreement with the analytic two-body solution, J2 nodal regression and a scipy
reference with J2."""
from __future__ import annotations

import math

import numpy as np
from support.plant import J2, MU, QUIET, RE, j2_reference, run

STILL = {**QUIET, "w0_BI_B_rpm": (0.0, 0.0, 0.0), "n_wheels": 0}   # attitude irrelevant here
GOLIAT = {"orbit_a": 7153140.0, "orbit_e": 0.0594, "orbit_i_deg": 71.0,
          "orbit_raan_deg": 40.0, "orbit_argp_deg": 60.0, "orbit_nu_deg": 10.0}
CONASAT = {"orbit_a": RE + 630e3, "orbit_e": 0.0, "orbit_i_deg": 25.0, "orbit_raan_deg": 0.0}


def kepler_position(a, e, i, raan, argp, nu0, t):
    """Independent two-body solution: mean anomaly advance, Kepler's equation by Newton."""
    E0 = 2 * math.atan2(math.sqrt(1 - e) * math.sin(nu0 / 2), math.sqrt(1 + e) * math.cos(nu0 / 2))
    M = E0 - e * math.sin(E0) + math.sqrt(MU / a**3) * np.asarray(t)
    E = M.copy()
    for _ in range(30):
        E -= (E - e * np.sin(E) - M) / (1 - e * np.cos(E))
    xp, yp = a * (np.cos(E) - e), a * math.sqrt(1 - e * e) * np.sin(E)
    R = (np.array([[math.cos(raan), -math.sin(raan), 0], [math.sin(raan), math.cos(raan), 0], [0, 0, 1]])
         @ np.array([[1, 0, 0], [0, math.cos(i), -math.sin(i)], [0, math.sin(i), math.cos(i)]])
         @ np.array([[math.cos(argp), -math.sin(argp), 0], [math.sin(argp), math.cos(argp), 0], [0, 0, 1]]))
    return (R[:, :2] @ np.vstack([xp, yp])).T


def measured_period(rec):
    """Time of the first return to the initial position's half-plane, from a cubic Hermite
    root of s(t) = r . q_hat (q_hat in the orbit plane, 90 deg ahead of r0)."""
    r, v, t = rec["r_I"], rec["v_I"], rec["t"]
    p_hat = r[0] / np.linalg.norm(r[0])
    q_hat = np.cross(np.cross(r[0], v[0]), p_hat)
    q_hat /= np.linalg.norm(q_hat)
    s, ds = r @ q_hat, v @ q_hat
    k = next(k for k in range(len(t) // 2, len(t) - 1) if s[k] < 0 <= s[k + 1] and r[k] @ p_hat > 0)
    h = t[k + 1] - t[k]
    lo, hi = 0.0, 1.0
    for _ in range(60):  # bisection on the Hermite cubic
        x = 0.5 * (lo + hi)
        h00, h10, h01, h11 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x, -2 * x**3 + 3 * x**2, x**3 - x**2
        val = h00 * s[k] + h10 * h * ds[k] + h01 * s[k + 1] + h11 * h * ds[k + 1]
        lo, hi = (x, hi) if val < 0 else (lo, x)
    return t[k] + 0.5 * (lo + hi) * h


def test_periods_of_the_two_papers_orbits():
    """Goliat (seed 000: a = 7153.14 km, e = 0.0594, printed T = 6020.8 s) and CONASAT
    (seed 001: 630 km circular) with two-body gravity: T = 2 pi sqrt(a^3 / mu) to 0.1 s."""
    for name, elems, printed in (("Goliat", GOLIAT, 6020.8), ("CONASAT", CONASAT, None)):
        rec = run({**STILL, **elems, "j2_on": False, "integrator_step": 1.0}, 700, 10.0, names=("r_I", "v_I"))
        T = measured_period(rec)
        T_kepler = 2 * math.pi * math.sqrt(elems["orbit_a"] ** 3 / MU)
        print(f"{name}: measured period {T:.6f} s, Kepler {T_kepler:.6f} s ({T - T_kepler:+.1e} s), printed {printed}")
        assert abs(T - T_kepler) < 0.1
        if printed:
            assert abs(T - printed) < 0.1
        # the whole trajectory against the analytic two-body solution
        ana = kepler_position(elems["orbit_a"], elems["orbit_e"], *(math.radians(elems.get(k, 0.0)) for k in
                              ("orbit_i_deg", "orbit_raan_deg", "orbit_argp_deg", "orbit_nu_deg")), rec["t"])
        err = np.linalg.norm(rec["r_I"] - ana, axis=1).max()
        print(f"{name}: max position error vs Kepler over {rec['t'][-1]:.0f} s: {err:.2e} m")
        assert err < 1e-3


def test_j2_nodal_regression():
    """One day at 10 s steps (env_period = 10 s, the orbit's RK4 step): the fitted RAAN rate of
    the osculating orbit matches the secular J2 rate -3/2 n J2 (R/p)^2 cos i within 1 %, and the
    trajectory matches a DOP853 reference with the same J2 field."""
    rec = run({**STILL, **CONASAT, "integrator_step": 10.0, "env_period": 10.0}, 8640, 10.0, names=("r_I", "v_I"))
    h = np.cross(rec["r_I"], rec["v_I"])
    raan = np.unwrap(np.arctan2(h[:, 0], -h[:, 1]))
    rate = np.polyfit(rec["t"], raan, 1)[0]
    a, i = CONASAT["orbit_a"], math.radians(CONASAT["orbit_i_deg"])
    analytic = -1.5 * math.sqrt(MU / a**3) * J2 * (RE / a) ** 2 * math.cos(i)
    ref = j2_reference(rec["r_I"][0], rec["v_I"][0], rec["t"])
    err = np.linalg.norm(rec["r_I"] - ref, axis=1).max()
    print(f"J2: RAAN rate {math.degrees(rate) * 86400:.5f} deg/day, analytic "
          f"{math.degrees(analytic) * 86400:.5f} deg/day ({rate / analytic - 1:+.2%}); "
          f"max position error vs DOP853 over 1 day at 10 s steps: {err:.2f} m")
    assert abs(rate / analytic - 1) < 0.01
    assert err < 1.0
    # and J2 off keeps the node fixed
    rec2 = run({**STILL, **CONASAT, "integrator_step": 10.0, "env_period": 10.0, "j2_on": False}, 600, 10.0,
               names=("r_I", "v_I"))
    h2 = np.cross(rec2["r_I"], rec2["v_I"])
    assert np.ptp(np.arctan2(h2[:, 0], -h2[:, 1])) < 1e-12
