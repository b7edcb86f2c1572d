"""The detumbling bounds of orchestration/validation/detumble_bound.py against closed forms, an
independent ODE and their own ordering: T1 <= T2 (T2 keeps a constraint T1 drops) and T2 <= T_box
(T2 bounds every law, the box optimum followed included)."""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from orchestration.analysis import kpi
from orchestration.validation import detumble_bound as db

RPM = 2.0 * math.pi / 60.0
# a field ten times the orbit's (the times a tenth, the tests quick)
B0, M_MAX = 3e-4, 0.07                 # T, A.m2
T_GRID = np.linspace(0.0, 5000.0, 2001)


def _constant_field(direction):
    return np.tile(B0 * np.asarray(direction, float), (len(T_GRID), 1))


def test_norm_bound_in_a_constant_field_is_the_momentum_over_the_largest_torque():
    H0, H_f, rho = np.array([0.02, 0.0, 0.0]), 0.004, math.sqrt(3.0) * M_MAX
    r = db.detumble_bound(T_GRID, _constant_field((0.0, 0.0, 1.0)), H0, H_f, rho)
    assert math.isclose(r["T1_s"], (0.02 - H_f) / (rho * B0), rel_tol=1e-9)
    # the momentum normal to a fixed field goes at the full disc radius: T2 = T1
    assert math.isclose(r["T2_s"], r["T1_s"], rel_tol=1e-3)


def test_momentum_along_a_constant_field_is_never_removed():
    r = db.detumble_bound(T_GRID, _constant_field((1.0, 0.0, 0.0)), np.array([0.02, 0.0, 0.0]), 0.004,
                          math.sqrt(3.0) * M_MAX)
    assert r["T1_s"] < 1e3 and math.isinf(r["T2_s"])


def test_box_optimum_of_a_sphere_spinning_normal_to_a_constant_field():
    """J = j I spinning about body x, normal to B: by symmetry the box optimum's torque stays along
    -H, |tau| = m_max B (|cos phi| + |sin phi|), phi the angle turned; the planar ODE
    (H, phi)' = (-|tau|, H / j), integrated by DOP853 to H = j rpm, is the reference (1 s, four
    RK4 steps of 0.25 s, on about 700 s)."""
    j, w0 = 0.05, 5.0 * RPM

    def planar(_, y):
        return [-M_MAX * B0 * (abs(math.cos(y[1])) + abs(math.sin(y[1]))), y[0] / j]

    stop = lambda _, y: y[0] - j * RPM   # noqa: E731
    stop.terminal = True
    ref = solve_ivp(planar, (0.0, 1e5), [j * w0, 0.0], method="DOP853", rtol=1e-11, atol=1e-14, events=stop)
    T_ref = float(ref.t_events[0][0])
    T = db.box_optimum_time(T_GRID, _constant_field((0.0, 0.0, 1.0)), [[0.0, 0.0, 0.0, 1.0]], [[w0, 0.0, 0.0]],
                            [j * np.eye(3)], M_MAX, [[0.0, 0.0, 0.0]])
    assert 600.0 < T_ref < 900.0
    assert abs(T[0] - T_ref) <= 1.0


def test_the_bounds_are_ordered_in_a_turning_field():
    """Five random tumbles in a field turning at twice the orbit rate with a steady out-of-plane
    part, the CONASAT inertia and a residual dipole: T1 <= T2 <= T_box < inf."""
    rng = np.random.default_rng(3)
    n2 = 2.0 * 2.0 * math.pi / 580.0        # the orbit's time scale shrunk with the times
    B_I = B0 * np.column_stack([np.cos(n2 * T_GRID), np.sin(n2 * T_GRID), 0.4 + 0.0 * T_GRID])
    J = np.diag([0.0547, 0.0519, 0.0574])
    m_res = np.array([0.01, -0.01, 0.005])
    q0 = rng.standard_normal((5, 4))
    q0 /= np.linalg.norm(q0, axis=1, keepdims=True)
    w0 = rng.standard_normal((5, 3))
    w0 *= 5.0 * RPM / np.linalg.norm(w0, axis=1, keepdims=True)
    T_box = db.box_optimum_time(T_GRID, B_I, q0, w0, np.tile(J, (5, 1, 1)), M_MAX, np.tile(m_res, (5, 1)))
    rho = math.sqrt(3.0) * M_MAX + float(np.linalg.norm(m_res))
    for k in range(5):
        H0_I = kpi.dcm(q0[k]).T @ (J @ w0[k])
        r = db.detumble_bound(T_GRID, B_I, H0_I, db.final_momentum(np.diag(J)), rho)
        assert r["T1_s"] <= r["T2_s"] <= T_box[k] < math.inf
