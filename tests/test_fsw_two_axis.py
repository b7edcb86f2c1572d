"""Two-axis (wheels on body x and y only) attitude control, fmus/adcs_fsw/two_axis.py.

Closed loop against an ideal rigid body simulated here, independently of the plant FMU:
full Euler equation with the wheel momenta, J w' = T - w x (J w + h), h' = -T (the body
feels T = -tau_w), q_BI' = 1/2 Omega(w) q_BI (seed 001 eq. 5), RK4 with 4 substeps per
control period; the controller is sampled at 10 Hz and its torque held (zero-order hold).
The simulation is vectorised across cases with numpy; the controller runs per case.
The simulator itself is checked against conservation of the inertial angular momentum and
against scipy's solve_ivp (DOP853) before it is used to judge the controller.

Requirement (issue 4, Goliat, seed 000): from rest relative to the target, from any
attitude, reach < 0.5 deg attitude error and < 0.01 deg/s rate error (norm of all three
axes, relative to the target) within 100 s, and stay there; |Tx|, |Ty| <= 0.12e-3 N.m at
every sample. "Reach" is checked as a settling time: the last instant the error was
outside the bounds, over a run of T_END = 150 s.
"""
from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmus.adcs_fsw import two_axis as ta
from fmus.common import rotation as rot
from fmus.common.interface import ParameterError

J_GOLIAT = np.diag([1.651e-3, 1.651e-3, 1.680e-3])
TMAX = 0.12e-3
DT = 0.1
T_END = 150.0
T_REQ = 100.0
ATT_TOL = math.radians(0.5)
RATE_TOL = math.radians(0.01)
N_ORBIT = 2.0 * math.pi / 6020.8
W_LVLH = (0.0, -N_ORBIT, 0.0)  # w_LI_L: LVLH turns about -y_L (y_L opposite the orbit normal)
DEG = math.pi / 180.0
TABLE1 = {"case1": (-117.74, 172.71, -82.29), "case2": (131.62, -96.35, 109.76)}


# ---------------------------------------------------------------- vectorised quaternion algebra
def qmul(q, p):
    """Shuster's product on (..., 4) arrays, like rotation.qmul."""
    q1, q2, q3, q4 = np.moveaxis(q, -1, 0)
    p1, p2, p3, p4 = np.moveaxis(p, -1, 0)
    return np.stack([q4 * p1 + p4 * q1 - (q2 * p3 - q3 * p2),
                     q4 * p2 + p4 * q2 - (q3 * p1 - q1 * p3),
                     q4 * p3 + p4 * q3 - (q1 * p2 - q2 * p1),
                     q4 * p4 - (q1 * p1 + q2 * p2 + q3 * p3)], axis=-1)


def conj(q):
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def rotate(q, v):
    """C(q) v for q_BA, v_A -> v_B, on (..., 4) and (..., 3) arrays."""
    e, n = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(v, e)  # C v = v + 2 eta (v x e) + 2 (v x e) x e  (seed 001 eq. 3 expanded)
    return v + n * t + np.cross(t, e)


def angle_of(q):
    return 2.0 * np.arctan2(np.linalg.norm(q[..., :3], axis=-1), np.abs(q[..., 3]))


def target_quat(t, w_TI_T):
    """q_TI(t) for a target turning at the constant rate w_TI_T from q_TI(0) = identity."""
    w = np.asarray(w_TI_T, float)
    wn = np.linalg.norm(w)
    if wn == 0.0:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.array(rot.quat_from_axis_angle(tuple(w / wn), wn * t))


def random_quats(n, seed):
    """Uniform on SO(3): normalised 4-D Gaussians (Shoemake)."""
    q = np.random.default_rng(seed).standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def euler_quats(cases_deg):
    return np.array([rot.quat_from_euler(121, tuple(a * DEG for a in c)) for c in cases_deg])


# ---------------------------------------------------------------- the rigid body
def _deriv(q, w, h, T, J, Jinv, T_ext=0.0):
    """T: wheel torque on the body (h' = -T); T_ext: external torque (magnetorquers)."""
    H = w @ J + h  # J symmetric: (J w) row-wise
    wdot = (T + T_ext - np.cross(w, H)) @ Jinv
    qdot = 0.5 * np.stack([w[:, 2] * q[:, 1] - w[:, 1] * q[:, 2] + w[:, 0] * q[:, 3],
                           -w[:, 2] * q[:, 0] + w[:, 0] * q[:, 2] + w[:, 1] * q[:, 3],
                           w[:, 1] * q[:, 0] - w[:, 0] * q[:, 1] + w[:, 2] * q[:, 3],
                           -(w[:, 0] * q[:, 0] + w[:, 1] * q[:, 1] + w[:, 2] * q[:, 2])], axis=1)
    return qdot, wdot, -T


def rk4(q, w, h, T, dt, J, Jinv, T_ext=0.0):
    k1 = _deriv(q, w, h, T, J, Jinv, T_ext)
    k2 = _deriv(q + 0.5 * dt * k1[0], w + 0.5 * dt * k1[1], h + 0.5 * dt * k1[2], T, J, Jinv, T_ext)
    k3 = _deriv(q + 0.5 * dt * k2[0], w + 0.5 * dt * k2[1], h + 0.5 * dt * k2[2], T, J, Jinv, T_ext)
    k4 = _deriv(q + dt * k3[0], w + dt * k3[1], h + dt * k3[2], T, J, Jinv, T_ext)
    q = q + dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    w = w + dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    h = h + dt / 6.0 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
    return q / np.linalg.norm(q, axis=1, keepdims=True), w, h


def simulate(q_BT0, w_TI_T=(0.0, 0.0, 0.0), t_end=T_END, J=J_GOLIAT, tmax=TMAX,
             rest="target", w_BT0=None, kick=None, record=False, substeps=4, **ctrl_kw):
    """Closed loop for every initial attitude in q_BT0 (n, 4), from rest relative to the
    target (rest="target": w_BI = w_TI) or inertially (rest="inertial"), wheels at zero.
    w_BT0 (x, y only) adds an initial rate relative to the target held against wheels
    spinning the other way (h = -J w_BT0: the total momentum is unchanged). kick = (t, dw)
    adds dw (body x, y) to the body rate at time t against the wheels, likewise (an
    internal impulse, e.g. a wheel glitch). Returns a dict with time, error angle and rate
    norm (samples x cases), max |T| per case, inertial momentum, controller time, and with
    record=True the q_BT, w_BT_B and T histories."""
    q_BT0 = np.atleast_2d(np.asarray(q_BT0, float))
    n = len(q_BT0)
    J = np.asarray(J, float)
    Jinv = np.linalg.inv(J)
    w_T = np.broadcast_to(np.asarray(w_TI_T, float), (n, 3))
    q = q_BT0.copy()  # q_TI(0) = identity, so q_BI(0) = q_BT(0)
    w = rotate(q, w_T) if rest == "target" else np.zeros((n, 3))
    h = np.zeros((n, 3))
    if w_BT0 is not None:
        dw = np.broadcast_to(np.asarray(w_BT0, float), (n, 3))
        assert not dw[:, 2].any(), "no z wheel to hold a z rate"
        w, h = w + dw, h - dw @ J
    ctrls = [ta.TwoAxisController(J, tmax, DT, **ctrl_kw) for _ in range(n)]
    steps = int(round(t_end / DT))
    out = {"t": np.arange(steps + 1) * DT, "angle": np.empty((steps + 1, n)),
           "rate": np.empty((steps + 1, n)), "tmax": np.zeros(n), "ctrls": ctrls,
           "H_I": [], "call_s": 0.0}
    if record:
        out.update(q_BT=np.empty((steps + 1, n, 4)), w_BT=np.empty((steps + 1, n, 3)),
                   T=np.zeros((steps + 1, n, 2)))
    T = np.zeros((n, 3))
    for k in range(steps + 1):
        t = k * DT
        q_TI = target_quat(t, w_TI_T)
        q_BT = qmul(q, conj(q_TI)[None, :])
        w_BT = w - rotate(q_BT, w_T)
        out["angle"][k] = angle_of(q_BT)
        out["rate"][k] = np.linalg.norm(w_BT, axis=1)
        out["H_I"].append(rotate(conj(q), w @ J + h))
        if record:
            out["q_BT"][k], out["w_BT"][k] = q_BT, w_BT
        if k == steps:
            break
        qb, wb = q_BT.tolist(), w_BT.tolist()
        c0 = time.perf_counter()
        if k == 0:
            for i, c in enumerate(ctrls):
                c.reset(t, qb[i], wb[i])
        for i, c in enumerate(ctrls):
            T[i, 0], T[i, 1] = c.command(t, qb[i], wb[i])
        out["call_s"] += time.perf_counter() - c0
        np.maximum(out["tmax"], np.abs(T[:, :2]).max(axis=1), out=out["tmax"])
        if record:
            out["T"][k] = T[:, :2]
        for _ in range(substeps):
            q, w, h = rk4(q, w, h, T, DT / substeps, J, Jinv)
        if kick is not None and k + 1 == int(round(kick[0] / DT)):
            dw = np.array([kick[1][0], kick[1][1], 0.0])
            w, h = w + dw, h - dw @ J
    out["H_I"] = np.array(out["H_I"])
    ok = (out["angle"] < ATT_TOL) & (out["rate"] < RATE_TOL)
    bad = ~ok
    # settling time: just after the last sample outside the bounds (inf if the last one is)
    last_bad = np.where(bad.any(axis=0), steps - np.argmax(bad[::-1], axis=0), 0)
    out["settle"] = np.where(bad[-1], np.inf, last_bad * DT)
    return out


def assert_meets_requirement(res, t_req=T_REQ):
    worst = int(np.argmax(res["settle"]))
    assert res["settle"].max() <= t_req, (
        f"case {worst} settles at {res['settle'][worst]} s; final error "
        f"{math.degrees(res['angle'][-1, worst]):.3g} deg, {math.degrees(res['rate'][-1, worst]):.3g} deg/s")
    assert res["tmax"].max() <= TMAX * (1.0 + 1e-12)
    # the bounds hold to the end of the run (settle is after the last violation)
    assert res["angle"][-1].max() < ATT_TOL and res["rate"][-1].max() < RATE_TOL


# ---------------------------------------------------------------- the simulator is right
def test_simulator_conserves_inertial_momentum():
    """No external torque: J w + h, rotated to inertial axes, is constant along the run."""
    res = simulate(random_quats(20, seed=7), W_LVLH, t_end=60.0)
    H = res["H_I"]
    drift = np.abs(H - H[0]).max()
    assert drift < 1e-12 * 1e-3, drift  # peak |h| ~ 1e-3 N.m.s during slews


def test_simulator_matches_solve_ivp():
    """The RK4 run reproduces a DOP853 integration (rtol 1e-12) of the same equations with
    the recorded zero-order-hold torques, to 1e-7 rad over 40 s of Table 1 case 1."""
    q0 = euler_quats([TABLE1["case1"]])
    res = simulate(q0, W_LVLH, t_end=40.0, record=True)
    J = J_GOLIAT
    Jinv = np.linalg.inv(J)

    def f(_, x, T):
        q, w, h = x[:4], x[4:7], x[7:]
        Tb = np.array([T[0], T[1], 0.0])
        wdot = Jinv @ (Tb - np.cross(w, J @ w + h))
        return np.concatenate([rot.qdot(tuple(q), tuple(w)), wdot, -Tb])

    x = np.concatenate([q0[0], rotate(q0[0], np.array(W_LVLH)), np.zeros(3)])
    for k in range(len(res["t"]) - 1):
        sol = solve_ivp(f, (0.0, DT), x, method="DOP853", rtol=1e-12, atol=1e-14, args=(res["T"][k, 0],))
        x = sol.y[:, -1]
    q_BT = qmul(x[:4], conj(target_quat(40.0, W_LVLH)))
    err = angle_of(qmul(q_BT, conj(res["q_BT"][-1, 0])))
    assert err < 1e-7, err


# ---------------------------------------------------------------- planner pieces
@pytest.mark.parametrize("angle", [1e-5, 0.01, 0.3, 1.0, math.pi, -2.5])
@pytest.mark.parametrize("rate_max", [math.inf, 0.05])
def test_slew_profile_is_exact_and_within_limits(angle, rate_max):
    a_max = 0.8 * TMAX / 1.651e-3
    n_acc, n_coast, a = ta.slew_profile(angle, a_max, rate_max, DT)
    # rest to rest in whole periods: the angle is covered exactly, a and the peak rate in bounds
    assert a * n_acc * (n_acc + n_coast) * DT ** 2 == pytest.approx(angle, rel=1e-14)
    assert abs(a) <= a_max * (1 + 1e-12) and abs(a) * n_acc * DT <= rate_max * (1 + 1e-12)
    if n_coast == 0 and n_acc > 1:  # one period less would need more than a_max
        assert abs(angle) / ((n_acc - 1) * DT) ** 2 > a_max


def test_slew_time_budget():
    """Seed 000: 'a full 360 deg rotation in around 40 s'. Bang-bang over pi about x at
    the full limit takes 2 sqrt(pi J / T) = 13.2 s; the profiles use 0.8 of it."""
    c = ta.TwoAxisController(J_GOLIAT, TMAX, DT)
    assert 2 * math.sqrt(math.pi * 1.651e-3 / TMAX) == pytest.approx(13.15, abs=0.01)
    t_pi = c._slew_time(0, math.pi)
    assert 2 * math.sqrt(math.pi * 1.651e-3 / (0.8 * TMAX)) <= t_pi < 14.8 + DT
    assert 2 * c._slew_time(0, math.pi) < 30.0  # a full turn, as a two-slew of pi each


def _residual(q, seq):
    return rot.rotation_angle(ta._apply(seq, tuple(q)))


@pytest.mark.parametrize("q", list(random_quats(200, seed=11)))
def test_decomposition_reaches_target_exactly(q, monkeypatch):
    """The planned slews, applied exactly, leave < 1e-9 rad (Euler plans) or < psi^3 (the
    z loop, whose two closing slews are exact to first order in their ~psi^1.5 / 2
    angles); the plan never takes longer than three slews of pi (time budget). Slews
    under _MIN_SLEW are kept here (they are dropped in flight: < 3e-6 rad in all)."""
    monkeypatch.setattr(ta, "_MIN_SLEW", 0.0)
    c = ta.TwoAxisController(J_GOLIAT, TMAX, DT)
    seq = c.decompose(tuple(q))
    assert _residual(q, seq) < (1e-9 if len(seq) <= 3 else rot.rotation_angle(tuple(q)) ** 3)
    assert sum(c._slew_time(ax, an) for ax, an in seq) <= 3 * c._slew_time(0, math.pi)


@pytest.mark.parametrize("euler_deg", [(a, b, g) for b in (0.0, 1e-4, 180.0, 180.0 - 1e-4)
                                       for a, g in [(0, 0), (40, -40), (179.9, 60), (-90, 90)]])
def test_decomposition_at_euler_singularities(euler_deg):
    """At and 1.7e-6 rad from beta = 0 or pi: rotation.euler_from_dcm puts the whole
    x rotation into one angle within ~1e-6 rad of the singularity (inexact there by up to
    ~1.4e-6 rad), so the plan leaves < 3e-6 rad, cleared by the fine PD."""
    q = tuple(euler_quats([euler_deg])[0])
    c = ta.TwoAxisController(J_GOLIAT, TMAX, DT)
    seq = c.decompose(q)
    assert _residual(q, seq) < 3e-6
    assert sum(c._slew_time(ax, an) for ax, an in seq) <= 3 * c._slew_time(0, math.pi)


@pytest.mark.parametrize("psi_deg", [0.05, 0.3, 2.0, 8.0, -4.0])
def test_small_z_error_uses_the_commutator_loop(psi_deg):
    """A z error no actuated axis can reach directly: x s, y r, x -s, y -r with |s| ~
    sqrt(|psi|), far quicker than the two ~90 deg x slews of the Euler decomposition."""
    c = ta.TwoAxisController(J_GOLIAT, TMAX, DT)
    q = rot.quat_from_axis_angle((0.0, 0.0, 1.0), math.radians(psi_deg))
    seq = c.decompose(q)
    assert [ax for ax, _ in seq[:4]] == [0, 1, 0, 1]
    assert abs(seq[0][1]) == pytest.approx(math.sqrt(math.radians(abs(psi_deg))), rel=0.05)
    assert _residual(q, seq) < math.radians(abs(psi_deg)) ** 3 + 1e-9
    euler = min(sum(c._slew_time(ax, -a) for ax, a in zip((0, 1, 0), rot.euler_from_quat(121, q)[::-1])),
                sum(c._slew_time(ax, -a) for ax, a in zip((1, 0, 1), rot.euler_from_quat(212, q)[::-1])))
    assert sum(c._slew_time(ax, an) for ax, an in seq) < euler


def test_fine_pointing_laws():
    kp, kd, tm = (2e-3, 3e-3), (4e-3, 5e-3), (1e-4, 1e-4)
    q = rot.quat_from_axis_angle(rot.unit((1.0, -2.0, 0.5)), 1e-3)
    w = (1e-4, 2e-4, -3e-4)
    tx, ty = ta.fine_pointing_xy(q, w, kp, kd, tm)
    d = rot.scale(2.0, q[:3])
    assert (tx, ty) == pytest.approx((-kp[0] * d[0] - kd[0] * w[0], -kp[1] * d[1] - kd[1] * w[1]), rel=1e-14)
    # -q is the same attitude; large errors clip per axis
    assert ta.fine_pointing_xy(tuple(-x for x in q), w, kp, kd, tm) == pytest.approx((tx, ty), rel=1e-14)
    assert ta.fine_pointing_xy(rot.quat_from_axis_angle((1, 1, 0), 1.0), (0, 0, 0), kp, kd, tm) == (-1e-4, -1e-4)
    assert ta.fine_pointing_z(q, w, 5.0, 7.0) == pytest.approx(-5.0 * d[2] - 7.0 * w[2], rel=1e-14)


def test_magnetic_z_leak_is_the_x_y_torque_of_the_dipole():
    B = (2.1e-5, -3.3e-5, 1.7e-5)
    u_z = 3e-6
    b2 = rot.dot(B, B)
    m = rot.scale(1.0 / b2, rot.cross(B, (0.0, 0.0, u_z)))
    torque = rot.cross(m, B)
    assert ta.magnetic_z_leak_xy(u_z, B) == pytest.approx(torque[:2], rel=1e-12, abs=1e-22)
    assert torque[2] == pytest.approx(u_z * (1.0 - B[2] ** 2 / b2), rel=1e-12)


@pytest.mark.parametrize("kw,name", [
    ({"J_B": ((1.0, 0.1, 0.0), (0.1, 1.0, 0.0), (0.0, 0.0, 1.0))}, "J_B"),
    ({"J_B": ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0))}, "J_B"),
    ({"torque_max_xy": 0.0}, "torque_max_xy"),
    ({"torque_max_xy": (1e-4, 1e-4, 1e-4)}, "torque_max_xy"),
    ({"dt": 0.0}, "dt"), ({"accel_fraction": 1.0}, "accel_fraction"),
    ({"bandwidth": 6.0}, "bandwidth"), ({"damping": 0.1}, "damping"),
    ({"rate_max": -1.0}, "rate_max"), ({"abort_deg": 120.0}, "abort_deg")])
def test_bad_parameters_are_named(kw, name):
    args = {"J_B": J_GOLIAT, "torque_max_xy": TMAX, "dt": DT} | kw
    with pytest.raises(ParameterError) as e:
        ta.TwoAxisController(args.pop("J_B"), args.pop("torque_max_xy"), **args)
    assert e.value.name == name and "valid range" in str(e.value)


def test_cost_per_call():
    """Per-call cost in plain floats (target < 20 us): median of the tracking call during
    a slew and of the settled fine-pointing call."""
    q = tuple(euler_quats([TABLE1["case1"]])[0])
    c = ta.TwoAxisController(J_GOLIAT, TMAX, DT)
    c.reset(0.0, q, (0.0, 0.0, 0.0))
    assert c.phase == ta.SLEW

    def median_us(f, n=5000):
        ts = []
        for _ in range(n):
            t0 = time.perf_counter()
            f()
            ts.append(time.perf_counter() - t0)
        return 1e6 * float(np.median(ts))

    slew = median_us(lambda: c.command(1.0, q, (0.01, 0.0, 0.0)))
    c._enter_fine(0.0)
    fine = median_us(lambda: c.command(10.0, (0.0, 0.0, 1e-5, 1.0), (0.0, 0.0, 0.0)))
    assert c.phase == ta.FINE
    assert slew < 20.0 and fine < 20.0, (slew, fine)


# ---------------------------------------------------------------- the controller meets the requirement
@pytest.mark.parametrize("w_target", [(0.0, 0.0, 0.0), W_LVLH], ids=["inertial_target", "lvlh_orbit_rate"])
def test_table1_cases(w_target):
    res = simulate(euler_quats(TABLE1.values()), w_target)
    assert_meets_requirement(res, t_req=40.0)  # seed 000 took 100 s
    assert all(c.plans == 1 for c in res["ctrls"])  # no correction manoeuvre needed


def test_euler_singularities():
    """beta = 0 and beta = pi, where the x-y-x angles are not unique and the seed's
    inverse dynamics (eq. 10 divides by sin beta) fails; also 1e-6 rad either side."""
    cases = [(a, b + d, g) for b in (0.0, 180.0) for a, g in [(0, 0), (179, -60), (-135, 135), (90, 90)]
             for d in (0.0, 1e-6 / DEG, -1e-6 / DEG)]
    assert_meets_requirement(simulate(euler_quats(cases), W_LVLH))


def test_pure_z_errors():
    """Rotations about the unactuated axis, from 0.1 deg (commutator loop) to 180 deg."""
    q = [rot.quat_from_axis_angle((0.0, 0.0, 1.0), math.radians(a)) for a in (0.1, 0.6, 3.0, 10.0, 45.0, 120.0, 180.0)]
    assert_meets_requirement(simulate(q, W_LVLH))


def test_random_attitudes_1000():
    """The full sweep: 1000 attitudes uniform on SO(3), target at the LVLH orbit rate.
    (About 6 s: the rigid body is vectorised across cases, so it runs by default.)"""
    res = simulate(random_quats(1000, seed=2025), W_LVLH)
    assert_meets_requirement(res)
    assert res["settle"].max() < 40.0 and np.degrees(res["angle"][-1]).max() < 0.1


def test_random_attitudes_at_inertial_rest_with_rotating_target():
    """Start at rest inertially (zero total momentum) while the target turns at orbit
    rate: the body z rate relative to the target is then -w_TI.z_B during the slews, which
    no slew plans for; the settled error check replans and corrects it."""
    res = simulate(random_quats(200, seed=5), W_LVLH, rest="inertial")
    assert_meets_requirement(res, t_req=60.0)


def test_initial_rates_are_damped_first():
    """Body tumbling at up to 3 deg/s on x and y against counter-spinning wheels."""
    rng = np.random.default_rng(3)
    w0 = np.zeros((50, 3))
    w0[:, :2] = rng.uniform(-0.05, 0.05, (50, 2))
    res = simulate(random_quats(50, seed=9), W_LVLH, w_BT0=w0)
    assert_meets_requirement(res, t_req=50.0)


def test_internal_kick_aborts_and_replans():
    """A 17 deg/s internal rate kick in mid-slew (momentum conserved): the tracking error
    passes abort_deg, the controller damps, replans and still meets the requirement."""
    res = simulate(random_quats(50, seed=10), W_LVLH, kick=(8.0, (0.3, -0.2)))
    assert_meets_requirement(res, t_req=60.0)
    assert all(c.plans >= 2 for c in res["ctrls"])


def test_conasat_after_z_wheel_failure():
    """CONASAT inertia and wheel torque (seed 001), wheels on x and y only, 100 attitudes:
    J/T is 6x Goliat's, so slews are 2.5x slower; the error reaches the bounds within
    150 s and the torque stays within 0.625e-3 N.m."""
    J = np.diag([0.0547, 0.0519, 0.0574])
    res = simulate(random_quats(100, seed=12), (0.0, -2.0 * math.pi / 5800.0, 0.0), t_end=160.0, J=J, tmax=0.625e-3)
    inside = (res["angle"] < ATT_TOL) & (res["rate"] < RATE_TOL)
    assert inside.any(axis=0).all()
    assert res["t"][np.argmax(inside, axis=0)].max() <= 150.0
    assert res["tmax"].max() <= 0.625e-3 * (1 + 1e-12)


def test_conasat_magnetic_z_assist_removes_a_yaw_error():
    """Fine pointing after a z-wheel failure: wheels hold x and y (fine_pointing_xy), the
    magnetorquers make the z torque of fine_pointing_z with m = B x u / |B|^2 (clipped to
    0.07 A.m2 per axis, the wheels cancelling the dipole's x-y torque). A 10 deg yaw error,
    neutral without the magnetorquers, is removed in 1500 s; B turns at twice the orbit
    rate on a 60 deg cone about the inertial z axis (a stand-in for a dipole field)."""
    J = np.diag([0.0547, 0.0519, 0.0574])
    Jinv = np.linalg.inv(J)
    wn, zeta = 2.0, 0.9
    kp, kd = (J[0, 0] * wn ** 2, J[1, 1] * wn ** 2), (2 * zeta * wn * J[0, 0], 2 * zeta * wn * J[1, 1])
    kpz, kdz = J[2, 2] * 0.01 ** 2, 2.0 * 0.01 * J[2, 2]
    n2 = 2.0 * 2.0 * math.pi / 5800.0
    q = np.array([rot.quat_from_axis_angle((0.0, 0.0, 1.0), math.radians(10.0))] * 2)
    w, h = np.zeros((2, 3)), np.zeros((2, 3))
    err = []
    for k in range(15000):
        t = k * DT
        B_I = 3e-5 * np.array([math.sin(math.pi / 3) * math.cos(n2 * t), math.sin(math.pi / 3) * math.sin(n2 * t),
                               math.cos(math.pi / 3)])
        T, Tm = np.zeros((2, 3)), np.zeros((2, 3))
        for i, assist in enumerate((True, False)):
            qi, wi = tuple(q[i]), tuple(w[i])
            T[i, :2] = ta.fine_pointing_xy(qi, wi, kp, kd, (0.625e-3, 0.625e-3))
            if assist:
                B = rot.rotate(qi, tuple(B_I))
                m = rot.scale(1.0 / rot.dot(B, B), rot.cross(B, (0.0, 0.0, ta.fine_pointing_z(qi, wi, kpz, kdz))))
                m = rot.scale(min(1.0, 0.07 / max(abs(x) for x in m)), m)
                Tm[i] = rot.cross(m, B)
                T[i, :2] -= Tm[i, :2]
        q, w, h = rk4(q, w, h, T, DT, J, Jinv, Tm)
        err.append(angle_of(q))
    err = np.degrees(np.array(err))
    assert err[10000:, 0].max() < 0.5  # assisted: removed after ~1000 s
    assert err[:, 1].min() > 9.9  # without the z assist the yaw error stays (neutral axis)


def test_magnetic_assist_dipole_z_first_dumping_normal_to_z():
    """magnetic_assist_dipole: the torque m x B is exactly the z demand projected normal to B
    plus the dumping demand projected on v = b x e_z (so dumping leaves z alone), both while
    within the limits; saturated, z keeps its direction and dumping gets what is left."""
    rng = np.random.default_rng(7)
    lim = (0.07, 0.07, 0.07)
    for _ in range(200):
        B = tuple(rng.uniform(-4e-5, 4e-5, 3))
        b = rot.unit(B)
        u_z, d = rng.uniform(-3e-7, 3e-7), tuple(rng.uniform(-3e-7, 3e-7, 2))
        m = ta.magnetic_assist_dipole(u_z, d, B, (1e9,) * 3)         # unlimited
        T = rot.cross(m, B)
        v = rot.unit((b[1], -b[0], 0.0))
        d_v = d[0] * v[0] + d[1] * v[1]
        expect = tuple(u_z * ((0.0, 0.0, 1.0)[i] - b[2] * b[i]) + d_v * v[i] for i in range(3))
        assert T == pytest.approx(expect, rel=1e-9, abs=1e-20)
        assert T[2] == pytest.approx(u_z * (1.0 - b[2] ** 2), rel=1e-9, abs=1e-20)
        ml = ta.magnetic_assist_dipole(u_z, d, B, lim)
        assert max(abs(x) for x in ml) <= 0.07 * (1 + 1e-12)
    # saturated z: direction kept, dumping squeezed out on the saturated axis
    B = (1e-5, 2e-5, 3e-5)
    mz = ta.magnetic_assist_dipole(1e-5, (0.0, 0.0), B, lim)
    m = ta.magnetic_assist_dipole(1e-5, (1e-5, -1e-5), B, lim)
    assert max(abs(x) for x in mz) == pytest.approx(0.07)
    assert rot.cross(m, B)[2] == pytest.approx(rot.cross(mz, B)[2], rel=1e-12)
    assert max(abs(x) for x in m) <= 0.07 * (1 + 1e-12)
    assert ta.magnetic_assist_dipole(1e-6, (1e-6, 1e-6), (0.0, 0.0, 0.0), lim) == (0.0, 0.0, 0.0)
