"""The MEKF's consider terms (mekf.c, Schmidt 1966): the magnetometer-bias estimate's error p enters
each measurement as z = de + G p + v, and the filter carries cov(x, p) without estimating p; the
field model's error c, a Gauss-Markov process, enters a field direction as G_c c.

Checked against independent references:
- one update against the augmented-state covariance in Joseph form with the gain [K; 0] (numpy):
  the filter's blocks and its correction must be exactly that filter's;
- a Monte Carlo of a body at rest with a constant p per draw: with the terms the attitude's NEES
  averages 3 (consistent) and without them it does not; TWOSTEP's shrinking covariance (the
  carry-over X Po^-1 Pn) keeps it consistent; and the part of the error fsw_mekf_converged
  judges (A - Xa Pp^-1 Xa^T) is consistent with the error less S p;
- the field model's error c = c_s + c_n: a vector update and a propagation against the augmented
  18-state covariance (de, db, p, c_s, c_n, r_n), c_s's transition phi = 1 / (1 + dt / tau)
  (mekf.c's exp(-dt / tau) to second order), c_n's the bilinear transform of the damped
  oscillator, itself checked against the matrix exponential and for the stationary covariance it
  keeps; Monte Carlos of a body at rest whose field direction carries a Gauss-Markov error c_s,
  or a narrowband one c_n: consistent with the terms, and not with the same error taken as white
  noise of its variance.
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, c_double, c_int

import numpy as np
import pytest

from support.adcs_fsw import D, Mekf, darr, fn, qmul

init = fn("fsw_mekf_init", None, POINTER(Mekf), D, D, c_double, c_double, c_double, c_double, c_double)
propagate = fn("fsw_mekf_propagate", None, POINTER(Mekf), D, c_double)
update = fn("fsw_mekf_update", None, POINTER(Mekf), D)
update_consider = fn("fsw_mekf_update_consider", None, POINTER(Mekf), D, D)
consider = fn("fsw_mekf_consider", None, POINTER(Mekf), D)
field_error = fn("fsw_mekf_field_error", None, POINTER(Mekf), c_double, c_double, c_double, c_double, c_double)
update_vector = fn("fsw_mekf_update_vector", c_int, POINTER(Mekf), D, D, D, D, D, c_double)
converged = fn("fsw_mekf_converged", ctypes.c_int, POINTER(Mekf), c_double)


def _blocks(f):
    return {k: np.array(getattr(f, k)[:]).reshape(3, 3) for k, _ in _BLOCKS}


# the reduced blocks against the augmented covariance of (de, db, p, c_s, c_n, r_n): rows, columns
_BLOCKS = (("A", (0, 0)), ("B", (0, 3)), ("D", (3, 3)), ("Xa", (0, 6)), ("Xb", (3, 6)), ("Pp", (6, 6)),
           ("Xsa", (0, 9)), ("Xsb", (3, 9)), ("Xna", (0, 12)), ("Xnb", (3, 12)), ("Xra", (0, 15)), ("Xrb", (3, 15)))
VAR_S, TAU_S = (5e-9) ** 2, 3000.0                       # the field model's error, the defaults
VAR_N, W_N, ZETA_N = (30e-9) ** 2, 2.0 * np.pi / 640.0, 0.31


def _oscillator(w, zeta):
    """F of c_n'' + 2 zeta w c_n' + w^2 c_n = noise (state (c_n, r_n)) and its stationary covariance
    for a unit displacement variance"""
    return np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]]), np.diag([1.0, w * w])


def _bilinear(F, dt):
    return np.linalg.solve(np.eye(2) - 0.5 * dt * F, np.eye(2) + 0.5 * dt * F)


def _cross(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _dcm(q):
    e, n = np.asarray(q[:3]), q[3]
    return (n * n - e @ e) * np.eye(3) + 2.0 * np.outer(e, e) - 2.0 * n * _cross(e)


def _filter_with(rng):
    """A filter with a full, correlated 18x18 covariance of (de, db, p, c_s, c_n, r_n) set into its
    blocks; the parameters stationary and independent of one another."""
    f = Mekf()
    init(ctypes.byref(f), darr([0.1, -0.2, 0.3, 0.9]), darr([1e-5, 0.0, -2e-5]), 1e-4, 1e-9, 1e-10, 0.0, 1e-5)
    consider(ctypes.byref(f), darr(np.eye(3) * 1e-14))
    field_error(ctypes.byref(f), VAR_S, TAU_S, VAR_N, W_N, ZETA_N)
    s = np.diag([1e-2] * 3 + [1e-4] * 3 + [3e-7] * 3 + [np.sqrt(VAR_S)] * 3 + [np.sqrt(VAR_N)] * 3
                + [W_N * np.sqrt(VAR_N)] * 3)
    P = s @ (_spd(rng, 18, 1.0) / 18.0) @ s
    P[6:, 6:] = _parameters_covariance(P[6:9, 6:9])
    for name, (i, j) in _BLOCKS:
        _set(f, name, P[i:i + 3, j:j + 3])
    return f, P


def _parameters_covariance(Pp):
    """cov(p, c_s, c_n, r_n): Pp, then the stationary field-error parts, independent"""
    _, Pu = _oscillator(W_N, ZETA_N)
    out = np.zeros((12, 12))
    out[:3, :3], out[3:6, 3:6] = Pp, VAR_S * np.eye(3)
    out[6:, 6:] = np.kron(VAR_N * Pu, np.eye(3))
    return out


def _check_blocks(f, P):
    got = _blocks(f)
    for name, (i, j) in _BLOCKS:
        ref = P[i:i + 3, j:j + 3]
        np.testing.assert_allclose(got[name], ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max(), err_msg=name)


def _set(f, name, m):
    getattr(f, name)[:] = list(np.asarray(m, float).ravel())


def _spd(rng, n, scale):
    a = rng.normal(size=(n, n))
    return scale * (a @ a.T + n * np.eye(n))


def _q_of(de):
    """The unit quaternion (de, 1) normalised (scalar last)."""
    q = np.append(de, 1.0)
    return q / np.linalg.norm(q)


def test_update_is_the_schmidt_filter_in_joseph_form():
    rng = np.random.default_rng(7)
    f = Mekf()
    init(ctypes.byref(f), darr([0.1, -0.2, 0.3, 0.9]), darr([1e-5, 0.0, -2e-5]), 1e-4, 1e-9, 1e-10, 0.0, 1e-5)
    # a full, correlated 9x9 covariance of (de, db, p): quaternion units, rad/s, T
    s = np.diag([1e-2] * 3 + [1e-4] * 3 + [3e-7] * 3)
    P9 = s @ (_spd(rng, 9, 1.0) / 9.0) @ s
    _set(f, "A", P9[:3, :3]); _set(f, "B", P9[:3, 3:6]); _set(f, "D", P9[3:6, 3:6])
    _set(f, "Xa", P9[:3, 6:]); _set(f, "Xb", P9[3:6, 6:]); _set(f, "Pp", P9[6:, 6:])
    f.consider = 1
    R = np.diag([2e-5, 3e-5, 1e-5])
    _set(f, "R", R)
    G = rng.normal(size=(3, 3)) * 2e3   # quaternion components per T
    q0, b0 = np.array(f.q[:]), np.array(f.b[:])
    dq = _q_of([3e-3, -1e-3, 2e-3])
    update_consider(ctypes.byref(f), darr(qmul(dq, q0)), darr(G))
    z = dq[:3]   # the residual: the vector part of q~ (x) q-^-1
    # reference: x = (de, db), measurement z = [I 0 G] (x, p) + v, gain [K; 0]
    H = np.hstack([np.eye(3), np.zeros((3, 3)), G])
    S = H @ P9 @ H.T + R
    K = np.vstack([(P9 @ H.T)[:6] @ np.linalg.inv(S), np.zeros((3, 3))])
    IKH = np.eye(9) - K @ H
    P9n = IKH @ P9 @ IKH.T + K @ R @ K.T
    got = _blocks(f)
    for name, ref in (("A", P9n[:3, :3]), ("B", P9n[:3, 3:6]), ("D", P9n[3:6, 3:6]), ("Xa", P9n[:3, 6:]),
                      ("Xb", P9n[3:6, 6:]), ("Pp", P9[6:, 6:])):
        np.testing.assert_allclose(got[name], ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max(), err_msg=name)
    dx = K[:6] @ z
    dq = qmul(np.array(f.q[:]), np.array([-q0[0], -q0[1], -q0[2], q0[3]]))
    np.testing.assert_allclose(np.array(dq[:3]) / dq[3], dx[:3], rtol=1e-9)
    np.testing.assert_allclose(np.array(f.b[:]) - b0, dx[3:], rtol=1e-9, atol=1e-20)


def _monte_carlo(use_consider, draws=400, steps=200, shrink_at=None, seed=3):
    """A body at rest, q_BI = identity, gyro reading zero (no bias): every 0.1 s a measured q whose
    error is G p + v, p ~ N(0, Pp) constant over the run (re-expressed as TWOSTEP's next error when
    Pp shrinks at step shrink_at). Returns the final NEES of the attitude, and that of the error less
    S p against A - Xa Pp^-1 Xa^T, per draw."""
    rng = np.random.default_rng(seed)
    Po = np.diag([200e-9, 300e-9, 150e-9]) ** 2
    Pn = Po / 16.0
    G = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.6, -0.8, 0.0]]) / (2.0 * 30e-6)   # about z only
    r = 1e-6
    nees, nees_n = [], []
    for _ in range(draws):
        f = Mekf()
        init(ctypes.byref(f), darr([0.0, 0.0, 0.0, 1.0]), darr([0.0, 0.0, 0.0]), 1e-4, 1e-14, 1e-14, 0.0, r)
        if use_consider:
            consider(ctypes.byref(f), darr(Po))
        p = rng.multivariate_normal(np.zeros(3), Po)
        de0 = rng.normal(scale=1e-2, size=3)   # the initial error, P0 = 1e-4
        f.q[:] = list(_q_of(-de0)[[0, 1, 2, 3]])
        for k in range(steps):
            if k == shrink_at:
                M = Pn @ np.linalg.inv(Po)
                p = M @ p + rng.multivariate_normal(np.zeros(3), Pn - M @ Po @ M.T)
                if use_consider:
                    consider(ctypes.byref(f), darr(Pn))
            propagate(ctypes.byref(f), darr([0.0, 0.0, 0.0]), 0.1)
            q_meas = _q_of(G @ p + rng.normal(scale=np.sqrt(r), size=3))
            (update_consider(ctypes.byref(f), darr(q_meas), darr(G)) if use_consider
             else update(ctypes.byref(f), darr(q_meas)))
        q = np.array(f.q[:])
        e = -q[:3] / q[3]            # de of the truth (identity) relative to the estimate
        b = _blocks(f)
        nees.append(e @ np.linalg.solve(b["A"], e))
        if use_consider:
            Pp = b["Pp"]
            S = b["Xa"] @ np.linalg.inv(Pp)
            en = e - S @ p
            An = b["A"] - b["Xa"] @ np.linalg.inv(Pp) @ b["Xa"].T
            nees_n.append(en @ np.linalg.solve(An, en))
    return np.array(nees), np.array(nees_n)


@pytest.mark.parametrize("shrink_at", [None, 100])
def test_consider_terms_make_the_attitude_covariance_consistent(shrink_at):
    nees, nees_n = _monte_carlo(True, shrink_at=shrink_at)
    # 400 draws of a chi-square with 3 dof: mean 3, standard error sqrt(6 / 400) = 0.12
    assert 3.0 - 0.45 < nees.mean() < 3.0 + 0.45        # measured 3.12 (no shrink), 3.06 (shrink)
    assert 3.0 - 0.45 < nees_n.mean() < 3.0 + 0.45      # measured 3.15, 3.05
    plain, _ = _monte_carlo(False)
    assert plain.mean() > 30.0                          # measured 4341: the bias's error unmodelled


def test_converged_judges_the_filters_own_part():
    """All of the attitude's uncertainty from p (at 1 deg), none of its own: converged at 2 deg 3-sigma,
    where the whole covariance is not."""
    f = Mekf()
    init(ctypes.byref(f), darr([0.0, 0.0, 0.0, 1.0]), darr([0.0, 0.0, 0.0]), 1e-12, 1e-14, 1e-14, 0.0, 1e-6)
    Pp = np.eye(3) * (100e-9) ** 2
    G = np.eye(3) * (np.radians(1.0) / 2.0) / 100e-9     # 100 nT -> 1 deg
    Xa = G @ Pp
    A = 1e-12 * np.eye(3) + Xa @ np.linalg.inv(Pp) @ Xa.T
    _set(f, "A", A); _set(f, "Xa", Xa); _set(f, "Pp", Pp)
    f.consider = 1
    assert converged(ctypes.byref(f), 2.0)
    f.consider = 0
    assert not converged(ctypes.byref(f), 2.0)


def test_field_error_update_is_the_schmidt_filter_in_joseph_form():
    """A field direction update z = H de + G p + G_c (c_s + c_n) + v (H = [2 [b x], 0]) against the
    augmented 18-state filter in Joseph form with the gain [K; 0]; a sun update (no p, no c) moves
    the cross-covariances too."""
    rng = np.random.default_rng(8)
    f, P = _filter_with(rng)
    r_I = np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])
    C = _dcm(np.array(f.q[:]))
    bh = C @ r_I
    b_meas = bh + np.array([2e-3, -1e-3, 1.5e-3])
    B = 30e-6
    G = (np.eye(3) - np.outer(bh, bh)) / B
    Gc = G @ C
    R = np.eye(3) * (100e-9 / B) ** 2
    Z = np.zeros((3, 3))
    for g, gc, h_p, h_c in ((G, Gc, G, Gc), (None, None, Z, Z)):
        bh = _dcm(np.array(f.q[:])) @ r_I
        update_vector(ctypes.byref(f), darr(r_I), darr(b_meas), darr(R), None if g is None else darr(g),
                      None if gc is None else darr(gc), 0.0)
        H = np.hstack([2.0 * _cross(bh), Z, h_p, h_c, h_c, Z])
        S = H @ P @ H.T + R
        K = np.vstack([(P @ H.T)[:6] @ np.linalg.inv(S), np.zeros((12, 3))])
        IKH = np.eye(18) - K @ H
        P = IKH @ P @ IKH.T + K @ R @ K.T
        _check_blocks(f, P)


def test_narrowband_transition_is_the_oscillator_to_third_order_and_keeps_it_stationary():
    """The bilinear transform (mekf.c's narrowband_transition, seen through the propagation below)
    against exp(F dt), and the stationary covariance Pu it keeps: Pu - Phi Pu Phi^T is the
    continuous process noise through the transform, a covariance (positive semi-definite)."""
    from scipy.linalg import expm
    F, Pu = _oscillator(W_N, ZETA_N)
    u = np.diag([1.0, W_N])   # the state (c_n, r_n / w_n): entries of one unit
    for dt in (0.1, 1.0, 10.0):
        Phi = _bilinear(F, dt)
        err = np.abs(np.linalg.solve(u, (Phi - expm(F * dt)) @ u)).max()
        assert err < (W_N * dt) ** 3 / 6.0, dt
        # the continuous noise density on the rate, 4 zeta w^3 per unit variance, through the transform
        M = np.linalg.inv(np.eye(2) - 0.5 * dt * F)
        Qd = dt * M @ np.diag([0.0, 4.0 * ZETA_N * W_N ** 3]) @ M.T
        np.testing.assert_allclose(Pu - Phi @ Pu @ Phi.T, Qd, rtol=1e-6, atol=1e-9 * np.abs(Qd).max())


def test_field_error_propagates_as_its_gauss_markov_processes():
    """Over dt: x- = Phi x + noise, c_s- = phi c_s + w with phi = 1 / (1 + dt / tau), (c_n, r_n)- =
    Phi_n (c_n, r_n) + w: the blocks against Phi_aug P Phi_aug^T + Q_aug (the filter's Qd on
    (de, db), the parameters' stationary covariance kept)."""
    rng = np.random.default_rng(9)
    dt = 0.1
    f, P = _filter_with(rng)
    w = np.array([1e-3, -2e-3, 1.5e-3])
    propagate(ctypes.byref(f), darr(w + np.array(f.b[:])), dt)
    th = np.linalg.norm(w) * dt
    W = _cross(w)
    lam = np.eye(3) - np.sin(th) / np.linalg.norm(w) * W + (1 - np.cos(th)) / np.linalg.norm(w) ** 2 * W @ W
    kst = -0.5 * (dt * np.eye(3) - (1 - np.cos(th)) / np.linalg.norm(w) ** 2 * W
                  + (th - np.sin(th)) / np.linalg.norm(w) ** 3 * W @ W)
    Phi = np.eye(18)
    Phi[:3, :3], Phi[:3, 3:6] = lam, kst
    Phi[9:12, 9:12] /= 1.0 + dt / TAU_S
    Phi[12:, 12:] = np.kron(_bilinear(_oscillator(W_N, ZETA_N)[0], dt), np.eye(3))
    Pn = Phi @ P @ Phi.T
    Pn[6:, 6:] = _parameters_covariance(P[6:9, 6:9])
    Pn[:3, :3] += 1e-10 * dt * np.eye(3)   # the filter's Qd: Q_q dt on A here, Q_b = 0
    _check_blocks(f, Pn)


def _field_monte_carlo(model, draws=200, steps=1200, dt=0.1, seed=5):
    """A body at rest, q_BI = identity, gyro reading zero: every cycle a field direction (30 uT along
    a fixed inertial axis) whose error is G_c c + v, v white (100 nT), c (30 nT per axis) a
    first-order Gauss-Markov process of 150 s or the narrowband oscillator of the defaults (drawn
    with the exact transition exp(F dt)); the sun direction, normal to it, to 1 deg. Returns the
    final attitude NEES per draw. The filter's model of c: `model`
    "slow" or "narrowband" (as drawn), "white" or "white-narrowband" (the slow or the narrowband
    error drawn, taken as white noise of its variance)."""
    from scipy.linalg import expm
    rng = np.random.default_rng(seed)
    sc, sm, tau, B = 30e-9, 100e-9, 150.0, 30e-6
    drawn = "slow" if model in ("slow", "white") else "narrowband"
    model = "white" if model == "white-narrowband" else model
    F, Pu = _oscillator(W_N, ZETA_N)
    Phi_n = expm(F * dt)
    L = np.linalg.cholesky(sc ** 2 * (Pu - Phi_n @ Pu @ Phi_n.T))
    phi = np.exp(-dt / tau)
    b_I, s_I = np.array([0.0, 0.6, 0.8]), np.array([1.0, 0.0, 0.0])
    G = (np.eye(3) - np.outer(b_I, b_I)) / B
    var_b = (sm ** 2 + (sc ** 2 if model == "white" else 0.0)) / B ** 2
    Rs = np.eye(3) * np.radians(1.0) ** 2
    terms = {"slow": (sc ** 2, tau, 0.0, 0.0, 0.0), "narrowband": (0.0, 0.0, sc ** 2, W_N, ZETA_N)}.get(model)
    nees = []
    for _ in range(draws):
        f = Mekf()
        init(ctypes.byref(f), darr([0.0, 0.0, 0.0, 1.0]), darr([0.0, 0.0, 0.0]), 1e-4, 1e-16, 1e-14, 0.0, 1e-6)
        if terms:
            field_error(ctypes.byref(f), *terms)
        de0 = rng.normal(scale=1e-2, size=3)
        f.q[:] = list(_q_of(-de0))
        u = rng.normal(size=(2, 3)) * np.sqrt(np.diag(Pu))[:, None] * sc   # (c_n, r_n) per axis, stationary
        c = rng.normal(scale=sc, size=3)
        for _ in range(steps):
            propagate(ctypes.byref(f), darr([0.0, 0.0, 0.0]), dt)
            if drawn == "slow":
                c = phi * c + rng.normal(scale=sc * np.sqrt(1.0 - phi * phi), size=3)
            else:
                u = Phi_n @ u + L @ rng.normal(size=(2, 3))
                c = u[0]
            b = b_I + G @ (c + rng.normal(scale=sm, size=3))
            update_vector(ctypes.byref(f), darr(b_I), darr(b / np.linalg.norm(b)), darr(var_b * np.eye(3)),
                          None, darr(G) if terms else None, 0.0)
            s = s_I + rng.normal(scale=np.radians(1.0), size=3)
            update_vector(ctypes.byref(f), darr(s_I), darr(s / np.linalg.norm(s)), darr(Rs), None, None, 0.0)
        q = np.array(f.q[:])
        e = -q[:3] / q[3]
        nees.append(e @ np.linalg.solve(np.array(f.A[:]).reshape(3, 3), e))
    return np.array(nees)


def test_field_error_terms_make_the_attitude_covariance_consistent():
    nees = _field_monte_carlo("slow")
    # 200 draws of a chi-square with 3 dof: mean 3, standard error sqrt(6 / 200) = 0.17
    assert 3.0 - 0.5 < nees.mean() < 3.0 + 0.5          # measured 3.10
    white = _field_monte_carlo("white")
    assert white.mean() > 2.0 * nees.mean()   # measured 145: the correlated error averaged away as if white
    print(f"field model error: NEES {nees.mean():.2f} with the terms, {white.mean():.2f} as white noise")


def test_narrowband_terms_make_the_attitude_covariance_consistent():
    """Over two periods of the oscillator (1280 s at 0.5 s), 100 draws: mean 3, standard error 0.24"""
    nees = _field_monte_carlo("narrowband", draws=100, steps=2560, dt=0.5)
    print(f"narrowband field model error: NEES {nees.mean():.2f} with its terms")
    assert 3.0 - 0.75 < nees.mean() < 3.0 + 0.75
    white = _field_monte_carlo("white-narrowband", draws=100, steps=2560, dt=0.5)
    assert white.mean() > 2.0 * nees.mean()
