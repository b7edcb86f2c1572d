"""The fastest magnetic detumbling any law can achieve along the scenario's orbit and field.

Momentum: H' = tau_mag + tau_other with tau_mag = (m + m_res) x B (inertial frame), where the
commanded dipole m lies in the body-fixed box |m_i| <= m_max and m_res is the residual dipole.
"Every body rate below 1 rpm" needs |H| <= H_f = w_1 |J (1, 1, 1)| (diagonal J, w_1 = 1 rpm):
the largest momentum any rate inside the 1 rpm cube has.

1. Instantaneous best removal rate. d|H|/dt = H^.(m x B) = m.(B x H^) over the box is most
   negative for m_i = -m_max sign((B_B x H_B)_i):  d|H|/dt >= -m_max ||B_B x H^_B||_1 (plus the
   residual dipole's |m_res| |B x H^|). ||v||_1 <= sqrt(3) |v| and |B x H^| <= |B| give the
   attitude-free rate  d|H|/dt >= -rho |B(t)|,  rho = sqrt(3) m_max + |m_res|.
2. Norm bound T1: the first t with  int_0^t rho |B| dt >= |H0| - H_f.
3. Reachable-set bound T2 >= T1. The box lies inside the ball |m| <= sqrt(3) m_max, whose torque
   set D(t) = {tau perpendicular to B(t), |tau| <= rho |B(t)|} does not depend on the attitude.
   H(T) lies in H0 + int_0^T D dt, a convex set with support function
   h(d, T) = d.H0 + int_0^T rho |B| sqrt(1 - (d.b^)^2) dt  (b^ = B/|B|, inertial). The set meets
   the ball |H| <= H_f iff h(d, T) >= -H_f for every unit d; h grows with T for each d, so
   T2 = max over unit d of the first T with h(d, T) >= -H_f. It counts that a coil can never
   push along B, which T1 ignores, so the momentum along the field's mean direction is slow
   to remove. No law (with the gyro or without) can beat T2 within the magnetic model; the
   other environmental torques (gravity gradient, drag) are not in it.

4. The box optimum followed (the issue's bound): T_box, the time the instantaneous box optimum
   m_i = -m_max sign((B_B x H_B)_i) takes along the body's own motion (Euler's equation, the
   quaternion kinematics, the residual dipole's torque; continuous, perfect knowledge of B and
   H), to every body rate below 1 rpm. No law removes momentum faster at any instant, but this
   greedy choice is not proven time-optimal over the whole manoeuvre: T2 <= T_box, and the
   laws are judged against both.

B_I(t) comes from a plant run whose flight software is in STANDBY (no dipole): the orbit and the
truth field (IGRF-13) along it do not depend on any control law.
"""
from __future__ import annotations

import math

import numpy as np

from orchestration.analysis import kpi

RPM = 2.0 * math.pi / 60.0


def final_momentum(J_diag, rate_rpm: float = 1.0) -> float:
    """The largest |J w| with every |w_i| <= rate_rpm (diagonal J): at a corner of the cube."""
    return rate_rpm * RPM * float(np.linalg.norm(J_diag))


def instantaneous_rate(B_B, H_B, m_max, m_res=(0.0, 0.0, 0.0)):
    """The most negative d|H|/dt any box dipole gives (N.m), with its dipole m_i =
    -m_max sign((B x H)_i); the residual dipole's own torque is added. Arrays (..., 3)."""
    B_B, H_B = np.asarray(B_B, float), np.asarray(H_B, float)
    h = H_B / np.linalg.norm(H_B, axis=-1, keepdims=True)
    c = np.cross(B_B, h)
    m = -np.asarray(m_max) * np.sign(c)
    return np.sum((m + np.asarray(m_res)) * c, axis=-1), m


def _cumulative(t, y):
    """int_0^t y dt by the trapezoidal rule, along the last axis."""
    d = 0.5 * (y[..., 1:] + y[..., :-1]) * np.diff(t)
    return np.concatenate([np.zeros(y.shape[:-1] + (1,)), np.cumsum(d, axis=-1)], axis=-1)


def _first_crossing(t, f, level):
    """First t with f(t) >= level (f nondecreasing, linear in between); inf if never."""
    k = np.argmax(f >= level, axis=-1)
    ok = f[..., -1] >= level
    k0 = np.maximum(k - 1, 0)
    f0, f1 = np.take_along_axis(f, k0[..., None], -1)[..., 0], np.take_along_axis(f, k[..., None], -1)[..., 0]
    frac = np.where(f1 > f0, (level - f0) / np.where(f1 > f0, f1 - f0, 1.0), 0.0)
    tt = np.where(k == 0, t[0], t[k0] + np.clip(frac, 0.0, 1.0) * (t[k] - t[k0]))
    return np.where(ok, tt, np.inf)


def _sphere(n: int) -> np.ndarray:
    """n nearly uniform unit vectors (Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    a = math.pi * (1.0 + math.sqrt(5.0)) * i
    return np.column_stack([r * np.cos(a), r * np.sin(a), z])


def detumble_bound(t, B_I, H0_I, H_f: float, rho: float, directions: int = 4000) -> dict:
    """T1 and T2 (s) of the module docstring for the field B_I (N, 3) at times t, the initial
    inertial momentum H0_I, the final momentum H_f and rho = sqrt(3) m_max + |m_res|."""
    t, B_I, H0 = np.asarray(t, float), np.asarray(B_I, float), np.asarray(H0_I, float)
    nb = np.linalg.norm(B_I, axis=1)
    b = B_I / nb[:, None]
    need = float(np.linalg.norm(H0)) - H_f
    T1 = float(_first_crossing(t, _cumulative(t, rho * nb), need)) if need > 0 else 0.0

    def T_of(d):
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
        perp = np.sqrt(np.clip(1.0 - (d @ b.T) ** 2, 0.0, 1.0))
        return _first_crossing(t, d @ H0[:, None] + _cumulative(t, rho * nb * perp), -H_f)

    D = _sphere(directions)
    T = T_of(D)
    best = D[int(np.argmax(T))]
    # refine the worst direction locally (T_d is continuous in d): a shrinking random search
    rng = np.random.default_rng(0)
    step, T_best = 0.05, float(T.max())
    for _ in range(12):
        cand = best + step * rng.standard_normal((64, 3))
        Tc = T_of(cand)
        k = int(np.argmax(Tc))
        if Tc[k] > T_best:
            T_best, best = float(Tc[k]), cand[k] / np.linalg.norm(cand[k])
        else:
            step *= 0.5
    return {"T1_s": T1, "T2_s": T_best, "d_worst": best.tolist(), "dH_needed_Nms": need,
            "H0_Nms": float(np.linalg.norm(H0)), "H_f_Nms": H_f}


def _qdot(q, w):
    """Scalar-last quaternion rate for the body rate w (body axes), q and w of shape (n, 4), (n, 3)."""
    e, n = q[:, :3], q[:, 3:]
    return 0.5 * np.concatenate([n * w + np.cross(e, w), -np.sum(e * w, axis=1, keepdims=True)], axis=1)


def box_optimum_time(t, B_I, q0, w0, J, m_max: float, m_res, dt: float = 0.25, t_max: float = 8 * 3600.0):
    """T_box (s) of the module docstring for n bodies at once: q0 (n, 4) scalar-last, w0 (n, 3)
    rad/s, J (n, 3, 3), m_res (n, 3) A.m2, the inertial field B_I (N, 3) at times t (linear in
    between). RK4 of step dt, the dipole chosen afresh at every stage; inf where t_max passes
    first."""
    q, w = np.array(q0, float), np.array(w0, float)
    J = np.asarray(J, float)
    J_inv, m_res = np.linalg.inv(J), np.asarray(m_res, float)
    t, B_I = np.asarray(t, float), np.asarray(B_I, float)

    def field(tt):
        return np.array([np.interp(tt, t, B_I[:, k]) for k in range(3)])

    def rates(q, w, b_I):
        B_B = np.einsum("nij,j->ni", kpi.dcm(q), b_I)
        H = np.einsum("nij,nj->ni", J, w)
        m = -m_max * np.sign(np.cross(B_B, H)) + m_res
        return _qdot(q, w), np.einsum("nij,nj->ni", J_inv, np.cross(m, B_B) - np.cross(w, H))

    done = np.full(len(q), np.inf)
    tk = 0.0
    while tk < min(t_max, t[-1] - dt):
        low = np.isinf(done) & (np.max(np.abs(w), axis=1) < RPM)
        done[low] = tk
        if not np.isinf(done).any():
            break
        b0, b1, b2 = field(tk), field(tk + 0.5 * dt), field(tk + dt)
        k1 = rates(q, w, b0)
        k2 = rates(q + 0.5 * dt * k1[0], w + 0.5 * dt * k1[1], b1)
        k3 = rates(q + 0.5 * dt * k2[0], w + 0.5 * dt * k2[1], b1)
        k4 = rates(q + dt * k3[0], w + dt * k3[1], b2)
        q = q + dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        w = w + dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        tk += dt
    return done


def _standby(overrides: dict, stop: float, record: float):
    """The plant's truth with the flight software in STANDBY (zero commands)."""
    from orchestration.api import run_scenario
    from orchestration.campaign.montecarlo import apply_event_overrides
    from orchestration.scenario.definition import load_scenario
    sc, fmu = apply_event_overrides(load_scenario("conasat-acquisition"), overrides)
    sc.record_interval = record
    r = run_scenario(sc, stop_time=stop, overrides={**fmu, "adcs_fsw.mode_request": 0, "adcs_fsw.mode_initial": 0},
                     out_dir=None, plots=False, engine="inprocess")
    return r.signals


def field_along_orbit(stop: float = 6 * 3600.0, record: float = 10.0):
    """(t, B_I) of the scenario's truth field (T, inertial) along its orbit."""
    s = _standby({}, stop, record)
    C = kpi.dcm(kpi.vec(s, "plant.q_BI"))
    return np.asarray(s["time"], float), np.einsum("nji,nj->ni", C, kpi.vec(s, "plant.B_B"))


def campaign_bounds(runs: int, m_max: float = 0.07, field=None) -> list[dict]:
    """T1, T2 and T_box for each of the first `runs` draws of the acquisition campaign: its
    initial attitude, rate, truth inertia and residual dipole (read from the plant at t = 0)."""
    from orchestration.campaign.montecarlo import overrides_for
    t, B_I = field if field is not None else field_along_orbit()
    out, starts = [], []
    for k in range(runs):
        ov = overrides_for("conasat-acquisition", k)
        s = _standby(ov, 0.2, 0.1)
        J = np.asarray(ov.get("plant.J_B"), float).reshape(3, 3)
        m_res = np.asarray(ov["plant.m_residual_B"], float)
        q0, w0 = kpi.vec(s, "plant.q_BI")[0], kpi.vec(s, "plant.w_BI_B")[0]
        H0_I = kpi.dcm(q0).T @ (J @ w0)
        r = detumble_bound(t, B_I, H0_I, final_momentum(np.diag(J)), math.sqrt(3.0) * m_max + float(np.linalg.norm(m_res)))
        out.append({"run": k, **r})
        starts.append((q0, w0, J, m_res))
    q0, w0, J, m_res = (np.array(x) for x in zip(*starts))
    for r, T in zip(out, box_optimum_time(t, B_I, q0, w0, J, m_max, m_res)):
        r["T_box_s"] = float(T)
    return out
