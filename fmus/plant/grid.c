/* grid.c: the plant's orbit and environment on a fixed time grid, computed ahead of the
   attitude integration and interpolated inside it.

   Grid: t_k = t0 + k T, T = m dt (dt = integrator_step, m = env_period / dt a whole number).
   The orbit does not depend on the attitude, so it is propagated on its own: classical RK4 with
   step T from grid point to grid point, r_dot = v, v_dot = a(r) (two-body + optional J2,
   orbit_rk4_step). At each grid point the plant evaluates, once:
     a_k = a(r_k),  B_k = geo_field_I(r_k, jd_k),  r_sun,k = sun_position_I(jd_k),
     rho_k = 1/2 rho Cd A at the point's height (aero on; atm_density),
     g_k = sqrt(3 mu / |r_k|^5) r_k  and its rate  g_dot = sqrt(3 mu / |r|^5) (v - 5/2 (r.v / r^2) r).
   Between t_k and t_k+1, with u = (t - t_k) / T in [0, 1]:
     r(u), v(u), g(u)   cubic Hermite on the values and rates at both ends (r with v, v with a,
                        g with g_dot)
     B_I(u), r_sun(u), rho(u)   linear.
   Errors at T = 1 s on the 630 km orbit (README; tests/models/plant/test_environment.py): B_I within
   0.02 nT of the field evaluated at every sub-step (x T^2 for other T); r, v, g at round-off
   level next to the RK4 propagation error (Hermite remainder T^4/384 max|x''''| ~ 2e-8 m for r).

   Where the model asks: at u = j2 / (2m) for whole communication steps (RK4 stages sit at whole
   and half sub-steps, so the same u whatever the communication step; u = 0 and 1 give the grid
   points themselves), at any u in between for other steps (plant.c). The interpolants are the
   same either way.

   What the torques need at an instant (env, inertial axes, 9 numbers): B_I; g, so that the
   gravity-gradient torque is g_B x J_B g_B (= 3 mu / |r|^5 (r_B x J_B r_B)); and
   f = -rho_k |v_rel| v_rel, the aerodynamic force (v_rel = v, or v - w_E x r when co-rotating),
   from the interpolated r, v and rho.

   The operations are the reference Python's (fmus/plant/environment_grid.py before the port),
   in its order, so the same bits. */
#include <math.h>

#include "atmosphere.h"
#include "grid.h"
#include "orbit.h"
#include "sun.h"
#include "timescales.h"

#define FLATTENING (1.0 / 298.257223563)   /* WGS-84 */

double plant_altitude(const double r[3])
{
    /* |r| - R (1 - f sin^2 phi), phi the geocentric latitude: an error of order f^2 R ~ 100 m,
       0.1 % in the density at 600 km, far below the exponential model's own error */
    const double rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const double s = r[2] / rn;
    return rn - R_EARTH * (1.0 - FLATTENING * s * s);
}

static void force(const PlantGrid *g, const double r[3], const double v[3], double rho_k, double f[3])
{
    if (rho_k == 0.0) {
        f[0] = f[1] = f[2] = 0.0;
        return;
    }
    double vx = v[0], vy = v[1];
    const double vz = v[2];
    if (g->corotating) {
        const double ux = vx + OMEGA_EARTH * r[1], uy = vy - OMEGA_EARTH * r[0];
        vx = ux;
        vy = uy;
    }
    const double k = -rho_k * sqrt(vx * vx + vy * vy + vz * vz);
    f[0] = k * vx;
    f[1] = k * vy;
    f[2] = k * vz;
}

int plant_grid_point(PlantGrid *g, int64_t k, const double r[3], const double v[3], PlantGridPoint *p)
{
    const double jd = g->jd0 + (double)k * g->T / TS_SECONDS_PER_DAY;
    for (int i = 0; i < 3; i++) {
        p->r[i] = r[i];
        p->v[i] = v[i];
    }
    orbit_gravity_accel(r, g->j2_on, p->a);
    if (geo_field_I(&g->field, r, jd, p->B)) return 1;
    sun_position_I(jd, p->r_sun);
    p->rho_k = g->aero_k != 0.0 ? g->aero_k * atm_density(plant_altitude(r)) : 0.0;
    if (g->gg_on) {
        const double rx = r[0], ry = r[1], rz = r[2];
        const double r2 = rx * rx + ry * ry + rz * rz;
        const double kg = sqrt(3.0 * MU_EARTH / (r2 * r2 * sqrt(r2)));
        const double c = 2.5 * (rx * v[0] + ry * v[1] + rz * v[2]) / r2;
        for (int i = 0; i < 3; i++) {
            p->g[i] = kg * r[i];
            p->g_dot[i] = kg * (v[i] - c * r[i]);
        }
    } else {
        for (int i = 0; i < 3; i++) p->g[i] = p->g_dot[i] = 0.0;
    }
    for (int i = 0; i < 3; i++) {
        p->env[i] = p->B[i];
        p->env[3 + i] = p->g[i];
    }
    force(g, r, v, p->rho_k, p->env + 6);
    return 0;
}

/* per component (c0, c1, c2, c3) of x(u) = c0 + u (c1 + u (c2 + u c3)), the cubic with
   x(0) = x0, x(1) = x1 and dx/dt = d0, d1 at the ends (t = t_k + u T) */
static void hermite(const double x0[3], const double d0[3], const double x1[3], const double d1[3], double T,
                    double c[12])
{
    for (int i = 0; i < 3; i++, c += 4) {
        const double a = x0[i], da = d0[i], b = x1[i], db = d1[i];
        c[0] = a;
        c[1] = T * da;
        c[2] = 3.0 * (b - a) - T * (2.0 * da + db);
        c[3] = 2.0 * (a - b) + T * (da + db);
    }
}

static double horner(const double c[4], double u)
{
    return c[0] + u * (c[1] + u * (c[2] + u * c[3]));
}

void plant_grid_coefficients(PlantGrid *g)
{
    const PlantGridPoint *p0 = &g->p0, *p1 = &g->p1;
    hermite(p0->r, p0->v, p1->r, p1->v, g->T, g->cr);
    hermite(p0->v, p0->a, p1->v, p1->a, g->T, g->cv);
    hermite(p0->g, p0->g_dot, p1->g, p1->g_dot, g->T, g->cg);
    for (int i = 0; i < 3; i++) {
        g->dB[i] = p1->B[i] - p0->B[i];
        g->ds[i] = p1->r_sun[i] - p0->r_sun[i];
    }
    g->drho = p1->rho_k - p0->rho_k;
}

int plant_grid_advance(PlantGrid *g)
{
    double r[3], v[3];
    PlantGridPoint p;
    orbit_rk4_step(g->p1.r, g->p1.v, g->T, g->j2_on, r, v);
    if (plant_grid_point(g, g->k + 2, r, v, &p)) return 1;
    g->k += 1;
    g->p0 = g->p1;
    g->p1 = p;
    plant_grid_coefficients(g);
    return 0;
}

void plant_grid_env(const PlantGrid *g, double u, double e[9])
{
    if (u == 0.0 || u == 1.0) {
        const double *pe = u == 0.0 ? g->p0.env : g->p1.env;
        for (int i = 0; i < 9; i++) e[i] = pe[i];
        return;
    }
    for (int i = 0; i < 3; i++) {
        e[i] = g->p0.B[i] + u * g->dB[i];
        e[3 + i] = horner(g->cg + 4 * i, u);
    }
    if (g->aero_k != 0.0) {
        double r[3], v[3];
        for (int i = 0; i < 3; i++) {
            r[i] = horner(g->cr + 4 * i, u);
            v[i] = horner(g->cv + 4 * i, u);
        }
        force(g, r, v, g->p0.rho_k + u * g->drho, e + 6);
    } else {
        e[6] = e[7] = e[8] = 0.0;
    }
}

void plant_grid_state(const PlantGrid *g, double u, double r[3], double v[3], double B[3], double r_sun[3])
{
    if (u == 0.0 || u == 1.0) {
        const PlantGridPoint *p = u == 0.0 ? &g->p0 : &g->p1;
        for (int i = 0; i < 3; i++) {
            r[i] = p->r[i];
            v[i] = p->v[i];
            B[i] = p->B[i];
            r_sun[i] = p->r_sun[i];
        }
        return;
    }
    for (int i = 0; i < 3; i++) {
        r[i] = horner(g->cr + 4 * i, u);
        v[i] = horner(g->cv + 4 * i, u);
        B[i] = g->p0.B[i] + u * g->dB[i];
        r_sun[i] = g->p0.r_sun[i] + u * g->ds[i];
    }
}
