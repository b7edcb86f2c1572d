"""Noise statistics of every sensor of the Sensors core: each error's mean and standard
deviation against its declared bias and sigma, the independence of a sensor's components, the
gyro's angle and rate random walks.

Over N >= 10^4 samples (2 x 10^4 for the nominal run) the sample mean of each error must lie
within mean +- Z sigma / sqrt(N) of the configured bias, the sample standard deviation within
the chi-square interval sigma sqrt(chi2_{A/2, 1 - A/2}(N - 1) / (N - 1)) and a correlation
within +- Z / sqrt(N), each at the false-alarm rate A = ALPHA / CHECKS (Z the two-sided normal
quantile at A): with ALPHA = 1 % and CHECKS = 98 checks in this file (Bonferroni), a correct
model fails this file by chance with probability <= 1 %, whatever the seed. At N = 2 x 10^4
that is a mean bound of 0.027 sigma, a standard-deviation bound of about +-1.9 % and a
correlation bound of 0.027: a wrong bias, sigma or unit conversion, noise shared between two
components, or correlation between samples (which widens the spread of the mean) fails it.
The seed is fixed, so the test is deterministic.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2, norm

from support.sensors import ARCSEC, DEG_H, SensorsCore

N = 10_000
ALPHA, CHECKS = 0.01, 98
A = ALPHA / CHECKS                 # false-alarm rate of one check
Z = float(norm.isf(A / 2.0))       # 3.89
PERIODS = {f"{s}_period": 0.1 for s in ("gyro", "mag", "css", "gnss", "tach", "st")}
BIAS_G = (50.0 * DEG_H,) * 3
BIAS_M = (400e-9, -300e-9, 200e-9)


def check(err, mean: float, sigma: float):
    """Two checks: the sample mean, the sample standard deviation."""
    err = np.asarray(err, dtype=float)
    n = err.size
    m, s = err.mean(), err.std(ddof=1)
    half = Z * sigma / math.sqrt(n)
    lo, hi = sigma * np.sqrt(chi2.ppf([A / 2.0, 1.0 - A / 2.0], n - 1) / (n - 1))
    assert n >= N
    assert abs(m - mean) <= half, f"mean {m!r} outside {mean!r} +- {half!r}"
    assert lo <= s <= hi, f"std {s!r} outside [{lo!r}, {hi!r}] (sigma {sigma!r})"
    return m, s


def truth(j: int) -> dict:
    """Prescribed, time-varying truth at sample j (t = 0.1 j)."""
    t = 0.1 * j
    q = Rotation.from_rotvec([0.3 * math.sin(0.01 * t), 0.2 * math.cos(0.013 * t), 0.001 * t]).as_quat()
    sgn = 1.0 if j % 2 == 0 else -1.0  # the sun alternates hemispheres: all six cells get lit
    s = np.array([1.0 + 0.3 * math.sin(0.02 * t), 1.0, 1.0 + 0.3 * math.cos(0.017 * t)])
    return {
        "w_BI_B": (0.02 * math.sin(0.05 * t), -0.01, 0.001 * t % 0.03),
        "B_B": (3e-5 * math.cos(0.001 * t), -2e-5, 1e-5 * math.sin(0.002 * t)),
        "sun_B": tuple(sgn * s / np.linalg.norm(s)),
        "illumination": 0.5 + 0.5 * math.cos(0.003 * t) ** 2,
        "r_I": (7e6 * math.cos(1e-3 * t), 7e6 * math.sin(1e-3 * t), 1e5),
        "v_I": (-7e3 * math.sin(1e-3 * t), 7e3 * math.cos(1e-3 * t), 1.0),
        "q_BI": tuple(q),
        "w_wheel": (100.0 * math.sin(0.01 * t), -50.0, 0.1 * t, 0.0),
    }


OUTS = ("gyro_w_B", "mag_B_B", "css_I", "gnss_r_I", "gnss_v_I", "tach_w_wheel", "st_q_BI")


def run(params: dict, n: int):
    """Truth and measurement arrays of n samples (one 0.1 s step each)."""
    s = SensorsCore({**PERIODS, "st_on": True, **params}, inputs=truth(0))
    tru = {k: [] for k in truth(0)}
    meas = {k: [] for k in OUTS}
    for j in range(n):
        u = truth(j)
        s.put(**u)
        s.step(0.1)
        for k, v in u.items():
            tru[k].append(v)
        for k, v in s.read(*OUTS).items():
            meas[k].append(v)
    return ({k: np.array(v) for k, v in tru.items()}, {k: np.array(v) for k, v in meas.items()})


@pytest.fixture(scope="module")
def nominal():
    return run({"seed": 3}, 2 * N)  # 2N: each sun cell is lit on every other sample


@pytest.mark.parametrize("axis", range(3))
def test_gyro_bias_and_white_noise(nominal, axis):
    tru, meas = nominal
    check(meas["gyro_w_B"][:, axis] - tru["w_BI_B"][:, axis], BIAS_G[axis], 5.0 * DEG_H)


@pytest.mark.parametrize("axis", range(3))
def test_magnetometer_bias_and_noise(nominal, axis):
    tru, meas = nominal
    check(meas["mag_B_B"][:, axis] - tru["B_B"][:, axis], BIAS_M[axis], 100e-9)


@pytest.mark.parametrize("cell", range(6))
def test_sun_sensor_relative_noise(nominal, cell):
    """tau = I / (cos(incidence) illumination) - 1 on the lit samples; unlit cells read 0."""
    tru, meas = nominal
    normal = np.zeros(3)
    normal[cell // 2] = 1.0 if cell % 2 == 0 else -1.0
    c = tru["sun_B"] @ normal
    lit = c > 0.0
    cur = meas["css_I"][:, cell]
    assert np.all(cur[~lit] == 0.0)
    check(cur[lit] / (c[lit] * tru["illumination"][lit]) - 1.0, 0.0, 0.01)


@pytest.mark.parametrize("axis", range(3))
def test_gnss_position_and_velocity_noise(nominal, axis):
    tru, meas = nominal
    check(meas["gnss_r_I"][:, axis] - tru["r_I"][:, axis], 0.0, 10.0)
    check(meas["gnss_v_I"][:, axis] - tru["v_I"][:, axis], 0.0, 0.1)


@pytest.mark.parametrize("wheel", range(4))
def test_tachometer_noise(nominal, wheel):
    tru, meas = nominal
    check(meas["tach_w_wheel"][:, wheel] - tru["w_wheel"][:, wheel], 0.0, 0.1)


@pytest.mark.parametrize("sensor", ["gyro", "mag", "gnss", "tach", "st"])
def test_the_components_of_a_sensor_are_uncorrelated(nominal, sensor):
    """Every pair of a sensor's error components (axes; GNSS position and velocity; wheels):
    the sample correlation of independent errors is N(0, 1/N), within Z / sqrt(N) each."""
    tru, meas = nominal
    if sensor == "st":
        e = star_tracker_errors(meas["st_q_BI"], tru["q_BI"])
    elif sensor == "gnss":
        e = np.hstack([meas["gnss_r_I"] - tru["r_I"], meas["gnss_v_I"] - tru["v_I"]])
    else:
        out, inp = {"gyro": ("gyro_w_B", "w_BI_B"), "mag": ("mag_B_B", "B_B"), "tach": ("tach_w_wheel", "w_wheel")}[sensor]
        e = meas[out] - tru[inp]
    r = np.corrcoef(e.T)
    for i in range(e.shape[1]):
        for j in range(i + 1, e.shape[1]):
            assert abs(r[i, j]) <= Z / math.sqrt(e.shape[0]), (i, j, r[i, j])


def star_tracker_errors(q_meas, q_true) -> np.ndarray:
    """Rotation vectors theta of dq = q_meas (x) q_true^-1, body axes. scipy reads the same
    scalar-last components as active rotations, R(q) = C(q)^T, so C(q_meas) = C(dq) C(q_true)
    gives R(q_meas) = R(q_true) R(dq)."""
    return (Rotation.from_quat(q_true).inv() * Rotation.from_quat(q_meas)).as_rotvec()


def test_star_tracker_error_angles(nominal):
    """Default boresight +z: x and y components are across the boresight, z about it."""
    tru, meas = nominal
    assert np.allclose(np.linalg.norm(meas["st_q_BI"], axis=1), 1.0, atol=1e-15, rtol=0)
    th = star_tracker_errors(meas["st_q_BI"], tru["q_BI"])
    check(th[:, 0], 0.0, 20.0 * ARCSEC)
    check(th[:, 1], 0.0, 20.0 * ARCSEC)
    check(th[:, 2], 0.0, 200.0 * ARCSEC)


def test_sun_vector_accuracy_of_the_chosen_tau_sigma(nominal):
    """README's reason for sigma_tau = 0.01: with the sun near a body diagonal, the sun
    vector of seed 001 eq. 22 (difference of opposite cells, normalised) errs by
    sigma sqrt(1 - sum u_i^4) RMS, 0.47 deg at most (diagonal), which is the seed's "0.5"."""
    tru, meas = nominal
    cur = meas["css_I"]
    s_est = np.stack([cur[:, 0] - cur[:, 1], cur[:, 2] - cur[:, 3], cur[:, 4] - cur[:, 5]], axis=1)
    s_est /= np.linalg.norm(s_est, axis=1, keepdims=True)
    u = tru["sun_B"]
    ang = np.arccos(np.clip(np.sum(s_est * u, axis=1), -1.0, 1.0))
    predicted_rms = 0.01 * np.sqrt(np.mean(1.0 - np.sum(u**4, axis=1)))
    rms = np.sqrt(np.mean(ang**2))
    assert abs(rms / predicted_rms - 1.0) < 0.02  # 2N samples: the RMS is known to ~1 %
    assert np.degrees(0.01 * math.sqrt(2.0 / 3.0)) == pytest.approx(0.468, abs=5e-4)


def test_gyro_angle_and_rate_random_walk():
    """ARW N: white noise N/sqrt(T) per sample. RRW K: the bias is a random walk, b_k - b_0 a
    sum of k independent increments of sigma K sqrt(T): the increments' mean and spread, and
    their lag-1 correlation (N(0, 1/N) for independent increments; white noise of the same
    spread, differenced, would give -1/2) within Z / sqrt(N), one check per axis."""
    arw, rrw, T = 3e-4, 2e-6, 0.1
    tru, meas = run({"seed": 7, "gyro_noise_deg_h": 0.0, "gyro_arw": arw}, N)
    e = meas["gyro_w_B"] - tru["w_BI_B"]
    for axis in range(3):
        check(e[:, axis], BIAS_G[axis], arw / math.sqrt(T))
    tru, meas = run({"seed": 7, "gyro_noise_deg_h": 0.0, "gyro_rrw": rrw}, N + 1)
    e = meas["gyro_w_B"] - tru["w_BI_B"]
    assert np.allclose(e[0], BIAS_G, rtol=0, atol=1e-17)  # b_0: the walk starts at the bias
    for axis in range(3):
        d = np.diff(e[:, axis])
        check(d, 0.0, rrw * math.sqrt(T))
        assert abs(np.corrcoef(d[:-1], d[1:])[0, 1]) <= Z / math.sqrt(d.size - 1)


def test_rate_random_walk_variance_grows_linearly():
    """Across 100 seeds, b_k - b_0 at k = 100, 200, 400 has the variance k K^2 T of a Wiener
    process: sum of squares / n ~ chi2(n) / n about it (mean 0 known), the interval at A / 2
    per side for each of the 3 k (A, as above, is 1 % over this file's checks)."""
    rrw, T, seeds, ks = 2e-6, 0.1, 100, (100, 200, 400)
    d = np.empty((seeds, len(ks)))
    for i in range(seeds):
        s = SensorsCore({"seed": 1000 + i, "gyro_noise_deg_h": 0.0, "gyro_rrw": rrw, "gyro_bias_deg_h": (0.0,) * 3},
                        inputs={"w_BI_B": (0.0, 0.0, 0.0)})
        for j, k in enumerate(ks):
            s.step((k - ks[j - 1]) * T if j else (k + 1) * T)   # the last sample taken is k: b_k
            d[i, j] = s.read("gyro_w_B")["gyro_w_B"][0]
    lo, hi = chi2.ppf([A / 6.0, 1.0 - A / 6.0], seeds) / seeds
    for j, k in enumerate(ks):
        ratio = np.mean(d[:, j] ** 2) / (k * rrw**2 * T)
        assert lo <= ratio <= hi, (k, ratio, lo, hi)
