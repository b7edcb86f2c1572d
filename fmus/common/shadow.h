/* shadow.h: the Earth's conical umbra and penumbra (shadow.c has
   the equations and the error budget). */
#ifndef ADCS_SHADOW_H
#define ADCS_SHADOW_H

/* fraction (0..1) of the solar disc visible from the inertial position r_I (m), the sun at
   r_sun_I (m) */
double shadow_illumination(const double r_I[3], const double r_sun_I[3]);

#endif
