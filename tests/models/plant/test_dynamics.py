"""Plant attitude dynamics through the plant's C core (fmus/plant/dynamics.c, plant.c):
conservation laws, the analytic axisymmetric solution and an independent scipy reference of the
full gyrostat equations; the RK4 stage torque through the C function itself."""
from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from support import clib
from support.plant import QUIET, angle_between, config, dcm, lib, run

RPM = 2.0 * math.pi / 60.0
MU = 3.986004418e14
J_GOLIAT = ((1.651e-3, 0.0, 0.0), (0.0, 1.651e-3, 0.0), (0.0, 0.0, 1.680e-3))


def axis_rotation(n, phi):
    """Frame rotation by phi about the unit axis n (v' = R v)."""
    n = np.asarray(n) / np.linalg.norm(n)
    nx = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return math.cos(phi) * np.eye(3) + (1 - math.cos(phi)) * np.outer(n, n) - math.sin(phi) * nx


def test_torque_free_tumbling_conserves_momentum_and_energy():
    """Seed 001 initial state, 600 s, disturbances off: |H| and E_kin constant to 1e-9."""
    rec = run(QUIET, 6000, 0.1, names=("H_I", "E_kin", "q_BI"), every=10)
    H = rec["H_I"]
    dH = np.linalg.norm(H - H[0], axis=1).max() / np.linalg.norm(H[0])
    dHn = np.abs(np.linalg.norm(H, axis=1) / np.linalg.norm(H[0]) - 1).max()
    dE = np.abs(rec["E_kin"] / rec["E_kin"][0] - 1).max()
    print(f"torque-free 600 s: |dH_I|/|H| = {dH:.2e}, d|H|/|H| = {dHn:.2e}, dE/E = {dE:.2e}")
    assert dH < 1e-9 and dHn < 1e-9 and dE < 1e-9
    assert np.abs(np.linalg.norm(rec["q_BI"], axis=1) - 1).max() < 1e-15


def test_axisymmetric_body_matches_analytic_solution():
    """Goliat inertia (seed 000), no wheels: C_BI(t) = R3(-lam t) C_BI(0) R_H(|H|/I t),
    lam = (I3 - I) w3 / I; w_perp rotates at lam in body axes (Euler's equations)."""
    I, I3 = J_GOLIAT[0][0], J_GOLIAT[2][2]
    rec = run({**QUIET, "J_B": J_GOLIAT, "n_wheels": 0}, 600, 1.0, names=("q_BI", "w_BI_B"))
    C0 = dcm(rec["q_BI"][0])
    w0 = rec["w_BI_B"][0]
    assert np.allclose(w0, np.array([0.6, 0.3, 0.9]) * RPM, rtol=1e-15)
    H_I = C0.T @ (np.array([I, I, I3]) * w0)
    lam = (I3 - I) * w0[2] / I
    wp = np.linalg.norm(H_I) / I
    att_err = rate_err = 0.0
    for t, q, w in zip(rec["t"], rec["q_BI"], rec["w_BI_B"]):
        C = axis_rotation((0, 0, 1), -lam * t) @ C0 @ axis_rotation(H_I, wp * t)
        att_err = max(att_err, angle_between(dcm(q), C))
        c, s = math.cos(lam * t), math.sin(lam * t)
        w_ana = (w0[0] * c - w0[1] * s, w0[0] * s + w0[1] * c, w0[2])
        rate_err = max(rate_err, np.abs(w - w_ana).max())
    print(f"axisymmetric 600 s: attitude error {att_err:.2e} rad, rate error {rate_err:.2e} rad/s")
    assert att_err < 1e-8
    assert rate_err < 1e-12


def _reference_gyrostat(J_B, axes, Jw, tau, C0, w0, Om0, r0, v0, t_end, gg_on):
    """Independent formulation: state (C_BI, w, Omega relative wheel speeds, r, v) with J_B the
    locked-rotor inertia:  J_B w' + sum a Jw Om' = g - w x (J_B w + sum a Jw Om),
    Jw (Om' + a.w') = tau;  C' = -[w x] C;  two-body orbit."""
    A = np.asarray(axes, dtype=float).T            # 3 x n
    n = A.shape[1]
    M = np.zeros((3 + n, 3 + n))
    M[:3, :3] = J_B
    M[:3, 3:] = A * Jw
    M[3:, :3] = (A * Jw).T
    M[3:, 3:] = np.diag(Jw)

    def f(t, y):
        C = y[:9].reshape(3, 3)
        w, Om, r, v = y[9:12], y[12:12 + n], y[12 + n:15 + n], y[15 + n:18 + n]
        H = J_B @ w + A @ (Jw * Om)
        g = np.zeros(3)
        if gg_on:
            rb = C @ r
            g = 3 * MU / np.linalg.norm(r) ** 5 * np.cross(rb, J_B @ rb)
        acc = np.linalg.solve(M, np.concatenate([g - np.cross(w, H), tau]))
        wx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return np.concatenate([(-wx @ C).ravel(), acc, v, -MU * r / np.linalg.norm(r) ** 3])

    y0 = np.concatenate([C0.ravel(), w0, Om0, r0, v0])
    return solve_ivp(f, (0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)


@pytest.mark.parametrize("gg_on", [False, True])
def test_full_gyrostat_against_scipy_reference(gg_on):
    """Asymmetric inertia with products of inertia, four wheels (one skewed) with constant
    torques and spinning rotors, gravity gradient on/off: the plant vs solve_ivp (DOP853, 1e-12)."""
    J = ((0.0547, 0.0012, -0.0008), (0.0012, 0.0519, 0.0005), (-0.0008, 0.0005, 0.0574))
    axes = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.57735026918962573,) * 3)
    Jw = np.array([1.88e-5, 1.88e-5, 1.88e-5, 2.5e-5])
    h0 = np.array([0.004, -0.002, 0.001, 0.003])
    tau = np.array([2e-4, -1e-4, 3e-4, -2.5e-4])
    params = {"J_B": J, "n_wheels": 4, "wheel_axis_B": axes, "wheel_J": tuple(Jw), "wheel_h0": tuple(h0),
              "residual_dipole_on": False, "gravity_gradient_on": gg_on, "j2_on": False,
              # an eccentric orbit, so that gravity gradient varies along it
              "orbit_a": 7153140.0, "orbit_e": 0.0594, "orbit_i_deg": 71.0, "orbit_nu_deg": 30.0}
    rec = run(params, 300, 0.1, names=("q_BI", "w_BI_B", "r_I", "v_I", "w_wheel", "H_I"),
              inputs={"tau_w_cmd": tuple(tau)}, every=10)
    C0, w0 = dcm(rec["q_BI"][0]), rec["w_BI_B"][0]
    a = np.array(axes) / np.linalg.norm(axes, axis=1)[:, None]
    Om0 = h0 / Jw - a @ w0
    assert np.allclose(rec["w_wheel"][0], Om0, rtol=0, atol=1e-12)
    sol = _reference_gyrostat(np.array(J), a, Jw, tau, C0, w0, Om0, rec["r_I"][0], rec["v_I"][0], 30.0, gg_on)
    att = rate = wheel = 0.0
    for t, q, w, Om in zip(rec["t"], rec["q_BI"], rec["w_BI_B"], rec["w_wheel"]):
        y = sol.sol(t)
        att = max(att, angle_between(dcm(q), y[:9].reshape(3, 3)))
        rate = max(rate, np.abs(w - y[9:12]).max())
        wheel = max(wheel, np.abs(Om - y[12:16]).max())
    print(f"gyrostat vs scipy (gg {gg_on}): attitude {att:.1e} rad, rate {rate:.1e} rad/s, wheel {wheel:.1e} rad/s")
    assert att < 2e-10 and rate < 5e-11 and wheel < 1e-10


# Everything on: residual dipole and magnetorquers in the field, gravity gradient, drag, J2,
# torqued wheels (one skewed) with viscous and Coulomb friction.
BUSY = {"aero_on": True, "n_wheels": 4, "wheel_viscous": (1e-8, 0.0, 2e-8, 0.0),
        "wheel_coulomb": (0.0, 1e-6, 0.0, 0.0), "wheel_h0": (0.001, 0.002, -0.001, 0.0)}
BUSY_INPUTS = {"tau_w_cmd": (1e-4, -5e-5, 2e-5, 3e-5), "m_cmd_B": (0.02, -0.05, 0.01)}
STEP_NAMES = ("q_BI", "w_BI_B", "r_I", "v_I", "B_B", "sun_B", "illumination", "w_wheel", "h_wheel",
              "tau_dist_B", "tau_mtq_B", "H_I", "E_kin", "w_BO_B", "nadir_angle")


@pytest.mark.parametrize("params, inputs", [(QUIET, None), ({}, None), (BUSY, BUSY_INPUTS)],
                         ids=["torque-free", "defaults", "everything-on"])
def test_communication_step_changes_nothing(params, inputs):
    """Time runs on whole integrator_step sub-steps and the environment on its own env_period
    grid, both counted from t0: at 0.1, 0.2 and 1 s communication steps (constant inputs) the
    trajectories are bit-identical, with or without field-dependent torques and friction."""
    runs = [run(params, int(round(60 / h)), h, names=STEP_NAMES, inputs=inputs, every=int(round(1 / h)))
            for h in (0.1, 0.2, 1.0)]
    for other in runs[1:]:
        assert np.allclose(runs[0]["t"], other["t"], rtol=0, atol=1e-9)
        for name in STEP_NAMES:
            assert np.array_equal(runs[0][name], other[name]), name
    if inputs:  # the run did exercise what it claims
        assert np.abs(runs[0]["tau_dist_B"]).max() > 1e-8 and np.ptp(runs[0]["h_wheel"][:, 0]) > 1e-3


def test_rk4_stage_torque_is_external_torque():
    """plant_rk4 writes the stage torque with its own products (and the gg_diag form for a
    diagonal J_B): from rest (H_B = 0, so w = 0 at every stage), one tiny sub-step changes H_B
    by dt g to O(dt^2) for the same attitude and environment, g from plant_external_torque;
    with products of inertia (the full matrix path) and the diagonal one."""
    L = lib()
    rng = np.random.default_rng(7)
    for J in (((0.0547, 0.0012, -0.0008), (0.0012, 0.0519, 0.0005), (-0.0008, 0.0005, 0.0574)), J_GOLIAT):
        cfg = config(J, cp=(0.01, -0.02, 0.005))
        for _ in range(20):
            q = rng.normal(size=4)
            q /= np.linalg.norm(q)
            e = clib.arr(*(rng.normal(size=9) * np.repeat([3e-5, 3e-3, 1e-6], 3)))   # B_I, g_I, f_I scales
            m = clib.arr(*(rng.normal(size=3) * 0.05))
            dt = 1e-7
            y = clib.arr(*q, 0.0, 0.0, 0.0, *[0.0] * 4)
            L.plant_rk4(ctypes.byref(cfg), y, dt, clib.zeros(4), m, e, e, e)
            c, g = clib.arr(*dcm(q).ravel()), clib.zeros(3)
            L.plant_external_torque(ctypes.byref(cfg), c, e, m, g)
            g = np.array(g)
            assert np.allclose(np.array(y[4:7]) / dt, g, rtol=1e-12, atol=1e-12 * np.linalg.norm(g)), (y[4:7], g)
