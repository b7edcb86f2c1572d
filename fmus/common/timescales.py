"""Time scales: Julian date from an ISO UTC string, decimal year, Greenwich mean sidereal time.

Julian date: Fliegel & Van Flandern (1968) integer algorithm for the proleptic Gregorian
calendar (Vallado 4th ed., Alg. 14 is the same result):

    JD = 367 Y - floor(7 (Y + floor((M + 9) / 12)) / 4) + floor(275 M / 9) + D + 1721013.5
         + (h + min/60 + s/3600) / 24                       (valid 1900-03-01 .. 2100-02-28)

implemented here with the exact integer day-number form valid for every Gregorian date.
Leap seconds are not represented (a UTC day is 86400 s; an input second of 60 is rejected).

GMST: IAU 1982 (Aoki et al. 1982, A&A 105, 359; Vallado eq. 3-47), in seconds of time,

    GMST = 67310.54841 + (876600 h + 8640184.812866) T + 0.093104 T^2 - 6.2e-6 T^3,
    T = (JD_UT1 - 2451545.0) / 36525,

taken modulo 86400 s and converted to radians. UT1 is assumed equal to UTC: |UT1 - UTC| < 0.9 s
is an angle error below 13.5 arcsec. Measured agreement with astropy/ERFA gmst82 on the same
UT1 instant: 3e-9 arcsec (tests/test_env_time.py); IAU 1982 and IAU 2006 GMST differ by ~0.06"
today. A JD held in one double resolves 4.7e-10 day (40 us, 0.6 mas of rotation).

Decimal year (the IGRF time argument): year + (JD - JD(Jan 1.0)) / (days in that year).
"""
from __future__ import annotations

import math
import re

JD_J2000 = 2451545.0          # 2000-01-01T12:00:00 TT, the J2000.0 epoch
DAYS_PER_CENTURY = 36525.0
SECONDS_PER_DAY = 86400.0
TT_MINUS_UTC = 69.184          # s: TAI - UTC = 37 s (since 2017-01-01) + 32.184 s
TWO_PI = 2.0 * math.pi

_ISO = re.compile(r"(\d{4})-(\d{2})-(\d{2})T(\d{2}):(\d{2}):(\d{2}(?:\.\d+)?)Z?")
_DAYS_IN_MONTH = (31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31)


def _is_leap(year: int) -> bool:
    return year % 4 == 0 and (year % 100 != 0 or year % 400 == 0)


def _jd_midnight(year: int, month: int, day: int) -> float:
    """JD at 0h of a Gregorian calendar date (Fliegel & Van Flandern 1968, integer form)."""
    a = (14 - month) // 12
    y = year + 4800 - a
    m = month + 12 * a - 3
    jdn = day + (153 * m + 2) // 5 + 365 * y + y // 4 - y // 100 + y // 400 - 32045
    return jdn - 0.5


def jd_from_iso(epoch_utc: str) -> float:
    """Julian date (UTC) of 'YYYY-MM-DDTHH:MM:SS[.fff][Z]'; ValueError on a malformed or
    impossible date/time."""
    match = _ISO.fullmatch(epoch_utc.strip()) if isinstance(epoch_utc, str) else None
    if match is None:
        raise ValueError(f"epoch {epoch_utc!r} is not of the form YYYY-MM-DDTHH:MM:SS[.fff]Z")
    year, month, day, hour, minute = (int(g) for g in match.groups()[:5])
    second = float(match.group(6))
    if not 1 <= month <= 12:
        raise ValueError(f"epoch {epoch_utc!r}: month {month} not in 1..12")
    days = _DAYS_IN_MONTH[month - 1] + (1 if month == 2 and _is_leap(year) else 0)
    if not 1 <= day <= days:
        raise ValueError(f"epoch {epoch_utc!r}: day {day} not in 1..{days}")
    if hour > 23 or minute > 59 or second >= 60.0:
        raise ValueError(f"epoch {epoch_utc!r}: time of day out of range (00:00:00 .. 23:59:59.999)")
    return _jd_midnight(year, month, day) + (hour * 3600.0 + minute * 60.0 + second) / SECONDS_PER_DAY


def calendar_year(jd: float) -> int:
    """Gregorian year containing the instant jd (inverse of the day-number formula)."""
    # Richards (2013) / Meeus ch. 7 inverse, integer part only
    j = int(math.floor(jd + 0.5))
    f = j + 1401 + (((4 * j + 274277) // 146097) * 3) // 4 - 38
    e = 4 * f + 3
    h = 5 * ((e % 1461) // 4) + 2
    month = (h // 153 + 2) % 12 + 1
    return e // 1461 - 4716 + (12 + 2 - month) // 12


def decimal_year(jd: float) -> float:
    """Year + fraction of that calendar year elapsed at jd (IGRF's time argument)."""
    year = calendar_year(jd)
    start = _jd_midnight(year, 1, 1)
    return year + (jd - start) / (_jd_midnight(year + 1, 1, 1) - start)


def centuries_tt(jd_utc: float) -> float:
    """Julian centuries of TT since J2000.0 (TT = UTC + 69.184 s, valid since 2017)."""
    return (jd_utc + TT_MINUS_UTC / SECONDS_PER_DAY - JD_J2000) / DAYS_PER_CENTURY


def gmst(jd_ut1: float) -> float:
    """Greenwich mean sidereal time (rad, in [0, 2 pi)), IAU 1982 model."""
    d = jd_ut1 - JD_J2000
    t = d / DAYS_PER_CENTURY
    # 876600 h T = 86400 s per day since J2000: whole days are whole turns, keep the fraction
    seconds = (67310.54841 + SECONDS_PER_DAY * (d - math.floor(d))
               + (8640184.812866 + (0.093104 - 6.2e-6 * t) * t) * t)
    return (seconds % SECONDS_PER_DAY) * (TWO_PI / SECONDS_PER_DAY)
