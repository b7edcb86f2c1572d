/* sun.h: the sun's position, Astronomical Almanac low-precision formulae precessed to the
   inertial frame (sun.c has the equations and the accuracy). */
#ifndef ADCS_SUN_H
#define ADCS_SUN_H

#define AU 149597870700.0            /* m, IAU 2012 Resolution B2 */
#define R_SUN 695700000.0            /* m, IAU 2015 Resolution B3 nominal solar radius */

/* geocentric sun position (m) in the mean equator and equinox of date */
void sun_position_mod(double jd_utc, double r[3]);
/* geocentric sun position (m) in the inertial frame (GCRF ~ J2000) */
void sun_position_I(double jd_utc, double r[3]);
/* unit vector from the Earth's centre to the sun, inertial frame */
void sun_direction_I(double jd_utc, double u[3]);

#endif
