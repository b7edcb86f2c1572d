/* frames.c: reference frames.

   Inertial frame I: GCRF, treated as J2000 (the 17-mas frame bias between them is neglected).
   All matrices C_XI are direction-cosine matrices with v_X = C_XI v_I; their rows are the X
   axes written in I (project convention, README).

   Local orbital frame O of Carrara et al. (CONASAT): x_O = r/|r| (zenith), z_O = h/|h| (orbit
   normal, h = r x v), y_O = z_O x x_O (along-track on a circular orbit).
   LVLH frame L of Dumitriu and Secara (Goliat): z_L = -r/|r| (nadir), y_L = -h/|h|,
   x_L = y_L x z_L (along-track on a circular orbit). On any orbit L relabels O:
   x_L = y_O, y_L = -z_O, z_L = -x_O.

   Inertial -> Earth-fixed (Vallado 4th ed., sec. 3.7, IAU-76/FK5 reduction without nutation and
   polar motion):

       C_EI = R3(GMST) P^T,   P^T = R3(-z) R2(theta) R3(-zeta)      (J2000 -> mean of date)

   with the IAU 1976 precession angles (Lieske et al. 1977; Vallado eq. 3-88), T in TT centuries:

       zeta  = 2306.2181" T + 0.30188" T^2 + 0.017998" T^3
       theta = 2004.3109" T - 0.42665" T^2 - 0.041833" T^3
       z     = 2306.2181" T + 1.09468" T^2 + 0.018203" T^3

   and GMST from ts_gmst (IAU 1982, UT1 = UTC). R_n are elementary frame rotations.

   Neglected, and the size of each as an angle of the Earth-fixed frame: nutation (|dpsi| < 17.3",
   |deps| < 9.3"; with the equation of the equinoxes they move the frame by up to ~20"),
   UT1 - UTC (< 0.9 s of rotation, < 13.5"), polar motion (< 0.5"), frame bias (0.02"). The bound
   is about 35" (1.7e-4 rad, 1.2 km of position at 7000 km). Against astropy GCRS -> ITRS
   (IAU 2006/2000A, IERS UT1 and polar motion) 2020-2026: 7-9" (tests/models/common/test_frames.py). The
   precession matrix equals ERFA's pmat76 to 2e-16. */
#include <math.h>

#include "frames.h"
#include "timescales.h"

void frames_orbit_frame(const double r[3], const double v[3], double c[9])
{
    const double rx = r[0], ry = r[1], rz = r[2], vx = v[0], vy = v[1], vz = v[2];
    const double rn = sqrt(rx * rx + ry * ry + rz * rz);
    const double x1 = rx / rn, x2 = ry / rn, x3 = rz / rn;
    const double hx = ry * vz - rz * vy, hy = rz * vx - rx * vz, hz = rx * vy - ry * vx;   /* h = r x v */
    const double hn = sqrt(hx * hx + hy * hy + hz * hz);
    const double z1 = hx / hn, z2 = hy / hn, z3 = hz / hn;
    c[0] = x1; c[1] = x2; c[2] = x3;
    c[3] = z2 * x3 - z3 * x2; c[4] = z3 * x1 - z1 * x3; c[5] = z1 * x2 - z2 * x1;
    c[6] = z1; c[7] = z2; c[8] = z3;
}

void frames_lvlh_frame(const double r[3], const double v[3], double c[9])
{
    double o[9];
    frames_orbit_frame(r, v, o);
    c[0] = o[3]; c[1] = o[4]; c[2] = o[5];
    c[3] = -o[6]; c[4] = -o[7]; c[5] = -o[8];
    c[6] = -o[0]; c[7] = -o[1]; c[8] = -o[2];
}

void frames_precession_angles(double jd_utc, double angles[3])
{
    const double t = ts_centuries_tt(jd_utc);
    angles[0] = ((0.017998 * t + 0.30188) * t + 2306.2181) * t * FRAMES_ARCSEC;
    angles[1] = ((-0.041833 * t - 0.42665) * t + 2004.3109) * t * FRAMES_ARCSEC;
    angles[2] = ((0.018203 * t + 1.09468) * t + 2306.2181) * t * FRAMES_ARCSEC;
}

void frames_r3_r2_r3(double a1, double a2, double a3, double c[9])
{
    const double c1 = cos(a1), s1 = sin(a1), c2 = cos(a2), s2 = sin(a2), c3 = cos(a3), s3 = sin(a3);
    c[0] = c3 * c2 * c1 - s3 * s1; c[1] = c3 * c2 * s1 + s3 * c1; c[2] = -c3 * s2;
    c[3] = -s3 * c2 * c1 - c3 * s1; c[4] = -s3 * c2 * s1 + c3 * c1; c[5] = s3 * s2;
    c[6] = s2 * c1; c[7] = s2 * s1; c[8] = c2;
}

void frames_mod_from_j2000(double jd_utc, double c[9])
{
    double p[3];
    frames_precession_angles(jd_utc, p);
    frames_r3_r2_r3(-p[0], p[1], -p[2], c);
}

void frames_eci_to_ecef(double jd_utc, double c[9])
{
    double p[3];
    frames_precession_angles(jd_utc, p);
    /* R3(GMST) R3(-z) = R3(GMST - z) */
    frames_r3_r2_r3(-p[0], p[1], ts_gmst(jd_utc) - p[2], c);
}
