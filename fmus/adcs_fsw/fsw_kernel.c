/* fsw_kernel.c: the C twin of the flight software's per-cycle arithmetic (fmus/adcs_fsw), bound by
 * fsw_kernel.py through fmus/common/kernels.py. The Python is the reference and runs wherever this
 * library is absent.
 *
 * Mirrors, function by function:
 *   fsw_propagate_orbit  FswModel._propagate_orbit with orbit.gravity_accel (model.py)
 *   fsw_estimate         FswModel._estimate: frames.orbit_frame / lvlh_frame, rotation.quat_from_dcm,
 *                        sun_sensing.sun_vector (cube normals) and eclipse, attitude.triad,
 *                        Mekf.propagate and Mekf.update (mekf.py), control.wheel_momentum
 *   fsw_nominal          FswModel._nominal: control.Pid.command, WheelAllocator.allocate,
 *                        control.dump_dipole
 *   fsw_step             FswModel.step: whole doSteps of NOMINAL cycles (TRIAD, cube sun sensors,
 *                        the MEKF running) on the model's cycle state held here, with
 *                        take_fix, field_I (the field and sun models evaluated by the caller),
 *                        FiniteDifferenceRate.update (rate_fd.py), ModeLogic.update (modes.py),
 *                        MomentumDumping.update, euler_from_dcm(123); other cycles to the Python
 *   fsw_quat_from_dcm, fsw_triad, fsw_mekf_propagate, fsw_mekf_update: the pieces on their own,
 *                        for the tests.
 *
 * Bit-identity rule: every result has the bits of the Python it mirrors. Same IEEE operations in
 * the same order (Python's a + b + c is (a + b) + c, and so is C's: expressions are written as in
 * the Python), the libm functions Python's math module calls (sqrt, sin, cos, atan2), no
 * reassociation or contraction (-std=c11 -ffp-contract=off; never -ffast-math). Where the Python
 * raises (a division by zero, math.sin(inf)) the C only produces inf or NaN: fsw_estimate and
 * fsw_propagate_orbit then report failure and the Python redoes the step. Change both sides
 * together; tests/test_fsw_kernel.py compares them.
 */
#include <math.h>
#include <stddef.h>

#include "env_kernel.h"
#include "rotation_kernel.h"

#define EXPORT __attribute__((visibility("default")))
#define MAXW 4              /* interface.MAX_WHEELS */
#define MIN_CROSS 1e-9      /* attitude.MIN_CROSS */
#define SERIES_TH 0.1       /* mekf._SERIES_TH */

/* Mekf's state, flat (Mekf.flat_state): what propagate and update change, then the constants;
 * 3x3 blocks row-major */
typedef struct {
    double q[4], b[3], A[9], B[9], D[9], qd[9], qd_dt, w_meas[3];
    double R[9], qq[3], qb[3];
} Mekf;

/* A model's workspace (fsw_kernel.py, WS_FIELDS: same order). Config is written once, the rest
 * by each call's binding before the call; outputs follow their call's inputs. */
typedef struct {
    /* configuration */
    double P, j2_on, lvlh, css_min, mag_min, sun_first, conv_rad, n_w;
    double axes[MAXW][3], wheel_J[MAXW], h_max[MAXW];
    double kp, ki, kd, i_max, t_max[MAXW], dump_gain, m_max[3];
    double rows[MAXW][3];                        /* WheelAllocator.rows of the active wheels */
    /* orbit (fsw_propagate_orbit: t_orbit, tc, r, v in; r, v out) */
    double t_orbit, tc, r[3], v[3];
    /* fsw_estimate inputs (after r, v) */
    double css[6], B_B[3], sun_I[3], B_I[3], gyro[3], gyro_prev[3], has_prev, st_valid, st_q[4],
        tach[MAXW], active[MAXW];
    /* fsw_estimate outputs */
    double q_OI[4], q_TI[4], w_OI[3], s_B[3], sun_valid, ecl, mag_valid, meas_ok, q_meas[4],
        C_BO[9], innovation, bias[3], w_gyro[3], w_gyro_max, att_ok, q_att[4], q_BT[4], C_BT[9],
        err_angle, converged, h_B[3], h_k[MAXW], frac;
    /* fsw_nominal inputs, the PID integral (in and out), outputs */
    double att_err[3], dump, n_q_att[4], n_w_gyro[3], n_w_OI[3], n_h_B[3], n_B_B[3], integral[3],
        tau[MAXW], m[3];
} Ws;

EXPORT int fsw_ws_size(void) { return (int)(sizeof(Ws) / sizeof(double)); }
EXPORT int fsw_mekf_size(void) { return (int)(sizeof(Mekf) / sizeof(double)); }

/* ------------------------------------------------------------------ rotation.py */
static double norm3(const double *a) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

/* qmul(q, qconj(p)) */
static void qmul_conj(const double *q, const double *p, double *out)
{
    double q1 = q[0], q2 = q[1], q3 = q[2], q4 = q[3];
    double p1 = -p[0], p2 = -p[1], p3 = -p[2], p4 = p[3];
    out[0] = q4 * p1 + p4 * q1 - (q2 * p3 - q3 * p2);
    out[1] = q4 * p2 + p4 * q2 - (q3 * p1 - q1 * p3);
    out[2] = q4 * p3 + p4 * q3 - (q1 * p2 - q2 * p1);
    out[3] = q4 * p4 - (q1 * p1 + q2 * p2 + q3 * p3);
}

static void dcm(const double *q, double *c)
{
    double e1 = q[0], e2 = q[1], e3 = q[2], n = q[3];
    c[0] = n * n + e1 * e1 - e2 * e2 - e3 * e3;
    c[1] = 2.0 * (e1 * e2 + n * e3);
    c[2] = 2.0 * (e1 * e3 - n * e2);
    c[3] = 2.0 * (e1 * e2 - n * e3);
    c[4] = n * n - e1 * e1 + e2 * e2 - e3 * e3;
    c[5] = 2.0 * (e2 * e3 + n * e1);
    c[6] = 2.0 * (e1 * e3 + n * e2);
    c[7] = 2.0 * (e2 * e3 - n * e1);
    c[8] = n * n - e1 * e1 - e2 * e2 + e3 * e3;
}

static void rotate(const double *q, const double *v, double *out)
{
    double e1 = q[0], e2 = q[1], e3 = q[2], n = q[3], x = v[0], y = v[1], z = v[2];
    out[0] = (n * n + e1 * e1 - e2 * e2 - e3 * e3) * x + 2.0 * (e1 * e2 + n * e3) * y
             + 2.0 * (e1 * e3 - n * e2) * z;
    out[1] = 2.0 * (e1 * e2 - n * e3) * x + (n * n - e1 * e1 + e2 * e2 - e3 * e3) * y
             + 2.0 * (e2 * e3 + n * e1) * z;
    out[2] = 2.0 * (e1 * e3 + n * e2) * x + 2.0 * (e2 * e3 - n * e1) * y
             + (n * n - e1 * e1 - e2 * e2 + e3 * e3) * z;
}

static double rotation_angle(const double *q)
{
    double v = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    return 2.0 * atan2(v, fabs(q[3]));
}


/* ------------------------------------------------------------------ frames.py */
/* orbit_frame (lvlh == 0) or lvlh_frame: C_OI rows x = r/|r|, y = z x x, z = h/|h|; C_LI rows
 * (y_O, -z_O, -x_O) */
static void local_frame(const double *r, const double *v, int lvlh, double *c)
{
    double rx = r[0], ry = r[1], rz = r[2], vx = v[0], vy = v[1], vz = v[2];
    double rn = sqrt(rx * rx + ry * ry + rz * rz);
    double x1 = rx / rn, x2 = ry / rn, x3 = rz / rn;
    double hx = ry * vz - rz * vy, hy = rz * vx - rx * vz, hz = rx * vy - ry * vx;
    double hn = sqrt(hx * hx + hy * hy + hz * hz);
    double z1 = hx / hn, z2 = hy / hn, z3 = hz / hn;
    double y1 = z2 * x3 - z3 * x2, y2 = z3 * x1 - z1 * x3, y3 = z1 * x2 - z2 * x1;
    if (!lvlh) {
        c[0] = x1; c[1] = x2; c[2] = x3; c[3] = y1; c[4] = y2; c[5] = y3; c[6] = z1; c[7] = z2; c[8] = z3;
    } else {
        c[0] = y1; c[1] = y2; c[2] = y3; c[3] = -z1; c[4] = -z2; c[5] = -z3; c[6] = -x1; c[7] = -x2; c[8] = -x3;
    }
}

/* ------------------------------------------------------------------ attitude.py */
/* triad_frame: rows s1, s2, s3; 0 where the Python raises ValueError */
static int triad_frame(const double *v1, const double *v2, double *s)
{
    double n = norm3(v1);
    if (!(n > 0.0))
        return 0;
    double x1 = v1[0] / n, y1 = v1[1] / n, z1 = v1[2] / n, x2 = v2[0], y2 = v2[1], z2 = v2[2];
    double cx = y1 * z2 - z1 * y2, cy = z1 * x2 - x1 * z2, cz = x1 * y2 - y1 * x2;
    n = sqrt(cx * cx + cy * cy + cz * cz);
    if (n < MIN_CROSS * sqrt(x2 * x2 + y2 * y2 + z2 * z2))
        return 0;
    cx = cx / n; cy = cy / n; cz = cz / n;
    s[0] = x1; s[1] = y1; s[2] = z1; s[3] = cx; s[4] = cy; s[5] = cz;
    s[6] = y1 * cz - z1 * cy; s[7] = z1 * cx - x1 * cz; s[8] = x1 * cy - y1 * cx;
    return 1;
}

/* C_BR = C_SB^T C_SR; 0 when a pair is parallel (or has a zero vector) */
static int triad(const double *b1, const double *b2, const double *r1, const double *r2, double *c)
{
    double b[9], r[9];
    if (!triad_frame(b1, b2, b) || !triad_frame(r1, r2, r))
        return 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            c[3 * i + j] = b[i] * r[j] + b[3 + i] * r[3 + j] + b[6 + i] * r[6 + j];
    return 1;
}

/* ------------------------------------------------------------------ mekf.py */
/* _propagated_blocks, written out as in the Python */
static void propagated_blocks(const double *lam, const double *kst, Mekf *f)
{
    const double *a = f->A, *b = f->B, *d = f->D, *qd = f->qd;
    double l0 = lam[0], l1 = lam[1], l2 = lam[2], l3 = lam[3], l4 = lam[4], l5 = lam[5], l6 = lam[6],
        l7 = lam[7], l8 = lam[8];
    double k0 = kst[0], k1 = kst[1], k2 = kst[2], k3 = kst[3], k4 = kst[4], k5 = kst[5], k6 = kst[6],
        k7 = kst[7], k8 = kst[8];
    double a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], a4 = a[4], a5 = a[5], a6 = a[6], a7 = a[7], a8 = a[8];
    double b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3], b4 = b[4], b5 = b[5], b6 = b[6], b7 = b[7], b8 = b[8];
    double d0 = d[0], d1 = d[1], d2 = d[2], d3 = d[3], d4 = d[4], d5 = d[5], d6 = d[6], d7 = d[7], d8 = d[8];
    /* G = Lambda B */
    double g0 = l0 * b0 + l1 * b3 + l2 * b6;
    double g1 = l0 * b1 + l1 * b4 + l2 * b7;
    double g2 = l0 * b2 + l1 * b5 + l2 * b8;
    double g3 = l3 * b0 + l4 * b3 + l5 * b6;
    double g4 = l3 * b1 + l4 * b4 + l5 * b7;
    double g5 = l3 * b2 + l4 * b5 + l5 * b8;
    double g6 = l6 * b0 + l7 * b3 + l8 * b6;
    double g7 = l6 * b1 + l7 * b4 + l8 * b7;
    double g8 = l6 * b2 + l7 * b5 + l8 * b8;
    /* B- = G + K* D (before Qd) */
    double m0 = g0 + (k0 * d0 + k1 * d3 + k2 * d6);
    double m1 = g1 + (k0 * d1 + k1 * d4 + k2 * d7);
    double m2 = g2 + (k0 * d2 + k1 * d5 + k2 * d8);
    double m3 = g3 + (k3 * d0 + k4 * d3 + k5 * d6);
    double m4 = g4 + (k3 * d1 + k4 * d4 + k5 * d7);
    double m5 = g5 + (k3 * d2 + k4 * d5 + k5 * d8);
    double m6 = g6 + (k6 * d0 + k7 * d3 + k8 * d6);
    double m7 = g7 + (k6 * d1 + k7 * d4 + k8 * d7);
    double m8 = g8 + (k6 * d2 + k7 * d5 + k8 * d8);
    /* C = Lambda A */
    double c0 = l0 * a0 + l1 * a3 + l2 * a6;
    double c1 = l0 * a1 + l1 * a4 + l2 * a7;
    double c2 = l0 * a2 + l1 * a5 + l2 * a8;
    double c3 = l3 * a0 + l4 * a3 + l5 * a6;
    double c4 = l3 * a1 + l4 * a4 + l5 * a7;
    double c5 = l3 * a2 + l4 * a5 + l5 * a8;
    double c6 = l6 * a0 + l7 * a3 + l8 * a6;
    double c7 = l6 * a1 + l7 * a4 + l8 * a7;
    double c8 = l6 * a2 + l7 * a5 + l8 * a8;
    /* A- = C Lambda^T + (G K*^T + K* B-^T) */
    double x01 = (c0 * l3 + c1 * l4 + c2 * l5) + (g0 * k3 + g1 * k4 + g2 * k5 + k0 * m3 + k1 * m4 + k2 * m5);
    double x02 = (c0 * l6 + c1 * l7 + c2 * l8) + (g0 * k6 + g1 * k7 + g2 * k8 + k0 * m6 + k1 * m7 + k2 * m8);
    double x12 = (c3 * l6 + c4 * l7 + c5 * l8) + (g3 * k6 + g4 * k7 + g5 * k8 + k3 * m6 + k4 * m7 + k5 * m8);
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

/* Mekf.propagate (eqs. 10-19) */
static void mekf_propagate(Mekf *f, const double *w_meas, double dt)
{
    double mx = w_meas[0], my = w_meas[1], mz = w_meas[2];
    f->w_meas[0] = mx; f->w_meas[1] = my; f->w_meas[2] = mz;
    double wx = mx - f->b[0], wy = my - f->b[1], wz = mz - f->b[2];
    double wn2 = wx * wx + wy * wy + wz * wz;
    double wn = sqrt(wn2);
    double th = wn * dt;
    double half = 0.5 * th;
    double k = wn > 0.0 ? sin(half) / wn : 0.5 * dt;
    double c = cos(half);
    /* increment phi = (k w, c); q- = phi (x) q^ (eq. 11) */
    double p1 = k * wx, p2 = k * wy, p3 = k * wz;
    double e1 = f->q[0], e2 = f->q[1], e3 = f->q[2], eta = f->q[3];
    double q1 = c * e1 + eta * p1 - (p2 * e3 - p3 * e2);
    double q2 = c * e2 + eta * p2 - (p3 * e1 - p1 * e3);
    double q3 = c * e3 + eta * p3 - (p1 * e2 - p2 * e1);
    double q4 = c * eta - (p1 * e1 + p2 * e2 + p3 * e3);
    double n = 1.0 / sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
    f->q[0] = q1 * n; f->q[1] = q2 * n; f->q[2] = q3 * n; f->q[3] = q4 * n;
    /* Lambda = C(phi) = exp(-[w x] dt) */
    double cc = c * c;
    double lam[9] = {cc + p1 * p1 - p2 * p2 - p3 * p3, 2.0 * (p1 * p2 + c * p3), 2.0 * (p1 * p3 - c * p2),
                     2.0 * (p1 * p2 - c * p3), cc - p1 * p1 + p2 * p2 - p3 * p3, 2.0 * (p2 * p3 + c * p1),
                     2.0 * (p1 * p3 + c * p2), 2.0 * (p2 * p3 - c * p1), cc - p1 * p1 - p2 * p2 + p3 * p3};
    /* K* = -1/2 [(dt - beta |w|^2) I + beta w w^T - alpha [w x]] (eq. 19, closed form) */
    double alpha = 2.0 * k * k, beta;
    if (th < SERIES_TH) {
        double t2 = th * th;
        beta = dt * dt * dt / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0));
    } else {
        beta = (th - sin(th)) / (wn2 * wn);
    }
    double d0 = dt - beta * wn2;
    double bxy = beta * wx * wy, bxz = beta * wx * wz, byz = beta * wy * wz;
    double ax = alpha * wx, ay = alpha * wy, az = alpha * wz;
    double kst[9] = {-0.5 * (d0 + beta * wx * wx), -0.5 * (bxy + az), -0.5 * (bxz - ay),
                     -0.5 * (bxy - az), -0.5 * (d0 + beta * wy * wy), -0.5 * (byz + ax),
                     -0.5 * (bxz + ay), -0.5 * (byz - ax), -0.5 * (d0 + beta * wz * wz)};
    /* P- = Phi~ P^ Phi~^T + Qd (eq. 17); Qd as Mekf._noise, kept while dt is the same */
    if (dt != f->qd_dt) {
        double dt2 = dt * dt;
        f->qd_dt = dt;
        for (int i = 0; i < 3; i++) {
            f->qd[i] = f->qq[i] * dt + f->qb[i] * dt2 * dt / 12.0;
            f->qd[3 + i] = -0.25 * f->qb[i] * dt2;
            f->qd[6 + i] = f->qb[i] * dt;
        }
    }
    propagated_blocks(lam, kst, f);
}

/* _updated_blocks: W = (A + R3)^-1, corrections de, db and the updated blocks */
static void updated_blocks(Mekf *f, const double *r, double z1, double z2, double z3, double *de)
{
    const double *a = f->A, *b = f->B, *d = f->D;
    double a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], a4 = a[4], a5 = a[5], a6 = a[6], a7 = a[7], a8 = a[8];
    double b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3], b4 = b[4], b5 = b[5], b6 = b[6], b7 = b[7], b8 = b[8];
    double r0 = r[0], r1 = r[1], r2 = r[2], r3 = r[3], r4 = r[4], r5 = r[5], r6 = r[6], r7 = r[7], r8 = r[8];
    /* W = (A + R3)^-1 (A + R3 symmetric positive definite) */
    double s0 = a0 + r0, s1 = a1 + r1, s2 = a2 + r2, s4 = a4 + r4, s5 = a5 + r5, s8 = a8 + r8;
    double c0 = s4 * s8 - s5 * s5;
    double c1 = s2 * s5 - s1 * s8;
    double c2 = s1 * s5 - s2 * s4;
    double fi = 1.0 / (s0 * c0 + s1 * c1 + s2 * c2);
    double w0 = c0 * fi, w1 = c1 * fi, w2 = c2 * fi;
    double w4 = (s0 * s8 - s2 * s2) * fi, w5 = (s1 * s2 - s0 * s5) * fi, w8 = (s0 * s4 - s1 * s1) * fi;
    /* W A = (A W)^T and W B = (B^T W)^T, the gains transposed */
    double wa0 = w0 * a0 + w1 * a3 + w2 * a6;
    double wa1 = w0 * a1 + w1 * a4 + w2 * a7;
    double wa2 = w0 * a2 + w1 * a5 + w2 * a8;
    double wa3 = w1 * a0 + w4 * a3 + w5 * a6;
    double wa4 = w1 * a1 + w4 * a4 + w5 * a7;
    double wa5 = w1 * a2 + w4 * a5 + w5 * a8;
    double wa6 = w2 * a0 + w5 * a3 + w8 * a6;
    double wa7 = w2 * a1 + w5 * a4 + w8 * a7;
    double wa8 = w2 * a2 + w5 * a5 + w8 * a8;
    double wb0 = w0 * b0 + w1 * b3 + w2 * b6;
    double wb1 = w0 * b1 + w1 * b4 + w2 * b7;
    double wb2 = w0 * b2 + w1 * b5 + w2 * b8;
    double wb3 = w1 * b0 + w4 * b3 + w5 * b6;
    double wb4 = w1 * b1 + w4 * b4 + w5 * b7;
    double wb5 = w1 * b2 + w4 * b5 + w5 * b8;
    double wb6 = w2 * b0 + w5 * b3 + w8 * b6;
    double wb7 = w2 * b1 + w5 * b4 + w8 * b7;
    double wb8 = w2 * b2 + w5 * b5 + w8 * b8;
    de[0] = wa0 * z1 + wa3 * z2 + wa6 * z3;
    de[1] = wa1 * z1 + wa4 * z2 + wa7 * z3;
    de[2] = wa2 * z1 + wa5 * z2 + wa8 * z3;
    double bx = f->b[0], by = f->b[1], bz = f->b[2];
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
    double d0 = d[0], d1 = d[1], d2 = d[2], d3 = d[3], d4 = d[4], d5 = d[5], d6 = d[6], d7 = d[7], d8 = d[8];
    x01 = 0.5 * ((d1 - (b0 * wb1 + b3 * wb4 + b6 * wb7)) + (d3 - (b1 * wb0 + b4 * wb3 + b7 * wb6)));
    x02 = 0.5 * ((d2 - (b0 * wb2 + b3 * wb5 + b6 * wb8)) + (d6 - (b2 * wb0 + b5 * wb3 + b8 * wb6)));
    x12 = 0.5 * ((d5 - (b1 * wb2 + b4 * wb5 + b7 * wb8)) + (d7 - (b2 * wb1 + b5 * wb4 + b8 * wb7)));
    dn[0] = d0 - (b0 * wb0 + b3 * wb3 + b6 * wb6); dn[1] = x01; dn[2] = x02;
    dn[3] = x01; dn[4] = d4 - (b1 * wb1 + b4 * wb4 + b7 * wb7); dn[5] = x12;
    dn[6] = x02; dn[7] = x12; dn[8] = d8 - (b2 * wb2 + b5 * wb5 + b8 * wb8);
}

/* Mekf.update (eqs. 12, 20) with the measurement covariance r (flat 3x3) */
static void mekf_update(Mekf *f, const double *q_meas, const double *r)
{
    double e1 = f->q[0], e2 = f->q[1], e3 = f->q[2], eta = f->q[3];
    double m1 = q_meas[0], m2 = q_meas[1], m3 = q_meas[2], m4 = q_meas[3];
    /* z = vector part of q~ (x) q-^-1; sign from its scalar part */
    double z1 = eta * m1 - m4 * e1 + (m2 * e3 - m3 * e2);
    double z2 = eta * m2 - m4 * e2 + (m3 * e1 - m1 * e3);
    double z3 = eta * m3 - m4 * e3 + (m1 * e2 - m2 * e1);
    if (m4 * eta + m1 * e1 + m2 * e2 + m3 * e3 < 0.0) {
        z1 = -z1; z2 = -z2; z3 = -z3;
    }
    double de[3];
    updated_blocks(f, r, z1, z2, z3, de);
    double d1 = de[0], d2 = de[1], d3 = de[2];
    /* q^ = normalised (de, 1) (x) q- (eq. 12) */
    double q1 = e1 + eta * d1 + (e2 * d3 - e3 * d2);
    double q2 = e2 + eta * d2 + (e3 * d1 - e1 * d3);
    double q3 = e3 + eta * d3 + (e1 * d2 - e2 * d1);
    double q4 = eta - (e1 * d1 + e2 * d2 + e3 * d3);
    double n = 1.0 / sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
    f->q[0] = q1 * n; f->q[1] = q2 * n; f->q[2] = q3 * n; f->q[3] = q4 * n;
}

/* ------------------------------------------------------------------ control.py */
/* clip_vector: scaled by the largest factor <= 1 that puts every |v_i| within lim_i */
static void clip_vector(double *v, const double *lim, int n)
{
    double s = 1.0;
    for (int i = 0; i < n; i++) {
        double ax = v[i] >= 0.0 ? v[i] : -v[i];
        if (ax > lim[i] && lim[i] / ax < s)
            s = lim[i] / ax;
    }
    if (s != 1.0)
        for (int i = 0; i < n; i++)
            v[i] = s * v[i];
}

/* Pid._law */
static void pid_law(const Ws *w, const double *theta, const double *rate, const double *i, double *u)
{
    for (int k = 0; k < 3; k++)
        u[k] = -w->kp * theta[k] - w->ki * i[k] - w->kd * rate[k];
}

/* WheelAllocator.raw: -pinv(A_active) u */
static void alloc_raw(const Ws *w, const double *u, double *tau)
{
    for (int k = 0; k < (int)w->n_w; k++)
        tau[k] = w->rows[k][0] * u[0] + w->rows[k][1] * u[1] + w->rows[k][2] * u[2];
}

/* WheelAllocator.saturates */
static int alloc_saturates(const Ws *w, const double *u)
{
    double tau[MAXW];
    alloc_raw(w, u, tau);
    for (int k = 0; k < (int)w->n_w; k++)
        if (fabs(tau[k]) > w->t_max[k])
            return 1;
    return 0;
}

/* ------------------------------------------------------------------ model.py */
static int all_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

/* FswModel._propagate_orbit: RK4 from t_orbit to tc in steps of at most P. Returns the number of
 * steps (r, v updated), or -1 when they are not finite (the Python redoes it). */
EXPORT long fsw_propagate_orbit(Ws *w)
{
    double nd = ceil((w->tc - w->t_orbit) / w->P - 1e-9);
    if (nd <= 0.0)
        return 0;
    long n = (long)nd;
    double dt = (w->tc - w->t_orbit) / nd;
    double hd = 0.5 * dt, sd = dt / 6.0;
    double x = w->r[0], y = w->r[1], z = w->r[2], vx = w->v[0], vy = w->v[1], vz = w->v[2];
    double a1[3], a2[3], a3[3], a4[3], p[3];
    for (long i = 0; i < n; i++) {
        p[0] = x; p[1] = y; p[2] = z;
        env_gravity_accel(p, w->j2_on != 0.0, a1);
        double v2x = vx + hd * a1[0], v2y = vy + hd * a1[1], v2z = vz + hd * a1[2];
        p[0] = x + hd * vx; p[1] = y + hd * vy; p[2] = z + hd * vz;
        env_gravity_accel(p, w->j2_on != 0.0, a2);
        double v3x = vx + hd * a2[0], v3y = vy + hd * a2[1], v3z = vz + hd * a2[2];
        p[0] = x + hd * v2x; p[1] = y + hd * v2y; p[2] = z + hd * v2z;
        env_gravity_accel(p, w->j2_on != 0.0, a3);
        double v4x = vx + dt * a3[0], v4y = vy + dt * a3[1], v4z = vz + dt * a3[2];
        p[0] = x + dt * v3x; p[1] = y + dt * v3y; p[2] = z + dt * v3z;
        env_gravity_accel(p, w->j2_on != 0.0, a4);
        x += sd * (vx + 2.0 * (v2x + v3x) + v4x);
        y += sd * (vy + 2.0 * (v2y + v3y) + v4y);
        z += sd * (vz + 2.0 * (v2z + v3z) + v4z);
        vx += sd * (a1[0] + 2.0 * (a2[0] + a3[0]) + a4[0]);
        vy += sd * (a1[1] + 2.0 * (a2[1] + a3[1]) + a4[1]);
        vz += sd * (a1[2] + 2.0 * (a2[2] + a3[2]) + a4[2]);
    }
    double out[6] = {x, y, z, vx, vy, vz};
    if (!all_finite(out, 6))
        return -1;
    w->r[0] = x; w->r[1] = y; w->r[2] = z; w->v[0] = vx; w->v[1] = vy; w->v[2] = vz;
    return n;
}

/* FswModel._estimate with TRIAD and the cube sun sensors; f: the MEKF, or NULL before it starts.
 * Returns 0, or 1 when a result is not finite (then nothing of it may be used: the Python redoes
 * the step from the state before it, and raises where it raises). */
EXPORT int fsw_estimate(Ws *w, Mekf *f)
{
    double c[9];
    /* frames and the orbit-frame rate (r x v) / |r|^2 */
    local_frame(w->r, w->v, 0, c);
    quat_from_dcm(c, w->q_OI);
    if (w->lvlh != 0.0) {
        local_frame(w->r, w->v, 1, c);
        quat_from_dcm(c, w->q_TI);
    } else {
        for (int i = 0; i < 4; i++)
            w->q_TI[i] = w->q_OI[i];
    }
    double x = w->r[0], y = w->r[1], z = w->r[2], vx = w->v[0], vy = w->v[1], vz = w->v[2];
    double fr = 1.0 / (x * x + y * y + z * z);
    w->w_OI[0] = fr * (y * vz - z * vy); w->w_OI[1] = fr * (z * vx - x * vz); w->w_OI[2] = fr * (x * vy - y * vx);
    /* sun vector and eclipse (sun_sensing: cube normals), field validity */
    const double *cs = w->css;
    double total = cs[0] + cs[1] + cs[2] + cs[3] + cs[4] + cs[5];
    int sun_valid = 0;
    w->s_B[0] = w->s_B[1] = w->s_B[2] = 0.0;
    if (!(total < w->css_min)) {
        double sx = (cs[0] > 0.0 ? cs[0] : 0.0) - (cs[1] > 0.0 ? cs[1] : 0.0);
        double sy = (cs[2] > 0.0 ? cs[2] : 0.0) - (cs[3] > 0.0 ? cs[3] : 0.0);
        double sz = (cs[4] > 0.0 ? cs[4] : 0.0) - (cs[5] > 0.0 ? cs[5] : 0.0);
        double n = sqrt(sx * sx + sy * sy + sz * sz);
        if (n != 0.0) {
            w->s_B[0] = sx / n; w->s_B[1] = sy / n; w->s_B[2] = sz / n;
            sun_valid = 1;
        }
    }
    w->sun_valid = sun_valid;
    w->ecl = total < w->css_min;
    int mag_valid = norm3(w->B_B) > w->mag_min;
    w->mag_valid = mag_valid;
    /* single-frame attitude (TRIAD) */
    int meas = 0;
    if (sun_valid && mag_valid) {
        meas = w->sun_first != 0.0 ? triad(w->s_B, w->B_B, w->sun_I, w->B_I, c)
                                   : triad(w->B_B, w->s_B, w->B_I, w->sun_I, c);
        if (meas)
            quat_from_dcm(c, w->q_meas);
    }
    w->meas_ok = meas;
    if (!meas)
        w->q_meas[0] = w->q_meas[1] = w->q_meas[2] = w->q_meas[3] = 0.0;
    /* MEKF: propagate with the previous reading, update with the star tracker or TRIAD */
    w->innovation = 0.0;
    if (f) {
        if (w->has_prev != 0.0)
            mekf_propagate(f, w->gyro_prev, w->P);
        const double *q_upd = NULL;
        double st[4];
        if (w->st_valid != 0.0) {
            const double *s = w->st_q;
            double n = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + s[3] * s[3]);
            st[0] = s[0] / n; st[1] = s[1] / n; st[2] = s[2] / n; st[3] = s[3] / n;
            q_upd = st;
        } else if (meas) {
            q_upd = w->q_meas;
        }
        if (q_upd) {
            double dq[4];
            qmul_conj(q_upd, f->q, dq);
            w->innovation = rotation_angle(dq);
            mekf_update(f, q_upd, f->R);
        }
    }
    for (int k = 0; k < 3; k++) {
        w->bias[k] = f ? f->b[k] : 0.0;
        w->w_gyro[k] = w->gyro[k] - w->bias[k];
    }
    double wm = fabs(w->w_gyro[0]);
    if (fabs(w->w_gyro[1]) > wm) wm = fabs(w->w_gyro[1]);
    if (fabs(w->w_gyro[2]) > wm) wm = fabs(w->w_gyro[2]);
    w->w_gyro_max = wm;
    /* C_BO for the finite-difference rate; the attitude w.r.t. the target frame */
    if (meas) {
        double q_BO[4];
        qmul_conj(w->q_meas, w->q_OI, q_BO);
        dcm(q_BO, w->C_BO);
    } else {
        for (int k = 0; k < 9; k++)
            w->C_BO[k] = 0.0;
    }
    const double *q_att = f ? f->q : (meas ? w->q_meas : NULL);
    w->att_ok = q_att != NULL;
    if (q_att) {
        for (int k = 0; k < 4; k++)
            w->q_att[k] = q_att[k];
        qmul_conj(q_att, w->q_TI, w->q_BT);
        dcm(w->q_BT, w->C_BT);
        w->err_angle = rotation_angle(w->q_BT);
    } else {
        for (int k = 0; k < 9; k++)
            w->C_BT[k] = 0.0;
        for (int k = 0; k < 4; k++)
            w->q_att[k] = w->q_BT[k] = 0.0;
        w->err_angle = 0.0;
    }
    /* Mekf.converged: 3 sigma of every axis below the threshold */
    w->converged = 0.0;
    if (f) {
        double m = 4.0 * f->A[0];
        if (4.0 * f->A[4] > m) m = 4.0 * f->A[4];
        if (4.0 * f->A[8] > m) m = 4.0 * f->A[8];
        double s3 = 3.0 * sqrt(m);
        if (!isfinite(s3))       /* math.sqrt of a negative variance raises */
            return 1;
        w->converged = s3 < w->conv_rad;
    }
    /* wheel momentum h_B = sum_k a_k J_k w_k and the largest active fraction |h_k| / h_max_k */
    double hx = 0.0, hy = 0.0, hz = 0.0, frac = 0.0;
    for (int k = 0; k < MAXW; k++)
        w->h_k[k] = 0.0;
    for (int k = 0; k < (int)w->n_w; k++) {
        double h = w->wheel_J[k] * w->tach[k];
        hx += w->axes[k][0] * h;
        hy += w->axes[k][1] * h;
        hz += w->axes[k][2] * h;
        w->h_k[k] = h;
    }
    w->h_B[0] = hx; w->h_B[1] = hy; w->h_B[2] = hz;
    for (int k = 0; k < (int)w->n_w; k++) {
        if (w->active[k] != 0.0) {
            double fk = fabs(w->h_k[k]) / w->h_max[k];
            if (fk > frac)
                frac = fk;
        }
    }
    w->frac = frac;
    /* the outputs, q_OI to frac, and the filter's state */
    const double *base = (const double *)w;
    size_t o0 = offsetof(Ws, q_OI) / sizeof(double), o1 = offsetof(Ws, frac) / sizeof(double);
    if (!all_finite(base + o0, (int)(o1 - o0 + 1))
        || (f && !all_finite((const double *)f, (int)(sizeof(Mekf) / sizeof(double)))))
        return 1;
    return 0;
}

/* FswModel._nominal: wheel PID (eq. 25) on att_err with the rate w.r.t. the target frame,
 * w_BT = w_gyro - C(q_att) w_OI_I, allocated to the active wheels; the dumping dipole when dump */
EXPORT void fsw_nominal(Ws *w)
{
    double rq[3], w_BT[3], old[3], nw[3], u[3];
    rotate(w->n_q_att, w->n_w_OI, rq);
    for (int k = 0; k < 3; k++)
        w_BT[k] = w->n_w_gyro[k] - rq[k];
    /* Pid.command with saturates = WheelAllocator.saturates */
    for (int k = 0; k < 3; k++) {
        old[k] = w->integral[k];
        nw[k] = clamp(old[k] + w->att_err[k] * w->P, w->i_max);
    }
    pid_law(w, w->att_err, w_BT, nw, u);
    if (alloc_saturates(w, u)) {
        for (int k = 0; k < 3; k++)
            nw[k] = fabs(nw[k]) < fabs(old[k]) ? nw[k] : old[k];
        pid_law(w, w->att_err, w_BT, nw, u);
    }
    for (int k = 0; k < 3; k++)
        w->integral[k] = nw[k];
    /* WheelAllocator.allocate */
    for (int k = 0; k < MAXW; k++)
        w->tau[k] = 0.0;
    alloc_raw(w, u, w->tau);
    if (alloc_saturates(w, u))
        clip_vector(w->tau, w->t_max, (int)w->n_w);
    /* dump_dipole: m = k (h x B) / |B|^2 */
    w->m[0] = w->m[1] = w->m[2] = 0.0;
    if (w->dump != 0.0) {
        double hx = w->n_h_B[0], hy = w->n_h_B[1], hz = w->n_h_B[2];
        double bx = w->n_B_B[0], by = w->n_B_B[1], bz = w->n_B_B[2];
        double b2 = bx * bx + by * by + bz * bz;
        if (b2 != 0.0) {
            double k = w->dump_gain / b2;
            w->m[0] = (hy * bz - hz * by) * k;
            w->m[1] = (hz * bx - hx * bz) * k;
            w->m[2] = (hx * by - hy * bx) * k;
            clip_vector(w->m, w->m_max, 3);
        }
    }
}

/* ------------------------------------------------------------------ the pieces, for the tests */
EXPORT void fsw_quat_from_dcm(const double *c, double *q) { quat_from_dcm(c, q); }

/* in: b1, b2, r1, r2; out: C_BR (row-major). 0 where attitude.triad raises */
EXPORT int fsw_triad(const double *in, double *c) { return triad(in, in + 3, in + 6, in + 9, c); }

EXPORT void fsw_mekf_propagate(Mekf *f, const double *w_meas, double dt) { mekf_propagate(f, w_meas, dt); }

EXPORT void fsw_mekf_update(Mekf *f, const double *q_meas, const double *r) { mekf_update(f, q_meas, r); }

/* ------------------------------------------------------------------ fsw_step: whole doSteps */
/* fsw_step runs FswModel.step's cycles itself while they are the common case (NOMINAL, TRIAD with
 * the cube sun sensors, the MEKF running), on the cycle state FswModel's Python objects hold
 * between cycles (fsw_kernel.py's from_model / to_model copy it here and back). Any other cycle is
 * handed to the Python (FSW_PYTHON) with the state as it was at the cycle's start: it is
 * snapshotted there and restored when the cycle turns out otherwise halfway (a fault fires, a
 * result is not finite). The field and sun references are evaluated here (env_kernel.h) with the
 * IGRF field, else by the Python (FSW_NEED_REF), which also raises where the date leaves the
 * field model's range. */
#define N_IN 33                 /* interface.ADCS_FSW's input scalars */
#define N_OUT 33                /* and output scalars */
#define NOMINAL 2               /* modes.NOMINAL */
#define SECONDS_PER_DAY 86400.0 /* model.SECONDS_PER_DAY */
#define FSW_DONE 0
#define FSW_PYTHON 1
#define FSW_NEED_REF 2

/* the input and output scalars by position (interface.py's order; fsw_kernel.py checks it) */
enum { I_GYRO = 0, I_MAG = 3, I_CSS = 6, I_GNSS_R = 12, I_GNSS_V = 15, I_GNSS_VALID = 18, I_TACH = 19,
       I_ST_Q = 23, I_ST_VALID = 27, I_MODE_REQUEST = 28, I_FAILED = 29 };
enum { O_TAU = 0, O_M = 4, O_MODE = 7, O_Q = 8, O_W = 12, O_BIAS = 15, O_ERR = 18, O_P_ATT = 21,
       O_P_BIAS = 24, O_SUN = 27, O_SUN_VALID = 30, O_ECL = 31, O_CONVERGED = 32 };

/* What of FswModel changes from cycle to cycle (fsw_kernel.py, STATE_FIELDS: same order); flags
 * stand for the Python's None */
typedef struct {
    double k;                                   /* the next cycle */
    double r[3], v[3], t_orbit;                 /* onboard orbit */
    double has_fix, fix[6];                     /* last_fix (r, v) */
    double n_refs, ref_k[2], ref_B[2][3];       /* ref_k, the older first */
    double sun_I[3];                            /* with n_refs > 0 */
    double has_gyro_prev, gyro_prev[3], has_B_prev, B_prev[3];
    /* FiniteDifferenceRate */
    double fd_has_ref, fd_t_ref, fd_c_ref[9], fd_w[3], fd_valid, fd_interval, fd_has_t_est, fd_t_est;
    /* ModeLogic: mode, cycles_in_mode, the counts of its faults (FAULTS order; NOMINAL updates no
     * other); FswModel.mode_prev */
    double mode, cycles_in_mode, n_fault[4], mode_prev;
    double integral[3], dumping;                /* Pid.integral, MomentumDumping.active */
    double ran;                                 /* cycles run here since from_model */
    double out[N_OUT];                          /* FswModel._out, flat */
    double has_mekf;
    Mekf mekf;
} State;

/* fsw_step's context (fsw_kernel.py, CTX_FIELDS): the workspace first, so that the pieces above
 * work on the context itself in the Python's cycles */
typedef struct {
    Ws ws;
    /* configuration */
    double t0, jd0, n_ref, max_cycles, triad_cube, mtq, dump_on, dump_on_level, dump_off_level, safe_err,
        sat_fraction, diverge, n_persist[4], fd_dtheta, fd_max_interval, fix_r_min, fix_r_max, fix_v_max;
    /* what from_model loaded with the state: the wheel-failure flags whose configuration ws.active
     * and ws.rows hold, whether it is three-axis; 1 while the state here is the model's */
    double failed[MAXW], wheels_3axis, loaded;
    /* the references of cycle ref_need_k (FSW_NEED_REF): evaluated by the caller at ref_r, ref_jd */
    double ref_need_k, ref_r[3], ref_jd, ref_ready, ref_B_I[3], ref_sun_I[3];
    /* the IGRF tables when the references are evaluated here (field_c), else FSW_NEED_REF */
    env_field_tables field;
    double field_c;
    State s, snap;
} Ctx;

EXPORT int fsw_ctx_size(void) { return (int)(sizeof(Ctx) / sizeof(double)); }
EXPORT int fsw_state_offset(void) { return (int)(offsetof(Ctx, s) / sizeof(double)); }

static void copy(double *to, const double *from, int n)
{
    for (int i = 0; i < n; i++)
        to[i] = from[i];
}

/* the cycle's state back to its start; rc for the caller */
static int restore(Ctx *c, int rc)
{
    c->s = c->snap;
    return rc;
}

/* NOMINAL with TRIAD on the cube sun sensors and the MEKF, staying there by telecommand (-1 or 2)
 * and wheel configuration (three-axis, the flags from_model loaded it for) */
static int common_case(const Ctx *c, const double *in)
{
    const State *s = &c->s;
    double request = in[I_MODE_REQUEST];
    if (!(c->triad_cube != 0.0 && c->wheels_3axis != 0.0 && s->has_mekf != 0.0 && s->mode == NOMINAL
          && s->mode_prev == NOMINAL && (request == -1.0 || request == NOMINAL)))
        return 0;
    for (int k = 0; k < (int)c->ws.n_w; k++)
        if ((in[I_FAILED + k] != 0.0) != (c->failed[k] != 0.0))
            return 0;
    return 1;
}

/* FswModel._take_fix: 1 a new fix taken, 0 none, -1 one the Python raises on (or not finite: its
 * tuple comparison treats NaN by identity) */
static int take_fix(Ctx *c, const double *in, double tc)
{
    State *s = &c->s;
    const double *r = in + I_GNSS_R, *v = in + I_GNSS_V;
    if (in[I_GNSS_VALID] == 0.0)
        return 0;
    if (!all_finite(r, 3) || !all_finite(v, 3))
        return -1;
    if (s->has_fix != 0.0) {
        int same = 1;
        for (int i = 0; i < 3; i++)
            same = same && r[i] == s->fix[i] && v[i] == s->fix[3 + i];
        if (same)
            return 0;
    }
    double rn = norm3(r);
    if (rn < c->fix_r_min)
        return 0;
    double vn = norm3(v);
    double h[3] = {r[1] * v[2] - r[2] * v[1], r[2] * v[0] - r[0] * v[2], r[0] * v[1] - r[1] * v[0]};
    if (rn > c->fix_r_max || vn > c->fix_v_max || norm3(h) <= 1e-9 * rn * vn)
        return -1;
    copy(s->fix, r, 3);
    copy(s->fix + 3, v, 3);
    s->has_fix = 1.0;
    copy(s->r, r, 3);
    copy(s->v, v, 3);
    s->t_orbit = tc;
    return 1;
}

/* step 1: the new fix, else the propagation to tc; 0 where the Python must do it */
static int orbit_step(Ctx *c, const double *in, double tc)
{
    State *s = &c->s;
    Ws *w = &c->ws;
    int fix = take_fix(c, in, tc);
    if (fix != 0)
        return fix > 0;
    w->t_orbit = s->t_orbit;
    w->tc = tc;
    copy(w->r, s->r, 3);
    copy(w->v, s->v, 3);
    long n = fsw_propagate_orbit(w);
    if (n > 0) {
        copy(s->r, w->r, 3);
        copy(s->v, w->v, 3);
        s->t_orbit = tc;
    }
    return n >= 0;
}

/* FswModel._field_I for cycle k into b; 0 when the models must be evaluated first (the request
 * written into the context) */
static int field_I(Ctx *c, double k, double tc, double *b)
{
    State *s = &c->s;
    int n = (int)s->n_refs;
    double kb = n > 0 ? s->ref_k[n - 1] : 0.0;
    if (n == 0 || k - kb >= c->n_ref || k < kb) {
        const double jd = c->jd0 + tc / SECONDS_PER_DAY;
        if (c->field_c != 0.0 && !(c->ref_ready != 0.0 && c->ref_need_k == k)
                && env_field_I(&c->field, s->r, jd, c->ref_B_I) == 0) {  /* FswModel._references */
            env_sun_direction_I(jd, c->ref_sun_I);
            c->ref_need_k = k;
            c->ref_ready = 1.0;
        }
        if (!(c->ref_ready != 0.0 && c->ref_need_k == k)) {
            c->ref_need_k = k;
            copy(c->ref_r, s->r, 3);
            c->ref_jd = jd;
            c->ref_ready = 0.0;
            return 0;
        }
        c->ref_ready = 0.0;
        if (n == 2) {               /* the older goes */
            s->ref_k[0] = s->ref_k[1];
            copy(s->ref_B[0], s->ref_B[1], 3);
            n = 1;
        }
        s->ref_k[n] = k;
        copy(s->ref_B[n], c->ref_B_I, 3);
        s->n_refs = n + 1;
        copy(s->sun_I, c->ref_sun_I, 3);
        copy(b, c->ref_B_I, 3);
        return 1;
    }
    const double *bb = s->ref_B[n - 1], *ba = s->ref_B[0];
    if (n == 1) {
        copy(b, bb, 3);
        return 1;
    }
    double f = (k - kb) / (kb - s->ref_k[0]);    /* exact integers: Python's int / int */
    for (int i = 0; i < 3; i++)
        b[i] = bb[i] + f * (bb[i] - ba[i]);
    return 1;
}

/* fsw_estimate's inputs of this cycle */
static void estimate_inputs(Ctx *c, const double *in, const double *B_I)
{
    State *s = &c->s;
    Ws *w = &c->ws;
    copy(w->r, s->r, 3);
    copy(w->v, s->v, 3);
    copy(w->css, in + I_CSS, 6);
    copy(w->B_B, in + I_MAG, 3);
    copy(w->sun_I, s->sun_I, 3);
    copy(w->B_I, B_I, 3);
    copy(w->gyro, in + I_GYRO, 3);
    copy(w->gyro_prev, s->gyro_prev, 3);
    w->has_prev = s->has_gyro_prev;
    w->st_valid = in[I_ST_VALID];
    copy(w->st_q, in + I_ST_Q, 4);
    copy(w->tach, in + I_TACH, MAXW);
}

/* FiniteDifferenceRate.reset and update(t, C_BO) (rate_fd.py); update gives 0 where it raises */
static void fd_reset(State *s)
{
    s->fd_has_ref = s->fd_t_ref = s->fd_valid = s->fd_interval = s->fd_has_t_est = s->fd_t_est = 0.0;
    for (int i = 0; i < 9; i++)
        s->fd_c_ref[i] = 0.0;
    s->fd_w[0] = s->fd_w[1] = s->fd_w[2] = 0.0;
}

static int fd_update(Ctx *c, double t, const double *cbo)
{
    State *s = &c->s;
    if (s->fd_has_ref == 0.0) {
        s->fd_has_ref = 1.0;
        s->fd_t_ref = t;
        copy(s->fd_c_ref, cbo, 9);
        return 1;
    }
    double dt = t - s->fd_t_ref;
    if (dt <= 0.0)
        return !(dt < 0.0);         /* time going backwards raises */
    double need = 0.0;              /* required_interval (eq. 29) */
    if (s->fd_valid != 0.0) {
        double wn = norm3(s->fd_w);
        need = wn * c->fd_max_interval <= c->fd_dtheta ? c->fd_max_interval : c->fd_dtheta / wn;
    }
    if (dt > need || dt >= c->fd_max_interval) {
        /* the rotation of dC = C_k C_(k-1)^T */
        const double *a = cbo, *b = s->fd_c_ref;
        double d[9], dq[4];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                d[3 * i + j] = a[3 * i] * b[3 * j] + a[3 * i + 1] * b[3 * j + 1] + a[3 * i + 2] * b[3 * j + 2];
        quat_from_dcm(d, dq);
        double v = sqrt(dq[0] * dq[0] + dq[1] * dq[1] + dq[2] * dq[2]);
        double f = v > 0.0 ? 2.0 * atan2(v, dq[3]) / v / dt : 2.0 / dt;
        for (int i = 0; i < 3; i++)
            s->fd_w[i] = f * dq[i];
        s->fd_valid = 1.0;
        s->fd_interval = dt;
        s->fd_has_t_est = 1.0;
        s->fd_t_est = t;
        s->fd_t_ref = t;
        copy(s->fd_c_ref, cbo, 9);
    }
    return 1;
}

/* ModeLogic.update in NOMINAL (request -1 or 2, three-axis wheels); 0 where it leaves NOMINAL
 * (a persistent fault) */
static int mode_logic(Ctx *c, double request, const int *fault)
{
    State *s = &c->s;
    if (request < 0.0) {
        int fired = 0;              /* every counter on every cycle */
        for (int i = 0; i < 4; i++) {
            s->n_fault[i] = fault[i] ? s->n_fault[i] + 1.0 : 0.0;
            fired = fired || s->n_fault[i] > c->n_persist[i];
        }
        if (fired)
            return 0;
    }
    s->cycles_in_mode += 1.0;
    return 1;
}

/* NOMINAL's control (FswModel._nominal via fsw_nominal), with MomentumDumping.update only when
 * dumping can act, as the Python's short-circuit */
static void control(Ctx *c, const double *att_err)
{
    State *s = &c->s;
    Ws *w = &c->ws;
    int dump = 0;
    if (c->dump_on != 0.0 && w->mag_valid != 0.0 && c->mtq != 0.0) {
        s->dumping = s->dumping != 0.0 ? w->frac >= c->dump_off_level : w->frac > c->dump_on_level;
        dump = s->dumping != 0.0;
    }
    copy(w->att_err, att_err, 3);
    w->dump = dump;
    copy(w->n_q_att, w->q_att, 4);
    copy(w->n_w_gyro, w->w_gyro, 3);
    copy(w->n_w_OI, w->w_OI, 3);
    copy(w->n_h_B, w->h_B, 3);
    copy(w->n_B_B, w->B_B, 3);
    copy(w->integral, s->integral, 3);
    fsw_nominal(w);
    copy(s->integral, w->integral, 3);
}

/* step 7: FswModel._out in NOMINAL */
static void outputs(Ctx *c, const double *att_err)
{
    Ws *w = &c->ws;
    double *o = c->s.out;
    const Mekf *f = &c->s.mekf;
    copy(o + O_TAU, w->tau, MAXW);
    copy(o + O_M, w->m, 3);
    o[O_MODE] = NOMINAL;
    copy(o + O_Q, w->q_att, 4);
    copy(o + O_W, w->w_gyro, 3);
    copy(o + O_BIAS, w->bias, 3);
    copy(o + O_ERR, att_err, 3);
    o[O_P_ATT] = 4.0 * f->A[0]; o[O_P_ATT + 1] = 4.0 * f->A[4]; o[O_P_ATT + 2] = 4.0 * f->A[8];
    o[O_P_BIAS] = f->D[0]; o[O_P_BIAS + 1] = f->D[4]; o[O_P_BIAS + 2] = f->D[8];
    copy(o + O_SUN, w->s_B, 3);
    o[O_SUN_VALID] = w->sun_valid;
    o[O_ECL] = w->ecl;
    o[O_CONVERGED] = w->converged;
}

/* FswModel._cycle(k, t0 + k P, in) in the common case; else the state of its start and
 * FSW_PYTHON or FSW_NEED_REF */
static int cycle(Ctx *c, double k, const double *in)
{
    State *s = &c->s;
    Ws *w = &c->ws;
    s->k = k;
    if (!common_case(c, in))
        return FSW_PYTHON;
    c->snap = *s;
    double tc = c->t0 + k * w->P, B_I[3], att_err[3];
    if (!orbit_step(c, in, tc))
        return restore(c, FSW_PYTHON);
    if (!field_I(c, k, tc, B_I))
        return restore(c, FSW_NEED_REF);
    estimate_inputs(c, in, B_I);
    if (fsw_estimate(w, &s->mekf))
        return restore(c, FSW_PYTHON);
    copy(s->gyro_prev, in + I_GYRO, 3);
    s->has_gyro_prev = 1.0;
    if (w->meas_ok != 0.0) {
        if (!fd_update(c, tc, w->C_BO))
            return restore(c, FSW_PYTHON);
    } else {
        fd_reset(s);
    }
    euler123_from_dcm(w->C_BT, att_err);
    int fault[4] = {w->err_angle > c->safe_err, w->frac >= c->sat_fraction, w->innovation > c->diverge,
                    w->mag_valid == 0.0};
    if (!mode_logic(c, in[I_MODE_REQUEST], fault))
        return restore(c, FSW_PYTHON);
    control(c, att_err);
    s->has_B_prev = w->mag_valid;
    if (w->mag_valid != 0.0)
        copy(s->B_prev, w->B_B, 3);
    outputs(c, att_err);
    if (!all_finite(s->out, N_OUT))     /* the Python redoes it, and the adapter reports it */
        return restore(c, FSW_PYTHON);
    s->k = k + 1.0;
    s->ran += 1.0;
    return FSW_DONE;
}

/* One doStep: FswModel.step(t, h, in)'s cycles. in: the interface's input scalars in order, as
 * doubles (Booleans 0/1, Integers exactly); out: all output scalars in order, as doubles.
 * Returns FSW_DONE (0): the step is done, out written; FSW_PYTHON (1): cycle k (ctx's next cycle)
 * must run in Python, the cycles before it done and the state consistent at its start (also when
 * the Python raises: a mode_request out of range, a step of too many cycles; and while the state
 * is not loaded); FSW_NEED_REF (2): cycle k needs the field and sun references: ctx holds the
 * position (after that cycle's orbit step) and the Julian date to evaluate them at; the caller
 * writes B_I and sun_I into ctx, marks them ready and calls again. */
EXPORT int fsw_step(void *ctx, double t, double h, const double *in, double *out)
{
    Ctx *c = ctx;
    State *s = &c->s;
    double request = in[I_MODE_REQUEST], P = c->ws.P, eps = 1e-9;
    if (c->loaded == 0.0 || !(-1.0 <= request && request <= 3.0))
        return FSW_PYTHON;
    /* FswModel.step's range: the cycles at instants in [t, t + h) */
    double x_end = (t + h - c->t0) / P - eps, x_start = (t - c->t0) / P - eps;
    if (!isfinite(x_end) || !isfinite(x_start) || x_end - s->k > c->max_cycles)
        return FSW_PYTHON;
    double k = ceil(x_start), k_end = ceil(x_end);
    if (s->k > k)
        k = s->k;
    for (; k < k_end; k += 1.0) {
        int rc = cycle(c, k, in);
        if (rc != FSW_DONE)
            return rc;
    }
    s->k = k;
    copy(out, s->out, N_OUT);
    return FSW_DONE;
}
