"""Julian date, decimal year and GMST (fmus/common/timescales.c) against astropy/ERFA and textbook
examples."""
import math
import warnings

import numpy as np
import pytest

from support.common import C as ts

astropy_time = pytest.importorskip("astropy.time")
from astropy.utils import iers  # noqa: E402

iers.conf.auto_download = False
iers.conf.auto_max_age = None
Time = astropy_time.Time

# ERFA flags dates past its leap-second table as "dubious year": harmless here (no leap second
# has been announced since 2017)
pytestmark = pytest.mark.filterwarnings("ignore:ERFA function")

ARCSEC = math.pi / 648000.0
# (2016-12-31 is left out on purpose: a leap-second day, 86401 s long, which a JD(UTC) built
# from 86400-s days, as here and in the module doc, does not represent.)
DATES = ["1996-10-26T14:20:00Z", "2000-01-01T12:00:00Z", "2016-12-30T23:59:59.5Z",
         "2020-02-29T00:00:00Z", "2024-12-31T23:59:59.999Z", "2025-07-04T06:30:15.25Z",
         "2026-03-20T00:00:00Z", "2028-11-11T11:11:11Z", "2030-01-01T00:00:00Z",
         "2049-06-30T18:45:00Z"]


@pytest.mark.parametrize("iso", DATES)
def test_jd_matches_astropy(iso):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = Time(iso.rstrip("Z"), scale="utc")
    # one double near 2.46e6 resolves 4.7e-10 day (40 us)
    assert abs(ts.jd_from_iso(iso) - (ref.jd1 + ref.jd2)) < 6e-10


def test_jd_textbook_values():
    assert ts.jd_from_iso("2000-01-01T12:00:00Z") == 2451545.0
    # Vallado 4th ed. Example 3-4: 1996 Oct 26, 14:20:00 UT -> 2450383.09722222
    assert abs(ts.jd_from_iso("1996-10-26T14:20:00Z") - 2450383.09722222) < 1e-8
    assert ts.jd_from_iso("2025-01-01T00:00:00") == 2460676.5      # trailing Z optional


@pytest.mark.parametrize("bad", ["2025-02-29T00:00:00Z", "2025-13-01T00:00:00Z", "2025-00-10T00:00:00Z",
                                 "2025-04-31T00:00:00Z", "2025-01-01T24:00:00Z", "2025-01-01T00:60:00Z",
                                 "2025-01-01T00:00:60Z", "2025-01-01 00:00:00Z", "2025-1-01T00:00:00Z",
                                 "yesterday", "", "2025-01-01T00:00:00+01:00"])
def test_bad_epochs_raise_value_error(bad):
    with pytest.raises(ValueError):
        ts.jd_from_iso(bad)


@pytest.mark.parametrize("seconds", ["06", "06.5", "12.345678901234567890123", "59.99999999999999"])
def test_seconds_read_as_a_correctly_rounded_float_around_white_space(seconds):
    # the C reads the seconds exactly as Python's float() does (short ones as an exact quotient,
    # long ones through strtod), whatever the C locale
    assert ts.jd_from_iso(f" \t2025-01-01T00:00:{seconds}Z\n") == 2460676.5 + float(seconds) / 86400.0


def test_seconds_that_round_to_60_are_rejected():
    with pytest.raises(ValueError):       # float("59.99999999999999999") == 60.0
        ts.jd_from_iso("2025-01-01T00:00:59.99999999999999999")


@pytest.mark.parametrize("iso", ["2025-01-01T00:00:00Z", "2025-07-02T12:00:00Z", "2026-12-31T23:59:59Z",
                                 "2028-02-29T06:00:00Z", "2029-09-30T00:00:00Z"])
def test_decimal_year_matches_astropy(iso):
    # no leap second since 2017, so astropy's UTC decimal year uses the same day lengths
    ref = Time(iso.rstrip("Z"), scale="utc").decimalyear
    assert abs(ts.decimal_year(ts.jd_from_iso(iso)) - ref) < 1e-11


def test_decimal_year_in_a_leap_year():
    assert ts.decimal_year(ts.jd_from_iso("2024-07-02T00:00:00Z")) == pytest.approx(2024 + 183 / 366, abs=1e-12)
    assert ts.calendar_year(ts.jd_from_iso("2024-12-31T23:59:59Z")) == 2024
    assert ts.calendar_year(ts.jd_from_iso("2025-01-01T00:00:00Z")) == 2025


@pytest.mark.parametrize("iso", DATES)
def test_gmst_matches_erfa_gmst82(iso):
    jd = ts.jd_from_iso(iso)
    ref = Time(jd, format="jd", scale="ut1").sidereal_time("mean", "greenwich", model="IAU1982")
    err = (ts.gmst(jd) - ref.to_value("rad") + math.pi) % (2 * math.pi) - math.pi
    # same formula on the same UT1 instant: round-off only (measured 3e-9 arcsec)
    assert abs(err) < 1e-6 * ARCSEC


def test_gmst_vallado_example_3_5():
    # 1992 Aug 20, 12:14 UT1 -> GMST = 152.578787886 deg (Vallado 4th ed. Example 3-5); the
    # example carries T to 9 digits (-0.073647919), i.e. +-0.2 s of time, ~1e-6 deg
    gmst_deg = math.degrees(ts.gmst(ts.jd_from_iso("1992-08-20T12:14:00Z")))
    assert gmst_deg == pytest.approx(152.578787886, abs=1e-6)


def test_gmst_rate_is_the_sidereal_rate():
    # d GMST / d UT1 = 1.002737909350795 + 5.9006e-11 T rev/day (Aoki et al. 1982)
    jd = ts.jd_from_iso("2026-03-20T00:00:00Z")
    t = (jd - 2451545.0) / 36525.0
    advance = (ts.gmst(jd + 1.0) - ts.gmst(jd)) % (2 * math.pi)
    assert advance == pytest.approx(2 * math.pi * (0.002737909350795 + 5.9006e-11 * t), abs=1e-10)
    assert 0.0 <= ts.gmst(jd) < 2 * np.pi
