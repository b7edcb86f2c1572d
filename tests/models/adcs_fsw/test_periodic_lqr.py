"""The ACQUISITION pointing's periodic LQR, fmus/adcs_fsw/lqr.c, tested directly.

References, both written here: the linearisation by central differences of the nonlinear
rigid-body equations (Euler's equation with the gravity gradient, the kinematics of the rotation
vector relative to a frame turning at w_O), and the Riccati equation integrated backward by
scipy's DOP853 with that A(t). The closed-loop check is a numpy rigid body under the C law.
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, c_double, c_int, c_int32

import numpy as np
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from support.adcs_fsw import FswCore, World, darr, fn

MAX_POINTS = 400                                 # state.h FSW_LQR_MAX_POINTS
# products of inertia, so that the linearisation's every term is tested; the closed loop takes the
# principal inertia, for which x = 0 is an equilibrium (with them the gravity gradient and the
# orbit rate hold the body off it)
J_FULL = np.array([[0.0547, 0.0004, 0.0], [0.0004, 0.0519, -0.0002], [0.0, -0.0002, 0.0574]])
J_PRINCIPAL = np.diag(np.diag(J_FULL))
N_ORB = 2.0 * np.pi / 5820.0                     # rad/s: an orbit of 5820 s, 291 grid steps
W_O = np.array([0.0, 0.0, N_ORB])               # T turns about its z (the orbit normal)
U = np.sqrt(3.0) * N_ORB * np.array([1.0, 0.0, 0.0])   # sqrt(3 mu / r^3) r_hat, r_hat = x
H, STEPS = 20.0, 873                             # three orbits
WN, ZETA = 2.2e-3, 0.9


class Lqr(Structure):
    _fields_ = [("t0", c_double), ("h", c_double), ("n", c_int32), ("K", (c_double * 18) * MAX_POINTS),
                ("b", (c_double * 3) * MAX_POINTS), ("w_O", (c_double * 3) * MAX_POINTS),
                ("u", (c_double * 3) * MAX_POINTS)]


def field_T(t):
    """A tilted-dipole-like field in T along a 25 deg orbit (T), periodic at the orbit rate."""
    t = np.asarray(t, float)
    si, ci, u = np.sin(np.radians(25.0)), np.cos(np.radians(25.0)), N_ORB * t + 0.3
    return 3e-5 * np.stack([-2.0 * si * np.sin(u), si * np.cos(u), ci + 0.2 * np.cos(2 * u)], axis=-1)


def plan(J, n_store=292):
    t = H * np.arange(STEPS + 1)
    b = field_T(t)
    w = np.tile(W_O, (STEPS + 1, 1))
    u = np.tile(U, (STEPS + 1, 1))
    lqr = Lqr()
    rc = fn("fsw_lqr_plan", c_int, POINTER(Lqr), c_double, c_double, c_int, c_int, POINTER(c_double),
            POINTER(c_double), POINTER(c_double), POINTER(c_double), POINTER(c_double), c_double, c_double)(
        ctypes.byref(lqr), 0.0, H, STEPS, n_store, darr(b), darr(w), darr(u), darr(J), darr(np.linalg.inv(J)),
        WN, ZETA)
    assert rc == 0
    return lqr, np.array([lqr.K[j][:] for j in range(lqr.n)]).reshape(-1, 3, 6)


def f_nonlinear(x, m, b, J):
    """x' for x = (theta, w_BT) of the body relative to T: Euler's equation with the gravity
    gradient u_B x J u_B and the torque m x b_B, and the rotation vector's kinematics."""
    theta, w = x[:3], x[3:]
    C = Rotation.from_rotvec(theta).as_matrix().T        # C_BT: v_B = C_BT v_T, q_BT = rotvec theta
    w_BI = w + C @ W_O
    u_B, b_B = C @ U, C @ b
    wd_BI = np.linalg.solve(J, -np.cross(w_BI, J @ w_BI) + np.cross(u_B, J @ u_B) + np.cross(m, b_B))
    wd = wd_BI + np.cross(w, C @ W_O)                   # d/dt (C_BT w_O) = -w x C_BT w_O
    a = np.linalg.norm(theta)
    if a < 1e-12:
        thd = w
    else:                                               # the rotation vector's exact kinematics
        e = theta / a
        thd = w + 0.5 * np.cross(theta, w) + (1 - a / 2 / np.tan(a / 2)) * np.cross(e, np.cross(e, w))
    return np.concatenate([thd, wd])


def rk4_step(x, m, t, dt, J=J_PRINCIPAL):
    """One RK4 step of f_nonlinear under the dipole m held over it, in the field_T along the orbit."""
    k1 = f_nonlinear(x, m, field_T(t), J)
    k2 = f_nonlinear(x + 0.5 * dt * k1, m, field_T(t + 0.5 * dt), J)
    k3 = f_nonlinear(x + 0.5 * dt * k2, m, field_T(t + 0.5 * dt), J)
    k4 = f_nonlinear(x + dt * k3, m, field_T(t + dt), J)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def jacobians(b, J):
    """A and G at x = 0, m = 0 by central differences."""
    eps = 1e-7
    A = np.column_stack([(f_nonlinear(eps * e, np.zeros(3), b, J) - f_nonlinear(-eps * e, np.zeros(3), b, J)) / (2 * eps)
                         for e in np.eye(6)])
    G = np.column_stack([(f_nonlinear(np.zeros(6), e, b, J) - f_nonlinear(np.zeros(6), -e, b, J)) / 2.0
                         for e in np.eye(3)])
    return A, G


def reference_gains(n_store, J):
    """K(t_j) = J^-1 (P_21, P_22) from -P' = A^T P + P A - P G G^T P + Q, P(end) = 0, DOP853."""
    A, _ = jacobians(np.zeros(3), J)                    # A does not depend on b
    t_grid = H * np.arange(STEPS + 1)
    b_grid = field_T(t_grid)
    beta = 2.0 / 3.0 * np.mean(np.sum(b_grid ** 2, axis=1))
    Jm = np.trace(J) / 3.0
    Q = np.diag([Jm ** 2 * WN ** 4 / beta] * 3 + [Jm ** 2 * WN ** 2 * (4 * ZETA ** 2 - 2) / beta] * 3)

    G_grid = np.array([jacobians(b, J)[1] for b in b_grid])

    def rhs(t, p):
        # the C's inputs are linear between grid points, and G is linear in b
        j = min(int(t // H), STEPS - 1)
        f = t / H - j
        G = G_grid[j] + f * (G_grid[j + 1] - G_grid[j])
        P = p.reshape(6, 6)
        return -(A.T @ P + P @ A - P @ G @ G.T @ P + Q).ravel()

    t_eval = t_grid[:n_store][::-1]
    sol = solve_ivp(rhs, (t_grid[-1], 0.0), np.zeros(36), method="DOP853", t_eval=t_eval, rtol=1e-11, atol=1e-16)
    P = sol.y.T[::-1].reshape(-1, 6, 6)
    return np.linalg.solve(J, P[:, 3:, :])


def test_the_gains_are_the_riccati_solution_of_the_linearised_rigid_body():
    """The C's linearisation (gyroscopic and gravity-gradient terms, a non-diagonal J) and its
    RK4 backward on the 20 s grid against central differences of the nonlinear equations and
    DOP853: the gains agree to 1e-6 of their largest value over the first orbit (measured 4e-7,
    RK4's truncation at 20 s; a sign or a factor wrong in A or S gives order 1)."""
    _, K = plan(J_FULL)
    K_ref = reference_gains(len(K), J_FULL)
    assert np.max(np.abs(K - K_ref)) < 1e-6 * np.max(np.abs(K_ref))


def test_the_first_orbit_is_periodic():
    """Planned over three orbits from P = 0, the gain at the first orbit's start and at its end
    (one field period later) agree to 1e-6 (measured 2e-9): the end value has been forgotten."""
    _, K = plan(J_FULL)
    assert np.max(np.abs(K[0] - K[-1])) < 1e-6 * np.max(np.abs(K[0]))


def test_the_law_brings_a_rigid_body_from_20_deg_to_the_target():
    """The nonlinear rigid body (numpy RK4 at 2 s) under m = -b_B x (K(t) x), unclipped, with the
    body's own field b_B = C_BT b_T, from a 20 deg error and w_BT = 0: the error falls by more
    than 50 times in each orbit (measured 1200, then 80), to below 0.001 deg after two
    (measured 2e-4). The gains repeat with the field's period (the test above)."""
    lqr, _ = plan(J_PRINCIPAL)
    period = H * (lqr.n - 1)
    dipole = fn("fsw_lqr_dipole", None, POINTER(Lqr), c_double, POINTER(c_double), POINTER(c_double),
                POINTER(c_double), POINTER(c_double))
    x = np.concatenate([np.radians(20.0) * np.array([0.6, -0.48, 0.64]), np.zeros(3)])
    dt, t, errors = 2.0, 0.0, []
    while t < 2 * period - dt / 2:
        if abs(t % period) < dt / 2:
            errors.append(np.degrees(np.linalg.norm(x[:3])))
        C = Rotation.from_rotvec(x[:3]).as_matrix().T
        b_B = C @ field_T(t)
        m = (c_double * 3)()
        dipole(ctypes.byref(lqr), t % period, darr(x[:3]), darr(x[3:]), darr(b_B), m)
        m = np.array(m[:])
        x = rk4_step(x, m, t, dt)
        t += dt
    errors.append(np.degrees(np.linalg.norm(x[:3])))
    assert errors[0] / errors[1] > 50.0 and errors[1] / errors[2] > 50.0, errors
    assert errors[2] < 0.001, errors


def test_a_plan_that_diverges_leaves_the_gains_unset():
    """wn = 0.05 rad/s (23 n) makes the Riccati solution too stiff for RK4 at 20 s: 1, n = 0."""
    lqr = Lqr()
    t = H * np.arange(STEPS + 1)
    rc = fn("fsw_lqr_plan", c_int, POINTER(Lqr), c_double, c_double, c_int, c_int, POINTER(c_double),
            POINTER(c_double), POINTER(c_double), POINTER(c_double), POINTER(c_double), c_double, c_double)(
        ctypes.byref(lqr), 0.0, H, STEPS, 292, darr(field_T(t)), darr(np.tile(W_O, (STEPS + 1, 1))),
        darr(np.tile(U, (STEPS + 1, 1))), darr(J_FULL), darr(np.linalg.inv(J_FULL)), 0.05, ZETA)
    assert rc == 1 and lqr.n == 0


def test_in_the_flight_software_a_failed_plan_is_an_event_and_the_pd_points():
    """ACQUISITION at rest in the orbit frame (the pointing starts with the MEKF): with
    acq_lqr_wn = 0.05 the plan fails, the step succeeds, one event says so and names the PD; the
    default plans without an event and commands a different dipole."""
    world = World()
    ins = world.sensors(0.0, world.q_OI(0.0), (0.0, 0.0, 0.0))
    dipoles, events = {}, {}
    for wn in (0.05, 2.2e-3):
        fsw = FswCore({"mode_initial": 1, "acq_lqr_wn": wn, "fdir_sensors": False, "fdir_wheels": False},
                      inputs=ins, logging_on=True)
        for _ in range(30):
            fsw.step(0.1)
        dipoles[wn] = fsw.vec("m_cmd_B")
        events[wn] = [m for _, c, m in fsw.core.messages if c == "logEvents" and "periodic LQR" in m]
    assert len(events[0.05]) == 1 and "its Riccati equation diverged; the PD points for 600 s" in events[0.05][0]
    assert events[2.2e-3] == [] and dipoles[0.05] != dipoles[2.2e-3]
