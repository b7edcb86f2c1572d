"""Local orbital frames, and inertial -> Earth-fixed (fmus/common/frames.c) against ERFA
(precession, GMST) and astropy's full GCRS -> ITRS chain within the neglected-terms bound."""
import math
import warnings

import numpy as np
import pytest

from support.common import C

frames = orbit = ts = C

erfa = pytest.importorskip("erfa")
from astropy.utils import iers  # noqa: E402

iers.conf.auto_download = False
iers.conf.auto_max_age = None
import astropy.units as u  # noqa: E402
from astropy.coordinates import GCRS, ITRS, CartesianRepresentation  # noqa: E402
from astropy.time import Time  # noqa: E402

ARCSEC = frames.ARCSEC
DEG = math.pi / 180.0


def _check_rotation(c):
    c = np.asarray(c)
    np.testing.assert_allclose(c @ c.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(c) == pytest.approx(1.0, abs=1e-14)


def test_orbit_frame_axes():
    r, v = orbit.elements_to_rv(7.0e6, 0.05, 25 * DEG, 0.3, 0.5, 1.0)
    c = np.array(frames.orbit_frame(r, v))
    _check_rotation(c)
    np.testing.assert_allclose(c[0], np.array(r) / np.linalg.norm(r), atol=1e-15)
    h = np.cross(r, v)
    np.testing.assert_allclose(c[2], h / np.linalg.norm(h), atol=1e-15)
    # circular orbit: y_O is along the velocity
    r, v = orbit.elements_to_rv(7.0e6, 0.0, 25 * DEG, 0.3, 0.0, 1.0)
    np.testing.assert_allclose(frames.orbit_frame(r, v)[1], np.array(v) / np.linalg.norm(v), atol=1e-15)


def test_lvlh_frame_axes():
    r, v = orbit.elements_to_rv(7153.14e3, 0.0594, 71 * DEG, 0.3, 0.5, 2.0)
    c = np.array(frames.lvlh_frame(r, v))
    _check_rotation(c)
    np.testing.assert_allclose(c[2], -np.array(r) / np.linalg.norm(r), atol=1e-15)      # nadir
    h = np.cross(r, v)
    np.testing.assert_allclose(c[1], -h / np.linalg.norm(h), atol=1e-15)
    np.testing.assert_allclose(c[0], np.cross(c[1], c[2]), atol=1e-15)
    assert np.dot(c[0], v) > 0.0                                                         # along-track


DATES = ["2020-03-01T00:00:00", "2021-09-15T12:34:56", "2022-07-19T06:17:00", "2023-12-31T23:00:00",
         "2024-05-05T18:00:00"]


@pytest.mark.parametrize("iso", DATES)
def test_precession_matches_erfa_pmat76(iso):
    t = Time(iso, scale="utc")
    ref = np.array(erfa.pmat76(t.tt.jd1, t.tt.jd2))
    np.testing.assert_allclose(frames.mod_from_j2000(ts.jd_from_iso(iso + "Z")), ref, rtol=0, atol=1e-14)


def _astropy_c_ei(t):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows = [GCRS(CartesianRepresentation(e * 7e6 * u.m), obstime=t).transform_to(ITRS(obstime=t))
                .cartesian.xyz.to_value(u.m) / 7e6 for e in np.eye(3)]
    return np.array(rows).T


@pytest.mark.parametrize("iso", DATES)
def test_eci_to_ecef_against_astropy_within_the_neglected_terms(iso):
    """astropy includes nutation (IAU 2000/2006 via ERFA), UT1 - UTC and polar motion from its
    bundled IERS tables; we neglect them. The rotation angle between the two must stay within
    |dpsi| + |deps| + 15.04"/s |UT1 - UTC| + 0.5" (polar motion) + 0.1" (frame bias, model)."""
    t = Time(iso, scale="utc")
    c = np.array(frames.eci_to_ecef(ts.jd_from_iso(iso + "Z")))
    _check_rotation(c)
    d = c @ _astropy_c_ei(t).T
    angle = math.acos(min(1.0, (np.trace(d) - 1.0) / 2.0))
    dpsi, deps = erfa.nut80(t.tt.jd1, t.tt.jd2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dut1 = float(t.delta_ut1_utc)
    bound = abs(dpsi) + abs(deps) + (15.04 * abs(dut1) + 0.6) * ARCSEC
    assert angle < bound
    assert angle < 35 * ARCSEC               # the module's stated worst case


def test_eci_to_ecef_rotates_eastward_at_the_sidereal_rate():
    # C_EI(t + dt) C_EI(t)^T = R3(w dt) for an Earth-fixed frame turning at +w about z. Against
    # the inertial frame, w is the sidereal rate (relative to the moving equinox) minus the
    # precession in right ascension, zeta_dot + z_dot = 4612.4"/century: 7.2921151467e-5 rad/s,
    # which is also the WGS-84 rate 7.292115e-5.
    jd, dt = ts.jd_from_iso("2026-03-20T00:00:00Z"), 3600.0
    d = np.array(frames.eci_to_ecef(jd + dt / 86400.0)) @ np.array(frames.eci_to_ecef(jd)).T
    w = math.atan2(d[0, 1], d[0, 0]) / dt
    assert w == pytest.approx(7.2921158553e-5 - 4612.4362 * ARCSEC / (36525 * 86400.0), rel=1e-8)
    assert w == pytest.approx(orbit.OMEGA_EARTH, rel=1e-7)   # WGS-84 value is rounded to 7 digits
    # the pole moves only by precession: theta_dot = 2004"/century, 1.1e-8 rad in an hour
    assert abs(d[0, 2]) < 1.5e-8 and abs(d[1, 2]) < 1.5e-8
