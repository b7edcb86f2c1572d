/* timescales.c: time scales.

   Julian date: Fliegel & Van Flandern (1968) integer algorithm for the proleptic Gregorian
   calendar (Vallado 4th ed., Alg. 14 is the same result):

       JD = 367 Y - floor(7 (Y + floor((M + 9) / 12)) / 4) + floor(275 M / 9) + D + 1721013.5
            + (h + min/60 + s/3600) / 24                    (valid 1900-03-01 .. 2100-02-28)

   implemented with the exact integer day-number form valid for every Gregorian date. Leap
   seconds are not represented (a UTC day is 86400 s; a second of 60 is rejected).

   GMST: IAU 1982 (Aoki et al. 1982, A&A 105, 359; Vallado eq. 3-47), in seconds of time,

       GMST = 67310.54841 + (876600 h + 8640184.812866) T + 0.093104 T^2 - 6.2e-6 T^3,
       T = (JD_UT1 - 2451545.0) / 36525,

   taken modulo 86400 s and converted to radians. UT1 = UTC: |UT1 - UTC| < 0.9 s is an angle
   error below 13.5 arcsec. Agreement with ERFA's gmst82 on the same UT1 instant: round-off
   (tests/models/common/test_time.py). A JD held in one double resolves 4.7e-10 day (40 us).

   Decimal year (the IGRF time argument): year + (JD - JD(Jan 1.0)) / (days in that year).

   Python's integer // and % and float % are pyfloat.h's. */
#include <locale.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pyfloat.h"
#include "timescales.h"

double ts_jd_midnight(int64_t year, int64_t month, int64_t day)
{
    const int64_t a = py_floordiv(14 - month, 12);
    const int64_t y = year + 4800 - a;
    const int64_t m = month + 12 * a - 3;
    const int64_t jdn = day + py_floordiv(153 * m + 2, 5) + 365 * y + py_floordiv(y, 4) - py_floordiv(y, 100)
                        + py_floordiv(y, 400) - 32045;
    return (double)jdn - 0.5;
}

/* ------------------------------------------------------------------ ISO text */

/* str.strip()'s ASCII white space */
static int is_space(char c)
{
    return c == ' ' || (c >= '\t' && c <= '\r') || (c >= '\x1c' && c <= '\x1f');
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

/* the n digits at s as a number, or -1 when they are not all digits */
static int digits(const char *s, int n)
{
    int v = 0;
    for (int k = 0; k < n; k++) {
        if (!is_digit(s[k])) return -1;
        v = 10 * v + (s[k] - '0');
    }
    return v;
}

/* float() of the seconds text s (n characters: SS[.f...]): correctly rounded, whatever the C
   locale's decimal point. Up to 15 digits the quotient of two exact doubles is the correctly
   rounded value; longer texts go through strtod with the locale's decimal point put in. */
static double seconds_value(const char *s, size_t n)
{
    double num = 0.0, den = 1.0;
    int count = 0;
    for (size_t k = 0; k < n; k++) {
        if (s[k] == '.') continue;
        num = 10.0 * num + (double)(s[k] - '0');
        if (++count > 15) break;
        if (k > 2) den *= 10.0;
    }
    if (count <= 15) return num / den;
    char buf[512];
    const char *point = localeconv()->decimal_point;
    const size_t np = strlen(point);
    if (n + np >= sizeof buf) n = sizeof buf - np - 1;  /* longer than an FMU's Strings */
    memcpy(buf, s, 2);
    memcpy(buf + 2, point, np);
    memcpy(buf + 2 + np, s + 3, n - 3);
    buf[n - 1 + np] = 0;
    return strtod(buf, NULL);
}

static const int DAYS_IN_MONTH[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};

static int is_leap(int64_t year)
{
    return year % 4 == 0 && (year % 100 != 0 || year % 400 == 0);
}

int ts_jd_from_iso(const char *text, double *jd)
{
    if (!text) return 1;
    const char *s = text, *end = text + strlen(text);
    while (s < end && is_space(*s)) s++;
    while (end > s && is_space(end[-1])) end--;
    /* (\d{4})-(\d{2})-(\d{2})T(\d{2}):(\d{2}):(\d{2}(?:\.\d+)?)Z?  as a whole */
    if (end - s < 19 || s[4] != '-' || s[7] != '-' || s[10] != 'T' || s[13] != ':' || s[16] != ':') return 1;
    const int year = digits(s, 4), month = digits(s + 5, 2), day = digits(s + 8, 2);
    const int hour = digits(s + 11, 2), minute = digits(s + 14, 2);
    if (year < 0 || month < 0 || day < 0 || hour < 0 || minute < 0 || digits(s + 17, 2) < 0) return 1;
    const char *sec = s + 17, *p = s + 19;
    if (p < end && *p == '.') {
        const char *f = ++p;
        while (p < end && is_digit(*p)) p++;
        if (p == f) return 1;
    }
    if (p < end && *p == 'Z') p++;
    if (p != end) return 1;
    const size_t n_sec = (size_t)(p - sec) - (p[-1] == 'Z');
    const double second = seconds_value(sec, n_sec);
    if (!(1 <= month && month <= 12)) return 1;
    const int days = DAYS_IN_MONTH[month - 1] + (month == 2 && is_leap(year) ? 1 : 0);
    if (!(1 <= day && day <= days)) return 1;
    if (hour > 23 || minute > 59 || second >= 60.0) return 1;
    *jd = ts_jd_midnight(year, month, day)
          + ((double)hour * 3600.0 + (double)minute * 60.0 + second) / TS_SECONDS_PER_DAY;
    return 0;
}

/* ------------------------------------------------------------------ years, centuries, GMST */

int64_t ts_calendar_year(double jd)
{
    /* Richards (2013) / Meeus ch. 7 inverse, integer part only */
    const int64_t j = (int64_t)floor(jd + 0.5);
    const int64_t f = j + 1401 + py_floordiv(py_floordiv(4 * j + 274277, 146097) * 3, 4) - 38;
    const int64_t e = 4 * f + 3;
    const int64_t h = 5 * py_floordiv(py_floormod(e, 1461), 4) + 2;
    const int64_t month = py_floormod(py_floordiv(h, 153) + 2, 12) + 1;
    return py_floordiv(e, 1461) - 4716 + py_floordiv(12 + 2 - month, 12);
}

double ts_decimal_year(double jd)
{
    const int64_t year = ts_calendar_year(jd);
    const double start = ts_jd_midnight(year, 1, 1);
    return (double)year + (jd - start) / (ts_jd_midnight(year + 1, 1, 1) - start);
}

double ts_centuries_tt(double jd_utc)
{
    return (jd_utc + TS_TT_MINUS_UTC / TS_SECONDS_PER_DAY - TS_JD_J2000) / TS_DAYS_PER_CENTURY;
}

double ts_gmst(double jd_ut1)
{
    const double d = jd_ut1 - TS_JD_J2000;
    const double t = d / TS_DAYS_PER_CENTURY;
    /* 876600 h T = 86400 s per day since J2000: whole days are whole turns, keep the fraction */
    const double seconds = (67310.54841 + TS_SECONDS_PER_DAY * (d - floor(d)))
                           + (8640184.812866 + (0.093104 - 6.2e-6 * t) * t) * t;
    return py_mod(seconds, TS_SECONDS_PER_DAY) * (TS_TWO_PI / TS_SECONDS_PER_DAY);
}
