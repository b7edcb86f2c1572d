"""The ACQUISITION pointing's large-angle MPC, fmus/adcs_fsw/mpc.c, tested directly.

References written here: the rigid body of test_periodic_lqr.py (Euler's equation with the
gravity gradient, the rotation vector's kinematics relative to the turning target frame)
integrated by scipy's DOP853 for the plan's cost, and a numpy RK4 of it for the closed loop, both
on that test's synthetic field along a 25 deg orbit.
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, c_double, c_int32

import numpy as np
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from models.adcs_fsw.test_periodic_lqr import J_PRINCIPAL, N_ORB, Lqr, f_nonlinear, field_T, plan, rk4_step
from support.adcs_fsw import darr, fn

SEGMENTS, SEGMENT_S = 10, 240.0                  # state.h FSW_MPC_SEGMENTS, FSW_MPC_SEGMENT_S
W_REF, C_W, C_W_END, C_Q_END = 5.4e-3, 0.2, 5.2, 11.0   # mpc.c's cost weights
LIM = np.array([0.06, 0.07, 0.05])              # A.m2, a box narrowed by a cancelled dipole


class Mpc(Structure):
    _fields_ = [("x", c_double * (3 * SEGMENTS)), ("t_plan", c_double), ("cost", c_double), ("valid", c_int32)]


def _c(name, restype, *args):
    return fn(name, restype, *args)


COST = _c("fsw_mpc_cost", c_double, POINTER(Lqr), POINTER(c_double), POINTER(c_double), POINTER(c_double),
          c_double, POINTER(c_double), POINTER(c_double), POINTER(c_double))
PLAN = _c("fsw_mpc_plan", None, POINTER(Mpc), POINTER(Lqr), POINTER(c_double), POINTER(c_double),
          POINTER(c_double), c_double, POINTER(c_double), POINTER(c_double))
DIPOLE = _c("fsw_mpc_dipole", None, POINTER(Mpc), POINTER(c_double), c_double, POINTER(c_double))
J, J_INV = darr(J_PRINCIPAL), darr(np.linalg.inv(J_PRINCIPAL))


def _q_BT(theta):
    """The flight software's scalar-last q_BT of the rotation vector theta (C_BT = R(theta)^T)."""
    return Rotation.from_rotvec(theta).as_quat()


def reference_cost(t0, theta0, w0, x):
    """The plan's cost from the rigid body integrated by DOP853 (rtol 1e-10) with the exact
    field: each segment's (1 - eta^2) and |w|^2 weighted as mpc.c's docstring states."""
    x = np.asarray(x).reshape(SEGMENTS, 3)
    state, t, cost = np.concatenate([theta0, w0]), t0, 0.0
    for k in range(SEGMENTS):
        m = x[k] * LIM
        sol = solve_ivp(lambda tt, s: f_nonlinear(s, m, field_T(tt), J_PRINCIPAL), (t, t + SEGMENT_S), state,
                        method="DOP853", rtol=1e-10, atol=1e-13)
        state, t = sol.y[:, -1], t + SEGMENT_S
        eta = np.cos(np.linalg.norm(state[:3]) / 2.0)
        last = k == SEGMENTS - 1
        cost += (C_Q_END if last else 1.0) * (1 - eta ** 2) + (C_W_END if last else C_W) * state[3:] @ state[3:] / W_REF ** 2
    return cost


def test_the_cost_is_the_rigid_body_under_the_planned_dipoles():
    """From 120 deg and 0.5 n, ten random dipoles in the box: the C cost (RK4 at 30 s on the
    LQR's 20 s prediction grid) agrees with DOP853 on the exact field to 1e-3 of its value
    (measured 8e-5); a sign wrong in the torque or the kinematics changes it by order 1."""
    lqr, _ = plan(J_PRINCIPAL)
    rng = np.random.default_rng(3)
    theta0 = np.radians(120.0) * np.array([0.48, -0.6, 0.64])
    w0 = 0.5 * N_ORB * np.array([1.0, -0.4, 0.7])
    x = rng.uniform(-1.0, 1.0, 3 * SEGMENTS)
    t0 = 1234.0
    c = COST(ctypes.byref(lqr), J, J_INV, darr(LIM), t0, darr(_q_BT(theta0)), darr(w0), darr(x))
    ref = reference_cost(t0, theta0, w0, x)
    assert abs(c - ref) < 1e-3 * ref, (c, ref)


def test_a_plan_lowers_the_cost_stays_in_the_box_and_repeats():
    """The plan from 150 deg: its cost below half the coils-off cost (measured 7.1 against 19.3,
    the body turned most of the way within the 2400 s horizon), every dipole inside
    the box, its first dipole the one for t_plan, and the same inputs give the same bits."""
    lqr, _ = plan(J_PRINCIPAL)
    q, w, t = _q_BT(np.radians(150.0) * np.array([0.0, 0.6, 0.8])), np.array([2e-4, -1e-4, 3e-4]), 500.0
    p1, p2 = Mpc(), Mpc()
    for p in (p1, p2):
        PLAN(ctypes.byref(p), ctypes.byref(lqr), J, J_INV, darr(LIM), t, darr(q), darr(w))
    off = COST(ctypes.byref(lqr), J, J_INV, darr(LIM), t, darr(q), darr(w), darr(np.zeros(3 * SEGMENTS)))
    x = np.array(p1.x[:])
    assert p1.valid == 1 and p1.t_plan == t and p1.cost < 0.5 * off, (p1.cost, off)
    assert np.all(np.abs(x) <= 1.0)
    assert bytes(p1) == bytes(p2)
    m = (c_double * 3)()
    DIPOLE(ctypes.byref(p1), darr(LIM), t + 10.0, m)
    assert np.array(m[:]).tolist() == (x[:3] * LIM).tolist()


def test_the_mpc_turns_a_rigid_body_from_150_deg_to_the_target():
    """The nonlinear rigid body (numpy RK4 at 2 s) under the plan, planned again every 240 s as the
    flight software does, from 150 deg and 0.3 n per axis relative to the target frame: within 10
    deg from 1.5 h on (measured 1.17 h) and within 2 deg at 3 h (0.44). The periodic LQR and the
    PD need 2.3-3.3 h from 90-150 deg on the same body (fmus/adcs_fsw/README.md)."""
    lqr, _ = plan(J_PRINCIPAL)
    lim = darr(np.full(3, 0.07))
    rng = np.random.default_rng(7)
    axis = rng.normal(size=3)
    theta = np.radians(150.0) * axis / np.linalg.norm(axis)
    x = np.concatenate([theta, rng.uniform(-1.0, 1.0, 3) * 0.3 * N_ORB])
    t0 = rng.uniform(0.0, 5820.0)
    t, dt, p, errors = t0, 2.0, Mpc(), []
    while t < t0 + 3 * 3600.0 - dt / 2:
        if not p.valid or t >= p.t_plan + SEGMENT_S - 1e-6:
            PLAN(ctypes.byref(p), ctypes.byref(lqr), J, J_INV, lim, t, darr(_q_BT(x[:3])), darr(x[3:]))
        m = (c_double * 3)()
        DIPOLE(ctypes.byref(p), lim, t, m)
        m = np.array(m[:])
        x = rk4_step(x, m, t, dt)
        a = np.linalg.norm(x[:3])
        if a > np.pi:                                # the same attitude, the shorter way round
            x[:3] *= 1.0 - 2.0 * np.pi / a
        t += dt
        errors.append((t - t0, np.degrees(np.linalg.norm(x[:3]))))
    e = np.array(errors)
    assert e[e[:, 0] >= 1.5 * 3600.0, 1].max() < 10.0
    assert e[-1, 1] < 2.0


def test_law_2_damps_with_its_own_gain_until_the_rates_are_low():
    """ACQUISITION, the body 40 deg off the orbit frame (beyond the LQR's reach) and turning at
    0.012 rad/s about its x (relative to the orbit frame above twice the MPC's 0.005 rad/s), the
    ideal sensors following it for 3 s: law 2's PD takes acq_damp_kd, so doubling it changes the
    dipole, while law 1's PD (acq_point_kd) ignores it."""
    from support.adcs_fsw import FswCore, World, dcm
    world = World()
    C0 = Rotation.from_rotvec(np.radians(40.0) * np.array([0.0, 0.6, 0.8])).as_matrix().T @ dcm(world.q_OI(0.0))
    w = np.array([0.012, 0.0, 0.0])

    def inputs(t):
        C_BI = Rotation.from_rotvec(w * t).as_matrix().T @ C0
        return world.sensors(t, Rotation.from_matrix(C_BI.T).as_quat(), tuple(w))
    m = {}
    for law in (1, 2):
        for kd in (1e-5, 2e-5):
            fsw = FswCore({"mode_initial": 1, "acq_point_law": law, "acq_damp_kd": kd, "acq_mres_estimate": False,
                           "fdir_sensors": False, "fdir_wheels": False}, inputs=inputs(0.0))
            for k in range(30):
                fsw.put(inputs(0.1 * k))
                fsw.step(0.1)
            m[law, kd] = fsw.vec("m_cmd_B")
    assert m[1, 1e-5] == m[1, 2e-5]
    assert m[2, 1e-5] != m[2, 2e-5] and max(abs(x) for x in m[2, 2e-5]) < 0.07, m
