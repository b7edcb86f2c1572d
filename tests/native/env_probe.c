/* env_probe.c: fmus/common/env_kernel.h's functions exported one by one, for
   tests/test_field_kernel.py to compare each with its Python twin (built there with the
   kernels' flags: fmus/native/loader.py kernel_binary). */
#include "env_kernel.h"

#define EXPORT __attribute__((visibility("default")))

EXPORT double probe_decimal_year(double jd) { return env_decimal_year(jd); }
EXPORT double probe_gmst(double jd) { return env_gmst(jd); }
EXPORT double probe_centuries_tt(double jd) { return env_centuries_tt(jd); }
EXPORT void probe_eci_to_ecef(double jd, double *c) { env_eci_to_ecef(jd, c); }
EXPORT void probe_sun_position_I(double jd, double *s) { env_sun_position_I(jd, s); }
EXPORT void probe_sun_direction_I(double jd, double *s) { env_sun_direction_I(jd, s); }
EXPORT double probe_density(double altitude) { return env_density(altitude); }
EXPORT void probe_gravity_accel(const double *r, int j2_on, double *a) { env_gravity_accel(r, j2_on, a); }
