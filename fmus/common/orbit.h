/* orbit.h: Keplerian elements <-> inertial state, two-body + J2 gravity, its RK4 step, period
   and J2 nodal rate (orbit.c has the equations and conventions).

   Frame: the inertial frame I (GCRF, treated as J2000). Units m, m/s, rad. Elements are
   (a, e, i, raan, argp, nu); elliptic orbits only (0 <= e < 1). */
#ifndef ADCS_ORBIT_H
#define ADCS_ORBIT_H

/* EGM2008 / WGS-84 */
#define MU_EARTH 3.986004418e14      /* m^3/s^2, GM */
#define R_EARTH 6378137.0            /* m, equatorial radius (also the J2 reference radius) */
#define J2 1.0826261738522e-3        /* J2 = -sqrt(5) Cbar20, Cbar20 = -4.84165143790815e-4 */
#define OMEGA_EARTH 7.292115e-5      /* rad/s, mean rotation rate */

/* two-body period (s) of the semi-major axis a (m) */
double orbit_period(double a, double mu);
/* secular J2 rate of the right ascension of the ascending node (rad/s) */
double orbit_raan_rate_j2(double a, double e, double i);
void orbit_elements_to_rv(double a, double e, double i, double raan, double argp, double nu, double mu,
                          double r[3], double v[3]);
/* el = (a, e, i, raan, argp, nu), angles in [0, 2 pi), i in [0, pi] (orbit.c: the conventions
   at e = 0 and i = 0) */
void orbit_rv_to_elements(const double r[3], const double v[3], double mu, double el[6]);
/* two-body (+ J2 when j2_on) gravitational acceleration (m/s^2) at the inertial r (m) */
void orbit_gravity_accel(const double r[3], int j2_on, double a[3]);
/* one classical RK4 step of length dt of r' = v, v' = orbit_gravity_accel(r) */
void orbit_rk4_step(const double r[3], const double v[3], double dt, int j2_on, double r_out[3],
                    double v_out[3]);

#endif
