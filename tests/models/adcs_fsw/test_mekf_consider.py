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
- the field model's error: a vector update and a propagation against the augmented 12-state
  covariance (de, db, p, c), c's transition phi = 1 / (1 + dt / tau) (mekf.c's exp(-dt / tau) to
  second order); a Monte Carlo of a body at rest
  whose field direction carries a Gauss-Markov error c: consistent with the terms, and not with the
  same error taken as white noise of its variance.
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
field_error = fn("fsw_mekf_field_error", None, POINTER(Mekf), c_double, c_double)
update_vector = fn("fsw_mekf_update_vector", c_int, POINTER(Mekf), D, D, D, D, D, c_double)
converged = fn("fsw_mekf_converged", ctypes.c_int, POINTER(Mekf), c_double)


def _blocks(f):
    return {k: np.array(getattr(f, k)[:]).reshape(3, 3) for k in ("A", "B", "D", "Xa", "Xb", "Pp", "Xca", "Xcb")}


def _cross(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _dcm(q):
    e, n = np.asarray(q[:3]), q[3]
    return (n * n - e @ e) * np.eye(3) + 2.0 * np.outer(e, e) - 2.0 * n * _cross(e)


def _filter_with(rng, var_c, tau):
    """A filter with a full, correlated 12x12 covariance of (de, db, p, c) set into its blocks."""
    f = Mekf()
    init(ctypes.byref(f), darr([0.1, -0.2, 0.3, 0.9]), darr([1e-5, 0.0, -2e-5]), 1e-4, 1e-9, 1e-10, 0.0, 1e-5)
    consider(ctypes.byref(f), darr(np.eye(3) * 1e-14))
    field_error(ctypes.byref(f), var_c, tau)
    s = np.diag([1e-2] * 3 + [1e-4] * 3 + [3e-7] * 3 + [np.sqrt(var_c)] * 3)
    P = s @ (_spd(rng, 12, 1.0) / 12.0) @ s
    P[9:, 9:] = var_c * np.eye(3)          # c stationary, isotropic
    P[6:9, 9:] = P[9:, 6:9] = 0.0          # p and c independent
    _set(f, "A", P[:3, :3]); _set(f, "B", P[:3, 3:6]); _set(f, "D", P[3:6, 3:6])
    _set(f, "Xa", P[:3, 6:9]); _set(f, "Xb", P[3:6, 6:9]); _set(f, "Pp", P[6:9, 6:9])
    _set(f, "Xca", P[:3, 9:]); _set(f, "Xcb", P[3:6, 9:])
    return f, P


def _check_blocks(f, P):
    got = _blocks(f)
    for name, ref in (("A", P[:3, :3]), ("B", P[:3, 3:6]), ("D", P[3:6, 3:6]), ("Xa", P[:3, 6:9]),
                      ("Xb", P[3:6, 6:9]), ("Xca", P[:3, 9:]), ("Xcb", P[3:6, 9:])):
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
    """A field direction update z = H de + G p + G_c c + v (H = [2 [b x], 0]) against the augmented
    12-state filter in Joseph form with the gain [K; 0; 0]."""
    rng = np.random.default_rng(8)
    var_c, tau = (30e-9) ** 2, 150.0
    f, P = _filter_with(rng, var_c, tau)
    r_I = np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])
    C = _dcm(np.array(f.q[:]))
    bh = C @ r_I
    b_meas = bh + np.array([2e-3, -1e-3, 1.5e-3])
    B = 30e-6
    G = (np.eye(3) - np.outer(bh, bh)) / B
    Gc = G @ C
    R = np.eye(3) * (100e-9 / B) ** 2
    update_vector(ctypes.byref(f), darr(r_I), darr(b_meas), darr(R), darr(G), darr(Gc), 0.0)
    H = np.hstack([2.0 * _cross(bh), np.zeros((3, 3)), G, Gc])
    S = H @ P @ H.T + R
    K = np.vstack([(P @ H.T)[:6] @ np.linalg.inv(S), np.zeros((6, 3))])
    IKH = np.eye(12) - K @ H
    _check_blocks(f, IKH @ P @ IKH.T + K @ R @ K.T)


def test_field_error_propagates_as_a_gauss_markov_process():
    """Over dt: x- = Phi x + noise, c- = phi c + w with phi = 1 / (1 + dt / tau): the blocks
    against Phi_aug P Phi_aug^T + Q_aug (the filter's Qd on (de, db), c's stationary variance kept)."""
    rng = np.random.default_rng(9)
    var_c, tau, dt = (30e-9) ** 2, 150.0, 0.1
    f, P = _filter_with(rng, var_c, tau)
    w = np.array([1e-3, -2e-3, 1.5e-3])
    propagate(ctypes.byref(f), darr(w + np.array(f.b[:])), dt)
    th = np.linalg.norm(w) * dt
    W = _cross(w)
    lam = np.eye(3) - np.sin(th) / np.linalg.norm(w) * W + (1 - np.cos(th)) / np.linalg.norm(w) ** 2 * W @ W
    kst = -0.5 * (dt * np.eye(3) - (1 - np.cos(th)) / np.linalg.norm(w) ** 2 * W
                  + (th - np.sin(th)) / np.linalg.norm(w) ** 3 * W @ W)
    Phi = np.eye(12)
    Phi[:3, :3], Phi[:3, 3:6] = lam, kst
    Phi[9:, 9:] /= 1.0 + dt / tau
    Pn = Phi @ P @ Phi.T
    Pn[9:, 9:] = var_c * np.eye(3)
    got = _blocks(f)
    for name, ref in (("Xa", Pn[:3, 6:9]), ("Xb", Pn[3:6, 6:9]), ("Xca", Pn[:3, 9:]), ("Xcb", Pn[3:6, 9:])):
        np.testing.assert_allclose(got[name], ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max(), err_msg=name)
    # A and B also gain the filter's Qd (Q_q dt on A here, Q_b = 0)
    np.testing.assert_allclose(got["A"], Pn[:3, :3] + 1e-10 * dt * np.eye(3), rtol=1e-9,
                               atol=1e-12 * np.abs(Pn[:3, :3]).max())


def _field_monte_carlo(with_terms, draws=200, steps=1200, dt=0.1, seed=5):
    """A body at rest, q_BI = identity, gyro reading zero: every cycle a field direction (30 uT along
    a fixed inertial axis) whose error is G_c c + v, c a Gauss-Markov process (30 nT per axis,
    150 s), v white (100 nT); the sun direction, normal to it, to 1 deg. Returns the final attitude
    NEES per draw; without the terms the filter takes c as white noise of its variance."""
    rng = np.random.default_rng(seed)
    sc, sm, tau, B = 30e-9, 100e-9, 150.0, 30e-6
    phi = np.exp(-dt / tau)
    b_I, s_I = np.array([0.0, 0.6, 0.8]), np.array([1.0, 0.0, 0.0])
    G = (np.eye(3) - np.outer(b_I, b_I)) / B
    var_b = (sm ** 2 + (0.0 if with_terms else sc ** 2)) / B ** 2
    Rs = np.eye(3) * np.radians(1.0) ** 2
    nees = []
    for _ in range(draws):
        f = Mekf()
        init(ctypes.byref(f), darr([0.0, 0.0, 0.0, 1.0]), darr([0.0, 0.0, 0.0]), 1e-4, 1e-16, 1e-14, 0.0, 1e-6)
        if with_terms:
            field_error(ctypes.byref(f), sc ** 2, tau)
        de0 = rng.normal(scale=1e-2, size=3)
        f.q[:] = list(_q_of(-de0))
        c = rng.normal(scale=sc, size=3)
        for _ in range(steps):
            propagate(ctypes.byref(f), darr([0.0, 0.0, 0.0]), dt)
            c = phi * c + rng.normal(scale=sc * np.sqrt(1.0 - phi * phi), size=3)
            b = b_I + G @ (c + rng.normal(scale=sm, size=3))
            update_vector(ctypes.byref(f), darr(b_I), darr(b / np.linalg.norm(b)), darr(var_b * np.eye(3)),
                          None, darr(G) if with_terms else None, 0.0)
            s = s_I + rng.normal(scale=np.radians(1.0), size=3)
            update_vector(ctypes.byref(f), darr(s_I), darr(s / np.linalg.norm(s)), darr(Rs), None, None, 0.0)
        q = np.array(f.q[:])
        e = -q[:3] / q[3]
        nees.append(e @ np.linalg.solve(np.array(f.A[:]).reshape(3, 3), e))
    return np.array(nees)


def test_field_error_terms_make_the_attitude_covariance_consistent():
    nees = _field_monte_carlo(True)
    # 200 draws of a chi-square with 3 dof: mean 3, standard error sqrt(6 / 200) = 0.17
    assert 3.0 - 0.5 < nees.mean() < 3.0 + 0.5          # measured 2.84
    white = _field_monte_carlo(False)
    assert white.mean() > 2.0 * nees.mean()   # measured 138: the correlated error averaged away as if white
    print(f"field model error: NEES {nees.mean():.2f} with the terms, {white.mean():.2f} as white noise")
