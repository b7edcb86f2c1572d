"""Single functions of the Sensors C (through tests/support/clib.py): the sample clock under float
rounding, quantisation and saturation, the star tracker's boresight triad; and the star
tracker's noise about and across a tilted boresight through the whole core."""
from __future__ import annotations

import math
from ctypes import POINTER, byref, c_double, c_int64

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from support import clib
from support.sensors import ARCSEC, SensorsCore


@pytest.fixture(scope="module")
def lib():
    return clib.functions(clib.model("Sensors"), {
        "sens_last_sample": (c_int64, c_double, c_double, POINTER(c_int64), c_double, POINTER(c_double)),
        "sens_quantise": (c_double, c_double, c_double),
        "sens_clip": (c_double, c_double, c_double),
        "sens_boresight_triad": (None, clib.D3, clib.D9),
    })


@pytest.mark.parametrize("h, period", [(0.1, 0.1), (0.02, 0.1), (0.1, 1.0), (0.01, 0.03), (0.3, 0.1)])
def test_clock_takes_every_instant_once_despite_float_rounding(lib, h, period):
    """t accumulated as a master does (t += h) from t0 = 1000 s; the instants k T in [t, t + h):
    after n steps exactly those below n h are taken, each once, the last returned."""
    t0 = t = 1000.0
    nxt, span = c_int64(0), c_double()
    for n in range(1, 20001):
        before = nxt.value
        k = lib.sens_last_sample(t0, period, byref(nxt), t + h, byref(span))
        assert k == (nxt.value - 1 if nxt.value > before else -1)
        t += h
        assert nxt.value == math.floor(round(n * h / period, 6) - 1e-9) + 1  # instants < n h


def test_clock_refuses_more_than_ten_million_samples_and_leaves_its_count(lib):
    nxt, span = c_int64(5), c_double()
    assert lib.sens_last_sample(0.0, 1e-7, byref(nxt), 1.0000006, byref(span)) == -2
    assert nxt.value == 5 and span.value == pytest.approx(1e7 + 1, abs=1e-5)
    assert lib.sens_last_sample(0.0, 1e-7, byref(nxt), 1.0000004, byref(span)) == 10_000_003


@pytest.mark.parametrize("x, q, expected", [
    (0.123456, 0.01, 0.12), (-0.123456, 0.01, -0.12), (0.0005001, 1e-3, 1e-3), (-0.0015001, 1e-3, -2e-3),
    (0.25, 0.5, 0.5), (-0.25, 0.5, 0.0),           # ties go upwards
    (7.0, 0.0, 7.0),                                # q = 0: no rounding
    (1e300, 1e-300, 1e300), (3.0, 1e-16, 3.0),      # q below x's resolution (x / q overflows, or >= 2^52)
])
def test_quantise(lib, x, q, expected):
    assert lib.sens_quantise(x, q) == pytest.approx(expected, rel=0, abs=1e-18)


def test_clip(lib):
    assert [lib.sens_clip(x, 2.0) for x in (3.0, -3.0, 1.5, -2.0)] == [2.0, -2.0, 1.5, -2.0]


@pytest.mark.parametrize("e3", [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (1 / 3, -2 / 3, 2 / 3), (0.6, 0.0, -0.8)])
def test_boresight_triad_is_right_handed_and_orthonormal(lib, e3):
    t = clib.zeros(9)
    lib.sens_boresight_triad(clib.arr(e3), t)
    m = np.array(list(t)).reshape(3, 3)
    assert np.allclose(m @ m.T, np.eye(3), rtol=0, atol=1e-15)
    assert np.allclose(np.cross(m[0], m[1]), m[2], rtol=0, atol=1e-15)
    assert np.array_equal(m[2], e3)
    least = int(np.argmin(np.abs(e3)))           # e1 = e3 x (the least aligned body axis), unit
    assert m[0][least] == 0.0


def test_star_tracker_noise_across_and_about_a_tilted_boresight():
    """10^4 samples: the about-boresight component's std within the 99 % chi-square interval of
    200", its mean within 2.576 sigma / sqrt(n); |across|^2 / sigma^2 summed over the samples is
    chi2(2 n) (two independent components of 20" each)."""
    bs = np.array([1.0, -2.0, 2.0]) / 3.0
    q_true = tuple(Rotation.from_rotvec([0.4, -0.1, 1.2]).as_quat())
    s = SensorsCore({"st_on": True, "st_boresight_B": tuple(bs), "seed": 8, "st_period": 0.5}, {"q_BI": q_true})
    n = 10_000
    q = []
    for _ in range(n):
        s.step(0.5)
        q.append(s.read("st_q_BI")["st_q_BI"])
    th = (Rotation.from_quat(q_true).inv() * Rotation.from_quat(np.array(q))).as_rotvec()
    about = th @ bs
    across = th - np.outer(about, bs)
    lo, hi = np.sqrt(chi2.ppf([0.005, 0.995], n - 1) / (n - 1))
    assert lo <= about.std(ddof=1) / (200 * ARCSEC) <= hi
    assert abs(about.mean()) < 2.576 * 200 * ARCSEC / math.sqrt(n)
    r2 = np.sum(across**2, axis=1) / (20 * ARCSEC) ** 2
    lo2, hi2 = chi2.ppf([0.005, 0.995], 2 * n) / n  # the mean of r2 is 2
    assert lo2 <= r2.mean() <= hi2
