/* grid.h: the plant's orbit and environment on a fixed time grid, computed ahead of the
   attitude integration and interpolated inside it (grid.c has the equations and the errors). */
#ifndef ADCS_PLANT_GRID_H
#define ADCS_PLANT_GRID_H

#include <stdint.h>

#include "geomagnetic.h"

/* One grid point: the orbit state and gravity, the field, the sun, 1/2 rho Cd A, the
   gravity-gradient vector and its rate, and what the torques read (env: B_I, g, f). */
typedef struct {
    double r[3], v[3], a[3], B[3], r_sun[3], g[3], g_dot[3], env[9], rho_k;
} PlantGridPoint;

typedef struct {
    double jd0;              /* UTC Julian date of t0 */
    double T;                /* period, m integrator steps */
    int64_t m;
    double aero_k;           /* 1/2 Cd A, 0 with the aerodynamic torque off */
    int32_t j2_on, gg_on, corotating, pad;
    GeoField field;
    int64_t k;               /* the current interval is [t_k, t_k+1], t_k = t0 + k T */
    PlantGridPoint p0, p1;
    /* the interval's interpolants: cubic Hermite of r, v, g (per component c0..c3, in
       u = (t - t_k) / T), the changes of B, r_sun and rho_k */
    double cr[12], cv[12], cg[12], dB[3], ds[3], drho;
} PlantGrid;

/* The point of index k at the orbit state (r, v): 0, or 1 when the date is outside the field
   model's years (the point is then incomplete). */
int plant_grid_point(PlantGrid *g, int64_t k, const double r[3], const double v[3], PlantGridPoint *p);
/* the interpolants of [p0, p1] */
void plant_grid_coefficients(PlantGrid *g);
/* Move to the next interval: one orbit RK4 step of T from p1 and its point. 0, or 1 (the grid
   unchanged) when that point's date is outside the field model's years. */
int plant_grid_advance(PlantGrid *g);
/* the torques' environment (B_I, g, f) at t_k + u T, u in [0, 1] */
void plant_grid_env(const PlantGrid *g, double u, double e[9]);
/* r, v, B_I and r_sun at t_k + u T, u in [0, 1] */
void plant_grid_state(const PlantGrid *g, double u, double r[3], double v[3], double B[3], double r_sun[3]);
/* height above the WGS-84 ellipsoid to first order in the flattening */
double plant_altitude(const double r[3]);

#endif
