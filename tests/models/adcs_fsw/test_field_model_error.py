"""The onboard field model's error along the orbit, against the spec tuning's model of it
(mekf.c: c = c_s + c_n, the narrowband c_n a damped oscillator; spec_field_model_*).

Independent reference: the IGRF-14 coefficients themselves. Along the truth world's 630 km, 25 deg
orbit (tests/support/adcs_fsw.py World) for three orbits, c = B(degree 13) - B(degree 8), the
part of the field the onboard model leaves out, every second in inertial axes:
- its sigma per axis is spec_field_model_nT's (26-31 nT along CONASAT's orbit);
- its autocorrelation is narrowband, negative at 300 s (-0.40), which no first-order process
  (exp(-|t| / tau) > 0) has; a damped oscillator fitted to it over 0-900 s has the default's
  period (617 s here, 640 s along conasat-nominal's orbit, the default's source) and a damping
  near it (0.20 here, 0.31 there: the damping is the loosely determined one);
- its mean over the run, the slow part, is of spec_field_model_offset_nT's size (a first-order
  process of 5 nT and 3000 s has a three-orbit mean of 2.9 nT rms per axis).
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, c_double, c_int

import numpy as np
from scipy.optimize import least_squares

from support import clib
from support.adcs_fsw import D, GeoField, World, darr, defaults

SPEC = defaults("parameter")
LAGS = np.arange(0, 901, 10)


def _omitted_field():
    """(t, c) every 1 s over three orbits: c = B_13 - B_8 (nT, inertial axes)"""
    world = World()
    common = clib.common()
    g8 = GeoField()
    clib.fn(common, "geo_init", c_int, POINTER(GeoField), c_int, c_int)(ctypes.byref(g8), 0, 8)
    field = clib.fn(common, "geo_field_I", c_int, POINTER(GeoField), D, c_double, D)
    t = np.arange(0.0, 18000.0, 1.0)
    c, b8 = np.zeros((len(t), 3)), clib.zeros(3)
    for k, tk in enumerate(t):
        r, _, b13, _, _ = world.env(tk)
        field(ctypes.byref(g8), darr(r), world.jd0 + tk / 86400.0, b8)
        c[k] = (b13 - np.array(b8[:])) * 1e9
    return t, c


def _oscillator_rho(lag, w, zeta):
    """the displacement's autocorrelation of c'' + 2 zeta w c' + w^2 c = white noise"""
    a, wd = zeta * w, w * np.sqrt(1.0 - zeta * zeta)
    return np.exp(-a * lag) * (np.cos(wd * lag) + a / wd * np.sin(wd * lag))


def test_the_omitted_harmonics_are_a_narrowband_error_of_the_defaults_size():
    _, c = _omitted_field()
    mean = c.mean(axis=0)
    d = c - mean
    var = np.mean(d * d)
    rho = np.array([1.0] + [np.mean(np.sum(d[:-k] * d[k:], axis=1)) / 3.0 / var for k in LAGS[1:]])
    fit = least_squares(lambda p: _oscillator_rho(LAGS, *p) - rho, [2.0 * np.pi / 600.0, 0.5],
                        bounds=([1e-4, 0.01], [0.1, 0.99]))
    period, zeta = 2.0 * np.pi / fit.x[0], fit.x[1]
    print(f"omitted field: sigma {np.sqrt(var):.1f} nT per axis, mean {np.round(mean, 1)} nT; "
          f"autocorrelation 150 s {rho[15]:.2f}, 300 s {rho[30]:.2f}; oscillator fit: period {period:.0f} s, "
          f"damping {zeta:.2f}, residual rms {np.sqrt(np.mean(fit.fun ** 2)):.3f}")
    assert 26.0 < np.sqrt(var) < 32.0                                   # spec_field_model_nT 30
    assert rho[30] < -0.2                                               # narrowband: no first-order process
    assert abs(period - SPEC["spec_field_model_period_s"]) < 0.1 * SPEC["spec_field_model_period_s"]
    assert abs(zeta - SPEC["spec_field_model_damping"]) < 0.15   # measured 0.20 here, 0.31 on conasat-nominal's
    assert np.sqrt(np.mean(fit.fun ** 2)) < 0.15                   # measured 0.13
    offset = SPEC["spec_field_model_offset_nT"]
    expected = offset * np.sqrt(2.0 * SPEC["spec_field_model_corr_s"] / 18000.0)   # a 3-orbit mean's rms
    assert 0.5 * expected < np.sqrt(np.mean(mean ** 2)) < 3.0 * expected
