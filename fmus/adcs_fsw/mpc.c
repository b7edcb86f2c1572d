/* mpc.c: magnetic-only large-angle pointing by a finite-horizon model predictive control on the
   field predicted along the orbit (fmus/adcs_fsw/README.md, "Large-angle MPC").

   Beyond the periodic LQR's linear reach (lqr.c) the body must turn far with a torque that is
   never along the field. A linear law is slow there (its gains must stay below the rate at
   which the field turns); a plan over a part of an orbit can wait for the field directions it
   needs. The plan: FSW_MPC_SEGMENTS dipoles, each held for FSW_MPC_SEGMENT_S, inside the box
   |m_i| <= m_lim_i, minimising
       sum_k [(1 - eta_k^2) + c_w |w_k|^2 / w_ref^2] + terminal weights on the last k,
   eta_k the scalar part of q_BT and w_k = w_BT at the end of segment k. The model is lqr.c's
   without the linearisation: Euler's equation with the gravity gradient and the magnetic torque
   m x A(q) b_T, and q_BT' = q_dot(q, w) (rotation.c), the body relative to the target frame T
   that turns at w_O, b_T, w_O and u from the LQR's prediction of the coming orbit, RK4 at
   FSW_MPC_DT. The cost's gradient by forward differences, the box by projection: projected
   gradient descent with a backtracking (Armijo) step, a fixed number of iterations, warm-started
   from the previous plan shifted by the time elapsed. Deterministic: the same inputs give the
   same plan. */
#include <math.h>
#include <string.h>

#include "rotation.h"
#include "state.h"

#define DIM (3 * FSW_MPC_SEGMENTS)
#define W_REF 5.4e-3      /* rad/s, about 5 n: the rate the cost weighs as much as a half-turn */
#define C_W 0.2           /* weight of the rate on each segment... */
#define C_W_END 5.2       /* ...and on the last (0.2 + 5) */
#define C_Q_END 11.0      /* weight of (1 - eta^2) on the last segment (1 + 10) */
#define FD_STEP 1e-4      /* of a dipole scaled to the box */
#define ITERATIONS 80

/* the prediction at time t (linear between grid points, the orbit's pattern repeated) */
static void predicted(const FswLqr *l, double t, double b[3], double w_O[3], double u[3])
{
    const double period = l->h * (double)(l->n - 1);
    double f = fmod(t - l->t0, period);
    if (f < 0.0) f += period;
    f /= l->h;
    int j = (int)floor(f);
    if (j > l->n - 2) j = l->n - 2;
    f -= (double)j;
    for (int i = 0; i < 3; i++) {
        b[i] = l->b[j][i] + f * (l->b[j + 1][i] - l->b[j][i]);
        w_O[i] = l->w_O[j][i] + f * (l->w_O[j + 1][i] - l->w_O[j][i]);
        u[i] = l->u[j][i] + f * (l->u[j + 1][i] - l->u[j][i]);
    }
}

/* (q, w)' of the body relative to T under the dipole m (body axes) at time t */
static void derivative(const FswLqr *l, const double J[9], const double J_inv[9], double t, const double q[4],
                       const double w[3], const double m[3], double qd[4], double wd[3])
{
    double bT[3], wO[3], uT[3], b[3], wO_B[3], u[3], wBI[3], Jw[3], Ju[3], tau[3], c1[3], c2[3], c3[3], a[3];
    predicted(l, t, bT, wO, uT);
    rot_rotate(q, bT, b);
    rot_rotate(q, wO, wO_B);
    rot_rotate(q, uT, u);
    for (int i = 0; i < 3; i++) wBI[i] = w[i] + wO_B[i];
    rot_mv(J, wBI, Jw);
    rot_mv(J, u, Ju);
    rot_cross(m, b, c1);
    rot_cross(u, Ju, c2);
    rot_cross(wBI, Jw, c3);
    for (int i = 0; i < 3; i++) tau[i] = c1[i] + c2[i] - c3[i];
    rot_mv(J_inv, tau, a);
    rot_cross(w, wO_B, c1);   /* d/dt (A(q) w_O) = -w x A(q) w_O */
    for (int i = 0; i < 3; i++) wd[i] = a[i] + c1[i];
    rot_qdot(q, w, qd);
}

static void rk4(const FswLqr *l, const double J[9], const double J_inv[9], double t, double h, double q[4],
                double w[3], const double m[3])
{
    double q1[4], w1[3], kq[4][4], kw[4][3];
    derivative(l, J, J_inv, t, q, w, m, kq[0], kw[0]);
    for (int s = 1; s < 4; s++) {
        const double c = s == 3 ? h : 0.5 * h;
        for (int i = 0; i < 4; i++) q1[i] = q[i] + c * kq[s - 1][i];
        for (int i = 0; i < 3; i++) w1[i] = w[i] + c * kw[s - 1][i];
        derivative(l, J, J_inv, t + c, q1, w1, m, kq[s], kw[s]);
    }
    for (int i = 0; i < 4; i++) q[i] += h / 6.0 * (kq[0][i] + 2.0 * kq[1][i] + 2.0 * kq[2][i] + kq[3][i]);
    for (int i = 0; i < 3; i++) w[i] += h / 6.0 * (kw[0][i] + 2.0 * kw[1][i] + 2.0 * kw[2][i] + kw[3][i]);
    rot_qnormalize(q, q);
}

double fsw_mpc_cost(const FswLqr *l, const double J[9], const double J_inv[9], const double m_lim[3], double t,
                    const double q0[4], const double w0[3], const double x[])
{
    const int steps = (int)lround(FSW_MPC_SEGMENT_S / FSW_MPC_DT);
    double q[4], w[3], cost = 0.0;
    memcpy(q, q0, sizeof q);
    memcpy(w, w0, sizeof w);
    for (int k = 0; k < FSW_MPC_SEGMENTS; k++) {
        const double m[3] = {x[3 * k] * m_lim[0], x[3 * k + 1] * m_lim[1], x[3 * k + 2] * m_lim[2]};
        for (int j = 0; j < steps; j++, t += FSW_MPC_DT) rk4(l, J, J_inv, t, FSW_MPC_DT, q, w, m);
        const int last = k == FSW_MPC_SEGMENTS - 1;
        cost += (last ? C_Q_END : 1.0) * (1.0 - q[3] * q[3]) + (last ? C_W_END : C_W) * rot_dot(w, w) / (W_REF * W_REF);
    }
    return cost;
}

static void project(double x[])
{
    for (int i = 0; i < DIM; i++) x[i] = x[i] > 1.0 ? 1.0 : x[i] < -1.0 ? -1.0 : x[i];
}

void fsw_mpc_plan(FswMpc *p, const FswLqr *l, const double J[9], const double J_inv[9], const double m_lim[3],
                  double t, const double q[4], const double w[3])
{
    /* warm start: the previous plan shifted by the whole segments elapsed, its last one repeated */
    if (p->valid) {
        int shift = (int)floor((t - p->t_plan) / FSW_MPC_SEGMENT_S + 1e-9);
        if (shift < 0 || shift > FSW_MPC_SEGMENTS) shift = FSW_MPC_SEGMENTS;
        double x[DIM];
        for (int k = 0; k < FSW_MPC_SEGMENTS; k++) {
            const int from = k + shift < FSW_MPC_SEGMENTS ? k + shift : FSW_MPC_SEGMENTS - 1;
            for (int i = 0; i < 3; i++) x[3 * k + i] = shift < FSW_MPC_SEGMENTS ? p->x[3 * from + i] : 0.0;
        }
        memcpy(p->x, x, sizeof x);
    } else {
        memset(p->x, 0, sizeof p->x);
    }
    double f = fsw_mpc_cost(l, J, J_inv, m_lim, t, q, w, p->x), step = 0.1;
    for (int it = 0; it < ITERATIONS; it++) {
        double g[DIM], x[DIM], gmax = 0.0;
        for (int i = 0; i < DIM; i++) {
            memcpy(x, p->x, sizeof x);
            x[i] += FD_STEP;
            g[i] = (fsw_mpc_cost(l, J, J_inv, m_lim, t, q, w, x) - f) / FD_STEP;
            if (fabs(g[i]) > gmax) gmax = fabs(g[i]);
        }
        if (!(gmax > 0.0)) break;
        /* backtracking along the projected direction, the step scaled to the largest component */
        int accepted = 0;
        for (int tries = 0; tries < 8 && !accepted; tries++) {
            double decrease = 0.0;
            for (int i = 0; i < DIM; i++) x[i] = p->x[i] - step * g[i] / gmax;
            project(x);
            for (int i = 0; i < DIM; i++) decrease += g[i] * (p->x[i] - x[i]);
            const double fx = fsw_mpc_cost(l, J, J_inv, m_lim, t, q, w, x);
            if (fx <= f - 1e-4 * decrease) {
                memcpy(p->x, x, sizeof x);
                f = fx;
                accepted = 1;
                step = step * 2.0 > 1.0 ? 1.0 : step * 2.0;
            } else {
                step *= 0.5;
            }
        }
        if (!accepted) break;
    }
    p->t_plan = t;
    p->cost = f;
    p->valid = 1;
}

/* the plan's dipole at time t (its segment; the last one beyond it) */
void fsw_mpc_dipole(const FswMpc *p, const double m_lim[3], double t, double m[3])
{
    int k = (int)floor((t - p->t_plan) / FSW_MPC_SEGMENT_S);
    if (k < 0) k = 0;
    if (k > FSW_MPC_SEGMENTS - 1) k = FSW_MPC_SEGMENTS - 1;
    for (int i = 0; i < 3; i++) m[i] = p->x[3 * k + i] * m_lim[i];
}
