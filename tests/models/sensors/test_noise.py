"""The sensors' noise generator (fmus/sensors/noise.c): Philox4x32-10 against Random123's
published known-answer vectors, the stream layout (sample k of a stream a pure function of
(seed, stream, k, component)), and the statistics of its Box-Muller normals.

Statistical tolerances. Each check compares a statistic of n = 10^6 normals with its
distribution under the hypothesis "independent N(0, 1)": the sample mean is N(0, 1/n), the
sample variance s^2 (n - 1) follows chi2(n - 1), a sample correlation (lag 1 along the samples,
between components, streams or seeds) is N(0, 1/n), the count beyond |z| > 3 is binomial, and
the Kolmogorov-Smirnov statistic has its own p-value (scipy.stats.kstest against
scipy.stats.norm). Every bound is the two-sided quantile at ALPHA = 1e-3 divided by the number
of checks in its test (Bonferroni), so each test fails by chance with probability <= 1e-3; the
seeds are fixed, so the result is deterministic. At n = 10^6 the mean bound is ~3.9e-3 sigma,
the standard-deviation bound ~0.28 %, a correlation bound ~4e-3: a bias, a wrong scale or a
dependence of that size fails.
"""
from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, c_double, c_int, c_int64, c_uint32

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation

from support import clib
from support.sensors import ARCSEC, DEG_H, SensorsCore

N = 1_000_000
ALPHA = 1e-3
STREAMS = 7  # gyro white, gyro RRW, magnetometer, sun sensors, GNSS, tachometers, star tracker
U32_4, U32_2 = c_uint32 * 4, c_uint32 * 2


@pytest.fixture(scope="module")
def lib():
    return clib.functions(clib.model("Sensors"), {
        "sens_philox4x32_10": (None, POINTER(c_uint32), POINTER(c_uint32), POINTER(c_uint32)),
        "sens_normal_pair": (None, c_uint32, c_uint32, c_int64, c_uint32, POINTER(c_double)),
        "sens_noise_rows": (None, c_uint32, c_uint32, c_int64, c_int64, c_int, POINTER(c_double)),
    })


def rows(lib, seed: int, stream: int, k: int, n: int, dim: int) -> np.ndarray:
    out = np.empty((n, dim))
    lib.sens_noise_rows(seed, stream, k, n, dim, out.ctypes.data_as(POINTER(c_double)))
    return out


def z_bound(checks: int) -> float:
    """The two-sided standard-normal quantile at ALPHA / checks."""
    return float(stats.norm.isf(ALPHA / checks / 2.0))


# ---------------------------------------------------------------- the core generator
# Random123 (Salmon et al. 2011), examples/kat_vectors: philox4x32 10 rounds,
# (counter words, key words) -> output words
KAT = [
    ((0x00000000, 0x00000000, 0x00000000, 0x00000000), (0x00000000, 0x00000000),
     (0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8)),
    ((0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff), (0xffffffff, 0xffffffff),
     (0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd)),
    ((0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344), (0xa4093822, 0x299f31d0),
     (0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1)),
]


@pytest.mark.parametrize("ctr, key, expected", KAT)
def test_philox4x32_10_known_answers(lib, ctr, key, expected):
    out = U32_4()
    lib.sens_philox4x32_10(U32_4(*ctr), U32_2(*key), out)
    assert tuple(out) == expected


def test_a_normal_pair_is_box_muller_of_the_documented_uniforms(lib):
    """noise.c's header, recomputed here from the Philox words: u1 = (a >> 11) + 1 over 2^53,
    u2 = (b >> 11) over 2^53, z = sqrt(-2 ln u1) (cos, sin)(2 pi u2); the same libm, so =="""
    for seed, stream, k, pair in [(1, 0, 0, 0), (7, 3, 12345, 2), (2**31 - 1, 6, 2**40 + 3, 1)]:
        x = U32_4()
        lib.sens_philox4x32_10(U32_4(k & 0xFFFFFFFF, k >> 32, pair, 0), U32_2(seed, stream), x)
        a, b = x[0] | x[1] << 32, x[2] | x[3] << 32
        u1, u2 = ((a >> 11) + 1) * 2.0**-53, (b >> 11) * 2.0**-53
        r = math.sqrt(-2.0 * math.log(u1))
        z = (c_double * 2)()
        lib.sens_normal_pair(seed, stream, k, pair, z)
        assert list(z) == [r * math.cos(2.0 * math.pi * u2), r * math.sin(2.0 * math.pi * u2)]


# ---------------------------------------------------------------- streams: pure functions of the sample index
def test_a_row_does_not_depend_on_how_it_is_asked_for(lib):
    """Row k is the same alone, inside a block from any start, and whatever the row width
    (component c is element c % 2 of pair c / 2): nothing but (seed, stream, k, c) decides it."""
    block = rows(lib, 5, 2, 0, 2000, 6)
    for k in (0, 1, 999, 1000, 1999):
        assert np.array_equal(rows(lib, 5, 2, k, 1, 6)[0], block[k])
    assert np.array_equal(rows(lib, 5, 2, 517, 100, 6), block[517:617])
    for dim in (1, 3, 4):
        assert np.array_equal(rows(lib, 5, 2, 0, 2000, dim), block[:, :dim])


def test_sample_index_beyond_32_bits(lib):
    """k's high word is part of the counter: rows 2^32 apart differ."""
    a, b = rows(lib, 1, 0, 3, 1, 4), rows(lib, 1, 0, 3 + 2**32, 1, 4)
    assert np.all(a != b)


def test_normals_are_bounded_by_the_smallest_uniform(lib):
    """u1 >= 2^-53, so |z| <= sqrt(-2 ln 2^-53) = 8.57; and no value is NaN."""
    x = rows(lib, 3, 1, 0, N // 4, 4)
    assert np.all(np.isfinite(x)) and np.max(np.abs(x)) <= math.sqrt(106.0 * math.log(2.0))


# ---------------------------------------------------------------- statistics of the normals
@pytest.fixture(scope="module")
def sample(lib):
    """n normals of one stream: component 0 of rows 0..n-1 of the sun-sensor stream, seed 1."""
    return rows(lib, 1, 3, 0, N, 1)[:, 0]


def test_mean_and_variance(sample):
    n = sample.size
    z = z_bound(2)
    assert abs(sample.mean()) <= z / math.sqrt(n)
    lo, hi = stats.chi2.ppf([ALPHA / 4, 1 - ALPHA / 4], n - 1) / (n - 1)
    assert lo <= sample.var(ddof=1) <= hi


def test_normality_kolmogorov_smirnov_and_tails(sample):
    """KS against scipy.stats.norm (sensitive in the body), and the count beyond 3 sigma
    (the tails, where KS is weak): binomial(n, 2 Phi(-3)) within its normal-approximation bound."""
    assert stats.kstest(sample, stats.norm.cdf).pvalue > ALPHA / 2
    n, p = sample.size, 2.0 * stats.norm.sf(3.0)
    count = int(np.sum(np.abs(sample) > 3.0))
    assert abs(count - n * p) <= z_bound(2) * math.sqrt(n * p * (1.0 - p))


@pytest.mark.parametrize("dim", [3, 6])
def test_no_correlation_along_the_samples_or_across_a_row(lib, dim):
    """Lag-1 autocorrelation of each component along k, and the correlation of every pair of
    components of a row (the two members of one Box-Muller pair and members of different
    pairs): each N(0, 1/n) if independent."""
    x = rows(lib, 2, 0, 0, N, dim)
    pairs = [(i, j) for i in range(dim) for j in range(i + 1, dim)]
    z = z_bound(dim + len(pairs)) / math.sqrt(N - 1)
    for c in range(dim):
        assert abs(np.corrcoef(x[:-1, c], x[1:, c])[0, 1]) <= z, c
    for i, j in pairs:
        assert abs(np.corrcoef(x[:, i], x[:, j])[0, 1]) <= z, (i, j)


def test_streams_are_independent(lib):
    """Component 0 of the same samples in every pair of the seven streams."""
    x = np.stack([rows(lib, 1, s, 0, N, 1)[:, 0] for s in range(STREAMS)])
    r = np.corrcoef(x)
    z = z_bound(STREAMS * (STREAMS - 1) // 2) / math.sqrt(N)
    for a in range(STREAMS):
        for b in range(a + 1, STREAMS):
            assert abs(r[a, b]) <= z, (a, b)


@pytest.mark.parametrize("seeds", [(1, 2), (0, 2**31 - 1), (41, 42)])
def test_seeds_are_independent(lib, seeds):
    """The same stream and samples under two seeds (neighbouring seeds included)."""
    a, b = (rows(lib, s, 0, 0, N, 1)[:, 0] for s in seeds)
    assert abs(np.corrcoef(a, b)[0, 1]) <= z_bound(1) / math.sqrt(N)
    assert not np.any(a == b)


# ---------------------------------------------------------------- which rows the sensors use
def test_each_sensor_takes_row_k_of_its_own_stream_for_sample_k(lib):
    """The model's outputs recomputed from the streams' rows, with the C's arithmetic (so ==):
    sample k of each sensor uses row k of its stream (gyro white 0 and random walk 1,
    magnetometer 2, sun sensors 3, GNSS 4 with position n[0:3] and velocity n[3:6],
    tachometers 5), and the random walk is b_(k+1) = b_k + K sqrt(T) m_k from b_0 = the bias."""
    seed, n, T, rrw = 77, 25, 0.1, 1e-5
    u = {"w_BI_B": (0.01, -0.02, 0.03), "B_B": (2e-5, -1e-5, 3e-5), "sun_B": (0.6, 0.0, 0.8),
         "illumination": 0.9, "r_I": (7e6, 1e3, -2e3), "v_I": (1.0, 7.5e3, -3.0), "w_wheel": (100.0, -50.0, 3.0, 0.5)}
    s = SensorsCore({"seed": seed, "gyro_rrw": rrw, "gnss_period": T}, u)
    white, walk = rows(lib, seed, 0, 0, n, 3), rows(lib, seed, 1, 0, n, 3)
    mag, css, gnss, tach = (rows(lib, seed, st, 0, n, d) for st, d in ((2, 3), (3, 6), (4, 6), (5, 4)))
    sg = math.sqrt((5.0 * DEG_H) * (5.0 * DEG_H) + 0.0 * 0.0 / T)
    b = [DEG_H * 50.0] * 3
    bm = [1e-9 * 400.0, 1e-9 * -300.0, 1e-9 * 200.0]
    c = [0.6, -0.6, 0.0, -0.0, 0.8, -0.8]   # the default normals . sun_B
    for k in range(n):
        s.step(T)
        out = s.read("gyro_w_B", "mag_B_B", "css_I", "gnss_r_I", "gnss_v_I", "tach_w_wheel")
        assert out["gyro_w_B"] == [u["w_BI_B"][i] + b[i] + sg * white[k, i] for i in range(3)]
        b = [b[i] + walk[k, i] * (rrw * math.sqrt(T)) for i in range(3)]
        assert out["mag_B_B"] == [u["B_B"][i] + bm[i] + 100.0 * 1e-9 * mag[k, i] for i in range(3)]
        cur = [c[j] * 0.9 * (1.0 + 0.01 * css[k, j]) if c[j] > 0.0 else 0.0 for j in range(6)]
        assert out["css_I"] == [x if x > 0.0 else 0.0 for x in cur]
        assert out["gnss_r_I"] == [u["r_I"][i] + 10.0 * gnss[k, i] + 0.0 for i in range(3)]
        assert out["gnss_v_I"] == [u["v_I"][i] + 0.1 * gnss[k, 3 + i] for i in range(3)]
        assert out["tach_w_wheel"] == [u["w_wheel"][j] + 0.1 * tach[k, j] + 0.0 for j in range(4)]


def test_star_tracker_takes_row_k_of_stream_6(lib):
    """theta_k = sigma_c (n1 e1 + n2 e2) + sigma_a n3 e3 with n = row k of stream 6 and (e1, e2,
    e3) sens_boresight_triad's for +z, recovered from q~ (x) q_BI^-1 within 1e-14 rad: the
    quaternions' rounding (~1e-16 per component); a row swapped or another stream would be off
    by ~1e-4 rad (20", 200")."""
    seed, n = 5, 20
    q = (0.1, -0.2, 0.3, math.sqrt(1.0 - 0.14))
    s = SensorsCore({"seed": seed, "st_on": True, "st_period": 0.1}, {"q_BI": q})
    noise = rows(lib, seed, 6, 0, n, 3)
    triad = clib.zeros(9)
    clib.fn(lib._lib, "sens_boresight_triad", None, clib.D3, clib.D9)(clib.arr(0.0, 0.0, 1.0), triad)
    e = np.array(list(triad)).reshape(3, 3)
    worst = 0.0
    for k in range(n):
        s.step(0.1)
        qm = s.read("st_q_BI")["st_q_BI"]
        th = (Rotation.from_quat(q).inv() * Rotation.from_quat(qm)).as_rotvec()
        expected = 20 * ARCSEC * (noise[k, 0] * e[0] + noise[k, 1] * e[1]) + 200 * ARCSEC * noise[k, 2] * e[2]
        worst = max(worst, np.max(np.abs(th - expected)))
    assert worst <= 1e-14, worst
