/* timescales.h: Julian date from an ISO UTC string, decimal year, TT centuries, Greenwich mean
   sidereal time (timescales.c has the equations).

   Leap seconds are not represented: a UTC day is 86400 s. UT1 is taken equal to UTC. The day
   numbers are held in 64-bit integers: ts_calendar_year and ts_decimal_year are defined for
   |jd| < TS_JD_LIMIT. */
#ifndef ADCS_TIMESCALES_H
#define ADCS_TIMESCALES_H

#include <stdint.h>

#define TS_JD_J2000 2451545.0          /* 2000-01-01T12:00:00 TT, the J2000.0 epoch */
#define TS_DAYS_PER_CENTURY 36525.0
#define TS_SECONDS_PER_DAY 86400.0
#define TS_TT_MINUS_UTC 69.184         /* s: TAI - UTC = 37 s (since 2017-01-01) + 32.184 s */
#define TS_TWO_PI (2.0 * 3.141592653589793)
#define TS_JD_LIMIT 1e12

/* The UTC Julian date of 'YYYY-MM-DDTHH:MM:SS[.fff][Z]' (surrounding white space allowed) into
   *jd: 0, or 1 (jd unset) for a malformed text or an impossible date or time of day. */
int ts_jd_from_iso(const char *text, double *jd);
/* JD at 0h of a proleptic Gregorian calendar date (Fliegel & Van Flandern 1968, integer form) */
double ts_jd_midnight(int64_t year, int64_t month, int64_t day);
/* the Gregorian year containing the instant jd */
int64_t ts_calendar_year(double jd);
/* year + the fraction of that calendar year elapsed at jd (IGRF's time argument) */
double ts_decimal_year(double jd);
/* Julian centuries of TT since J2000.0 (TT = UTC + 69.184 s, valid since 2017) */
double ts_centuries_tt(double jd_utc);
/* Greenwich mean sidereal time (rad, in [0, 2 pi)), IAU 1982 */
double ts_gmst(double jd_ut1);

#endif
