"""Analytic sun ephemeris (fmus/common/sun.c) against astropy get_sun (ERFA epv00 + aberration,
GCRS)."""
import math
import warnings

import numpy as np
import pytest

from support.common import C

sun = ts = C

pytest.importorskip("astropy")
from astropy.utils import iers  # noqa: E402

iers.conf.auto_download = False
iers.conf.auto_max_age = None
from astropy.coordinates import get_sun  # noqa: E402
from astropy.time import Time  # noqa: E402

# 24 dates spread over 2020-2030, all seasons and hours
DATES = [f"{2020 + k % 11}-{1 + (5 * k) % 12:02d}-{1 + (11 * k) % 28:02d}T{(7 * k) % 24:02d}:{(13 * k) % 60:02d}:00"
         for k in range(24)]


def _astropy_sun(iso):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # ERFA "dubious year" past its leap-second table
        return get_sun(Time(iso, scale="utc")).cartesian.xyz.to_value("m")


@pytest.mark.parametrize("iso", DATES)
def test_sun_direction_and_distance_match_astropy(iso):
    ref = _astropy_sun(iso)
    jd = ts.jd_from_iso(iso + "Z")
    u = np.array(sun.sun_direction_I(jd))
    err_deg = math.degrees(math.acos(min(1.0, u @ ref / np.linalg.norm(ref))))
    # Astronomical Almanac: 0.01 deg 1950-2050; measured max over these dates 0.011 deg
    assert err_deg < 0.015
    assert np.linalg.norm(sun.sun_position_I(jd)) / np.linalg.norm(ref) == pytest.approx(1.0, abs=1e-4)
    assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-15)


def test_precession_to_j2000_is_needed():
    """Without precession the mean-of-date vector is off by ~0.36 deg in 2026: the test above
    would catch a missing or wrong-sign precession."""
    iso = "2026-06-21T12:00:00"
    ref = _astropy_sun(iso)
    mod = np.array(sun.sun_position_mod(ts.jd_from_iso(iso + "Z")))
    err_deg = math.degrees(math.acos(min(1.0, mod @ ref / np.linalg.norm(mod) / np.linalg.norm(ref))))
    assert 0.3 < err_deg < 0.45
