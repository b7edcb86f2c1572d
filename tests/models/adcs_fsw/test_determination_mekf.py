"""Attitude and gyro-bias filter (fmus/adcs_fsw/mekf.c) against (1) a literal numpy
implementation of seed 001 eqs. 10-20 (7-state quaternion, S(q), Xi(q), quadrature for the
integrals), (2) Monte Carlo consistency (NEES) on a simulated truth, (3) seed 001's bias
convergence figure, (4) eclipse behaviour."""
import math

import numpy as np
import pytest
from scipy.stats import chi2

from support.adcs_fsw import MekfFilter as Mekf
from support.adcs_fsw import qconj, qmul, qpositive, unit

DT = 0.1
DEG_H = math.pi / 180.0 / 3600.0
RPM = 2.0 * math.pi / 60.0
SIGMA_GYRO = 5.0 * DEG_H              # seed 001: white noise 5 deg/h per sample, 10 Hz
BIAS_SEED = (50.0 * DEG_H,) * 3       # seed 001: (50, 50, 50) deg/h
W0 = (0.6 * RPM, 0.3 * RPM, 0.9 * RPM)  # seed 001 nominal-run initial rate
W_ORB = 2.0 * math.pi / 5800.0


# ---------------------------------------------------------------- literal seed equations
def _xi(q):
    """Xi(q), eq. 16 with the standard last row (-e1, -e2, -e3)."""
    e1, e2, e3, n = q
    return np.array([[n, -e3, e2], [e3, n, -e1], [-e2, e1, n], [-e1, -e2, -e3]])


def _xi_as_printed(q):
    e1, e2, e3, n = q
    return np.array([[n, -e3, e2], [e3, n, -e1], [-e2, e1, n], [e1, -e2, -e3]])


def _omega(w):
    """Omega(w) = [[-[w x], w], [-w^T, 0]], eq. 5."""
    wx, wy, wz = w
    return np.array([[0, wz, -wy, wx], [-wz, 0, wx, wy], [wy, -wx, 0, wz], [-wx, -wy, -wz, 0]])


def _phi_q(w, t):
    """Eq. 11."""
    wn = np.linalg.norm(w)
    return math.cos(wn * t / 2) * np.eye(4) + math.sin(wn * t / 2) / wn * _omega(w)


def _s(q):
    s = np.zeros((7, 6))
    s[:4, :3] = _xi(q)
    s[4:, 3:] = np.eye(3)
    return s


class _SeedFilter:
    """Eqs. 10-20 as printed (with the corrected Xi), additive update, 4x4 R."""

    GL = np.polynomial.legendre.leggauss(12)

    def __init__(self, q0, b0, p0q, p0b, qq, qb, r):
        self.q, self.b = np.array(q0, float), np.array(b0, float)
        self.P = _s(self.q).T @ np.diag([p0q] * 4 + [p0b] * 3) @ _s(self.q)  # eq. 14
        self.Q = np.diag([qq] * 4 + [qb] * 3)
        self.R = r * np.eye(4)

    def _nodes(self, dt):
        x, w = self.GL
        return 0.5 * dt * (x + 1.0), 0.5 * dt * w

    def _phi_tilde(self, q, w, dt):
        """Eq. 18 with Lambda of eq. 19 and K* = -1/2 int Lambda by quadrature."""
        lam = lambda t: _xi(_phi_q(w, t) @ q).T @ _phi_q(w, t) @ _xi(q)
        tau, wt = self._nodes(dt)
        f = np.eye(6)
        f[:3, :3] = lam(dt)
        f[:3, 3:] = -0.5 * sum(wi * lam(ti) for ti, wi in zip(tau, wt))
        return f

    def propagate(self, w_meas, dt):
        w = np.array(w_meas) - self.b
        tau, wt = self._nodes(dt)
        qd = np.zeros((6, 6))
        for ti, wi in zip(tau, wt):  # eq. 17's integral: noise entering at ti
            qt = _phi_q(w, ti) @ self.q
            f = self._phi_tilde(qt, w, dt - ti)
            qd += wi * f @ (_s(qt).T @ self.Q @ _s(qt)) @ f.T  # eq. 15
        f = self._phi_tilde(self.q, w, dt)
        self.P = f @ self.P @ f.T + qd
        self.q = _phi_q(w, dt) @ self.q  # eq. 10

    def update(self, q_meas):
        qm = np.array(q_meas) * (1.0 if np.dot(q_meas, self.q) >= 0.0 else -1.0)
        h = np.zeros((4, 6))
        h[:, :3] = _xi(self.q)  # H~ = H S
        k = self.P @ h.T @ np.linalg.inv(h @ self.P @ h.T + self.R)  # eq. 20
        x = np.concatenate([self.q, self.b]) + _s(self.q) @ k @ (qm - self.q)  # eq. 12
        self.q, self.b = x[:4] / np.linalg.norm(x[:4]), x[4:]
        self.P = (np.eye(6) - k @ h) @ self.P


def test_xi_as_printed_is_not_an_isometry_and_the_standard_form_is():
    q = unit((0.3, -0.5, 0.2, 0.7))
    assert np.abs(_xi(q).T @ np.array(q)).max() < 1e-15
    assert np.abs(_xi(q).T @ _xi(q) - np.eye(3)).max() < 1e-15
    assert np.abs(_xi_as_printed(q).T @ np.array(q)).max() > 0.1
    # Xi(q) a = (a, 0) (x) q: the reduced state is the body-frame error quaternion's vector part
    a = (0.01, -0.02, 0.03)
    assert np.abs(_xi(q) @ a - qmul(a + (0.0,), q)).max() < 1e-16


def test_matches_the_literal_seed_equations():
    rng = np.random.default_rng(51)
    q0 = tuple(unit(rng.normal(size=4)))
    args = (q0, (0.001, -0.002, 0.0005), 0.0025, 0.001, 1e-4, 1e-10, 1e-4)
    f, ref = Mekf(*args), _SeedFilter(*args)
    for k in range(60):
        w = tuple(rng.normal(size=3) * 0.2)
        f.propagate(w, DT)
        ref.propagate(w, DT)
        if k % 3 == 0:
            qm = tuple(unit(np.array(f.q) + rng.normal(size=4) * 0.03))
            qm = qm if k % 2 else tuple(-x for x in qm)  # both signs of the measurement
            f.update(qm)
            ref.update(qm)
    assert np.abs(np.array(f.q) - ref.q).max() < 1e-11
    assert np.abs(np.array(f.bias) - ref.b).max() < 1e-11
    p = np.array(f.P_reduced)
    scale = np.sqrt(np.outer(np.diag(ref.P), np.diag(ref.P)))
    assert np.abs((p - ref.P) / scale).max() < 1e-9
    assert np.abs(p - p.T).max() == 0.0


def test_zero_rate_and_series_branch():
    f = Mekf((0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0025, 0.001, 0.0, 0.0, 1e-4)
    f.propagate((0.0, 0.0, 0.0), DT)
    assert f.q == (0.0, 0.0, 0.0, 1.0)
    p = np.array(f.P_reduced)  # Phi~ = [[I, -dt/2 I], [0, I]]
    assert p[:3, :3] == pytest.approx(np.eye(3) * (0.0025 + 0.25 * DT * DT * 0.001), rel=1e-15)
    assert p[:3, 3:] == pytest.approx(-0.5 * DT * 0.001 * np.eye(3), rel=1e-15)
    # the (th - sin th)/|w|^3 term: series and direct formula agree at the switch th = 0.1
    covs = []
    for th in (0.1 * (1 - 1e-9), 0.1 * (1 + 1e-9)):
        g = Mekf((0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0025, 0.001, 0.0, 0.0, 1e-4)
        g.propagate((th / DT, 0.0, 0.0), DT)
        covs.append(np.array(g.P_reduced))
    assert np.abs(covs[0] - covs[1]).max() < 1e-12


# ---------------------------------------------------------------- simulated truth
def _small_q(n):
    return (n[0], n[1], n[2], math.sqrt(1.0 - n[0] * n[0] - n[1] * n[1] - n[2] * n[2]))


def _truth_rate(t):
    """Tumbling (seed's 0.6, 0.3, 0.9 rpm) decaying to pointing (orbit rate about z), tau 60 s."""
    f = math.exp(-t / 60.0)
    return (W0[0] * f, W0[1] * f, W0[2] * f + W_ORB)


def _simulate(seed, n_steps, filter_kw, bias=None, p0=None, r_meas=1e-4, qb_true=0.0,
              eclipse=(math.inf, math.inf), every=1):
    """Truth with the rate held over each 0.1 s step (the filter's model, eq. 10); gyro
    w + b + v (eq. 24); quaternion measurements dq (x) q_true with dq's vector part
    ~ N(0, r_meas I3), i.e. consistent with R = r_meas I4, half of them sign-flipped.
    bias None: drawn from N(0, p0[1]); the filter then starts from an attitude error drawn
    from N(0, p0[0]) (quaternion units), otherwise from a measurement.
    Returns rows (t, error 6-vector (de, db), P^r, b_est, b_true, |q_est|)."""
    rng = np.random.default_rng(seed)
    q = unit(rng.normal(size=4))
    if bias is None:
        b = tuple(rng.normal(size=3) * math.sqrt(p0[1]))
        q0 = qmul(_small_q(rng.normal(size=3) * math.sqrt(p0[0])), q)
    else:
        b = tuple(bias)
        q0 = qmul(_small_q(rng.normal(size=3) * math.sqrt(r_meas)), q)
    gyro_noise = (rng.normal(size=(n_steps, 3)) * SIGMA_GYRO).tolist()
    meas_noise = (rng.normal(size=(n_steps, 3)) * math.sqrt(r_meas)).tolist()
    bias_walk = (rng.normal(size=(n_steps, 3)) * math.sqrt(qb_true * DT)).tolist()
    flip = (rng.random(n_steps) < 0.5).tolist()
    f = Mekf(q0, (0.0, 0.0, 0.0), **filter_kw)
    rows = []
    for k in range(n_steps):
        w = _truth_rate(k * DT)
        v = gyro_noise[k]
        f.propagate((w[0] + b[0] + v[0], w[1] + b[1] + v[1], w[2] + b[2] + v[2]), DT)
        wn = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        s = math.sin(0.5 * wn * DT) / wn
        q = unit(qmul((s * w[0], s * w[1], s * w[2], math.cos(0.5 * wn * DT)), q))
        b = tuple(x + y for x, y in zip(b, bias_walk[k]))
        t = (k + 1) * DT
        if not eclipse[0] <= t < eclipse[1]:
            qm = qmul(_small_q(meas_noise[k]), q)
            f.update(tuple(-x for x in qm) if flip[k] else qm)
        if k % every == 0:
            dq = qpositive(qmul(q, qconj(f.q)))
            err = tuple(dq[:3]) + tuple(x - y for x, y in zip(b, f.bias))
            rows.append((t, err, f.P_reduced, f.bias, b, float(np.linalg.norm(f.q))))
    return rows


def _nees(rows_per_run, sl):
    e = np.array([[r[1] for r in rows] for rows in rows_per_run])[..., sl]
    p = np.array([[r[2] for r in rows] for rows in rows_per_run])[..., sl, sl]
    return np.einsum("rki,rkij,rkj->rk", e, np.linalg.inv(p), e)


def test_gyro_bias_converges_within_seed_figure_with_seed_tuning():
    """Seed 001: bias 90 % converged after 37 min (seed tuning, bias (50, 50, 50) deg/h, filter
    started with zero bias). Checked: from some time on every axis stays within 10 % of the true
    bias until 40 min; that time must be below 37 min for each of three noise seeds."""
    times = []
    for seed in (1, 2, 3):
        rows = _simulate(seed, 24000, {}, bias=BIAS_SEED, every=10)
        t = np.array([r[0] for r in rows])
        err = np.abs(np.array([r[3] for r in rows]) - BIAS_SEED)
        bad = np.nonzero(np.any(err > 0.1 * np.array(BIAS_SEED), axis=1))[0]
        times.append(0.0 if len(bad) == 0 else math.inf if bad[-1] == len(t) - 1 else t[bad[-1] + 1])
    assert max(times) < 37 * 60.0, times


def _consistent_tuning():
    """Filter tuned to the simulated truth: Q_q = sigma_v^2 dt / 4 (quaternion units)."""
    p0 = (0.0025, (50.0 * DEG_H) ** 2)
    qb = 1e-14
    kw = dict(P0_q=p0[0], P0_b=p0[1], Q_q=0.25 * SIGMA_GYRO ** 2 * DT, Q_b=qb, R=1e-4)
    return p0, qb, kw


def test_nees_is_consistent_with_chi_square():
    """40 Monte Carlo runs, 150 s, filter tuned to the truth and started from errors drawn from
    P0. For the full 6-state NEES and for its attitude and bias 3-state parts, after t = 10 s:
    the run- and time-averaged NEES per degree of freedom lies in [0.8, 1.2], and the run-average
    NEES lies inside its two-sided 95 % chi-square interval at >= 80 % of the sampled times
    (the NEES of one run is correlated in time, so this fraction scatters more than binomially)."""
    p0, qb, kw = _consistent_tuning()
    n_runs = 40
    runs = [_simulate(100 + i, 1500, kw, p0=p0, qb_true=qb, every=5) for i in range(n_runs)]
    t = np.array([r[0] for r in runs[0]])
    after = t > 10.0
    for sl, dof in ((slice(0, 6), 6), (slice(0, 3), 3), (slice(3, 6), 3)):
        mean = _nees(runs, sl).mean(axis=0)[after]
        lo, hi = chi2.ppf([0.025, 0.975], dof * n_runs) / n_runs
        assert 0.8 < mean.mean() / dof < 1.2, (sl, mean.mean())
        assert np.mean((mean >= lo) & (mean <= hi)) >= 0.8, (sl, np.mean((mean >= lo) & (mean <= hi)))


def test_eclipse_propagates_without_updates():
    """Seed tuning; 600 s in sunlight, then a 2130 s eclipse (the seed's duration) without
    measurement updates, then sunlight again."""
    t_in, t_out = 600.0, 600.0 + 2130.0
    rows = _simulate(7, 30000, {}, bias=BIAS_SEED, eclipse=(t_in, t_out))
    t = np.array([r[0] for r in rows])
    p_att = np.array([[4.0 * r[2][i][i] for i in range(3)] for r in rows])
    p_b = np.array([[r[2][3 + i][3 + i] for i in range(3)] for r in rows])
    b_est = np.array([r[3] for r in rows])
    ecl = (t >= t_in) & (t < t_out)
    i_in, i_out = np.argmax(ecl), len(t) - np.argmax(ecl[::-1])  # first eclipse, first sunlit after
    # covariance grows at every step: attitude by at least 4 Q_q dt, bias by exactly Q_b dt
    d_att = np.diff(p_att[i_in - 1:i_out], axis=0)
    assert np.all(d_att >= 4e-4 * DT * (1 - 1e-9))
    assert np.abs(np.diff(p_b[i_in - 1:i_out], axis=0) - 1e-10 * DT).max() < 1e-20
    # the bias estimate is frozen and the attitude keeps being propagated with it
    assert np.abs(b_est[i_in:i_out] - b_est[i_in - 1]).max() == 0.0
    # error bound: error at entry + |bias error| x time + 5 sigma of the gyro's angle random walk
    err = 2.0 * np.linalg.norm(np.array([r[1][:3] for r in rows]), axis=1)
    tau = t[i_in:i_out] - t[i_in - 1]
    bound = err[i_in - 1] + np.linalg.norm(b_est[i_in - 1] - BIAS_SEED) * tau \
        + 5.0 * SIGMA_GYRO * np.sqrt(DT * tau)
    assert np.all(err[i_in:i_out] <= bound)
    err_deg = np.degrees(err)
    assert np.all(err_deg[i_in:i_out] < 3.0 * np.degrees(np.sqrt(p_att[i_in:i_out].max(axis=1))))
    # after the eclipse the first updates bring the uncertainty back to its sunlit level
    assert p_att[i_out + 100].max() < 1.1 * p_att[i_in - 1].max()
    assert max(abs(r[5] - 1.0) for r in rows) < 1e-12


def test_covariance_outputs_and_convergence_flag():
    f = Mekf()
    assert f.P_att_diag() == pytest.approx((0.01,) * 3)  # 4 x 0.0025: 0.1 rad 1-sigma
    assert f.P_bias_diag() == pytest.approx((0.001,) * 3)
    assert not f.converged(2.0) and f.converged(3.0 * 5.8)
    for _ in range(300):
        f.propagate((0.0, 0.0, 0.0), DT)
        f.update((0.0, 0.0, 0.0, 1.0))
    sigma3_deg = 3.0 * math.degrees(math.sqrt(max(f.P_att_diag())))
    assert f.converged(sigma3_deg * 1.0001) and not f.converged(sigma3_deg * 0.9999)
    f.propagate((0.01, 0.02, 0.03), DT)
    assert f.w == pytest.approx(tuple(x - y for x, y in zip((0.01, 0.02, 0.03), f.bias)), abs=1e-18)
