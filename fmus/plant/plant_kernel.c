/* plant_kernel.c: the plant's per-step hot path in C (fmus/common/kernels.py).

   The twin of model.py's sub-step loop (PlantModel.step_state: wheel torque laws of
   wheels.py, dynamics.rk4 with environment_grid.env interpolation) and of PlantModel.outputs
   (with rotation.euler_from_dcm and quat_from_dcm). Same equations,
   same operations in the same order, so the same bits: each expression below is the Python
   one with its implicit left-to-right grouping made explicit where it matters. Compiled as
   ISO C11 with -ffp-contract=off (no fused multiply-add) against the libm that Python's math
   module calls. tests/test_plant_kernel.py compares the two with ==.

   The environment grid (environment_grid.py) lives here too while the kernel runs: with the
   IGRF field, plant_run advances it itself (orbit RK4 step, field, sun, density, gravity
   gradient and the interval's coefficients: grid_advance, with env_kernel.h's models). It
   stops instead, for the model to advance the Python grid and load the interval (kernel.py),
   when the Python must: the dipole field, a date outside the IGRF's years (the Python raises
   its error), a point that is not finite (where the Python may raise). */
#include <math.h>
#include <stdint.h>

#include "env_kernel.h"
#include "rotation_kernel.h"

#define EXPORT __attribute__((visibility("default")))
#define MAXW 4            /* interface.MAX_WHEELS */
#define NB 7              /* dynamics.N_BASE: q (4), H_B (3) */
#define N_OUT 63          /* the interface's output scalars */
#define OMEGA_REST 1e-9   /* wheels.OMEGA_REST */
#define FLATTENING (1.0 / 298.257223563)  /* environment_grid._FLATTENING (WGS-84) */

typedef struct {  /* environment_grid.GridPoint */
    double r[3], v[3], a[3], B[3], r_sun[3], g[3], g_dot[3], env[9], rho_k;
} grid_point;

typedef struct {
    /* constants (kernel.py load_constants) */
    double J[9], Jp[9], Jpi[9], gg_diag[3], cp[3], m_res[3], nadir[3], q_OL[4];
    double ax[MAXW], ay[MAXW], az[MAXW], jw[MAXW], visc[MAXW];
    double tau_max[MAXW], h_max[MAXW], coulomb[MAXW], stick[MAXW];
    double dt, aero_k;
    int32_t n, m, J_diag, Jp_diag, gg_on, viscous, has_coulomb, has_friction, corotating, j2_on;
    /* the grid: its epoch and period, the IGRF tables when grid_advance runs (grid_c) */
    double jd0, T;
    env_field_tables field;
    int32_t grid_c, grid_pad;
    /* the grid interval [t_k, t_k+1] (load_interval, grid_advance): its end points and the
       coefficients (EnvironmentGrid._coefficients; tc = torque_coef) */
    int64_t k;
    grid_point p0, p1;
    double tc[18], cr[12], cv[12], drho, dB[3], ds[3];
    /* state: y = (q_BI, H_B, h), N sub-steps since t0, e the torques' environment at t */
    int64_t N;
    double y[NB + MAXW], e[9];
    /* the communication step in progress: its inputs, sub-steps done, torques */
    double m_B[3], cmd[MAXW];
    int32_t failed[MAXW], sub, constant;
    double m_tot[3], tau[MAXW], acc[MAXW], tau_avg[MAXW];
    double out[N_OUT];
    /* the fused loop's step (plant_fused_step): magnetorquer limits, sub-steps per step */
    double mtq_max[3];
    int32_t fused_n_sub, fused_pad;
} plant_ws;

EXPORT int64_t plant_ws_size(void) { return (int64_t)sizeof(plant_ws); }

/* ------------------------------------------------------------ wheels.py */
static double motor_torque(double cmd, int failed, double tau_max, double h, double h_max, double dt) {
    if (failed) return 0.0;
    double tau = cmd > tau_max ? tau_max : cmd < -tau_max ? -tau_max : cmd;
    if (tau > 0.0) {
        double room = (h_max - h) / dt;
        return tau <= room ? tau : (0.0 > room ? 0.0 : room);       /* max(room, 0.0) */
    }
    if (tau < 0.0) {
        double room = (-h_max - h) / dt;
        return tau >= room ? tau : (0.0 < room ? 0.0 : room);       /* min(room, 0.0) */
    }
    return tau;
}

static double coulomb_torque(double omega, double tau_motor, double tau_c) {
    if (omega > OMEGA_REST) return -tau_c;
    if (omega < -OMEGA_REST) return tau_c;
    if (-tau_c <= tau_motor && tau_motor <= tau_c) return -tau_motor;
    return tau_motor > 0.0 ? -tau_c : tau_c;
}

static int sticks(double om0, double om1, double tau_motor, double tau_c) {
    if (fabs(tau_motor) > tau_c) return 0;
    return fabs(om0) <= OMEGA_REST || ((om0 > 0.0) != (om1 > 0.0));
}

/* ------------------------------------------------------------ dynamics.py */
static void body_rate(const plant_ws *w, const double *y, double *out) {
    double Hx = y[4], Hy = y[5], Hz = y[6];
    for (int i = 0; i < w->n; i++) {
        double h = y[NB + i];
        Hx -= w->ax[i] * h;
        Hy -= w->ay[i] * h;
        Hz -= w->az[i] * h;
    }
    const double *J = w->Jpi;
    out[0] = J[0] * Hx + J[1] * Hy + J[2] * Hz;
    out[1] = J[3] * Hx + J[4] * Hy + J[5] * Hz;
    out[2] = J[6] * Hx + J[7] * Hy + J[8] * Hz;
}

static void wheel_speeds(const plant_ws *w, const double *y, const double *rate, double *out) {
    for (int i = 0; i < w->n; i++)
        out[i] = y[NB + i] / w->jw[i] - (w->ax[i] * rate[0] + w->ay[i] * rate[1] + w->az[i] * rate[2]);
}

/* dynamics.external_torque (diag = 0) and its copy written out in dynamics.rk4 (diag = J_diag,
   where a diagonal J_B takes the gg_diag form): the torque of the dipole m, the gravity
   gradient and the drag for the attitude matrix c (row-major) and the environment e. */
static void external_torque(const plant_ws *w, const double *c, const double *e, const double *m, int diag, double *g) {
    const double mx = m[0], my = m[1], mz = m[2], *J = w->J, *K = w->gg_diag, *cp = w->cp;
    double gx = 0.0, gy = 0.0, gz = 0.0;
    if (mx != 0.0 || my != 0.0 || mz != 0.0) {
        double Bx = c[0] * e[0] + c[1] * e[1] + c[2] * e[2];
        double By = c[3] * e[0] + c[4] * e[1] + c[5] * e[2];
        double Bz = c[6] * e[0] + c[7] * e[1] + c[8] * e[2];
        gx = my * Bz - mz * By; gy = mz * Bx - mx * Bz; gz = mx * By - my * Bx;
    }
    if (w->gg_on) {
        double ux = c[0] * e[3] + c[1] * e[4] + c[2] * e[5];
        double uy = c[3] * e[3] + c[4] * e[4] + c[5] * e[5];
        double uz = c[6] * e[3] + c[7] * e[4] + c[8] * e[5];
        if (diag) {
            gx += K[0] * uy * uz;
            gy += K[1] * uz * ux;
            gz += K[2] * ux * uy;
        } else {
            double jx = J[0] * ux + J[1] * uy + J[2] * uz;
            double jy = J[3] * ux + J[4] * uy + J[5] * uz;
            double jz = J[6] * ux + J[7] * uy + J[8] * uz;
            gx += uy * jz - uz * jy;
            gy += uz * jx - ux * jz;
            gz += ux * jy - uy * jx;
        }
    }
    if (w->aero_k != 0.0) {
        double fx = c[0] * e[6] + c[1] * e[7] + c[2] * e[8];
        double fy = c[3] * e[6] + c[4] * e[7] + c[5] * e[8];
        double fz = c[6] * e[6] + c[7] * e[7] + c[8] * e[8];
        gx += cp[1] * fz - cp[2] * fy;
        gy += cp[2] * fx - cp[0] * fz;
        gz += cp[0] * fy - cp[1] * fx;
    }
    g[0] = gx; g[1] = gy; g[2] = gz;
}

static void rk4(plant_ws *w, const double *tau_w, const double *e0, const double *e1, const double *e2) {
    double *y = w->y;
    const int nw = w->n, visc = w->viscous, J_diag = w->J_diag, Jp_diag = w->Jp_diag;
    const double dt = w->dt, *I = w->Jpi;
    double q1 = y[0], q2 = y[1], q3 = y[2], q4 = y[3], H1 = y[4], H2 = y[5], H3 = y[6];
    const double *hs = y + NB;
    double Hwx = 0.0, Hwy = 0.0, Hwz = 0.0, Twx = 0.0, Twy = 0.0, Twz = 0.0;
    double dh[MAXW] = {0.0}, sh[MAXW] = {0.0}, stage_h[MAXW] = {0.0};
    if (!visc) {
        for (int i = 0; i < nw; i++) {
            Hwx += w->ax[i] * hs[i];
            Hwy += w->ay[i] * hs[i];
            Hwz += w->az[i] * hs[i];
            Twx += w->ax[i] * tau_w[i];
            Twy += w->ay[i] * tau_w[i];
            Twz += w->az[i] * tau_w[i];
        }
    }
    double d1 = 0.0, d2 = 0.0, d3 = 0.0, d4 = 0.0, d5 = 0.0, d6 = 0.0, d7 = 0.0;
    double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, s5 = 0.0, s6 = 0.0, s7 = 0.0;
    const double hh = 0.5 * dt;
    const double cs[4] = {0.0, hh, hh, dt}, chs[4] = {0.0, 0.5 * hh, 0.5 * hh, hh}, wts[4] = {1.0, 2.0, 2.0, 1.0};
    const double *es[4] = {e0, e1, e1, e2};
    for (int st = 0; st < 4; st++) {
        const double c = cs[st], ch = chs[st], wt = wts[st], *e = es[st];
        double a1 = q1 + ch * d1, a2 = q2 + ch * d2, a3 = q3 + ch * d3, a4 = q4 + ch * d4;
        double G1 = H1 + c * d5, G2 = H2 + c * d6, G3 = H3 + c * d7;
        double Hx, Hy, Hz;
        if (visc) {
            Hx = Hy = Hz = 0.0;
            for (int i = 0; i < nw; i++) {
                double h = stage_h[i] = hs[i] + c * dh[i];
                Hx += w->ax[i] * h;
                Hy += w->ay[i] * h;
                Hz += w->az[i] * h;
            }
        } else {
            Hx = Hwx + c * Twx;
            Hy = Hwy + c * Twy;
            Hz = Hwz + c * Twz;
        }
        double Gx = G1 - Hx, Gy = G2 - Hy, Gz = G3 - Hz, b1, b2, b3;
        if (Jp_diag) {
            b1 = I[0] * Gx; b2 = I[4] * Gy; b3 = I[8] * Gz;
        } else {
            b1 = I[0] * Gx + I[1] * Gy + I[2] * Gz;
            b2 = I[3] * Gx + I[4] * Gy + I[5] * Gz;
            b3 = I[6] * Gx + I[7] * Gy + I[8] * Gz;
        }
        if (visc) {
            for (int i = 0; i < nw; i++) {
                double cv = w->visc[i];
                double tau = cv != 0.0 ? tau_w[i] - cv * (stage_h[i] / w->jw[i] - (w->ax[i] * b1 + w->ay[i] * b2 + w->az[i] * b3))
                                       : tau_w[i];
                dh[i] = tau;
                sh[i] += wt * tau;
            }
        }
        double xx = a1 * a1, yy = a2 * a2, zz = a3 * a3, ww = a4 * a4;
        double t1 = 2.0 * a1, t2 = 2.0 * a2, t3 = 2.0 * a3;
        double xy2 = t1 * a2, xz2 = t1 * a3, xw2 = t1 * a4, yz2 = t2 * a3, yw2 = t2 * a4, zw2 = t3 * a4;
        double c0 = ww + xx - yy - zz, c4 = ww - xx + yy - zz, c8 = ww - xx - yy + zz;
        double c1 = xy2 + zw2, c2 = xz2 - yw2, c3 = xy2 - zw2;
        double c5 = yz2 + xw2, c6 = xz2 + yw2, c7 = yz2 - xw2;
        const double cm[9] = {c0, c1, c2, c3, c4, c5, c6, c7, c8};
        double g[3];
        external_torque(w, cm, e, w->m_tot, J_diag, g);
        const double gx = g[0], gy = g[1], gz = g[2];
        d1 = b3 * a2 - b2 * a3 + b1 * a4;
        d2 = b1 * a3 - b3 * a1 + b2 * a4;
        d3 = b2 * a1 - b1 * a2 + b3 * a4;
        d4 = -(b1 * a1 + b2 * a2 + b3 * a3);
        d5 = gx - (b2 * G3 - b3 * G2);
        d6 = gy - (b3 * G1 - b1 * G3);
        d7 = gz - (b1 * G2 - b2 * G1);
        s1 += wt * d1; s2 += wt * d2; s3 += wt * d3; s4 += wt * d4;
        s5 += wt * d5; s6 += wt * d6; s7 += wt * d7;
    }
    const double k = dt / 6.0, kh = 0.5 * k;
    q1 = q1 + kh * s1; q2 = q2 + kh * s2; q3 = q3 + kh * s3; q4 = q4 + kh * s4;
    const double nq = sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
    y[0] = q1 / nq; y[1] = q2 / nq; y[2] = q3 / nq; y[3] = q4 / nq;
    y[4] = H1 + k * s5; y[5] = H2 + k * s6; y[6] = H3 + k * s7;
    for (int i = 0; i < nw; i++)
        y[NB + i] = visc ? hs[i] + k * sh[i] : hs[i] + dt * tau_w[i];
}

/* ------------------------------------------------------------ environment_grid.py */
static double horner(const double *c, double u) { return c[0] + u * (c[1] + u * (c[2] + u * c[3])); }

static void force(const plant_ws *w, double rx, double ry, double vx, double vy, double vz, double rho_k, double *f) {
    if (rho_k == 0.0) { f[0] = f[1] = f[2] = 0.0; return; }
    if (w->corotating) {
        double ux = vx + ENV_OMEGA_EARTH * ry, uy = vy - ENV_OMEGA_EARTH * rx;
        vx = ux; vy = uy;
    }
    double k = -rho_k * sqrt(vx * vx + vy * vy + vz * vz);
    f[0] = k * vx; f[1] = k * vy; f[2] = k * vz;
}

/* EnvironmentGrid.env: the torques' environment at t_k + j2 T / (2m) into out (9) */
static const double *env(const plant_ws *w, int j2, double *out) {
    if (j2 == 0) return w->p0.env;
    if (j2 == 2 * w->m) return w->p1.env;
    const double u = (double)j2 / (double)(2 * w->m), *c = w->tc;
    out[0] = c[0] + u * c[3]; out[1] = c[1] + u * c[4]; out[2] = c[2] + u * c[5];
    out[3] = horner(c + 6, u); out[4] = horner(c + 10, u); out[5] = horner(c + 14, u);
    if (w->aero_k != 0.0)
        force(w, horner(w->cr, u), horner(w->cr + 4, u), horner(w->cv, u), horner(w->cv + 4, u),
              horner(w->cv + 8, u), w->p0.rho_k + u * w->drho, out + 6);
    else
        out[6] = out[7] = out[8] = 0.0;
    return out;
}

static int all_finite(const double *x, int n) {
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

static double altitude(const double *r) {  /* environment_grid._altitude */
    const double rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const double s = r[2] / rn;
    return rn - ENV_R_EARTH * (1.0 - FLATTENING * s * s);
}

/* EnvironmentGrid._rk4: one RK4 step of length T of the orbit from the point p */
static void grid_rk4(const plant_ws *w, const grid_point *p, double *r, double *v) {
    const double T = w->T, hh = 0.5 * T, *r0 = p->r, *v0 = p->v, *a1 = p->a;
    double x[3], a2[3], a3[3], a4[3], v2[3], v3[3], v4[3];
    for (int i = 0; i < 3; i++) x[i] = r0[i] + hh * v0[i];
    env_gravity_accel(x, w->j2_on, a2);
    for (int i = 0; i < 3; i++) v2[i] = v0[i] + hh * a1[i];
    for (int i = 0; i < 3; i++) x[i] = r0[i] + hh * v2[i];
    env_gravity_accel(x, w->j2_on, a3);
    for (int i = 0; i < 3; i++) v3[i] = v0[i] + hh * a2[i];
    for (int i = 0; i < 3; i++) x[i] = r0[i] + T * v3[i];
    env_gravity_accel(x, w->j2_on, a4);
    for (int i = 0; i < 3; i++) v4[i] = v0[i] + T * a3[i];
    const double s = T / 6.0;
    for (int i = 0; i < 3; i++) {
        r[i] = r0[i] + s * (v0[i] + 2.0 * (v2[i] + v3[i]) + v4[i]);
        v[i] = v0[i] + s * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]);
    }
}

/* EnvironmentGrid._point: the grid point k at (r, v). Returns 1 where the Python must compute
   it: a date outside the field's years (the Python raises), or a value that is not finite
   (which an error of the Python's math module or a division by zero would have made: those
   give inf or NaN here, and they reach the point's values). */
static int grid_point_at(const plant_ws *w, int64_t k, const double *r, const double *v, grid_point *p) {
    const double jd = w->jd0 + (double)k * w->T / ENV_SECONDS_PER_DAY;
    for (int i = 0; i < 3; i++) { p->r[i] = r[i]; p->v[i] = v[i]; }
    env_gravity_accel(r, w->j2_on, p->a);
    if (env_field_I(&w->field, r, jd, p->B)) return 1;
    env_sun_position_I(jd, p->r_sun);
    p->rho_k = w->aero_k != 0.0 ? w->aero_k * env_density(altitude(r)) : 0.0;
    if (w->gg_on) {
        const double rx = r[0], ry = r[1], rz = r[2];
        const double r2 = rx * rx + ry * ry + rz * rz;
        const double kg = sqrt(3.0 * ENV_MU_EARTH / (r2 * r2 * sqrt(r2)));
        const double c = 2.5 * (rx * v[0] + ry * v[1] + rz * v[2]) / r2;
        for (int i = 0; i < 3; i++) { p->g[i] = kg * r[i]; p->g_dot[i] = kg * (v[i] - c * r[i]); }
    } else {
        for (int i = 0; i < 3; i++) p->g[i] = p->g_dot[i] = 0.0;
    }
    for (int i = 0; i < 3; i++) { p->env[i] = p->B[i]; p->env[3 + i] = p->g[i]; }
    force(w, r[0], r[1], v[0], v[1], v[2], p->rho_k, p->env + 6);
    return !all_finite((const double *)p, (int)(sizeof(grid_point) / sizeof(double)));
}

/* environment_grid._hermite, the three components into c[12] */
static void hermite(const double *x0, const double *d0, const double *x1, const double *d1, double T, double *c) {
    for (int i = 0; i < 3; i++, c += 4) {
        const double a = x0[i], da = d0[i], b = x1[i], db = d1[i];
        c[0] = a;
        c[1] = T * da;
        c[2] = 3.0 * (b - a) - T * (2.0 * da + db);
        c[3] = 2.0 * (a - b) + T * (da + db);
    }
}

static void grid_coefficients(plant_ws *w) {  /* EnvironmentGrid._coefficients */
    const grid_point *p0 = &w->p0, *p1 = &w->p1;
    hermite(p0->r, p0->v, p1->r, p1->v, w->T, w->cr);
    hermite(p0->v, p0->a, p1->v, p1->a, w->T, w->cv);
    hermite(p0->g, p0->g_dot, p1->g, p1->g_dot, w->T, w->tc + 6);
    for (int i = 0; i < 3; i++) {
        w->dB[i] = p1->B[i] - p0->B[i];
        w->ds[i] = p1->r_sun[i] - p0->r_sun[i];
        w->tc[i] = p0->B[i];
        w->tc[3 + i] = w->dB[i];
    }
    w->drho = p1->rho_k - p0->rho_k;
}

/* EnvironmentGrid.advance: 0 when done, 1 (nothing changed) when the Python must do it */
static int grid_advance(plant_ws *w) {
    double r[3], v[3];
    grid_point p;
    grid_rk4(w, &w->p1, r, v);
    if (grid_point_at(w, w->k + 2, r, v, &p)) return 1;
    w->k += 1;
    w->p0 = w->p1;
    w->p1 = p;
    grid_coefficients(w);
    return 0;
}

/* ------------------------------------------------------------ model.py: the step */
static void motor_torques(plant_ws *w, double *tau) {
    for (int i = 0; i < w->n; i++)
        tau[i] = motor_torque(w->cmd[i], w->failed[i], w->tau_max[i], w->y[NB + i], w->h_max[i], w->dt);
}

/* Run the communication step of n_sub sub-steps (inputs m_B, cmd, failed written by
   kernel.py) from where it stands. Returns 0 when the next sub-step needs a grid interval that
   the kernel does not compute (the Python advances the grid, load_interval, call again), 1 when
   the step is done (tau_avg and the outputs set), -1 when it is done but the state is not
   finite. */
EXPORT int plant_run(plant_ws *w, int n_sub);
EXPORT void plant_outputs(plant_ws *w);

int plant_run(plant_ws *w, int n_sub) {
    const int n = w->n;
    if (w->sub == 0) {
        for (int i = 0; i < 3; i++) w->m_tot[i] = w->m_B[i] + w->m_res[i];
        motor_torques(w, w->tau);
        int constant = !w->has_friction;
        const double span = (double)n_sub * w->dt;
        for (int i = 0; constant && i < n; i++)
            if (!(fabs(w->y[NB + i] + span * w->tau[i]) < w->h_max[i] * (1.0 - 1e-9))) constant = 0;
        w->constant = constant;
        for (int i = 0; i < n; i++) w->acc[i] = 0.0;
    }
    double tau_w[MAXW], om0[MAXW], rate[3], mid[9], end[9];
    while (w->sub < n_sub) {
        int64_t j = w->N - w->k * w->m;
        if (j == w->m) {
            if (!w->grid_c || grid_advance(w)) return 0;
            j = 0;
        }
        if (!w->constant) {
            motor_torques(w, w->tau);
            for (int i = 0; i < n; i++) w->acc[i] += w->tau[i];
            if (w->has_coulomb) {  /* friction sign frozen at the sub-step's start */
                body_rate(w, w->y, rate);
                wheel_speeds(w, w->y, rate, om0);
                for (int i = 0; i < n; i++) tau_w[i] = w->tau[i] + coulomb_torque(om0[i], w->tau[i], w->coulomb[i]);
            } else {
                for (int i = 0; i < n; i++) tau_w[i] = w->tau[i];
            }
        } else {
            for (int i = 0; i < n; i++) tau_w[i] = w->tau[i];
        }
        const double *e2 = env(w, (int)(2 * j + 2), end);
        rk4(w, tau_w, w->e, env(w, (int)(2 * j + 1), mid), e2);
        for (int i = 0; i < 9; i++) w->e[i] = e2[i];
        w->N += 1;
        w->sub += 1;
        if (w->has_coulomb) {  /* model._stick */
            double om1[MAXW];
            body_rate(w, w->y, rate);
            wheel_speeds(w, w->y, rate, om1);
            for (int i = 0; i < n; i++)
                if (w->coulomb[i] != 0.0 && sticks(om0[i], om1[i], w->tau[i], w->coulomb[i]))
                    w->y[NB + i] -= w->stick[i] * om1[i];
        }
    }
    w->sub = 0;
    double s = 0.0;
    for (int i = 0; i < NB + n; i++) s += w->y[i];
    for (int i = 0; i < n; i++) w->tau_avg[i] = w->constant ? w->tau[i] : w->acc[i] / n_sub;
    if (!isfinite(s)) return -1;
    plant_outputs(w);
    return 1;
}

/* ------------------------------------------------------------ model.py: outputs */

static double clip1(double x) {  /* max(-1.0, min(1.0, x)) */
    double m = x < 1.0 ? x : 1.0;
    return m > -1.0 ? m : -1.0;
}

static double illumination(const double *r, const double *r_sun) {  /* shadow.illumination */
    double rx = r[0], ry = r[1], rz = r[2];
    double dx = r_sun[0] - rx, dy = r_sun[1] - ry, dz = r_sun[2] - rz;
    double r2 = rx * rx + ry * ry + rz * rz, d2 = dx * dx + dy * dy + dz * dz;
    double rd = rx * dx + ry * dy + rz * dz;
    if (rd >= 0.0 && ENV_R_EARTH * ENV_R_EARTH * d2 * (1.0 + 1e-9) <= r2 * (d2 - ENV_R_SUN * ENV_R_SUN)) return 1.0;
    double rn = sqrt(r2), dn = sqrt(d2);
    double a = asin(ENV_R_SUN / dn), sb = ENV_R_EARTH / rn;
    double b = asin(sb < 1.0 ? sb : 1.0);
    double c = acos(clip1(-rd / (rn * dn)));
    if (c >= a + b) return 1.0;
    if (c <= b - a) return 0.0;
    if (c <= a - b) return 1.0 - pow(b / a, 2.0);
    double x = (c * c + a * a - b * b) / (2.0 * c);
    double yv = a * a - x * x;
    double yy = sqrt(yv > 0.0 ? yv : 0.0);
    double area = a * a * acos(clip1(x / a)) + b * b * acos(clip1((c - x) / b)) - c * yy;
    double ill = 1.0 - area / (ENV_PI * a * a);
    ill = ill > 0.0 ? ill : 0.0;          /* max(0.0, .): Python's max keeps the first of equals */
    return ill < 1.0 ? ill : 1.0;         /* min(1.0, .) */
}

/* Output layout: the interface's output scalars in their order (q_BI 0, w_BI_B 4, r_I 7, v_I 10,
   B_B 13, sun_B 16, illumination 19, w_wheel 20, h_wheel 24, tau_wheel 28, m_B 32, tau_mtq_B 35,
   tau_dist_B 38, H_I 41, E_kin 44, q_BO 45, euler123_BO 49, w_BO_B 52, q_BL 55, euler121_BL 59,
   nadir_angle 62). */
void plant_outputs(plant_ws *w) {
    double *o = w->out;
    const double *y = w->y;
    const int n = w->n, j2 = (int)(2 * (w->N - w->k * w->m)), m2 = 2 * w->m;
    double r[3], v[3], B[3], rs[3];
    if (j2 == 0 || j2 == m2) {
        const grid_point *p = j2 != 0 ? &w->p1 : &w->p0;
        for (int i = 0; i < 3; i++) { r[i] = p->r[i]; v[i] = p->v[i]; B[i] = p->B[i]; rs[i] = p->r_sun[i]; }
    } else {
        const double u = (double)j2 / (double)m2;
        for (int i = 0; i < 3; i++) {
            r[i] = horner(w->cr + 4 * i, u); v[i] = horner(w->cv + 4 * i, u);
            B[i] = w->p0.B[i] + u * w->dB[i]; rs[i] = w->p0.r_sun[i] + u * w->ds[i];
        }
    }
    const double q1 = y[0], q2 = y[1], q3 = y[2], q4 = y[3];
    double wr[3];
    body_rate(w, y, wr);
    /* dynamics.dcm_rows */
    double xx = q1 * q1, yy = q2 * q2, zz = q3 * q3, ww = q4 * q4;
    double xy = q1 * q2, xz = q1 * q3, yz = q2 * q3, xw = q4 * q1, yw = q4 * q2, zw = q4 * q3;
    const double c[9] = {ww + xx - yy - zz, 2.0 * (xy + zw), 2.0 * (xz - yw),
                         2.0 * (xy - zw), ww - xx + yy - zz, 2.0 * (yz + xw),
                         2.0 * (xz + yw), 2.0 * (yz - xw), ww - xx - yy + zz};
#define TO_BODY(M, X, Y, Z, i) ((M)[3 * (i)] * (X) + (M)[3 * (i) + 1] * (Y) + (M)[3 * (i) + 2] * (Z))
    double BB[3];
    for (int i = 0; i < 3; i++) BB[i] = TO_BODY(c, B[0], B[1], B[2], i);
    /* frames.orbit_frame: rows x, y, z of C_OI */
    double rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    double x1 = r[0] / rn, x2 = r[1] / rn, x3 = r[2] / rn;
    double hx = r[1] * v[2] - r[2] * v[1], hy = r[2] * v[0] - r[0] * v[2], hz = r[0] * v[1] - r[1] * v[0];
    double hn = sqrt(hx * hx + hy * hy + hz * hz);
    double z1 = hx / hn, z2 = hy / hn, z3 = hz / hn;
    double y1 = z2 * x3 - z3 * x2, y2 = z3 * x1 - z1 * x3, y3 = z1 * x2 - z2 * x1;
    /* model._times_transpose: C_BO = C_BI C_OI^T */
    double bo[9];
    for (int i = 0; i < 3; i++) {
        const double a0 = c[3 * i], a1 = c[3 * i + 1], a2 = c[3 * i + 2];
        bo[3 * i] = x1 * a0 + x2 * a1 + x3 * a2;
        bo[3 * i + 1] = y1 * a0 + y2 * a1 + y3 * a2;
        bo[3 * i + 2] = z1 * a0 + z2 * a1 + z3 * a2;
    }
    double qbo[4];
    quat_from_dcm(bo, qbo);
    const double ax = w->nadir[0], ay = w->nadir[1], az = w->nadir[2];
    const double zx = bo[0], zy = bo[3], zzz = bo[6];
    double nx = ay * zzz - az * zy, ny = az * zx - ax * zzz, nz = ax * zy - ay * zx;
    double sx = rs[0] - r[0], sy = rs[1] - r[1], sz = rs[2] - r[2];
    double sn = sqrt(sx * sx + sy * sy + sz * sz);
    sx = sx / sn; sy = sy / sn; sz = sz / sn;
    for (int i = 0; i < 4; i++) o[i] = y[i];
    for (int i = 0; i < 3; i++) {
        o[4 + i] = wr[i]; o[7 + i] = r[i]; o[10 + i] = v[i]; o[13 + i] = BB[i];
        o[16 + i] = TO_BODY(c, sx, sy, sz, i);
    }
    o[19] = illumination(r, rs);
    double om[MAXW];
    wheel_speeds(w, y, wr, om);
    for (int i = 0; i < MAXW; i++) {
        o[20 + i] = i < n ? om[i] : 0.0;
        o[24 + i] = i < n ? y[NB + i] : 0.0;
        o[28 + i] = i < n ? w->tau_avg[i] : 0.0;
    }
    const double *mB = w->m_B;
    for (int i = 0; i < 3; i++) o[32 + i] = mB[i];
    o[35] = mB[1] * BB[2] - mB[2] * BB[1];
    o[36] = mB[2] * BB[0] - mB[0] * BB[2];
    o[37] = mB[0] * BB[1] - mB[1] * BB[0];
    external_torque(w, c, w->e, w->m_res, 0, o + 38);  /* dynamics.external_torque */
    for (int i = 0; i < 3; i++)  /* dynamics.to_inertial */
        o[41 + i] = c[i] * y[4] + c[3 + i] * y[5] + c[6 + i] * y[6];
    { /* dynamics.kinetic_energy */
        const double *Jp = w->Jp;
        double ek = 0.5 * (wr[0] * (Jp[0] * wr[0] + Jp[1] * wr[1] + Jp[2] * wr[2])
                           + wr[1] * (Jp[3] * wr[0] + Jp[4] * wr[1] + Jp[5] * wr[2])
                           + wr[2] * (Jp[6] * wr[0] + Jp[7] * wr[1] + Jp[8] * wr[2]));
        for (int i = 0; i < n; i++) ek += 0.5 * y[NB + i] * y[NB + i] / w->jw[i];
        o[44] = ek;
    }
    for (int i = 0; i < 4; i++) o[45 + i] = qbo[i];
    { /* model._orbit_frame_rate, then w_BO_B = w - C_BO w_OI_O */
        double a[3];
        env_gravity_accel(r, w->j2_on, a);
        double vy = v[0] * y1 + v[1] * y2 + v[2] * y3;
        double wo0 = (a[0] * z1 + a[1] * z2 + a[2] * z3) / vy, wo1 = 0.0, wo2 = vy / rn;
        for (int i = 0; i < 3; i++) o[52 + i] = wr[i] - TO_BODY(bo, wo0, wo1, wo2, i);
    }
    { /* q_BL = qpositive(qmul(q_BO, q_OL)) */
        const double *p = w->q_OL;
        double b1 = qbo[3] * p[0] + p[3] * qbo[0] - (qbo[1] * p[2] - qbo[2] * p[1]);
        double b2 = qbo[3] * p[1] + p[3] * qbo[1] - (qbo[2] * p[0] - qbo[0] * p[2]);
        double b3 = qbo[3] * p[2] + p[3] * qbo[2] - (qbo[0] * p[1] - qbo[1] * p[0]);
        double b4 = qbo[3] * p[3] - (qbo[0] * p[0] + qbo[1] * p[1] + qbo[2] * p[2]);
        const double sg = b4 >= 0.0 ? 1.0 : -1.0;
        o[55] = sg * b1; o[56] = sg * b2; o[57] = sg * b3; o[58] = sg * b4;
    }
    euler123_from_dcm(bo, o + 49);
    { /* C_BL = C_BO C_LO^T relabels the columns (x_L = y_O, y_L = -z_O, z_L = -x_O) */
        const double bl[9] = {bo[1], -bo[2], -bo[0], bo[4], -bo[5], -bo[3], bo[7], -bo[8], -bo[6]};
        euler121_from_dcm(bl, o + 59);
    }
    o[62] = atan2(sqrt(nx * nx + ny * ny + nz * nz), -(ax * zx + ay * zy + az * zzz));
#undef TO_BODY
}

/* ------------------------------------------------------------ the fused loop's step */

/* One communication step for orchestration/fused_loop.c: model.step_state's kernel path with
   the interface's inputs in[] (tau_w_cmd[4], wheel_failed[4] as 0/1, m_cmd_B[3]) and every
   output scalar into out[]. The step size is the one whose sub-step count fused_n_sub holds
   (kernel.py fused). Returns 0 when done, 1 when the next interval of the grid is needed and
   plant_run hands it to the Python (model.py fused_resolve advances it; call again to go on),
   2 when the state is no longer finite (the model raises its error). */
EXPORT int plant_fused_step(plant_ws *w, double t, double h, const double *in, double *out);

int plant_fused_step(plant_ws *w, double t, double h, const double *in, double *out) {
    (void)t, (void)h;
    if (w->sub == 0) {  /* a new step (not a resumed one): its inputs */
        for (int i = 0; i < MAXW; i++) {
            w->cmd[i] = in[i];
            w->failed[i] = in[MAXW + i] != 0.0;
        }
        for (int i = 0; i < 3; i++) w->m_B[i] = clamp(in[2 * MAXW + i], w->mtq_max[i]);
    }
    const int rc = plant_run(w, w->fused_n_sub);
    if (rc == 0) return 1;
    if (rc < 0) return 2;
    for (int i = 0; i < N_OUT; i++) out[i] = w->out[i];
    return 0;
}
