/* dynamics.c: attitude equations of motion of the plant (body + reaction wheels), the external
   torques and their fixed-step RK4 sub-step.

   State y: q_BI (4, scalar last), H_B (3), h (n wheels). The orbit is not part of it: it does
   not depend on the attitude and is propagated ahead on the environment grid (grid.c), which
   also supplies the field and the gravity-gradient and drag terms at each RK4 stage.

   Momentum bookkeeping (README, "Euler's equation with wheels"):
     J_B    total inertia of the spacecraft with the wheel rotors as if locked (the parameter);
     J_p    = J_B - sum_i Jw_i a_i a_i^T, the J of Carrara et al. "excluding the flywheel
            inertias around their axes";
     h_i    = Jw_i (Omega_i + a_i . w), the wheel's ABSOLUTE spin momentum (Omega_i relative);
     H_B    = J_p w + sum_i a_i h_i, the total angular momentum.
   Equations (Carrara et al., eq. 7 with the conserving sign, J_p w_dot = g - w x H_B - sum a_i
   tau_i, written for H_B, of which it is the time derivative in body axes):
     H_B_dot = g - w x H_B,    w = J_p^-1 (H_B - sum a_i h_i),    h_i_dot = tau_i,
   where tau_i is the total axial torque on rotor i from the body (motor + friction), internal
   to H_B, and g the external torque. Then d/dt (C_IB H_B) = C_IB (H_B_dot + w x H_B) = C_IB g
   exactly. Kinematics: q_dot = 1/2 Omega(w) q (Carrara et al., eq. 5). Viscous friction -c Omega_i
   is part of tau_i inside the derivative; the motor torque and Coulomb friction are held over the
   sub-step (wheels.c).

   External torque g (body axes), at every RK4 stage with the stage's attitude C = C(q) and the
   stage's environment e = (B_I, g_I, f_I) (grid.c):
     magnetic      m x B_B,           B_B = C B_I,  m = m_mtq + m_residual
     gravity grad. g_B x J_B g_B,     g_B = C g_I,  g_I = sqrt(3 mu / |r|^5) r_I
                                      (= 3 mu / |r|^5 (r_B x J_B r_B))
     aerodynamic   c_p x F_B,         F_B = C f_I,  f_I = -1/2 rho Cd A |v_rel| v_rel

   Shared products: the stage's C(q) from doubled products (exact); zeros of a diagonal inertia
   are skipped. */
#include <math.h>

#include "dynamics.h"

/* the external torque; diag: a diagonal J_B takes the gg_diag form (the RK4 stages) */
static void torque(const PlantConfig *p, const double c[9], const double e[9], const double m[3], int diag,
                   double g[3])
{
    const double mx = m[0], my = m[1], mz = m[2], *J = p->J, *K = p->gg_diag, *cp = p->cp;
    double gx = 0.0, gy = 0.0, gz = 0.0;
    if (mx != 0.0 || my != 0.0 || mz != 0.0) {
        const double Bx = c[0] * e[0] + c[1] * e[1] + c[2] * e[2];
        const double By = c[3] * e[0] + c[4] * e[1] + c[5] * e[2];
        const double Bz = c[6] * e[0] + c[7] * e[1] + c[8] * e[2];
        gx = my * Bz - mz * By;
        gy = mz * Bx - mx * Bz;
        gz = mx * By - my * Bx;
    }
    if (p->gg_on) {
        const double ux = c[0] * e[3] + c[1] * e[4] + c[2] * e[5];
        const double uy = c[3] * e[3] + c[4] * e[4] + c[5] * e[5];
        const double uz = c[6] * e[3] + c[7] * e[4] + c[8] * e[5];
        if (diag) {
            gx += K[0] * uy * uz;
            gy += K[1] * uz * ux;
            gz += K[2] * ux * uy;
        } else {
            const double jx = J[0] * ux + J[1] * uy + J[2] * uz;
            const double jy = J[3] * ux + J[4] * uy + J[5] * uz;
            const double jz = J[6] * ux + J[7] * uy + J[8] * uz;
            gx += uy * jz - uz * jy;
            gy += uz * jx - ux * jz;
            gz += ux * jy - uy * jx;
        }
    }
    if (p->aero_on) {
        const double fx = c[0] * e[6] + c[1] * e[7] + c[2] * e[8];
        const double fy = c[3] * e[6] + c[4] * e[7] + c[5] * e[8];
        const double fz = c[6] * e[6] + c[7] * e[7] + c[8] * e[8];
        gx += cp[1] * fz - cp[2] * fy;
        gy += cp[2] * fx - cp[0] * fz;
        gz += cp[0] * fy - cp[1] * fx;
    }
    g[0] = gx;
    g[1] = gy;
    g[2] = gz;
}

void plant_external_torque(const PlantConfig *p, const double c[9], const double e[9], const double m[3],
                           double g[3])
{
    torque(p, c, e, m, 0, g);
}

void plant_rk4(const PlantConfig *p, double y[PLANT_NY], double dt, const double tau_w[], const double m[3],
               const double e0[9], const double e1[9], const double e2[9])
{
    const int nw = p->n, visc = p->viscous;
    const double *I = p->Jpi;
    const double q1 = y[0], q2 = y[1], q3 = y[2], q4 = y[3], H1 = y[4], H2 = y[5], H3 = y[6];
    const double *hs = y + PLANT_NB;
    /* Without viscous friction the rotor torques are constant over the sub-step, so
       sum a_i h_i is linear in time: Hw + c Tw at the stage time c. */
    double Hwx = 0.0, Hwy = 0.0, Hwz = 0.0, Twx = 0.0, Twy = 0.0, Twz = 0.0;
    double dh[PLANT_MAX_WHEELS] = {0.0}, sh[PLANT_MAX_WHEELS] = {0.0}, stage_h[PLANT_MAX_WHEELS] = {0.0};
    if (!visc) {
        for (int i = 0; i < nw; i++) {
            Hwx += p->ax[i] * hs[i];
            Hwy += p->ay[i] * hs[i];
            Hwz += p->az[i] * hs[i];
            Twx += p->ax[i] * tau_w[i];
            Twy += p->ay[i] * tau_w[i];
            Twz += p->az[i] * tau_w[i];
        }
    }
    /* d: the previous stage's derivative, with 2 q_dot in d1..d4 (the 1/2 goes into ch) */
    double d1 = 0.0, d2 = 0.0, d3 = 0.0, d4 = 0.0, d5 = 0.0, d6 = 0.0, d7 = 0.0;
    double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, s5 = 0.0, s6 = 0.0, s7 = 0.0;
    const double hh = 0.5 * dt;
    const double cs[4] = {0.0, hh, hh, dt}, chs[4] = {0.0, 0.5 * hh, 0.5 * hh, hh}, wts[4] = {1.0, 2.0, 2.0, 1.0};
    const double *es[4] = {e0, e1, e1, e2};
    for (int st = 0; st < 4; st++) {
        const double c = cs[st], ch = chs[st], wt = wts[st], *e = es[st];
        const double a1 = q1 + ch * d1, a2 = q2 + ch * d2, a3 = q3 + ch * d3, a4 = q4 + ch * d4;
        const double G1 = H1 + c * d5, G2 = H2 + c * d6, G3 = H3 + c * d7;
        double Hx, Hy, Hz;
        if (visc) {
            Hx = Hy = Hz = 0.0;
            for (int i = 0; i < nw; i++) {
                const double h = stage_h[i] = hs[i] + c * dh[i];
                Hx += p->ax[i] * h;
                Hy += p->ay[i] * h;
                Hz += p->az[i] * h;
            }
        } else {
            Hx = Hwx + c * Twx;
            Hy = Hwy + c * Twy;
            Hz = Hwz + c * Twz;
        }
        const double Gx = G1 - Hx, Gy = G2 - Hy, Gz = G3 - Hz;
        double b1, b2, b3;   /* the stage's body rate */
        if (p->Jp_diag) {
            b1 = I[0] * Gx;
            b2 = I[4] * Gy;
            b3 = I[8] * Gz;
        } else {
            b1 = I[0] * Gx + I[1] * Gy + I[2] * Gz;
            b2 = I[3] * Gx + I[4] * Gy + I[5] * Gz;
            b3 = I[6] * Gx + I[7] * Gy + I[8] * Gz;
        }
        if (visc) {
            for (int i = 0; i < nw; i++) {
                const double cv = p->visc[i];
                const double tau = cv != 0.0
                    ? tau_w[i] - cv * (stage_h[i] / p->jw[i] - (p->ax[i] * b1 + p->ay[i] * b2 + p->az[i] * b3))
                    : tau_w[i];
                dh[i] = tau;
                sh[i] += wt * tau;
            }
        }
        /* C(a), Carrara et al. eq. 3, from shared products; the doubled ones (xy2 = 2 a1 a2 ...) are
           exact, so c1 = xy2 + zw2 has the bits of 2 (xy + zw) */
        const double xx = a1 * a1, yy = a2 * a2, zz = a3 * a3, ww = a4 * a4;
        const double t1 = 2.0 * a1, t2 = 2.0 * a2, t3 = 2.0 * a3;
        const double xy2 = t1 * a2, xz2 = t1 * a3, xw2 = t1 * a4, yz2 = t2 * a3, yw2 = t2 * a4, zw2 = t3 * a4;
        const double cm[9] = {ww + xx - yy - zz, xy2 + zw2, xz2 - yw2,
                              xy2 - zw2, ww - xx + yy - zz, yz2 + xw2,
                              xz2 + yw2, yz2 - xw2, ww - xx - yy + zz};
        double g[3];
        torque(p, cm, e, m, p->J_diag, g);
        d1 = b3 * a2 - b2 * a3 + b1 * a4;
        d2 = b1 * a3 - b3 * a1 + b2 * a4;
        d3 = b2 * a1 - b1 * a2 + b3 * a4;
        d4 = -(b1 * a1 + b2 * a2 + b3 * a3);
        d5 = g[0] - (b2 * G3 - b3 * G2);
        d6 = g[1] - (b3 * G1 - b1 * G3);
        d7 = g[2] - (b1 * G2 - b2 * G1);
        s1 += wt * d1;
        s2 += wt * d2;
        s3 += wt * d3;
        s4 += wt * d4;
        s5 += wt * d5;
        s6 += wt * d6;
        s7 += wt * d7;
    }
    const double k = dt / 6.0, kh = 0.5 * k;
    const double n1 = q1 + kh * s1, n2 = q2 + kh * s2, n3 = q3 + kh * s3, n4 = q4 + kh * s4;
    const double nq = sqrt(n1 * n1 + n2 * n2 + n3 * n3 + n4 * n4);
    y[0] = n1 / nq;
    y[1] = n2 / nq;
    y[2] = n3 / nq;
    y[3] = n4 / nq;
    y[4] = H1 + k * s5;
    y[5] = H2 + k * s6;
    y[6] = H3 + k * s7;
    for (int i = 0; i < nw; i++) y[PLANT_NB + i] = visc ? hs[i] + k * sh[i] : hs[i] + dt * tau_w[i];
}

void plant_initial_state(const PlantConfig *p, const double q[4], const double w[3], const double h[],
                         double y[PLANT_NY])
{
    const double w1 = w[0], w2 = w[1], w3 = w[2], *Jp = p->Jp;
    double H[3] = {Jp[0] * w1 + Jp[1] * w2 + Jp[2] * w3, Jp[3] * w1 + Jp[4] * w2 + Jp[5] * w3,
                   Jp[6] * w1 + Jp[7] * w2 + Jp[8] * w3};
    for (int i = 0; i < p->n; i++) {
        H[0] += p->ax[i] * h[i];
        H[1] += p->ay[i] * h[i];
        H[2] += p->az[i] * h[i];
    }
    for (int k = 0; k < 4; k++) y[k] = q[k];
    for (int k = 0; k < 3; k++) y[4 + k] = H[k];
    for (int i = 0; i < p->n; i++) y[PLANT_NB + i] = h[i];
}

void plant_body_rate(const PlantConfig *p, const double y[PLANT_NY], double w[3])
{
    double Hx = y[4], Hy = y[5], Hz = y[6];
    for (int i = 0; i < p->n; i++) {
        const double h = y[PLANT_NB + i];
        Hx -= p->ax[i] * h;
        Hy -= p->ay[i] * h;
        Hz -= p->az[i] * h;
    }
    const double *J = p->Jpi;
    w[0] = J[0] * Hx + J[1] * Hy + J[2] * Hz;
    w[1] = J[3] * Hx + J[4] * Hy + J[5] * Hz;
    w[2] = J[6] * Hx + J[7] * Hy + J[8] * Hz;
}

void plant_wheel_speeds(const PlantConfig *p, const double y[PLANT_NY], const double w[3], double omega[])
{
    for (int i = 0; i < p->n; i++)
        omega[i] = y[PLANT_NB + i] / p->jw[i] - (p->ax[i] * w[0] + p->ay[i] * w[1] + p->az[i] * w[2]);
}

double plant_kinetic_energy(const PlantConfig *p, const double y[PLANT_NY], const double w[3])
{
    const double w1 = w[0], w2 = w[1], w3 = w[2], *Jp = p->Jp;
    /* body with the locked-rotor transverse inertia, plus each rotor's 1/2 Jw (Omega + a.w)^2 */
    double e = 0.5 * (w1 * (Jp[0] * w1 + Jp[1] * w2 + Jp[2] * w3) + w2 * (Jp[3] * w1 + Jp[4] * w2 + Jp[5] * w3)
                      + w3 * (Jp[6] * w1 + Jp[7] * w2 + Jp[8] * w3));
    for (int i = 0; i < p->n; i++) {
        const double h = y[PLANT_NB + i];
        e += 0.5 * h * h / p->jw[i];
    }
    return e;
}
