"""The magnetometer-bias estimate (fmus/adcs_fsw/mag_cal.c, TWOSTEP) on a synthetic field with a
known bias, and the sun vector's covariance of the spec tuning (sun_sensing.c) against Monte Carlo
samples of the very function it describes (fsw_sun_vector)."""
import ctypes
import math
from ctypes import POINTER, c_double, c_int, c_int64

import numpy as np
import pytest

from support import clib

NT = 1e-9
CUBE = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


class MagCal(ctypes.Structure):
    """state.h's FswMagCal"""
    _fields_ = [("sw", c_double), ("sy", c_double), ("sB", c_double * 3), ("syB", c_double * 3),
                ("sBB", c_double * 9), ("var_m", c_double), ("var_e", c_double), ("info0", c_double),
                ("b", c_double * 3), ("P", c_double * 9), ("n", c_int64)]


def _fn(name, restype, *argtypes):
    return clib.fn(clib.model("AdcsFsw"), name, restype, *argtypes)


def _arr(x):
    x = np.ascontiguousarray(x, float).ravel()
    return (c_double * len(x))(*x)


def _rot(axis, angle):
    """Frame rotation (v_new = R v) by angle about the unit axis."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) - math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def _field_samples(rng, n, bias, sigma):
    """A tilted-dipole-like field along a circular orbit (|H| ~ 17 to 45 uT) seen by a body
    tumbling at 0.02 rad/s about (1, 2, 3): measured B = C H + b + noise (body axes)."""
    t = np.arange(n) * 0.1
    nu = 2 * math.pi * t / 6000.0
    H = 30e-6 * np.stack([np.cos(nu), np.sin(nu), 1.2 * np.sin(0.6 * np.sin(nu)) + 0.5], axis=1)
    a = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    th = 0.02 * t[:, None]
    # Rodrigues, frame rotation: C v = v cos - (a x v) sin + a (a.v) (1 - cos)
    B = H * np.cos(th) - np.cross(a, H) * np.sin(th) + np.outer(H @ a, a) * (1 - np.cos(th))
    return B + bias + sigma * rng.normal(size=(n, 3)), np.linalg.norm(H, axis=1)


def _estimate(B, H_norm, sigma_m, sigma_c=0.0, sigma_0=1e-5):
    cal = MagCal()
    _fn("fsw_magcal_init", None, POINTER(MagCal), c_double, c_double, c_double)(
        ctypes.byref(cal), sigma_m, sigma_c, sigma_0)
    add = _fn("fsw_magcal_add", None, POINTER(MagCal), POINTER(c_double), c_double)
    for Bk, Hk in zip(B, H_norm):
        add(ctypes.byref(cal), _arr(Bk), float(Hk))
    assert _fn("fsw_magcal_solve", c_int, POINTER(MagCal))(ctypes.byref(cal)) == 0
    return np.array(cal.b), np.array(cal.P).reshape(3, 3)


def test_no_data_gives_the_prior():
    b, P = _estimate(np.zeros((0, 3)), np.zeros(0), 100 * NT, sigma_0=1000 * NT)
    assert np.all(b == 0.0)
    assert np.allclose(P, (1000 * NT) ** 2 * np.eye(3), rtol=1e-15)


def test_noise_free_field_gives_the_bias_exactly():
    """Without noise the cost's minimum is the bias (the prior at 1 T pulls by ~1e-17 of it);
    a bias of 20 uT, two thirds of the field, is where the centred estimate alone is far off
    and Gauss-Newton must converge."""
    rng = np.random.default_rng(1)
    for bias in (np.array([400.0, -300.0, 200.0]) * NT, np.array([12e-6, -15e-6, 5e-6])):
        B, H = _field_samples(rng, 3000, bias, 0.0)
        b, _ = _estimate(B, H, 1e-12, sigma_0=1.0)
        assert np.max(np.abs(b - bias)) < 1e-6 * NT


def test_noisy_field_converges_to_the_bias_within_its_covariance():
    """100 nT white noise (Carrara et al.'s magnetometer), 3000 samples (5 min at 10 Hz), 200
    noise draws: every component within 4.5 sigma of the bias (400, -300, 200) nT and within
    20 nT (sigma is 3 to 4 nT here), and the normalised error squared has mean 3 (dof) within
    its 95 % interval for 200 runs (chi-square 600 dof / 200: 2.67 .. 3.35), so the covariance
    F^-1 is the error's."""
    bias = np.array([400.0, -300.0, 200.0]) * NT
    nees, worst, worst_sigma = [], 0.0, 0.0
    for seed in range(200):
        rng = np.random.default_rng(5000 + seed)
        B, H = _field_samples(rng, 3000, bias, 100 * NT)
        b, P = _estimate(B, H, 100 * NT, sigma_0=1000 * NT)
        e = b - bias
        nees.append(e @ np.linalg.solve(P, e))
        worst = max(worst, np.max(np.abs(e)))
        worst_sigma = max(worst_sigma, np.max(np.abs(e) / np.sqrt(np.diag(P))))
    assert worst < 20 * NT
    assert worst_sigma < 4.5
    assert 2.67 < np.mean(nees) < 3.35


def _sample_cov(x):
    x = np.asarray(x)
    return x.T @ x / len(x)


def _ratio_eigs(P_model, P_sample):
    """Eigenvalues of P_model^-1/2 P_sample P_model^-1/2 over the subspace P_model spans (1 = exact)."""
    w, V = np.linalg.eigh(P_model)
    keep = w > 1e-12 * w.max()
    T = V[:, keep] / np.sqrt(w[keep])
    return np.linalg.eigvalsh(T.T @ P_sample @ T)


@pytest.mark.parametrize("normals", ["cube", "tilted"])
def test_sun_vector_covariance_matches_its_samples(normals):
    """Relative current noise 1 % (Carrara et al., eq. 21): the sample covariance of
    fsw_sun_vector's error over 3000 draws against fsw_sun_covariance, within 8 % per
    principal axis (the sampling error of 3000 draws is ~3 %, the first-order error ~1 %)."""
    rng = np.random.default_rng(7)
    N = CUBE if normals == "cube" else np.array([_rot([1, 2, 3], 0.3) @ n for n in CUBE])
    sun_vector = _fn("fsw_sun_vector", c_int, POINTER(c_double), POINTER(c_double), c_double, POINTER(c_double))
    cov = _fn("fsw_sun_covariance", c_int, POINTER(c_double), POINTER(c_double), c_double, c_double,
              POINTER(c_double))
    for s in (np.array([0.6, -0.5, 0.62]), np.array([0.9, 0.3, -0.1]), np.array([0.2, 0.1, 0.97])):
        s = s / np.linalg.norm(s)
        c = np.maximum(N @ s, 0.0)
        S = (c_double * 9)()
        assert cov(_arr(c), _arr(N), 0.1, 0.01, S) == 1
        S = np.array(S).reshape(3, 3)
        out, errs = (c_double * 3)(), []
        for _ in range(3000):
            assert sun_vector(_arr(c * (1 + 0.01 * rng.normal(size=6))), _arr(N), 0.1, out) == 1
            errs.append(np.array(out) - s)
        ratios = _ratio_eigs(S, _sample_cov(errs))
        assert np.all(np.abs(ratios - 1.0) < 0.08), (s, ratios)
        assert abs(S @ s).max() < 1e-15                 # normal to s


def test_sun_weights_from_the_expected_currents_leave_the_average_unbiased():
    """The filter weighs each sun sample by the inverse of its covariance. Made of the measured
    currents (I_k = c_k (1 + tau_k)), the weight shares the sample's noise and correlates with its
    error; averaged over many samples, as the MEKF does between eclipses, that is a bias of order
    sigma_tau^2, which outgrows the average's own error. Made of the currents the filter expects
    (fsw_css_expected, the cosine law at the predicted sun, here the true one), the weights are
    fixed and the average unbiased. 200 000 draws at 1 %, in the plane normal to the sun (basis U):
    z^2 = e^T (sum W) e of the weighted mean error, W = (U^T S U)^-1 (chi-square, 2 dof)."""
    rng = np.random.default_rng(11)
    sun_vector = _fn("fsw_sun_vector", c_int, POINTER(c_double), POINTER(c_double), c_double, POINTER(c_double))
    cov = _fn("fsw_sun_covariance", c_int, POINTER(c_double), POINTER(c_double), c_double, c_double,
              POINTER(c_double))
    expected = _fn("fsw_css_expected", None, POINTER(c_double), POINTER(c_double), POINTER(c_double))
    s = np.array([0.86, 0.5, -0.05]) / np.linalg.norm([0.86, 0.5, -0.05])
    U = np.linalg.svd(np.eye(3) - np.outer(s, s))[0][:, :2]
    c = (c_double * 6)()
    expected(_arr(s), _arr(CUBE), c)
    np.testing.assert_array_equal(np.array(c), np.maximum(CUBE @ s, 0.0))
    S = (c_double * 9)()

    def weight():
        return np.linalg.inv(U.T @ np.array(S).reshape(3, 3) @ U)

    cov(c, _arr(CUBE), 0.1, 0.01, S)
    W_fixed = weight()
    n, out = 200_000, (c_double * 3)()
    sums = {"measured": [np.zeros((2, 2)), np.zeros(2)], "expected": [np.zeros((2, 2)), np.zeros(2)]}
    for I in np.array(c) * (1.0 + 0.01 * rng.normal(size=(n, 6))):
        currents = _arr(I)
        sun_vector(currents, _arr(CUBE), 0.1, out)
        cov(currents, _arr(CUBE), 0.1, 0.01, S)
        e = U.T @ (np.array(out) - s)
        for name, W in (("measured", weight()), ("expected", W_fixed)):
            sums[name][0] += W
            sums[name][1] += W @ e
    z2 = {}
    for name, (Wsum, We) in sums.items():
        mean = np.linalg.solve(Wsum, We)
        z2[name] = mean @ Wsum @ mean
    print(f"weighted mean sun error, z^2 (2 dof): {z2['measured']:.1f} with the measured currents' weights, "
          f"{z2['expected']:.1f} with the expected ones'")
    assert z2["measured"] > 25.0
    assert z2["expected"] < 13.8         # chi-square 2 dof, 0.1 %
