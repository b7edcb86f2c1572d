"""The MEKF consistency measure of the validation (orchestration/validation/nominal.py: nees)
against errors drawn from a known covariance: chi-square with 3 degrees of freedom."""
from __future__ import annotations

import numpy as np
from scipy.stats import chi2

from orchestration.validation import nominal

P = np.array([[4.0, 1.0, -0.5], [1.0, 2.0, 0.3], [-0.5, 0.3, 1.0]]) * 1e-5   # rad2, off-diagonal


def _quat(e):
    """Scalar-last quaternion of the rotation vectors e (n, 3)."""
    a = np.linalg.norm(e, axis=1, keepdims=True)
    return np.hstack([np.sin(a / 2.0) * e / a, np.cos(a / 2.0)])


def _signals(e, q_true, t):
    q_est = nominal.kpi.qmul(_quat(e), q_true)      # so that q_est q_true^-1 is the error
    cols = {"time": t}
    for k in range(4):
        cols[f"plant.q_BI[{k + 1}]"], cols[f"adcs_fsw.q_BI_est[{k + 1}]"] = q_true[:, k], q_est[:, k]
    for k in range(3):
        cols[f"adcs_fsw.P_att_diag[{k + 1}]"] = np.full(len(t), P[k, k])
        cols[f"adcs_fsw.P_att_offdiag[{k + 1}]"] = np.full(len(t), P[[(0, 1), (0, 2), (1, 2)][k]])
    sig = np.zeros(len(t), dtype=[(n, float) for n in cols])
    for n, v in cols.items():
        sig[n] = v
    return sig


def test_nees_of_errors_drawn_from_the_covariance_is_chi_square_3():
    rng = np.random.default_rng(11)
    n = 20000
    q_true = rng.standard_normal((n, 4))
    q_true /= np.linalg.norm(q_true, axis=1, keepdims=True)
    e = rng.multivariate_normal(np.zeros(3), P, size=n)
    x = nominal.nees(_signals(e, q_true, np.linspace(0.0, 20000.0, n)), after=300.0)
    t = np.linspace(0.0, 20000.0, n)
    assert np.isnan(x[t < 300.0]).all()
    x = x[t >= 300.0]
    # the mean of ~19700 chi-square(3) samples: 3 +- 0.017 (1 sigma); the band's share 95 % +- 0.16 %
    assert abs(x.mean() - 3.0) < 0.06
    inside = np.mean((x >= nominal.NEES_BAND[0]) & (x <= nominal.NEES_BAND[1]))
    assert abs(inside - 0.95) < 0.006
    assert nominal.NEES_BAND == (round(chi2.ppf(0.025, 3), 4), round(chi2.ppf(0.975, 3), 4))


def test_nees_of_one_error_is_its_quadratic_form():
    e = np.array([[0.004, -0.002, 0.001]])
    x = nominal.nees(_signals(e, np.array([[0.0, 0.0, 0.0, 1.0]]), np.array([400.0])))
    assert np.isclose(x[0], float(e[0] @ np.linalg.inv(P) @ e[0]), rtol=1e-6)
