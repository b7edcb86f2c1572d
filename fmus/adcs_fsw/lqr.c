/* lqr.c: magnetic-only pointing by a periodic LQR on the field predicted along the orbit
   (Psiaki 2001, "Magnetic torquer attitude control via asymptotic periodic linear quadratic
   regulation", JGCD 24(2); fmus/adcs_fsw/README.md, "Periodic LQR").

   State x = (theta, w): theta = 2 sign(eta) eps of q_BT (body relative to the orbit-fixed
   target frame T) and w = w_BT, both in body axes. Linearised about x = 0, with T turning at
   w_O (T axes) and the gravity gradient written through u = sqrt(3 mu / r^3) r_hat (T axes):
     theta' = w
     w'     = J^-1 (-M (w + w_O x theta) + N theta - b x m) - w_O x w
     M = [w_O x] J - [(J w_O) x]          (gyroscopic: Euler's w x J w about w = w_O)
     N = ([u x] J - [(J u) x]) [u x]      (gravity gradient u x J u, u_B = u + u x theta)
   that is x' = A x + G m, G = (0; -J^-1 [b x]), b the field in T along the orbit.

   Cost: the integral of x^T Q x + m^T m, Q = diag(q_theta I, q_w I). For a field seen
   isotropically, mean(|b|^2 I - b b^T) = beta I with beta = (2/3) mean|b|^2, the torque costs
   |tau|^2 / beta and the double integrator J theta'' = tau then has the poles of wn, zeta when
     q_theta = J^2 wn^4 / beta,   q_w = J^2 wn^2 max(4 zeta^2 - 2, 0) / beta
   (J the mean principal inertia): wn and zeta are the design's two parameters.

   The Riccati equation -P' = A^T P + P A - P S P + Q, S = G G^T, is integrated backward by RK4
   from P = 0 at the end of the prediction (several orbits) to its start: P forgets its end
   value within about an orbit, so the first orbit of the result is the periodic solution for
   the field of the coming hours (the pattern changes slowly from orbit to orbit as the Earth
   turns under it). Stored: the gain K = J^-1 (P_21, P_22) on the grid, over the first orbit.
   The law: m = -G^T P x = -b x (K x) with the measured b; the torque m x b = -|b|^2 (K x)_perp. */
#include <math.h>

#include "rotation.h"
#include "state.h"

static void skew(const double v[3], double s[9])
{
    s[0] = 0.0;   s[1] = -v[2]; s[2] = v[1];
    s[3] = v[2];  s[4] = 0.0;   s[5] = -v[0];
    s[6] = -v[1]; s[7] = v[0];  s[8] = 0.0;
}

/* A (6x6 row-major) and S = G G^T (only its lower-right 3x3 block is non-zero) at one point */
typedef struct {
    double A21[9], A22[9], S22[9];
} LqrModel;

static void lqr_model(const double b[3], const double w_O[3], const double u[3], const double J[9],
                      const double J_inv[9], LqrModel *m)
{
    double W[9], U[9], Jw[3], Ju[3], JW[9], M[9], N[9], t[9], t2[9];
    skew(w_O, W);
    skew(u, U);
    rot_mv(J, w_O, Jw);
    rot_mv(J, u, Ju);
    rot_mm(W, J, t);
    skew(Jw, JW);
    for (int i = 0; i < 9; i++) M[i] = t[i] - JW[i];
    rot_mm(U, J, t);
    skew(Ju, JW);
    for (int i = 0; i < 9; i++) t[i] -= JW[i];
    rot_mm(t, U, N);
    rot_mm(M, W, t);
    for (int i = 0; i < 9; i++) t[i] = N[i] - t[i];
    rot_mm(J_inv, t, m->A21);
    rot_mm(J_inv, M, t);
    for (int i = 0; i < 9; i++) m->A22[i] = -t[i] - W[i];
    /* S22 = J^-1 [b x] [b x]^T J^-1 = J^-1 (|b|^2 I - b b^T) J^-1 */
    const double b2 = rot_dot(b, b);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[3 * i + j] = (i == j ? b2 : 0.0) - b[i] * b[j];
    rot_mm(J_inv, t, t2);
    rot_mm(t2, J_inv, m->S22);
}

/* F(P) = A^T P + P A - P S P + Q, 6x6 row-major, with A = (0 I; A21 A22) and S's one block at
   rows and columns 3..5 */
static void riccati_rhs(const LqrModel *m, const double q[2], const double P[36], double F[36])
{
    double PA[36], PS[18];
    for (int i = 0; i < 6; i++) {
        const double *p = P + 6 * i, *p2 = p + 3;   /* row i: P_i,0..2 and P_i,3..5 */
        for (int j = 0; j < 3; j++) {
            double a21 = 0.0, a22 = 0.0, s = 0.0;
            for (int k = 0; k < 3; k++) {
                a21 += p2[k] * m->A21[3 * k + j];
                a22 += p2[k] * m->A22[3 * k + j];
                s += p2[k] * m->S22[3 * k + j];
            }
            PA[6 * i + j] = a21;
            PA[6 * i + 3 + j] = p[j] + a22;
            PS[3 * i + j] = s;
        }
    }
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) {
            double psp = 0.0;
            for (int k = 0; k < 3; k++) psp += PS[3 * i + k] * P[6 * (3 + k) + j];
            F[6 * i + j] = PA[6 * i + j] + PA[6 * j + i] - psp;
        }
    for (int i = 0; i < 3; i++) {
        F[6 * i + i] += q[0];
        F[6 * (3 + i) + 3 + i] += q[1];
    }
}

static void store_gain(FswLqr *l, int j, const double P[36], const double J_inv[9])
{
    for (int c = 0; c < 6; c++) {
        const double col[3] = {P[6 * 3 + c], P[6 * 4 + c], P[6 * 5 + c]};
        double k[3];
        rot_mv(J_inv, col, k);
        for (int i = 0; i < 3; i++) l->K[j][6 * i + c] = k[i];
    }
}

int fsw_lqr_plan(FswLqr *l, double t0, double h, int n_steps, int n_store, const double (*b)[3],
                 const double (*w_O)[3], const double (*u)[3], const double J[9], const double J_inv[9],
                 double wn, double zeta)
{
    if (n_store > FSW_LQR_MAX_POINTS || n_store > n_steps + 1 || n_store < 2) return 1;
    double beta = 0.0;
    for (int j = 0; j <= n_steps; j++) beta += rot_dot(b[j], b[j]);
    beta *= 2.0 / 3.0 / (double)(n_steps + 1);
    if (!(beta > 0.0)) return 1;
    const double Jm = (J[0] + J[4] + J[8]) / 3.0, z2 = 4.0 * zeta * zeta - 2.0;
    const double q[2] = {Jm * Jm * wn * wn * wn * wn / beta, Jm * Jm * wn * wn * (z2 > 0.0 ? z2 : 0.0) / beta};
    double P[36] = {0.0};
    LqrModel m1, m2, mm;
    lqr_model(b[n_steps], w_O[n_steps], u[n_steps], J, J_inv, &m1);
    if (n_steps < n_store) store_gain(l, n_steps, P, J_inv);
    for (int j = n_steps - 1; j >= 0; j--) {   /* backward: dP/ds = F(P), s = t_end - t */
        double bm[3], wm[3], um[3], k1[36], k2[36], k3[36], k4[36], Pt[36];
        for (int i = 0; i < 3; i++) {
            bm[i] = 0.5 * (b[j][i] + b[j + 1][i]);
            wm[i] = 0.5 * (w_O[j][i] + w_O[j + 1][i]);
            um[i] = 0.5 * (u[j][i] + u[j + 1][i]);
        }
        lqr_model(bm, wm, um, J, J_inv, &mm);
        lqr_model(b[j], w_O[j], u[j], J, J_inv, &m2);
        riccati_rhs(&m1, q, P, k1);
        for (int i = 0; i < 36; i++) Pt[i] = P[i] + 0.5 * h * k1[i];
        riccati_rhs(&mm, q, Pt, k2);
        for (int i = 0; i < 36; i++) Pt[i] = P[i] + 0.5 * h * k2[i];
        riccati_rhs(&mm, q, Pt, k3);
        for (int i = 0; i < 36; i++) Pt[i] = P[i] + h * k3[i];
        riccati_rhs(&m2, q, Pt, k4);
        for (int i = 0; i < 36; i++) P[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        for (int i = 0; i < 36; i++)
            if (!isfinite(P[i])) return 1;
        if (j < n_store) store_gain(l, j, P, J_inv);
        m1 = m2;
    }
    for (int j = 0; j < n_store; j++)
        for (int i = 0; i < 3; i++) {
            l->b[j][i] = b[j][i];
            l->w_O[j][i] = w_O[j][i];
            l->u[j][i] = u[j][i];
        }
    l->t0 = t0;
    l->h = h;
    l->n = n_store;
    return 0;
}

int fsw_lqr_covers(const FswLqr *l, double t)
{
    return l->n > 0 && t >= l->t0 && t <= l->t0 + l->h * (double)(l->n - 1);
}

void fsw_lqr_dipole(const FswLqr *l, double t, const double theta[3], const double w[3], const double B[3],
                    double m[3])
{
    double f = (t - l->t0) / l->h;
    int j = (int)floor(f);
    if (j < 0) j = 0;
    if (j > l->n - 2) j = l->n - 2;
    f -= (double)j;
    const double x[6] = {theta[0], theta[1], theta[2], w[0], w[1], w[2]};
    double kx[3];
    for (int i = 0; i < 3; i++) {
        double a = 0.0, c = 0.0;
        for (int k = 0; k < 6; k++) {
            a += l->K[j][6 * i + k] * x[k];
            c += l->K[j + 1][6 * i + k] * x[k];
        }
        kx[i] = a + f * (c - a);
    }
    rot_cross(B, kx, m);
    for (int i = 0; i < 3; i++) m[i] = -m[i];
}
