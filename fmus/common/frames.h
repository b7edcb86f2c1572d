/* frames.h: local orbital frames of the two source papers, and inertial -> Earth-fixed (frames.c has
   the definitions and the accuracy).

   Matrices C_XI are direction-cosine matrices, v_X = C_XI v_I, row-major: their rows are the
   X axes written in I. */
#ifndef ADCS_FRAMES_H
#define ADCS_FRAMES_H

#define FRAMES_ARCSEC (3.141592653589793 / (180.0 * 3600.0))

/* C_OI of the local orbital frame of Carrara et al., CONASAT (x zenith, z orbit normal,
   y = z x x) */
void frames_orbit_frame(const double r[3], const double v[3], double c[9]);
/* C_LI of the LVLH frame of Dumitriu and Secara, Goliat (z nadir, y = -h/|h|, x = y x z) */
void frames_lvlh_frame(const double r[3], const double v[3], double c[9]);
/* IAU 1976 precession angles (zeta, theta, z) in rad at a UTC Julian date */
void frames_precession_angles(double jd_utc, double angles[3]);
/* R3(a3) R2(a2) R3(a1), elementary frame rotations */
void frames_r3_r2_r3(double a1, double a2, double a3, double c[9]);
/* C_MI: J2000 -> mean equator and equinox of date (IAU 1976 precession) */
void frames_mod_from_j2000(double jd_utc, double c[9]);
/* C_EI: inertial (J2000) -> Earth-fixed, precession + GMST */
void frames_eci_to_ecef(double jd_utc, double c[9]);

#endif
