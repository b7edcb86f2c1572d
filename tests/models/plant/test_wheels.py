"""Reaction wheels through the plant's C core (fmus/plant/wheels.c, dynamics.c): momentum
exchange, torque and momentum saturation, failure, friction laws, magnetorquer clipping and
torque; the torque laws through their C functions."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from support.plant import QUIET, lib, run

JW = 1.88e-5
J_DIAG = np.array([0.0547, 0.0519, 0.0574])
JP = np.diag(J_DIAG) - JW * np.eye(3)          # body without the three rotors' spin inertia
AT_REST = {**QUIET, "w0_BI_B_rpm": (0.0, 0.0, 0.0)}


def test_commanded_torque_changes_rate_by_minus_dh_over_J():
    """From rest with zero total momentum, H_B = J_p w + h = 0 at all times: w = -J_p^-1 h,
    h = tau t exactly (constant torque), H_I stays zero."""
    tau = np.array([2e-4, -1e-4, 3e-4])
    rec = run(AT_REST, 200, 0.1, names=("w_BI_B", "h_wheel", "tau_wheel", "H_I", "w_wheel"),
              inputs={"tau_w_cmd": (*tau, 0.0)})
    t = rec["t"][:, None]
    h = rec["h_wheel"][:, :3]
    assert np.allclose(h, tau * t, rtol=1e-13, atol=0)
    assert np.abs(rec["tau_wheel"][1:, :3] - tau).max() == 0.0
    w_expected = -np.linalg.solve(JP, h.T).T
    assert np.allclose(rec["w_BI_B"], w_expected, rtol=1e-12, atol=1e-18)
    assert np.abs(rec["H_I"]).max() < 1e-16
    # relative wheel speed Omega = h / Jw - w
    assert np.allclose(rec["w_wheel"][:, :3], h / JW - rec["w_BI_B"], rtol=1e-14, atol=0)


def test_tumbling_with_four_wheels_conserves_inertial_momentum():
    """Seed 001 tumbling plus a skewed fourth wheel, all wheels torqued (no saturation within
    the 60 s): internal torques leave H_I unchanged up to the RK4 truncation error, which falls
    as dt^4; the kinetic energy changes by the motors' work sum tau_i Omega_i."""
    tau = (1e-4, -1.5e-4, 1e-4, -1.2e-4)
    dH = {}
    for dt in (0.05, 0.025):
        rec = run({**QUIET, "n_wheels": 4, "wheel_h0": (0.002, 0.0, -0.001, 0.004), "integrator_step": dt},
                  600, 0.1, names=("H_I", "E_kin", "w_wheel", "tau_wheel"), inputs={"tau_w_cmd": tau})
        H = rec["H_I"]
        dH[dt] = np.linalg.norm(H - H[0], axis=1).max() / np.linalg.norm(H[0])
    assert np.array_equal(rec["tau_wheel"][-1], tau)
    power = rec["w_wheel"] @ np.array(tau)
    work = cumulative_simpson(power, x=rec["t"], initial=0.0)
    dE = np.abs(rec["E_kin"] - rec["E_kin"][0] - work).max() / np.abs(work).max()
    print(f"4 wheels, 60 s: |dH_I|/|H| = {dH[0.05]:.1e} (dt 0.05 s), {dH[0.025]:.1e} (0.025 s); "
          f"energy-work mismatch {dE:.1e}")
    assert dH[0.05] < 1e-9
    assert 12 < dH[0.05] / dH[0.025] < 20      # fourth order: a truncation error, not a leak
    assert dE < 1e-8  # Simpson's rule on the sampled power


def test_torque_saturation():
    rec = run(AT_REST, 50, 0.1, names=("tau_wheel", "h_wheel"),
              inputs={"tau_w_cmd": (1e-3, -5e-3, 1e-4, 0.0)})
    assert np.array_equal(rec["tau_wheel"][-1, :3], [0.625e-3, -0.625e-3, 1e-4])
    assert np.allclose(rec["h_wheel"][-1, :3], np.array([0.625e-3, -0.625e-3, 1e-4]) * 5.0, rtol=1e-13)


def test_momentum_saturation_stops_torque_in_the_saturating_direction_only():
    """tau_max = 0.625e-3 reaches h_max = 0.0118 after 18.88 s; h then stays on the limit
    while the command pushes outward, and a reversed command is delivered at once."""
    def cmd(t):
        s = 1.0 if t < 25.0 - 1e-9 else -1.0
        return {"tau_w_cmd": (s * 1e-3, -s * 1e-3, 0.0, 0.0)}
    rec = run(AT_REST, 300, 0.1, names=("tau_wheel", "h_wheel", "w_BI_B", "H_I"), inputs=cmd)
    t, h, tau = rec["t"], rec["h_wheel"], rec["tau_wheel"]
    sat = (t > 18.9) & (t <= 25.0 + 1e-9)
    assert np.abs(h[sat, 0] / 0.0118 - 1).max() < 1e-15
    assert np.abs(h[sat, 1] / -0.0118 - 1).max() < 1e-15
    assert np.abs(tau[(t > 19.0) & (t <= 25.0 + 1e-9), :2]).max() < 1e-16
    pre = t < 18.8
    assert np.allclose(h[pre, 0], 0.625e-3 * t[pre], rtol=1e-12, atol=1e-18)
    after = t > 25.05
    assert np.array_equal(tau[after, 0], np.full(after.sum(), -0.625e-3))
    assert np.allclose(h[after, 0], 0.0118 - 0.625e-3 * (t[after] - 25.0), rtol=1e-12)
    assert np.abs(rec["H_I"]).max() < 1e-16


def test_failed_wheel_delivers_nothing():
    rec = run(AT_REST, 50, 0.1, names=("tau_wheel", "h_wheel", "w_BI_B"),
              inputs={"tau_w_cmd": (1e-4, 2e-4, 3e-4, 0.0), "wheel_failed": (False, True, False, False)})
    assert np.all(rec["tau_wheel"][:, 1] == 0.0) and np.all(rec["h_wheel"][:, 1] == 0.0)
    assert np.allclose(rec["h_wheel"][-1, [0, 2]], [5e-4, 15e-4], rtol=1e-13)
    # the body turns about x and z only
    assert np.abs(rec["w_BI_B"][:, 1]).max() < 1e-18


def _free_wheel(viscous, coulomb, n_steps):
    """Wheel 1 spinning (h0 = 1e-3 N.m.s, 53.2 rad/s) with zero command, body at rest."""
    return run({**AT_REST, "wheel_h0": (1e-3, 0.0, 0.0, 0.0), "wheel_viscous": (viscous, 0.0, 0.0, 0.0),
                "wheel_coulomb": (coulomb, 0.0, 0.0, 0.0)}, n_steps, 0.1, names=("w_wheel", "H_I", "w_BI_B"))


# Friction acts between rotor and body: with H = J'_xx w + h conserved, the relative speed obeys
# J_eff Omega' = -(c Omega + tau_c sign Omega), 1/J_eff = 1/Jw + 1/J'_xx.
J_EFF = 1.0 / (1.0 / JW + 1.0 / JP[0, 0])


def test_viscous_friction_decays_exponentially():
    c = 1e-7
    rec = _free_wheel(c, 0.0, 2000)
    om = rec["w_wheel"][:, 0]
    ana = om[0] * np.exp(-c * rec["t"] / J_EFF)
    err = np.abs(om / ana - 1).max()
    print(f"viscous: relative error {err:.1e} over 200 s ({om[0]:.2f} -> {om[-1]:.2f} rad/s)")
    assert err < 1e-11
    assert np.abs(rec["H_I"] - rec["H_I"][0]).max() < 1e-13 * np.linalg.norm(rec["H_I"][0])


def test_coulomb_friction_decelerates_linearly_and_stops():
    tc = 1e-5
    rec = _free_wheel(0.0, tc, 1500)
    t, om = rec["t"], rec["w_wheel"][:, 0]
    ana = np.maximum(om[0] - tc / J_EFF * t, 0.0)
    t_stop = om[0] * J_EFF / tc
    err = np.abs(om - ana).max()
    print(f"Coulomb: stop at {t_stop:.2f} s, max |Omega - analytic| {err:.1e} rad/s")
    assert err < 1e-10
    assert np.abs(om[t > t_stop + 0.1]).max() < 1e-12 and t[-1] > t_stop + 10
    assert np.abs(rec["H_I"] - rec["H_I"][0]).max() < 1e-13 * np.linalg.norm(rec["H_I"][0])


def test_viscous_plus_coulomb():
    c, tc = 1e-7, 1e-5
    rec = _free_wheel(c, tc, 1500)
    t, om = rec["t"], rec["w_wheel"][:, 0]
    ana = np.maximum((om[0] + tc / c) * np.exp(-c * t / J_EFF) - tc / c, 0.0)
    assert np.abs(om - ana).max() < 1e-10


def test_magnetorquer_clipping_and_torque():
    """m_B = clip(m_cmd, +-0.07); tau_mtq = m_B x B_B; over one 0.1 s step from rest the
    momentum change is the torque integral, B_I being linear in time between grid points."""
    m_cmd = (0.1, -0.03, -0.5)
    rec = run({**AT_REST, "n_wheels": 0}, 1, 0.1, names=("m_B", "tau_mtq_B", "B_B", "H_I", "q_BI"),
              inputs={"m_cmd_B": m_cmd})
    m = np.array([0.07, -0.03, -0.07])
    assert np.array_equal(rec["m_B"][1], m)
    assert np.allclose(rec["tau_mtq_B"][1], np.cross(m, rec["B_B"][1]), rtol=1e-15, atol=0)
    from support.plant import dcm
    # trapezoidal rule: exact for the linear B_I; the body barely turns in 0.1 s
    tau_I = [dcm(q).T @ np.cross(m, B_B) for q, B_B in zip(rec["q_BI"], rec["B_B"])]
    dH = 0.5 * (tau_I[0] + tau_I[1]) * 0.1
    assert np.allclose(rec["H_I"][1] - rec["H_I"][0], dH, rtol=1e-6, atol=0)


def test_coulomb_static_friction_holds_a_weakly_driven_wheel_and_releases_a_strong_one():
    """Rotor at rest relative to the body (h0 = Jw a.w0): a motor torque below tau_c cannot
    break it loose (Omega stays 0, the rotor co-rotates); above tau_c it accelerates at
    (tau - tau_c) / J_eff."""
    tc = 1e-5
    w0 = 0.5  # rpm about x
    base = {**QUIET, "w0_BI_B_rpm": (w0, 0.0, 0.0), "wheel_coulomb": (tc, 0.0, 0.0, 0.0),
            "wheel_h0": (JW * w0 * math.pi / 30, 0.0, 0.0, 0.0)}
    held = run(base, 100, 0.1, names=("w_wheel", "w_BI_B", "H_I"), inputs={"tau_w_cmd": (0.5 * tc, 0.0, 0.0, 0.0)})
    assert np.abs(held["w_wheel"][:, 0]).max() < 1e-12
    assert np.abs(held["w_BI_B"][:, 0] - w0 * math.pi / 30).max() < 1e-12
    assert np.abs(held["H_I"] - held["H_I"][0]).max() < 1e-13 * np.linalg.norm(held["H_I"][0])
    free = run(base, 100, 0.1, names=("w_wheel",), inputs={"tau_w_cmd": (3 * tc, 0.0, 0.0, 0.0)})
    assert np.allclose(free["w_wheel"][:, 0], 2 * tc / J_EFF * free["t"], rtol=1e-10, atol=1e-12)


def test_goliat_two_wheel_configuration():
    """Seed 000: two wheels, torque on body x and y only, T_max = 0.12e-3 N.m."""
    J = ((1.651e-3, 0.0, 0.0), (0.0, 1.651e-3, 0.0), (0.0, 0.0, 1.680e-3))
    rec = run({**AT_REST, "J_B": J, "n_wheels": 2, "wheel_torque_max": (0.12e-3,) * 4},
              100, 0.1, names=("tau_wheel", "h_wheel", "w_wheel", "w_BI_B", "H_I"),
              inputs={"tau_w_cmd": (1e-3, -1e-3, 1e-3, 1e-3)})
    assert np.array_equal(rec["tau_wheel"][-1], [0.12e-3, -0.12e-3, 0.0, 0.0])
    assert np.all(rec["h_wheel"][:, 2:] == 0.0) and np.all(rec["w_wheel"][:, 2:] == 0.0)
    Jp = np.array(J) - JW * np.diag([1.0, 1.0, 0.0])
    w_expected = -np.linalg.solve(Jp, np.column_stack([rec["h_wheel"][:, :2], np.zeros(len(rec["t"]))]).T).T
    assert np.allclose(rec["w_BI_B"], w_expected, rtol=1e-12, atol=1e-16)
    assert np.abs(rec["H_I"]).max() < 1e-16


def test_torque_laws_at_their_edges():
    """plant_motor_torque cuts the torque so that h lands on h_max at the end of the sub-step
    and lets a reversing torque through at once; plant_coulomb_torque holds a rotor at rest
    against a weak motor; plant_sticks only when the motor cannot break it loose."""
    L = lib()
    mt, ct, st = L.plant_motor_torque, L.plant_coulomb_torque, L.plant_sticks
    assert mt(1e-3, 0, 0.625e-3, 0.0118 - 1e-6, 0.0118, 0.05) == pytest.approx(1e-6 / 0.05, rel=1e-9)
    assert mt(1e-3, 0, 0.625e-3, 0.0118, 0.0118, 0.05) == 0.0
    assert mt(-1e-3, 0, 0.625e-3, 0.0118, 0.0118, 0.05) == -0.625e-3
    assert mt(-1e-3, 0, 0.625e-3, -0.02, 0.0118, 0.05) == 0.0          # beyond the limit: no push out
    assert mt(5e-4, 1, 0.625e-3, 0.0, 0.0118, 0.05) == 0.0             # failed
    assert ct(0.0, 5e-6, 1e-5) == -5e-6 and ct(0.0, 3e-5, 1e-5) == -1e-5 and ct(1.0, 0.0, 1e-5) == -1e-5
    assert ct(-1.0, 0.0, 1e-5) == 1e-5 and ct(5e-10, 3e-5, 1e-5) == -1e-5
    assert st(1e-3, -1e-3, 5e-6, 1e-5) == 1 and st(1e-3, -1e-3, 3e-5, 1e-5) == 0 and st(1e-3, 5e-4, 0.0, 1e-5) == 0
