/* mekf.c: quaternion and gyro-bias Kalman filter with a reduced 6x6 covariance (Carrara et al.,
   CONASAT, sec. 3, eqs. 8-20, after Lefferts, Markley & Shuster 1982).

   State x = (q, b): q = q_BI (scalar last), b the gyro bias (rad/s); the gyro reads
   w~ = w + b + v (eq. 6) and the rate estimate is w^ = w~ - b^ (eq. 13).

   Propagation over dt with w^ held (eqs. 10-11): q- = Phi_q(w^) q^ with
       Phi_q = cos(|w|dt/2) I4 + sin(|w|dt/2)/|w| Omega(w),  Omega = [[-[w x], w], [-w^T, 0]],
   which equals phi (x) q^ with phi = (sin(|w|dt/2) w/|w|, cos(|w|dt/2)); b- = b^.

   Reduced covariance (eqs. 14-16). The 7x7 covariance is replaced by P^r = S^T P S with
   S = blockdiag(Xi(q), I3) and
       Xi(q) = [[eta I3 + [e x]], [-e^T]]          (4x3; the last row is (-e1, -e2, -e3)),
   the standard form. The paper prints the last row as (e1, -e2, -e3), a sign misprint: only the
   standard form satisfies Xi^T q = 0 and Xi^T Xi = I3, which eqs. 14-20 rely on.
   Xi(q) a = (a, 0) (x) q, so the reduced attitude state is the vector part de of the body-frame
   error quaternion dq = q_true (x) q^-1 (small-angle error dtheta = 2 de). P^r is kept in the
   paper's units (quaternion components) as three 3x3 blocks
       P^r = [[A, B], [B^T, D]],  A = cov(de), B = cov(de, db), D = cov(db).

   Covariance propagation (eqs. 17-19). For unit quaternions Lambda = Xi^T(q-) Phi_q Xi(q^) is
   the rotation C(phi) = exp(-[w x] dt), and
       K* = -1/2 int_0^dt Lambda = -1/2 [dt I - (1 - cos th)/|w|^2 [w x] + (th - sin th)/|w|^3 [w x]^2],
   th = |w| dt (closed form; series for small th). These follow from the error dynamics
   de_dot = -[w^ x] de - db/2 - v/2. The paper's Q is a spectral density (per second), diagonal
   Q_q on the four quaternion components and Q_b on the bias; reduced, Q^r = S^T Q S =
   blockdiag(Q_q I3, Q_b I3), and the integral of eq. 17 is (to first order in th for the tiny
   bias-noise cross terms)
       Qd = [[(Q_q dt + Q_b dt^3/12) I, -Q_b dt^2/4 I], [-Q_b dt^2/4 I, Q_b dt I]].

   Measurement update (eqs. 12, 20) with a TRIAD/QUEST quaternion q~, H = [I4 0], R = r I4.
   Because [Xi(q-), q-] is an orthogonal 4x4 matrix, the 4-dimensional update with
   H~ = H S(q-) = [Xi(q-), 0] and an isotropic R is exactly the 3-dimensional update with
       z = Xi^T(q-) q~ = vector part of q~ (x) q-^-1,   H3 = [I3 0],   R3 = r I3:
       W = (A + R3)^-1,  de^ = A W z,  db^ = B^T W z,
       A+ = R3 W A,  B+ = R3 W B,  D+ = D - B^T W B        (= (I - K H) P, cancellation-free).
   The state update of eq. 12, q^ = q- + Xi(q-) de^, is exactly (de^, 1) (x) q-: renormalised,
   it is the multiplicative (reset) update used here; b^ = b- + db^. q~ and -q~ are one
   attitude: the sign giving a non-negative scalar part of q~ (x) q-^-1 is used.

   Units: a quaternion-component variance s maps to an attitude-angle variance 4 s
   (dtheta = 2 de): the paper's P0 = 0.0025 is a 1-sigma error of 0.1 rad (5.7 deg) per axis,
   R = 1e-4 one of 0.02 rad (1.15 deg), Q_q = 1e-4 /s an angle random walk of 0.02 rad/sqrt(s).
   A gyro with white noise sigma_v per sample at period T corresponds to Q_q = sigma_v^2 T / 4.

   Consider terms (Schmidt 1966; the spec tuning with the magnetometer calibration). The
   calibrated field carries the error p of TWOSTEP's bias estimate (body axes, T; mag_cal.c), a
   parameter the filter does not estimate but whose covariance Pp it takes from TWOSTEP. A
   measurement is then z = H x + G p + v: the filter carries Xa = cov(de, p) and Xb = cov(db, p),
   propagated like the state (Xa- = Lambda Xa + K* Xb, Xb- = Xb; p is constant), and updates with
       S = H A H^T + H Xa G^T + G Xa^T H^T + G Pp G^T + R,   K = [A H^T + Xa G^T; B^T H^T + Xb G^T] S^-1,
       P+ = P - K S K^T,   X+ = X - K (H Xa + G Pp),
   so that A and D hold the part of the error that p's slow drift through the measurements puts
   into the attitude and the gyro-bias estimate (no averaging removes it). As TWOSTEP adds
   samples its estimate moves: its error becomes Pn Po^-1 (old error) plus new noise (recursive
   least squares), so X is carried over as X Po^-1 Pn when Pp goes from Po to Pn.

   The field model's error (the spec tuning). The onboard field model errs by c (inertial axes,
   T) along the orbit (IGRF degree 8 against the truth's 13), an error correlated over minutes,
   which no white noise describes: white noise of the same low-frequency power overstates the
   error of a short average, while a white noise of the same variance lets the filter average it
   away. Along CONASAT's orbit it is narrowband: the omitted harmonics (degree 9-13) pass under
   the spacecraft with periods of an orbit over n, and its autocorrelation is 0.44 at 150 s and
   -0.33 at 300 s (a first-order process's stays positive), over an offset that drifts as the
   ground track does. c = c_s + c_n, two consider parameters (Bryson and Henrikson 1968: coloured
   measurement noise as a state; here considered, not estimated), independent, each stationary:
     c_s, the slow part: a first-order Gauss-Markov process c_s,k+1 = phi c_s,k + w_k,
       phi = 1 / (1 + dt / tau_s), cov(c_s) = var_s I;
     c_n, the narrowband part: the displacement of a damped oscillator (a second-order
       Gauss-Markov process, Gelb 1974, table 3.8-1), c_n'' + 2 zeta_n w_n c_n' + w_n^2 c_n = w,
       stationary with cov(c_n) = var_n I, cov(c_n, r_n) = 0 (r_n = c_n'); over dt, per axis,
       (c_n, r_n)+ = Phi_n (c_n, r_n) + noise with Phi_n = (I - F dt/2)^-1 (I + F dt/2),
       F = [[0, 1], [-w_n^2, -2 zeta_n w_n]] (the bilinear transform: it keeps the stationary
       covariance exactly, and exp(F dt) to (w_n dt)^3).
   Both transitions use the basic operations only: the hosts' libms round exp and cos
   differently, by an ulp the covariance carries into every output. c enters a field direction
   measurement as G_c c with G_c = (I - b b^T) C(q-) / |B|. Each part's cross-covariances are
   propagated as the state is, Xs- = (Lambda Xsa + K* Xsb) phi, Xsb- = Xsb phi, and
   [Xn Xr]- = (Lambda [Xna Xra] + K* [Xnb Xrb]) Phi_n^T (the same for the b rows), and updated
   as Xa, Xb are, with Czs = H Xsa + var_s G_c and Czn = H Xna + var_n G_c in place of
   H Xa + G Pp, and Czr = H Xra for the rate, which enters no measurement. p, c_s and c_n are
   taken as independent.

   The 3x3 products are written out element by element in a fixed order (the reference's). */
#include <math.h>

#include "rotation.h"
#include "state.h"

#define SERIES_TH 0.1   /* below this th = |w| dt the (th - sin th) term uses its Taylor series */

static void diag3(double x, double m[9])
{
    for (int i = 0; i < 9; i++) m[i] = 0.0;
    m[0] = m[4] = m[8] = x;
}

/* q0 (normalised here), b0 and the paper's variances: P0_q, Q_q and R of a quaternion
   component (Q_q per second), P0_b (rad/s)^2, Q_b (rad/s)^2/s */
void fsw_mekf_init(FswMekf *f, const double q0[4], const double b0[3], double P0_q, double P0_b,
                   double Q_q, double Q_b, double R)
{
    const double n = sqrt(q0[0] * q0[0] + q0[1] * q0[1] + q0[2] * q0[2] + q0[3] * q0[3]);
    for (int i = 0; i < 4; i++) f->q[i] = q0[i] / n;
    for (int i = 0; i < 3; i++) {
        f->b[i] = b0[i];
        f->qq[i] = Q_q;
        f->qb[i] = Q_b;
        f->w_meas[i] = 0.0;
    }
    diag3(P0_q, f->A);
    for (int i = 0; i < 9; i++) f->B[i] = f->qd[i] = 0.0;
    diag3(P0_b, f->D);
    diag3(R, f->R);
    f->qd_dt = 0.0;
    f->consider = 0;
    f->field_consider = 0;
    f->var_s = f->var_n = 0.0;
}

/* Start the field model's error terms (X = 0): the slow part, cov(c_s) = var_s I (T^2) with the
   time constant tau_s > 0, and the narrowband part, cov(c_n) = var_n I with the angular frequency
   w_n > 0 (rad/s) and the damping zeta_n > 0; a part with a zero variance is left out */
void fsw_mekf_field_error(FswMekf *f, double var_s, double tau_s, double var_n, double w_n, double zeta_n)
{
    for (int i = 0; i < 9; i++) f->Xsa[i] = f->Xsb[i] = f->Xna[i] = f->Xnb[i] = f->Xra[i] = f->Xrb[i] = 0.0;
    f->var_s = var_s;
    f->tau_s = tau_s;
    f->var_n = var_n;
    f->w_n = w_n;
    f->zeta_n = zeta_n;
    f->field_consider = var_s > 0.0 || var_n > 0.0;
}

/* The attitude restarted at q (unit) with cov(de) = P0_q I, its correlations with the bias and
   with every consider parameter cleared */
void fsw_mekf_restart_attitude(FswMekf *f, const double q[4], double P0_q)
{
    for (int i = 0; i < 4; i++) f->q[i] = q[i];
    diag3(P0_q, f->A);
    for (int i = 0; i < 9; i++) f->B[i] = f->Xa[i] = f->Xsa[i] = f->Xna[i] = f->Xra[i] = 0.0;
}

/* The bias restarted at zero with cov(db) = P0_b I, its correlations cleared */
void fsw_mekf_restart_bias(FswMekf *f, double P0_b)
{
    for (int i = 0; i < 3; i++) f->b[i] = 0.0;
    diag3(P0_b, f->D);
    for (int i = 0; i < 9; i++) f->B[i] = f->Xb[i] = f->Xsb[i] = f->Xnb[i] = f->Xrb[i] = 0.0;
}

/* Phi_n = (I - F dt/2)^-1 (I + F dt/2), F = [[0, 1], [-w^2, -2 zeta w]], row-major 2x2 */
static void narrowband_transition(double w, double zeta, double dt, double phi[4])
{
    const double h = 0.5 * dt, a = 2.0 * zeta * w * h, w2h = w * w * h;
    const double det = 1.0 + a + w2h * h;   /* of I - F dt/2 = [[1, -h], [w^2 h, 1 + a]] */
    phi[0] = (1.0 + a - w2h * h) / det;     /* its inverse [[1 + a, h], [-w^2 h, 1]] / det times */
    phi[1] = 2.0 * h / det;                 /* I + F dt/2 = [[1, h], [-w^2 h, 1 - a]] */
    phi[2] = -2.0 * w2h / det;
    phi[3] = (1.0 - a - w2h * h) / det;
}

/* P- = Phi~ P^ Phi~^T + Qd (eq. 17), Phi~ = [[Lambda, K*], [0, I]], blockwise: G = Lambda B,
   B- = G + K* D, A- = Lambda A Lambda^T + G K*^T + K* B-^T (symmetric: the upper triangle,
   mirrored), D- = D; then Qd's diagonals are added */
static void propagated_blocks(const double *lam, const double *kst, FswMekf *f)
{
    const double *a = f->A, *b = f->B, *d = f->D, *qd = f->qd;
    const double l0 = lam[0], l1 = lam[1], l2 = lam[2], l3 = lam[3], l4 = lam[4], l5 = lam[5], l6 = lam[6],
                 l7 = lam[7], l8 = lam[8];
    const double k0 = kst[0], k1 = kst[1], k2 = kst[2], k3 = kst[3], k4 = kst[4], k5 = kst[5], k6 = kst[6],
                 k7 = kst[7], k8 = kst[8];
    const double a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], a4 = a[4], a5 = a[5], a6 = a[6], a7 = a[7],
                 a8 = a[8];
    const double b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3], b4 = b[4], b5 = b[5], b6 = b[6], b7 = b[7],
                 b8 = b[8];
    const double d0 = d[0], d1 = d[1], d2 = d[2], d3 = d[3], d4 = d[4], d5 = d[5], d6 = d[6], d7 = d[7],
                 d8 = d[8];
    /* G = Lambda B */
    const double g0 = l0 * b0 + l1 * b3 + l2 * b6;
    const double g1 = l0 * b1 + l1 * b4 + l2 * b7;
    const double g2 = l0 * b2 + l1 * b5 + l2 * b8;
    const double g3 = l3 * b0 + l4 * b3 + l5 * b6;
    const double g4 = l3 * b1 + l4 * b4 + l5 * b7;
    const double g5 = l3 * b2 + l4 * b5 + l5 * b8;
    const double g6 = l6 * b0 + l7 * b3 + l8 * b6;
    const double g7 = l6 * b1 + l7 * b4 + l8 * b7;
    const double g8 = l6 * b2 + l7 * b5 + l8 * b8;
    /* B- = G + K* D (before Qd) */
    const double m0 = g0 + (k0 * d0 + k1 * d3 + k2 * d6);
    const double m1 = g1 + (k0 * d1 + k1 * d4 + k2 * d7);
    const double m2 = g2 + (k0 * d2 + k1 * d5 + k2 * d8);
    const double m3 = g3 + (k3 * d0 + k4 * d3 + k5 * d6);
    const double m4 = g4 + (k3 * d1 + k4 * d4 + k5 * d7);
    const double m5 = g5 + (k3 * d2 + k4 * d5 + k5 * d8);
    const double m6 = g6 + (k6 * d0 + k7 * d3 + k8 * d6);
    const double m7 = g7 + (k6 * d1 + k7 * d4 + k8 * d7);
    const double m8 = g8 + (k6 * d2 + k7 * d5 + k8 * d8);
    /* C = Lambda A */
    const double c0 = l0 * a0 + l1 * a3 + l2 * a6;
    const double c1 = l0 * a1 + l1 * a4 + l2 * a7;
    const double c2 = l0 * a2 + l1 * a5 + l2 * a8;
    const double c3 = l3 * a0 + l4 * a3 + l5 * a6;
    const double c4 = l3 * a1 + l4 * a4 + l5 * a7;
    const double c5 = l3 * a2 + l4 * a5 + l5 * a8;
    const double c6 = l6 * a0 + l7 * a3 + l8 * a6;
    const double c7 = l6 * a1 + l7 * a4 + l8 * a7;
    const double c8 = l6 * a2 + l7 * a5 + l8 * a8;
    /* A- = C Lambda^T + (G K*^T + K* B-^T) */
    const double x01 = (c0 * l3 + c1 * l4 + c2 * l5) + (g0 * k3 + g1 * k4 + g2 * k5 + k0 * m3 + k1 * m4 + k2 * m5);
    const double x02 = (c0 * l6 + c1 * l7 + c2 * l8) + (g0 * k6 + g1 * k7 + g2 * k8 + k0 * m6 + k1 * m7 + k2 * m8);
    const double x12 = (c3 * l6 + c4 * l7 + c5 * l8) + (g3 * k6 + g4 * k7 + g5 * k8 + k3 * m6 + k4 * m7 + k5 * m8);
    double *an = f->A, *bn = f->B, *dn = f->D;
    an[0] = (c0 * l0 + c1 * l1 + c2 * l2) + (g0 * k0 + g1 * k1 + g2 * k2 + k0 * m0 + k1 * m1 + k2 * m2) + qd[0];
    an[1] = x01; an[2] = x02; an[3] = x01;
    an[4] = (c3 * l3 + c4 * l4 + c5 * l5) + (g3 * k3 + g4 * k4 + g5 * k5 + k3 * m3 + k4 * m4 + k5 * m5) + qd[1];
    an[5] = x12; an[6] = x02; an[7] = x12;
    an[8] = (c6 * l6 + c7 * l7 + c8 * l8) + (g6 * k6 + g7 * k7 + g8 * k8 + k6 * m6 + k7 * m7 + k8 * m8) + qd[2];
    bn[0] = m0 + qd[3]; bn[1] = m1; bn[2] = m2; bn[3] = m3; bn[4] = m4 + qd[4]; bn[5] = m5;
    bn[6] = m6; bn[7] = m7; bn[8] = m8 + qd[5];
    dn[0] = d0 + qd[6]; dn[1] = d1; dn[2] = d2; dn[3] = d3; dn[4] = d4 + qd[7]; dn[5] = d5;
    dn[6] = d6; dn[7] = d7; dn[8] = d8 + qd[8];
}

/* q, b and P^r over dt > 0 with the gyro reading w_meas (rad/s) held (eqs. 10-19) */
void fsw_mekf_propagate(FswMekf *f, const double w_meas[3], double dt)
{
    const double mx = w_meas[0], my = w_meas[1], mz = w_meas[2];
    f->w_meas[0] = mx; f->w_meas[1] = my; f->w_meas[2] = mz;
    const double wx = mx - f->b[0], wy = my - f->b[1], wz = mz - f->b[2];
    const double wn2 = wx * wx + wy * wy + wz * wz;
    const double wn = sqrt(wn2);
    const double th = wn * dt;
    const double half = 0.5 * th;
    const double k = wn > 0.0 ? sin(half) / wn : 0.5 * dt;
    const double c = cos(half);
    /* increment phi = (k w, c); q- = phi (x) q^ = Phi_q(w) q^ (eq. 11) */
    const double p1 = k * wx, p2 = k * wy, p3 = k * wz;
    const double e1 = f->q[0], e2 = f->q[1], e3 = f->q[2], eta = f->q[3];
    const double q1 = c * e1 + eta * p1 - (p2 * e3 - p3 * e2);
    const double q2 = c * e2 + eta * p2 - (p3 * e1 - p1 * e3);
    const double q3 = c * e3 + eta * p3 - (p1 * e2 - p2 * e1);
    const double q4 = c * eta - (p1 * e1 + p2 * e2 + p3 * e3);
    const double n = 1.0 / sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
    f->q[0] = q1 * n; f->q[1] = q2 * n; f->q[2] = q3 * n; f->q[3] = q4 * n;
    /* Lambda = C(phi) = exp(-[w x] dt) */
    const double cc = c * c;
    const double lam[9] = {cc + p1 * p1 - p2 * p2 - p3 * p3, 2.0 * (p1 * p2 + c * p3), 2.0 * (p1 * p3 - c * p2),
                           2.0 * (p1 * p2 - c * p3), cc - p1 * p1 + p2 * p2 - p3 * p3, 2.0 * (p2 * p3 + c * p1),
                           2.0 * (p1 * p3 + c * p2), 2.0 * (p2 * p3 - c * p1), cc - p1 * p1 - p2 * p2 + p3 * p3};
    /* K* = -1/2 [(dt - beta |w|^2) I + beta w w^T - alpha [w x]] (eq. 19, closed form) */
    const double alpha = 2.0 * k * k;   /* (1 - cos th) / |w|^2 */
    double beta;
    if (th < SERIES_TH) {
        const double t2 = th * th;
        beta = dt * dt * dt / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0));
    } else {
        beta = (th - sin(th)) / (wn2 * wn);
    }
    const double d0 = dt - beta * wn2;
    const double bxy = beta * wx * wy, bxz = beta * wx * wz, byz = beta * wy * wz;
    const double ax = alpha * wx, ay = alpha * wy, az = alpha * wz;
    const double kst[9] = {-0.5 * (d0 + beta * wx * wx), -0.5 * (bxy + az), -0.5 * (bxz - ay),
                           -0.5 * (bxy - az), -0.5 * (d0 + beta * wy * wy), -0.5 * (byz + ax),
                           -0.5 * (bxz + ay), -0.5 * (byz - ax), -0.5 * (d0 + beta * wz * wz)};
    /* Qd's diagonals (A's, B's, D's), kept while the step is the same */
    if (dt != f->qd_dt) {
        const double dt2 = dt * dt;
        f->qd_dt = dt;
        for (int i = 0; i < 3; i++) {
            f->qd[i] = f->qq[i] * dt + f->qb[i] * dt2 * dt / 12.0;
            f->qd[3 + i] = -0.25 * f->qb[i] * dt2;
            f->qd[6 + i] = f->qb[i] * dt;
        }
    }
    propagated_blocks(lam, kst, f);
    if (f->consider) {   /* Xa- = Lambda Xa + K* Xb */
        double T[9], U[9];
        rot_mm(lam, f->Xa, T);
        rot_mm(kst, f->Xb, U);
        for (int i = 0; i < 9; i++) f->Xa[i] = T[i] + U[i];
    }
    if (f->var_s > 0.0) {   /* Xsa- = (Lambda Xsa + K* Xsb) phi, Xsb- = Xsb phi */
        double T[9], U[9];
        const double phi = 1.0 / (1.0 + dt / f->tau_s);   /* exp(-dt / tau_s) to (dt / tau_s)^2 */
        rot_mm(lam, f->Xsa, T);
        rot_mm(kst, f->Xsb, U);
        for (int i = 0; i < 9; i++) {
            f->Xsa[i] = (T[i] + U[i]) * phi;
            f->Xsb[i] = f->Xsb[i] * phi;
        }
    }
    if (f->var_n > 0.0) {   /* [Xna Xra]- = (Lambda [Xna Xra] + K* [Xnb Xrb]) Phi_n^T, [Xnb Xrb]- = [Xnb Xrb] Phi_n^T */
        double T[9], U[9], V[9], W[9], p[4];
        narrowband_transition(f->w_n, f->zeta_n, dt, p);
        rot_mm(lam, f->Xna, T);
        rot_mm(kst, f->Xnb, U);
        rot_mm(lam, f->Xra, V);
        rot_mm(kst, f->Xrb, W);
        for (int i = 0; i < 9; i++) {
            const double mn = T[i] + U[i], mr = V[i] + W[i], bn = f->Xnb[i], br = f->Xrb[i];
            f->Xna[i] = mn * p[0] + mr * p[1];
            f->Xra[i] = mn * p[2] + mr * p[3];
            f->Xnb[i] = bn * p[0] + br * p[1];
            f->Xrb[i] = bn * p[2] + br * p[3];
        }
    }
}

/* The 3-dimensional update (eq. 20 reduced): W = (A + R3)^-1 (symmetric, by cofactors), the
   corrections de = (W A)^T z, db = (W B)^T z, and A+ = R3 W A, B+ = R3 W B, D+ = D - B^T W B
   (A+, D+ symmetrised); the bias corrected, de returned */
static void updated_blocks(FswMekf *f, double z1, double z2, double z3, double *de)
{
    const double *a = f->A, *b = f->B, *d = f->D, *r = f->R;
    const double a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], a4 = a[4], a5 = a[5], a6 = a[6], a7 = a[7],
                 a8 = a[8];
    const double b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3], b4 = b[4], b5 = b[5], b6 = b[6], b7 = b[7],
                 b8 = b[8];
    const double r0 = r[0], r1 = r[1], r2 = r[2], r3 = r[3], r4 = r[4], r5 = r[5], r6 = r[6], r7 = r[7],
                 r8 = r[8];
    /* W = (A + R3)^-1 (A + R3 symmetric positive definite) */
    const double s0 = a0 + r0, s1 = a1 + r1, s2 = a2 + r2, s4 = a4 + r4, s5 = a5 + r5, s8 = a8 + r8;
    const double c0 = s4 * s8 - s5 * s5;
    const double c1 = s2 * s5 - s1 * s8;
    const double c2 = s1 * s5 - s2 * s4;
    const double fi = 1.0 / (s0 * c0 + s1 * c1 + s2 * c2);
    const double w0 = c0 * fi, w1 = c1 * fi, w2 = c2 * fi;
    const double w4 = (s0 * s8 - s2 * s2) * fi, w5 = (s1 * s2 - s0 * s5) * fi, w8 = (s0 * s4 - s1 * s1) * fi;
    /* W A = (A W)^T and W B = (B^T W)^T, the gains transposed */
    const double wa0 = w0 * a0 + w1 * a3 + w2 * a6;
    const double wa1 = w0 * a1 + w1 * a4 + w2 * a7;
    const double wa2 = w0 * a2 + w1 * a5 + w2 * a8;
    const double wa3 = w1 * a0 + w4 * a3 + w5 * a6;
    const double wa4 = w1 * a1 + w4 * a4 + w5 * a7;
    const double wa5 = w1 * a2 + w4 * a5 + w5 * a8;
    const double wa6 = w2 * a0 + w5 * a3 + w8 * a6;
    const double wa7 = w2 * a1 + w5 * a4 + w8 * a7;
    const double wa8 = w2 * a2 + w5 * a5 + w8 * a8;
    const double wb0 = w0 * b0 + w1 * b3 + w2 * b6;
    const double wb1 = w0 * b1 + w1 * b4 + w2 * b7;
    const double wb2 = w0 * b2 + w1 * b5 + w2 * b8;
    const double wb3 = w1 * b0 + w4 * b3 + w5 * b6;
    const double wb4 = w1 * b1 + w4 * b4 + w5 * b7;
    const double wb5 = w1 * b2 + w4 * b5 + w5 * b8;
    const double wb6 = w2 * b0 + w5 * b3 + w8 * b6;
    const double wb7 = w2 * b1 + w5 * b4 + w8 * b7;
    const double wb8 = w2 * b2 + w5 * b5 + w8 * b8;
    de[0] = wa0 * z1 + wa3 * z2 + wa6 * z3;
    de[1] = wa1 * z1 + wa4 * z2 + wa7 * z3;
    de[2] = wa2 * z1 + wa5 * z2 + wa8 * z3;
    const double bx = f->b[0], by = f->b[1], bz = f->b[2];
    f->b[0] = bx + wb0 * z1 + wb3 * z2 + wb6 * z3;
    f->b[1] = by + wb1 * z1 + wb4 * z2 + wb7 * z3;
    f->b[2] = bz + wb2 * z1 + wb5 * z2 + wb8 * z3;
    /* A+ = R3 W A, symmetrised */
    double x01 = 0.5 * ((r0 * wa1 + r1 * wa4 + r2 * wa7) + (r3 * wa0 + r4 * wa3 + r5 * wa6));
    double x02 = 0.5 * ((r0 * wa2 + r1 * wa5 + r2 * wa8) + (r6 * wa0 + r7 * wa3 + r8 * wa6));
    double x12 = 0.5 * ((r3 * wa2 + r4 * wa5 + r5 * wa8) + (r6 * wa1 + r7 * wa4 + r8 * wa7));
    double *an = f->A, *bn = f->B, *dn = f->D;
    an[0] = r0 * wa0 + r1 * wa3 + r2 * wa6; an[1] = x01; an[2] = x02;
    an[3] = x01; an[4] = r3 * wa1 + r4 * wa4 + r5 * wa7; an[5] = x12;
    an[6] = x02; an[7] = x12; an[8] = r6 * wa2 + r7 * wa5 + r8 * wa8;
    bn[0] = r0 * wb0 + r1 * wb3 + r2 * wb6; bn[1] = r0 * wb1 + r1 * wb4 + r2 * wb7;
    bn[2] = r0 * wb2 + r1 * wb5 + r2 * wb8;
    bn[3] = r3 * wb0 + r4 * wb3 + r5 * wb6; bn[4] = r3 * wb1 + r4 * wb4 + r5 * wb7;
    bn[5] = r3 * wb2 + r4 * wb5 + r5 * wb8;
    bn[6] = r6 * wb0 + r7 * wb3 + r8 * wb6; bn[7] = r6 * wb1 + r7 * wb4 + r8 * wb7;
    bn[8] = r6 * wb2 + r7 * wb5 + r8 * wb8;
    /* D+ = D - B^T W B, symmetrised */
    const double d0 = d[0], d1 = d[1], d2 = d[2], d3 = d[3], d4 = d[4], d5 = d[5], d6 = d[6], d7 = d[7],
                 d8 = d[8];
    x01 = 0.5 * ((d1 - (b0 * wb1 + b3 * wb4 + b6 * wb7)) + (d3 - (b1 * wb0 + b4 * wb3 + b7 * wb6)));
    x02 = 0.5 * ((d2 - (b0 * wb2 + b3 * wb5 + b6 * wb8)) + (d6 - (b2 * wb0 + b5 * wb3 + b8 * wb6)));
    x12 = 0.5 * ((d5 - (b1 * wb2 + b4 * wb5 + b7 * wb8)) + (d7 - (b2 * wb1 + b5 * wb4 + b8 * wb7)));
    dn[0] = d0 - (b0 * wb0 + b3 * wb3 + b6 * wb6); dn[1] = x01; dn[2] = x02;
    dn[3] = x01; dn[4] = d4 - (b1 * wb1 + b4 * wb4 + b7 * wb7); dn[5] = x12;
    dn[6] = x02; dn[7] = x12; dn[8] = d8 - (b2 * wb2 + b5 * wb5 + b8 * wb8);
}

static void apply_attitude(FswMekf *f, const double de[3]);

/* new process-noise densities (sensor FDIR: one vector, or no gyro), from the next propagation */
void fsw_mekf_set_noise(FswMekf *f, double Q_q, double Q_b)
{
    if (f->qq[0] == Q_q && f->qb[0] == Q_b) return;
    for (int i = 0; i < 3; i++) {
        f->qq[i] = Q_q;
        f->qb[i] = Q_b;
    }
    f->qd_dt = 0.0;
}

/* z = Xi^T(q-) q~ = vector part of q~ (x) q-^-1; sign from its scalar part */
static void quaternion_residual(const FswMekf *f, const double q_meas[4], double z[3])
{
    const double e1 = f->q[0], e2 = f->q[1], e3 = f->q[2], eta = f->q[3];
    const double m1 = q_meas[0], m2 = q_meas[1], m3 = q_meas[2], m4 = q_meas[3];
    z[0] = eta * m1 - m4 * e1 + (m2 * e3 - m3 * e2);
    z[1] = eta * m2 - m4 * e2 + (m3 * e1 - m1 * e3);
    z[2] = eta * m3 - m4 * e3 + (m1 * e2 - m2 * e1);
    if (m4 * eta + m1 * e1 + m2 * e2 + m3 * e3 < 0.0) {
        z[0] = -z[0];
        z[1] = -z[1];
        z[2] = -z[2];
    }
}

/* Process a measured q_BI (TRIAD, QUEST or the star tracker) with the constant R (eqs. 12, 20) */
void fsw_mekf_update(FswMekf *f, const double q_meas[4])
{
    double z[3], de[3];
    quaternion_residual(f, q_meas, z);
    updated_blocks(f, z[0], z[1], z[2], de);
    apply_attitude(f, de);
}

/* q^ = normalised (de, 1) (x) q- = q- + Xi(q-) de (eq. 12) */
static void apply_attitude(FswMekf *f, const double de[3])
{
    const double e1 = f->q[0], e2 = f->q[1], e3 = f->q[2], eta = f->q[3];
    const double d1 = de[0], d2 = de[1], d3 = de[2];
    const double q1 = e1 + eta * d1 + (e2 * d3 - e3 * d2);
    const double q2 = e2 + eta * d2 + (e3 * d1 - e1 * d3);
    const double q3 = e3 + eta * d3 + (e1 * d2 - e2 * d1);
    const double q4 = eta - (e1 * d1 + e2 * d2 + e3 * d3);
    const double n = 1.0 / sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
    f->q[0] = q1 * n; f->q[1] = q2 * n; f->q[2] = q3 * n; f->q[3] = q4 * n;
}

/* Pa += Xp G^T, Pb += Xq G^T (Xp, Xq = cov(de, .), cov(db, .) of one consider parameter) and
   Cz = H Xp + G Pp = cov(z, parameter) */
static void consider_terms(const double H[9], const double G[9], const double Xp[9], const double Xq[9],
                           const double Pp[9], double Pa[9], double Pb[9], double Cz[9])
{
    double T[9], U[9];
    rot_transpose(G, U);
    rot_mm(Xp, U, T);
    for (int i = 0; i < 9; i++) Pa[i] += T[i];
    rot_mm(Xq, U, T);
    for (int i = 0; i < 9; i++) Pb[i] += T[i];
    rot_mm(H, Xp, Cz);
    rot_mm(G, Pp, T);
    for (int i = 0; i < 9; i++) Cz[i] += T[i];
}

/* S += G Cz^T */
static void add_consider_share(const double G[9], const double Cz[9], double S[9])
{
    double T[9], U[9];
    rot_transpose(Cz, T);
    rot_mm(G, T, U);
    for (int i = 0; i < 9; i++) S[i] += U[i];
}

/* X -= K Cz: Xp -= Ka Cz, Xq -= Kb Cz (the cross-covariances of one consider parameter) */
static void consider_correction(const double Ka[9], const double Kb[9], const double Cz[9], double Xp[9],
                                double Xq[9])
{
    double T[9], U[9];
    rot_mm(Ka, Cz, T);
    rot_mm(Kb, Cz, U);
    for (int i = 0; i < 9; i++) {
        Xp[i] -= T[i];
        Xq[i] -= U[i];
    }
}

/* The update of z = H de + G p + G_c c + v, cov(v) = Rm, in the reduced blocks (and the consider
   terms, see above; G or Gc NULL: p or c does not enter this measurement). With gate > 0, a
   normalised innovation squared z^T S^-1 z beyond it leaves the update out: returns 0 then, 1
   when applied */
static int general_update(FswMekf *f, const double H[9], const double *G, const double *Gc, const double Rm[9],
                          const double z[3], double gate)
{
    double Ht[9], Pa[9], Pb[9], Cz[9], Czs[9], Czn[9], Czr[9], S[9], W[9], Ka[9], Kb[9], T[9], de[3], db[3];
    static const double ZERO[9] = {0.0};
    const int x = f->consider, xs = f->var_s > 0.0, xn = f->var_n > 0.0;
    if (!G) G = ZERO;
    if (!Gc) Gc = ZERO;
    rot_transpose(H, Ht);
    /* Pa = A H^T + Xa G^T + (Xsa + Xna) Gc^T = cov(de, z), Pb = B^T H^T + Xb G^T + (Xsb + Xnb) Gc^T = cov(db, z) */
    rot_mm(f->A, Ht, Pa);
    rot_transpose(f->B, T);
    rot_mm(T, Ht, Pb);
    if (x) consider_terms(H, G, f->Xa, f->Xb, f->Pp, Pa, Pb, Cz);
    if (xs) {
        double Pc[9];
        diag3(f->var_s, Pc);
        consider_terms(H, Gc, f->Xsa, f->Xsb, Pc, Pa, Pb, Czs);
    }
    if (xn) {
        double Pc[9];
        diag3(f->var_n, Pc);
        consider_terms(H, Gc, f->Xna, f->Xnb, Pc, Pa, Pb, Czn);
        rot_mm(H, f->Xra, Czr);   /* cov(z, r_n): the rate enters no measurement */
    }
    /* S = H Pa + G Cz^T + Gc (Czs + Czn)^T + R (= H A H^T + H Xa G^T + G Xa^T H^T + G Pp G^T + (c's) + R) */
    rot_mm(H, Pa, S);
    if (x) add_consider_share(G, Cz, S);
    if (xs) add_consider_share(Gc, Czs, S);
    if (xn) add_consider_share(Gc, Czn, S);
    for (int i = 0; i < 9; i++) S[i] += Rm[i];
    rot_inv3(S, W);
    if (gate > 0.0) {
        double Wz[3];
        rot_mv(W, z, Wz);
        if (rot_dot(z, Wz) > gate) return 0;
    }
    rot_mm(Pa, W, Ka);
    rot_mm(Pb, W, Kb);
    rot_mv(Ka, z, de);
    rot_mv(Kb, z, db);
    /* P - K S K^T = P - K [Pa; Pb]^T, symmetrised on the diagonal blocks */
    double A[9], B[9], D[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double a = f->A[3 * i + j], b = f->B[3 * i + j], d = f->D[3 * i + j];
            for (int k = 0; k < 3; k++) {
                a -= Ka[3 * i + k] * Pa[3 * j + k];
                b -= Ka[3 * i + k] * Pb[3 * j + k];
                d -= Kb[3 * i + k] * Pb[3 * j + k];
            }
            A[3 * i + j] = a;
            B[3 * i + j] = b;
            D[3 * i + j] = d;
        }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            f->A[3 * i + j] = 0.5 * (A[3 * i + j] + A[3 * j + i]);
            f->B[3 * i + j] = B[3 * i + j];
            f->D[3 * i + j] = 0.5 * (D[3 * i + j] + D[3 * j + i]);
        }
    if (x) consider_correction(Ka, Kb, Cz, f->Xa, f->Xb);
    if (xs) consider_correction(Ka, Kb, Czs, f->Xsa, f->Xsb);
    if (xn) {
        consider_correction(Ka, Kb, Czn, f->Xna, f->Xnb);
        consider_correction(Ka, Kb, Czr, f->Xra, f->Xrb);
    }
    rot_add(f->b, db, f->b);
    apply_attitude(f, de);
    return 1;
}

/* As fsw_mekf_update, with the consider terms: G (quaternion components per T) maps the
   bias estimate's error p into the measured q's error (z = de + G p + v, R3 = f->R; NULL: none) */
void fsw_mekf_update_consider(FswMekf *f, const double q_meas[4], const double G[9])
{
    double z[3];
    static const double I3[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
    quaternion_residual(f, q_meas, z);
    general_update(f, I3, G, NULL, f->R, z, 0.0);
}

/* Process one measured unit direction b_meas (body axes: the sun or the field) of the
   reference r_I. With dq = (de, 1), b = C(dq) C(q-) r_I = b^ - 2 de x b^ = b^ + 2 [b^ x] de to
   first order, so z = b_meas - b^, H = [2 [b^ x], 0] and Rm the covariance of b_meas's error
   (rad^2, body axes; H A H^T is singular along b^, so Rm must be regular there): the standard
   vector update of the MEKF (Lefferts, Markley and Shuster 1982), written in the reduced blocks
   A, B, D. G, Gc: the direction's error per T of the bias estimate's error and of the field
   model's (the field), or NULL. gate: as general_update's (0: none); returns 1 when applied. */
int fsw_mekf_update_vector(FswMekf *f, const double r_I[3], const double b_meas[3], const double Rm[9],
                           const double G[9], const double Gc[9], double gate)
{
    double bh[3], z[3];
    rot_rotate(f->q, r_I, bh);
    rot_sub(b_meas, bh, z);
    const double H[9] = {0.0, -2.0 * bh[2], 2.0 * bh[1], 2.0 * bh[2], 0.0, -2.0 * bh[0],
                         -2.0 * bh[1], 2.0 * bh[0], 0.0};
    return general_update(f, H, G, Gc, Rm, z, gate);
}

/* The bias estimate's covariance Pp (T^2) from TWOSTEP, every cycle it solves: the first call
   starts the consider terms (X = 0), later ones carry X over as X Po^-1 Pn */
void fsw_mekf_consider(FswMekf *f, const double Pp[9])
{
    double Pi[9], M[9], T[9];
    if (!f->consider) {
        for (int i = 0; i < 9; i++) f->Xa[i] = f->Xb[i] = 0.0;
    } else if (!rot_inv3(f->Pp, Pi)) {
        rot_mm(Pi, Pp, M);
        rot_mm(f->Xa, M, T);
        for (int i = 0; i < 9; i++) f->Xa[i] = T[i];
        rot_mm(f->Xb, M, T);
        for (int i = 0; i < 9; i++) f->Xb[i] = T[i];
    }
    for (int i = 0; i < 9; i++) f->Pp[i] = Pp[i];
    f->consider = 1;
}

/* the 3-sigma attitude uncertainty of every axis is below sigma3_deg: the attitude-angle
   variances are 4 A_ii. With the consider terms, of the filter's own error only: the error is
   x_n + S p with S = X Pp^-1 (x_n independent of p), so that part's covariance is
   A - Xa Pp^-1 Xa^T; the rest is the bias estimate's error, TWOSTEP's to remove, not the filter's */
int fsw_mekf_converged(const FswMekf *f, double sigma3_deg)
{
    double A[9], Pi[9], T[9], Xt[9], share[9];
    for (int i = 0; i < 9; i++) A[i] = f->A[i];
    if (f->consider && !rot_inv3(f->Pp, Pi)) {   /* share = Xa Pp^-1 Xa^T */
        rot_mm(f->Xa, Pi, T);
        rot_transpose(f->Xa, Xt);
        rot_mm(T, Xt, share);
        for (int i = 0; i < 9; i++) A[i] -= share[i];
    }
    double m = 4.0 * A[0];
    if (4.0 * A[4] > m) m = 4.0 * A[4];
    if (4.0 * A[8] > m) m = 4.0 * A[8];
    return 3.0 * sqrt(m) < sigma3_deg * FSW_DEG;
}
