/* two_axis.c: the two-axis controller (wheels on body x and y only) of mode TWO_AXIS: the
   slew planner, the slew tracking law, fine pointing and the magnetic help on z. The method,
   its equations, frames and signs are in two_axis.h.

   Bit-identity with the Python reference it was ported from: the same IEEE operations in
   the same order, Python's left-to-right grouping written out (a * b * c is (a * b) * c),
   compiled with -ffp-contract=off, the libm functions that Python's math module calls (sin,
   cos, sqrt, atan2 through rotation.h). Where Python's own arithmetic is not libm's,
   pyfloat.h's: x ** 2 is libm pow(x, 2.0), not x * x (py_pow), math.hypot is CPython's own
   algorithm (py_hypot), a % b is floored (py_mod). Besides:
     - min(a, b) keeps a unless b < a, max(a, b) keeps a unless b > a;
     - Python's ints (the profile's period counts) are held as exact doubles: every count
       and sum of counts below 2^53 rounds the same when it meets a float;
     - sum() of floats adds left to right from 0 (CPython 3.11; 3.12 compensates).
   Where the Python raises (math.ceil of an infinite profile, a zero z-loop rotation for a
   z error under ~1e-300 rad) the C goes on with inf or NaN. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "pyfloat.h"
#include "rotation.h"
#include "two_axis.h"

static const double DEG = ROT_PI / 180.0;   /* math.radians' factor */

/* ------------------------------------------------------------------ helpers */

/* _wrap: (a + pi) % (2 pi) - pi, Python's floored remainder */
static double wrap(double a)
{
    return py_mod(a + ROT_PI, 2.0 * ROT_PI) - ROT_PI;
}

static double clip(double x, double limit)
{
    return x > limit ? limit : x < -limit ? -limit : x;
}

/* ------------------------------------------------------------------ the laws */

void two_axis_slew_profile(double angle, double accel_max, double rate_max, double h,
                           double *n_acc, double *n_coast, double *accel)
{
    double th = fabs(angle);
    double na = ceil(sqrt(th / accel_max) / h - 1e-9), nc = 0.0;
    na = na > 1.0 ? na : 1.0;
    if (th / (na * h) > rate_max) {   /* the peak rate a * n_acc * h would exceed rate_max */
        na = ceil(rate_max / (accel_max * h) - 1e-9);
        na = na > 1.0 ? na : 1.0;
        nc = ceil(th / (rate_max * h) - na - 1e-9);
        nc = nc > 0.0 ? nc : 0.0;
    }
    double a = th / (na * (na + nc) * h * h);
    *n_acc = na;
    *n_coast = nc;
    *accel = copysign(a, angle);
}

void two_axis_fine_pointing_xy(const double q_BT[4], const double w_BT_B[3], const double kp_xy[2],
                               const double kd_xy[2], const double torque_max_xy[2], double T_xy[2])
{
    double s = q_BT[3] >= 0.0 ? 2.0 : -2.0;
    double tx = -kp_xy[0] * s * q_BT[0] - kd_xy[0] * w_BT_B[0];
    double ty = -kp_xy[1] * s * q_BT[1] - kd_xy[1] * w_BT_B[1];
    T_xy[0] = clip(tx, torque_max_xy[0]);
    T_xy[1] = clip(ty, torque_max_xy[1]);
}

double two_axis_fine_pointing_z(const double q_BT[4], const double w_BT_B[3], double kp_z, double kd_z)
{
    double s = q_BT[3] >= 0.0 ? 2.0 : -2.0;
    return -kp_z * s * q_BT[2] - kd_z * w_BT_B[2];
}

void two_axis_magnetic_z_leak_xy(double u_z, const double B_B[3], double T_xy[2])
{
    double b2 = B_B[0] * B_B[0] + B_B[1] * B_B[1] + B_B[2] * B_B[2];
    double k = -u_z * B_B[2] / b2;
    double tx = k * B_B[0], ty = k * B_B[1];
    T_xy[0] = tx;
    T_xy[1] = ty;
}

void two_axis_magnetic_assist_dipole(double u_z, const double d_xy[2], const double B_B[3],
                                     const double m_max[3], double m[3])
{
    double bx = B_B[0], by = B_B[1], bz = B_B[2], dx = d_xy[0], dy = d_xy[1];
    double b2 = bx * bx + by * by + bz * bz;
    if (b2 == 0.0) {
        m[0] = m[1] = m[2] = 0.0;
        return;
    }
    /* z part: m_z = B x (0, 0, u_z) / |B|^2, scaled into the limits (direction kept) */
    double k = u_z / b2;
    double m1[3] = {by * k, -bx * k, 0.0}, s = 1.0;
    for (int i = 0; i < 3; i++)
        if (fabs(m1[i]) * s > m_max[i]) s = m_max[i] / fabs(m1[i]);
    m1[0] = m1[0] * s;
    m1[1] = m1[1] * s;
    /* dumping part: T_d = (d . v) v / |v|^2 with v = (b_y, -b_x, 0) |B|; m_d = B x T_d / |B|^2 */
    double v2 = bx * bx + by * by;
    if (v2 <= 1e-12 * b2) {
        m[0] = m1[0];
        m[1] = m1[1];
        m[2] = 0.0;
        return;
    }
    double c = (dx * by - dy * bx) / (v2 * b2);      /* T_d = c (b_y, -b_x, 0) |B|^2 / |B|^2 */
    double m2[3] = {bz * bx * c, bz * by * c, -v2 * c};   /* B x (c B_y, -c B_x, 0) / |B|^2 */
    double alpha = 1.0, x;
    for (int i = 0; i < 3; i++) {
        if (m2[i] > 0.0) {
            x = (m_max[i] - m1[i]) / m2[i];
            if (x < alpha) alpha = x;
        } else if (m2[i] < 0.0) {
            x = (-m_max[i] - m1[i]) / m2[i];
            if (x < alpha) alpha = x;
        }
    }
    if (0.0 > alpha) alpha = 0.0;
    for (int i = 0; i < 3; i++) m[i] = m1[i] + alpha * m2[i];
}

/* ------------------------------------------------------------------ planning */

/* the body slew about `axis` by `angle` as a quaternion: (s, 0, 0, c) or (0, s, 0, c) */
static void elementary_q(int axis, double angle, double e[4])
{
    double s = sin(0.5 * angle), c = cos(0.5 * angle);
    e[0] = axis == 0 ? s : 0.0;
    e[1] = axis == 0 ? 0.0 : s;
    e[2] = 0.0;
    e[3] = c;
}

void two_axis_apply(int n, const int *axes, const double *angles, const double q_BT[4],
                    double out[4])
{
    double q[4] = {q_BT[0], q_BT[1], q_BT[2], q_BT[3]}, e[4];
    for (int i = 0; i < n; i++) {
        elementary_q(axes[i], angles[i], e);
        rot_qmul(e, q, q);
    }
    memcpy(out, q, sizeof q);
}

double two_axis_slew_time(const TwoAxis *c, int axis, double angle)
{
    if (fabs(angle) < TWO_AXIS_MIN_SLEW) return 0.0;
    double n_acc, n_coast, a;
    two_axis_slew_profile(angle, c->accel_max[axis], c->rate_max, c->h, &n_acc, &n_coast, &a);
    return (2.0 * n_acc + n_coast) * c->h;
}

static const int LOOP_AXES[4] = {0, 1, 0, 1};

/* ~ the z rotation angle (small) of the loop x s, y r, x -s, y -r */
static double loop_rot_z(double s, double r)
{
    static const double identity[4] = {0.0, 0.0, 0.0, 1.0};
    double angles[4] = {s, r, -s, -r}, m[4];
    two_axis_apply(4, LOOP_AXES, angles, identity, m);
    return 2.0 * m[2] / m[3];
}

/* _z_loop: slews x by s, y by r, x by -s, y by -r: their product is a rotation of about
   -+ s r about z (the commutator of two principal-axis rotations; the x and y parts are
   third order, the z error left is fourth order). |s| = |r| is solved so that the z
   rotation is -dz, undoing a z error dz that no single axis can reach. */
static void z_loop(double dz, double angles[4])
{
    double s = sqrt(fabs(dz));
    double r = loop_rot_z(s, s) * dz < 0.0 ? s : -s;
    for (int i = 0; i < 2; i++) {   /* rot_z ~ s r: rescale both to hit -dz */
        double k = sqrt(fabs(dz / loop_rot_z(s, r)));
        s = k * s;
        r = k * r;
    }
    angles[0] = s;
    angles[1] = r;
    angles[2] = -s;
    angles[3] = -r;
}

int two_axis_sequence(const TwoAxis *c, const double q_BT[4], int axes[TWO_AXIS_MAX_SLEWS],
                      double angles[TWO_AXIS_MAX_SLEWS])
{
    /* candidates: the two branches of the x-y-x and of the y-x-y decomposition, then the z loop */
    int n_cand = 0, len[5], ax[5][TWO_AXIS_MAX_SLEWS];
    double an[5][TWO_AXIS_MAX_SLEWS], C[9], t[3], q[4];
    rot_dcm(q_BT, C);
    for (int first = 0; first < 2; first++) {
        rot_euler_from_dcm(first == 0 ? 121 : 212, C, t);
        int other = 1 - first;
        double branch[2][3] = {{t[0], t[1], t[2]}, {wrap(t[0] + ROT_PI), -t[1], wrap(t[2] + ROT_PI)}};
        for (int b = 0; b < 2; b++) {
            /* C = R_f(a3) R_o(a2) R_f(a1): undo a3 about f, then a2 about o, then a1 about f */
            int *x = ax[n_cand];
            double *y = an[n_cand];
            x[0] = first, y[0] = -branch[b][2];
            x[1] = other, y[1] = -branch[b][1];
            x[2] = first, y[2] = -branch[b][0];
            len[n_cand++] = 3;
        }
    }
    rot_qpositive(q_BT, q);
    if (py_hypot(q[0], q[1]) < 0.25 * fabs(q[2]) && fabs(q[2]) < 0.5) {
        int *x = ax[n_cand];
        double *y = an[n_cand], r[4];
        z_loop(2.0 * q[2], y);
        for (int i = 0; i < 4; i++) x[i] = LOOP_AXES[i];
        two_axis_apply(4, x, y, q, r);   /* third-order x, y remainder: two more slews */
        rot_qpositive(r, r);
        x[4] = 0, y[4] = -2.0 * r[0];
        x[5] = 1, y[5] = -2.0 * r[1];
        len[n_cand++] = 6;
    }
    /* rot_euler_from_dcm sets t3 = 0 within ~1e-6 rad of its singularity, leaving up to
       ~1e-6 rad undone; the z loop leaves ~psi^3: rank by time among those leaving
       < 1e-3 rad (then cleared by the fine PD or the next correction); the first of equal
       ranks wins, as Python's min */
    int best = 0, best_bad = 0;
    double best_time = 0.0;
    for (int i = 0; i < n_cand; i++) {
        double e[4], time = 0.0;
        two_axis_apply(len[i], ax[i], an[i], q, e);
        int bad = rot_rotation_angle(e) > 1e-3;
        for (int j = 0; j < len[i]; j++) time = time + two_axis_slew_time(c, ax[i][j], an[i][j]);
        if (i == 0 || (bad != best_bad ? bad < best_bad : time < best_time)) {
            best = i;
            best_bad = bad;
            best_time = time;
        }
    }
    for (int j = 0; j < len[best]; j++) {
        axes[j] = ax[best][j];
        angles[j] = an[best][j];
    }
    return len[best];
}

int two_axis_decompose(const TwoAxis *c, const double q_BT[4], int axes[TWO_AXIS_MAX_SLEWS],
                       double angles[TWO_AXIS_MAX_SLEWS])
{
    int ax[TWO_AXIS_MAX_SLEWS], n = 0;
    double an[TWO_AXIS_MAX_SLEWS];
    int len = two_axis_sequence(c, q_BT, ax, an);
    for (int j = 0; j < len; j++)
        if (fabs(an[j]) >= TWO_AXIS_MIN_SLEW) {
            axes[n] = ax[j];
            angles[n++] = an[j];
        }
    return n;
}

static void enter_slew(TwoAxis *c, int k)
{
    const TwoAxisSlew *s = &c->plan[k];
    c->phase = TWO_AXIS_SLEW;
    c->k = k;
    c->axis = s->axis;
    c->t0 = s->t_start;
    c->a = s->accel;
    memcpy(c->q0, s->q_start, sizeof c->q0);
    c->T1 = s->n_acc * c->h;
    c->T2 = (s->n_acc + s->n_coast) * c->h;
    c->Tf = (2.0 * s->n_acc + s->n_coast) * c->h;
    c->wc = s->accel * c->T1;
    c->thf = s->accel * c->T1 * c->T2;   /* = the slew angle */
}

static void enter_fine(TwoAxis *c, double t)
{
    c->phase = TWO_AXIS_FINE;
    c->t_fine = t;
}

static void make_plan(TwoAxis *c, double t, const double q_BT[4])
{
    int axes[TWO_AXIS_MAX_SLEWS];
    double angles[TWO_AXIS_MAX_SLEWS], q[4], e[4], tk = t;
    rot_qpositive(q_BT, q);
    int n = two_axis_decompose(c, q, axes, angles);
    for (int i = 0; i < n; i++) {
        TwoAxisSlew *s = &c->plan[i];
        s->axis = axes[i];
        s->angle = angles[i];
        s->t_start = tk;
        two_axis_slew_profile(angles[i], c->accel_max[axes[i]], c->rate_max, c->h,
                              &s->n_acc, &s->n_coast, &s->accel);
        memcpy(s->q_start, q, sizeof q);
        tk += (2.0 * s->n_acc + s->n_coast) * c->h;
        elementary_q(axes[i], angles[i], e);
        rot_qmul(e, q, q);
    }
    c->n_plan = n;
    c->plans += 1;
    c->plan_end = tk;
    if (n > 0)
        enter_slew(c, 0);
    else
        enter_fine(c, t);
}

/* ------------------------------------------------------------------ the controller */

void two_axis_options(TwoAxisOptions *o)
{
    o->accel_fraction = 0.8;
    o->rate_max = INFINITY;
    o->bandwidth = 1.5;
    o->damping = 0.9;
    o->replan_deg = 0.2;
    o->settle_time = 3.0;
    o->abort_deg = 10.0;
    o->rest_rate = 1e-3;
}

/* the Python's ParameterError text: "parameter <name> = <value> is invalid: valid range is <valid>" */
static int param_error(char *error, size_t size, const char *name, const char *value, const char *valid)
{
    snprintf(error, size, "parameter %s = %s is invalid: valid range is %s", name, value, valid);
    return 1;
}

int two_axis_init(TwoAxis *c, const double J_B[9], const double torque_max_xy[2], double dt,
                  const TwoAxisOptions *o, char *error, size_t size)
{
    char value[TWO_AXIS_ERROR_MAX], n[9][NUM_TEXT], range[64];
    double diag[3] = {J_B[0], J_B[4], J_B[8]}, off = fabs(J_B[1]);
    static const int OFF[5] = {2, 3, 5, 6, 7};   /* the off-diagonal ones after J_B[1], row by row */
    for (int i = 0; i < 5; i++)
        if (fabs(J_B[OFF[i]]) > off) off = fabs(J_B[OFF[i]]);
    double dmin = diag[0], dmax = diag[0];
    for (int i = 1; i < 3; i++) {
        if (diag[i] < dmin) dmin = diag[i];
        if (diag[i] > dmax) dmax = diag[i];
    }
    if (dmin <= 0.0 || off > 1e-9 * dmax) {
        for (int i = 0; i < 9; i++) fmt_g9(n[i], J_B[i]);
        snprintf(value, sizeof value, "((%s, %s, %s), (%s, %s, %s), (%s, %s, %s))",
                 n[0], n[1], n[2], n[3], n[4], n[5], n[6], n[7], n[8]);
        return param_error(error, size, "J_B", value,
                           "diagonal (body axes principal) with positive diagonal");
    }
    double tm0 = torque_max_xy[0], tm1 = torque_max_xy[1];
    if ((tm1 < tm0 ? tm1 : tm0) <= 0.0) {
        snprintf(value, sizeof value, "(%s, %s)", fmt_g9(n[0], tm0), fmt_g9(n[1], tm1));
        return param_error(error, size, "torque_max_xy", value, "> 0 N.m (scalar or pair)");
    }
    if (!(dt > 0.0)) return param_error(error, size, "dt", fmt_g9(n[0], dt), "> 0 s");
    snprintf(range, sizeof range, "(0, %g) rad/s", 0.5 / dt);
    double bw_dt = o->bandwidth * dt;
    const struct { const char *name; double v; int ok; const char *range; } checks[] = {
        {"accel_fraction", o->accel_fraction, 0.0 < o->accel_fraction && o->accel_fraction < 1.0, "(0, 1)"},
        {"rate_max", o->rate_max, o->rate_max > 0.0, "> 0 rad/s"},
        {"bandwidth", o->bandwidth, 0.0 < bw_dt && bw_dt < 0.5, range},
        {"damping", o->damping, 0.3 <= o->damping && o->damping <= 2.0, "[0.3, 2]"},
        {"replan_deg", o->replan_deg, o->replan_deg > 0.0, "> 0 deg"},
        {"settle_time", o->settle_time, o->settle_time >= 0.0, ">= 0 s"},
        {"abort_deg", o->abort_deg, 0.0 < o->abort_deg && o->abort_deg <= 90.0, "(0, 90] deg"},
        {"rest_rate", o->rest_rate, o->rest_rate > 0.0, "> 0 rad/s"}};
    for (size_t i = 0; i < sizeof checks / sizeof checks[0]; i++)
        if (!checks[i].ok)
            return param_error(error, size, checks[i].name, fmt_g9(n[0], checks[i].v), checks[i].range);

    memset(c, 0, sizeof *c);
    memcpy(c->J, diag, sizeof diag);
    c->torque_max[0] = tm0;
    c->torque_max[1] = tm1;
    c->h = dt;
    c->accel_max[0] = o->accel_fraction * tm0 / diag[0];
    c->accel_max[1] = o->accel_fraction * tm1 / diag[1];
    c->rate_max = o->rate_max;
    double wn2 = py_pow(o->bandwidth, 2.0);
    c->kp[0] = diag[0] * wn2;
    c->kp[1] = diag[1] * wn2;
    c->kd[0] = 2.0 * o->damping * o->bandwidth * diag[0];
    c->kd[1] = 2.0 * o->damping * o->bandwidth * diag[1];
    c->wn2 = wn2;
    c->zwn2 = 2.0 * o->damping * o->bandwidth;
    c->replan = o->replan_deg * DEG;
    c->settle_time = o->settle_time;
    c->abort2 = py_pow(2.0 * sin(0.5 * (o->abort_deg * DEG)), 2.0);   /* on |2 eps|^2 */
    c->rest_rate = o->rest_rate;
    c->phase = TWO_AXIS_DAMP;
    return 0;
}

void two_axis_reset(TwoAxis *c, double t, const double q_BT[4], const double w_BT_B[3])
{
    c->plans = 0;
    c->n_plan = 0;
    if (py_hypot(w_BT_B[0], w_BT_B[1]) < c->rest_rate)
        make_plan(c, t, q_BT);
    else
        c->phase = TWO_AXIS_DAMP;
}

/* (angle, rate) of the current slew profile at time tau after its start */
static void profile(const TwoAxis *c, double tau, double *th, double *w)
{
    double a = c->a, d;
    if (tau <= 0.0) {
        *th = 0.0, *w = 0.0;
    } else if (tau < c->T1) {
        *th = 0.5 * a * tau * tau, *w = a * tau;
    } else if (tau < c->T2) {
        *th = c->wc * (tau - 0.5 * c->T1), *w = c->wc;
    } else if (tau < c->Tf) {
        d = c->Tf - tau;
        *th = c->thf - 0.5 * a * d * d, *w = a * d;
    } else {
        *th = c->thf, *w = 0.0;
    }
}

static void damp(const TwoAxis *c, const double w_BT_B[3], double T_xy[2])
{
    T_xy[0] = clip(-c->kd[0] * w_BT_B[0], c->torque_max[0]);
    T_xy[1] = clip(-c->kd[1] * w_BT_B[1], c->torque_max[1]);
}

/* Feedforward of the profile's mean acceleration over [tau, tau + h) plus a PD on the x, y
   error of the body w.r.t. the reference attitude R(tau) = R_axis(theta) Q0. */
static void track(TwoAxis *c, double tau, const double q_BT[4], const double w_BT_B[3], double T_xy[2])
{
    double h = c->h, th, w, w1, unused;
    profile(c, tau, &th, &w);
    profile(c, tau + h, &unused, &w1);
    double ff = (w1 - w) / h;
    double s = sin(0.5 * th), co = cos(0.5 * th);
    double p1 = c->q0[0], p2 = c->q0[1], p3 = c->q0[2], p4 = c->q0[3], r1, r2, r3, r4;
    /* q_RT = e (x) q0 with e = (s, 0, 0, c) or (0, s, 0, c): Shuster's product, sparse */
    if (c->axis == 0) {
        r1 = co * p1 + p4 * s, r2 = co * p2 + s * p3, r3 = co * p3 - s * p2, r4 = co * p4 - s * p1;
    } else {
        r1 = co * p1 - s * p3, r2 = co * p2 + p4 * s, r3 = co * p3 + s * p1, r4 = co * p4 - s * p2;
    }
    /* q_BR = q_BT (x) conj(q_RT): error rotation of the body w.r.t. the reference */
    double q1 = q_BT[0], q2 = q_BT[1], q3 = q_BT[2], q4 = q_BT[3];
    double e1 = -q4 * r1 + r4 * q1 + (q2 * r3 - q3 * r2);
    double e2 = -q4 * r2 + r4 * q2 + (q3 * r1 - q1 * r3);
    double e3 = -q4 * r3 + r4 * q3 + (q1 * r2 - q2 * r1);
    double e4 = q4 * r4 + (q1 * r1 + q2 * r2 + q3 * r3);
    double sg = e4 >= 0.0 ? 2.0 : -2.0;
    double d1 = sg * e1, d2 = sg * e2, d3 = sg * e3;
    if (d1 * d1 + d2 * d2 + d3 * d3 > c->abort2) {
        c->phase = TWO_AXIS_DAMP;
        damp(c, w_BT_B, T_xy);
        return;
    }
    /* w_BR = w_BT - C_BR w e_axis, C_BR ~ 1 - [d x] */
    double wn2 = c->wn2, zw = c->zwn2, ex, ey, tx, ty;
    if (c->axis == 0) {
        ex = w_BT_B[0] - w;
        ey = w_BT_B[1] + d3 * w;
        tx = c->J[0] * (ff - wn2 * d1 - zw * ex);
        ty = c->J[1] * (-wn2 * d2 - zw * ey);
    } else {
        ex = w_BT_B[0] - d3 * w;
        ey = w_BT_B[1] - w;
        tx = c->J[0] * (-wn2 * d1 - zw * ex);
        ty = c->J[1] * (ff - wn2 * d2 - zw * ey);
    }
    T_xy[0] = clip(tx, c->torque_max[0]);
    T_xy[1] = clip(ty, c->torque_max[1]);
}

/* FINE: the fine PD; once settled and at rest, an error above replan starts a correction */
static void fine(TwoAxis *c, double t, const double q_BT[4], const double w_BT_B[3], double T_xy[2])
{
    const double *w = w_BT_B;
    if (t - c->t_fine >= c->settle_time
        && w[0] * w[0] + w[1] * w[1] + w[2] * w[2] < c->rest_rate * c->rest_rate
        && rot_rotation_angle(q_BT) > c->replan) {
        make_plan(c, t, q_BT);
        if (c->phase == TWO_AXIS_SLEW) {
            track(c, 0.0, q_BT, w_BT_B, T_xy);
            return;
        }
    }
    two_axis_fine_pointing_xy(q_BT, w_BT_B, c->kp, c->kd, c->torque_max, T_xy);
}

void two_axis_command(TwoAxis *c, double t, const double q_BT[4], const double w_BT_B[3],
                      double T_xy[2])
{
    if (c->phase == TWO_AXIS_SLEW) {
        double tau = t - c->t0;
        if (tau >= c->Tf - 0.5 * c->h) {
            if (c->k + 1 < c->n_plan) {
                enter_slew(c, c->k + 1);
                tau = t - c->t0;
            } else {
                enter_fine(c, t);
                fine(c, t, q_BT, w_BT_B, T_xy);
                return;
            }
        }
        track(c, tau, q_BT, w_BT_B, T_xy);
        return;
    }
    if (c->phase == TWO_AXIS_FINE) {
        fine(c, t, q_BT, w_BT_B, T_xy);
        return;
    }
    /* DAMP: null the x-y rate, then plan from wherever the body is */
    if (py_hypot(w_BT_B[0], w_BT_B[1]) < c->rest_rate) {
        make_plan(c, t, q_BT);
        two_axis_command(c, t, q_BT, w_BT_B, T_xy);
        return;
    }
    damp(c, w_BT_B, T_xy);
}
