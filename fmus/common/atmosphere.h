/* atmosphere.h: exponential atmospheric density (atmosphere.c has the model and its table). */
#ifndef ADCS_ATMOSPHERE_H
#define ADCS_ATMOSPHERE_H

/* density (kg/m^3) at a geodetic altitude (m) */
double atm_density(double altitude_m);

#endif
