/* fsw.c: the ADCS flight software's model core: onboard reference models, attitude
   determination, operating modes and control, run as a discrete cycle every fsw_period.

   Per cycle at t_k = t0 + k fsw_period (integer k; the commands are held between cycles):
    1. orbit: the latest GNSS fix (r, v), propagated on board with RK4 on orbit_gravity_accel
       from the cycle it arrived (between fixes and through an outage); frames C_OI, C_LI and
       the orbit-frame rate w_OI_I = (r x v) / |r|^2;
    2. references: sun direction and field (IGRF at igrf_degree or the tilted dipole) in I at
       epoch_utc + t_k, evaluated every ref_model_period; the field is linearly extrapolated
       from the last two evaluations in between (error ~ (2 n T)^2 |B|, 5e-6 |B| at T = 1 s);
    3. measurements: sun vector and eclipse from the six currents (sun_sensing.c), field from
       the magnetometer; single-frame attitude C_BI by TRIAD or QUEST (attitude.c) when the sun
       is valid;
       sensor FDIR (fdir.c) while the MEKF runs, the faulty sensors left out (one vector into
       the MEKF, or without the gyro the orbit-frame rate); wheel FDIR on the tachometers, a
       failed wheel isolated as a telecommanded one;
    4. modes (modes.c) from rates, filter state, faults and telecommands;
    5. the MEKF (mekf.c), started in the background once the rates are low in ACQUISITION (or
       on entry to a wheel mode), propagated every cycle with the previous cycle's gyro
       reading and updated with the star-tracker quaternion when valid, else the single-frame
       quaternion when the sun is valid (no update in eclipse);
    6. control of the mode (control.c): STANDBY none; ACQUISITION the detumbling law
       acq_law (1: bang-bang B-dot on the low-passed field rate; 2, 3: gyro laws; 0: the
       paper's magnetic PD on the TRIAD attitude w.r.t. the target frame with the
       finite-difference rate, eqs. 26-30, rate_fd.c, in sunlight, B-dot, eqs. 31-32,
       otherwise), and once the MEKF runs
       (acq_point_mekf) the safe-mode pointing PD on its attitude and the gyro, in sunlight
       and eclipse, with the residual dipole estimated and cancelled; NOMINAL wheel PID
       (eq. 25) with momentum dumping; TWO_AXIS the wheels on x and y with magnetic help on z,
       or, without magnetorquers, the slew planner (two_axis.c).

   Frames: I inertial (GCRF ~ J2000), O the orbit frame of Carrara et al. (x zenith, z orbit
   normal), L the LVLH of Dumitriu and Secara (z nadir, y anti-normal), T the target frame (O or
   L), B body. Every check and message is the reference's (fmus/adcs_fsw/README.md, "Errors"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frames.h"
#include "geomagnetic.h"
#include "model.h"
#include "orbit.h"
#include "pyfloat.h"
#include "rotation.h"
#include "shadow.h"
#include "sun.h"
#include "timescales.h"
#include "two_axis.h"

#define SECONDS_PER_DAY 86400.0
/* a GNSS position closer to the centre than this is not a fix (sensor start-up zeros) */
#define MIN_FIX_RADIUS (0.5 * R_EARTH)
#define MAX_FIX_RADIUS 1e9      /* m, beyond the Moon's orbit */
#define MAX_FIX_SPEED 2e4       /* m/s, above the escape speed at the Earth's surface (11.2 km/s) */
/* cycles one doStep may run (10 to 30 s of computing): beyond, the host asked for an absurd
   step (h = 1e300) and gets an error instead of a hang */
#define MAX_CYCLES_PER_STEP 100000
/* residual-dipole estimator: 60 s blocks, those with a rate above 0.01 rad/s (~9 times the
   orbit rate) dropped, an estimate once 10 blocks are in, old blocks forgotten with a time
   constant of 100 blocks (about one orbit) */
#define MRES_BLOCK_S 60.0
#define MRES_RATE_MAX 0.01
#define MRES_MIN_BLOCKS 10
#define MRES_FORGET 0.99
#define H_TRACK_S 100.0   /* s: the angular momentum follows the healthy gyro this slowly */
#define GATE_RESTART_S 10.0   /* s of every vector update gated before the attitude restarts: well
                                 beyond the gate's own vote on the gyro (1 s, fdir.c) */
/* rad/s: the MPC plans once every rate relative to the target is below this (back to the PD
   above twice it, which damps faster): its RK4 steps of FSW_MPC_DT then turn the body by at
   most 0.3 rad */
#define MPC_RATE_MAX 0.005
#define FD_MAX_INTERVAL 60.0    /* s, the longest wait of the finite-difference rate */
/* deep sunlight for the sun sensors' zero test: 100 km outside the cylindrical shadow (the
   penumbra reaches ~35 km beyond it at CONASAT's height) */
#define SUNLIT_MARGIN 100e3
/* eclipse look-ahead of the NOMINAL entry: RK4 steps of 10 s (the entry time to 10 s; the
   orbit to well under a metre over an hour), repeated every 60 s over the margin + 60 s */
#define ECLIPSE_STEP 10.0
#define ECLIPSE_REFRESH 60.0
/* the periodic LQR's plan: the field predicted on a 20 s grid over three orbits (the Riccati
   solution forgets its end value within one), its first orbit kept; planned again when it
   runs out */
#define LQR_STEP 20.0
#define LQR_ORBITS 3.0
#define LQR_RETRY 600.0

static const double ZERO3[3] = {0.0, 0.0, 0.0};
static const double E_X[3] = {1.0, 0.0, 0.0}, E_Y[3] = {0.0, 1.0, 0.0};

static void copy(double *to, const double *from, int n)
{
    for (int i = 0; i < n; i++) to[i] = from[i];
}

static double max_abs3(const double v[3])
{
    double m = fabs(v[0]);
    if (fabs(v[1]) > m) m = fabs(v[1]);
    if (fabs(v[2]) > m) m = fabs(v[2]);
    return m;
}

static int is_01(double x) { return x == 0.0 || x == 1.0; }

/* ------------------------------------------------------------------ inputs */

static int check_inputs(const ModelData *d, Report *r)
{
    const double q = d->v[V_mode_request];
    if (!(-1.0 <= q && q <= 3.0))
        return input_error(r, d, V_mode_request, "-1 (automatic) or a mode 0 .. 3");
    return 0;
}

/* ------------------------------------------------------------------ orbit and references */

/* Restart the onboard orbit from a new GNSS fix (always taken as valid at initialisation):
   1 taken, 0 none, -1 an error reported */
static int take_fix(ModelData *d, double tc, int at_init, Report *r)
{
    ModelState *s = &d->m;
    const double *rf = d->v + V_gnss_r_I, *vf = d->v + V_gnss_v_I;
    if (!at_init && d->v[V_gnss_valid] == 0.0) return 0;
    if (s->has_fix) {
        int same = 1;
        for (int i = 0; i < 3; i++) same = same && rf[i] == s->fix[i] && vf[i] == s->fix[3 + i];
        if (same) return 0;
    }
    const double rn = rot_norm(rf);
    if (rn < MIN_FIX_RADIUS) return 0;
    /* a fix far outside any Earth orbit would overflow the onboard orbit and frames */
    if (rn > MAX_FIX_RADIUS) {
        input_error(r, d, V_gnss_r_I, "a position within %g m of the Earth's centre", MAX_FIX_RADIUS);
        return -1;
    }
    const double vn = rot_norm(vf);
    if (vn > MAX_FIX_SPEED) {
        input_error(r, d, V_gnss_v_I, "a velocity below %g m/s", MAX_FIX_SPEED);
        return -1;
    }
    double h[3];
    rot_cross(rf, vf, h);
    if (rot_norm(h) <= 1e-9 * rn * vn) {
        input_error(r, d, V_gnss_v_I, "a velocity not parallel to gnss_r_I (the orbit frame needs the orbit "
                    "normal r x v)");
        return -1;
    }
    copy(s->fix, rf, 3);
    copy(s->fix + 3, vf, 3);
    s->has_fix = 1;
    copy(s->r, rf, 3);
    copy(s->v, vf, 3);
    s->t_orbit = tc;
    return 1;
}

/* RK4 on r'' = orbit_gravity_accel(r, j2_on) over dt_total (s), in steps of at most P;
   returns the number of steps (0: r, v unchanged) */
int64_t fsw_propagate_orbit(double r[3], double v[3], double dt_total, double P, int j2_on)
{
    const double nd = ceil(dt_total / P - 1e-9);
    if (nd <= 0.0) return 0;
    const int64_t n = (int64_t)nd;
    const double dt = dt_total / nd;
    for (int64_t i = 0; i < n; i++) orbit_rk4_step(r, v, dt, j2_on, r, v);
    return n;
}

/* B_I of cycle k at the Julian date jd: the models every n_ref cycles (and the sun with
   them), the linear extrapolation of the last two evaluations in between */
static int field_I(ModelData *d, int64_t k, double jd, double B[3], Report *r)
{
    ModelState *s = &d->m;
    const int n = s->n_refs;
    if (n == 0 || k - s->ref_k[n - 1] >= s->n_ref || k < s->ref_k[n - 1]) {
        if (geo_field_I(&s->field, s->r, jd, B)) {   /* the run has left the model's years */
            char t[NUM_TEXT];
            return model_error(r, "onboard geomagnetic field at epoch_utc + %s s: date %.3f outside the "
                               "IGRF-14 range %.0f .. %.0f", fmt_repr(t, (double)k * s->P),
                               ts_decimal_year(jd), GEO_YEAR_MIN, GEO_YEAR_MAX);
        }
        double r_sun[3];   /* from the spacecraft: the parallax (up to 4.7e-5 rad) is above the filter's sigma */
        sun_position_I(jd, r_sun);
        rot_sub(r_sun, s->r, r_sun);
        rot_unit(r_sun, s->sun_I);
        if (n == 2) {            /* the older goes */
            s->ref_k[0] = s->ref_k[1];
            copy(s->ref_B[0], s->ref_B[1], 3);
        }
        const int i = n == 2 ? 1 : n;
        s->ref_k[i] = k;
        copy(s->ref_B[i], B, 3);
        s->n_refs = i + 1;
        return 0;
    }
    const double *bb = s->ref_B[n - 1], *ba = s->ref_B[0];
    if (n == 1) {
        copy(B, bb, 3);
        return 0;
    }
    const double f = (double)(k - s->ref_k[1]) / (double)(s->ref_k[1] - s->ref_k[0]);
    for (int i = 0; i < 3; i++) B[i] = bb[i] + f * (bb[i] - ba[i]);
    return 0;
}

/* The first instant in [tc, tc + horizon] (to ECLIPSE_STEP) at which the onboard orbit, from
   its state at tc, is in the Earth's shadow (visible fraction of the sun's disc below 1/2, the
   plant's conical shadow model) with the sun fixed at its position at tc (it moves 0.04 deg an
   hour), or INFINITY */
static double predict_eclipse(const ModelState *s, double tc, double horizon)
{
    double r[3], v[3], sun[3];
    copy(r, s->r, 3);
    copy(v, s->v, 3);
    sun_position_I(s->jd0 + tc / SECONDS_PER_DAY, sun);
    const int64_t n = (int64_t)ceil(horizon / ECLIPSE_STEP);
    for (int64_t j = 0; j <= n; j++) {
        if (shadow_illumination(r, sun) < 0.5) return tc + (double)j * ECLIPSE_STEP;
        orbit_rk4_step(r, v, ECLIPSE_STEP, s->onboard_j2, r, v);
    }
    return INFINITY;
}

/* An eclipse under way or predicted within acq_eclipse_margin of tc. A prediction made at
   t_p covers [t_p, t_p + margin + ECLIPSE_REFRESH], so it answers for every tc before
   t_p + ECLIPSE_REFRESH; once the predicted eclipse has begun, every cycle predicts again (one
   shadow evaluation while in the shadow), so that its end is seen on the cycle it comes */
static int eclipse_near(ModelState *s, double tc)
{
    if (tc >= s->ecl_refresh || tc >= s->ecl_next) {
        s->ecl_next = predict_eclipse(s, tc, s->ecl_margin + ECLIPSE_REFRESH);
        s->ecl_refresh = tc + ECLIPSE_REFRESH;
    }
    return s->ecl_next - tc < s->ecl_margin;
}

/* The periodic LQR's gains from tc on (lqr.c): the onboard orbit propagated from its state at
   tc, and along it the onboard field model, the target frame's rate and the gravity-gradient
   direction, in target-frame axes. A plan that cannot be made (an orbit that is not
   elliptic, a prediction beyond the field model's years, a diverging Riccati solution) is an
   event, not an error: the PD points until the next try, LQR_RETRY later. 1 only when out of
   memory. */
static int plan_lqr(ModelData *d, double tc, Report *r)
{
    ModelState *s = &d->m;
    char t_text[NUM_TEXT];
    const char *why = NULL;
    s->lqr.n = 0;
    s->lqr_retry = tc + LQR_RETRY;
    const double a = 1.0 / (2.0 / rot_norm(s->r) - rot_dot(s->v, s->v) / MU_EARTH);
    if (!(a > 0.0) || !(a < 1e9)) {
        model_event(r, "periodic LQR at t = %s s: the onboard orbit is not elliptic; the PD points",
                    fmt_repr(t_text, tc));
        return 0;
    }
    const double T = orbit_period(a, MU_EARTH);
    const int n_steps = (int)ceil(LQR_ORBITS * T / LQR_STEP), n_keep = (int)ceil(T / LQR_STEP) + 1;
    const int n_store = n_keep < FSW_LQR_MAX_POINTS ? n_keep : FSW_LQR_MAX_POINTS;
    double (*b)[3] = malloc(3 * (size_t)(n_steps + 1) * sizeof *b);
    if (!b) return model_error(r, "periodic LQR at t = %s s: out of memory", fmt_repr(t_text, tc));
    double (*w)[3] = b + n_steps + 1, (*u)[3] = w + n_steps + 1, rj[3], vj[3];
    copy(rj, s->r, 3);
    copy(vj, s->v, 3);
    for (int j = 0; j <= n_steps && !why; j++) {
        double B_I[3], c[9], w_I[3], f;
        const double t = tc + (double)j * LQR_STEP, rn = rot_norm(rj);
        if (geo_field_I(&s->field, rj, s->jd0 + t / SECONDS_PER_DAY, B_I)) {
            why = "its prediction leaves the onboard field model's years";
            break;
        }
        if (s->target == 0) frames_orbit_frame(rj, vj, c);
        else frames_lvlh_frame(rj, vj, c);
        rot_mv(c, B_I, b[j]);
        rot_cross(rj, vj, w_I);
        rot_scale(1.0 / (rn * rn), w_I, w_I);
        rot_mv(c, w_I, w[j]);
        f = sqrt(3.0 * MU_EARTH / (rn * rn * rn)) / rn;
        rot_scale(f, rj, w_I);
        rot_mv(c, w_I, u[j]);
        orbit_rk4_step(rj, vj, LQR_STEP, s->onboard_j2, rj, vj);
    }
    if (!why && fsw_lqr_plan(&s->lqr, tc, LQR_STEP, n_steps, n_store, (const double (*)[3])b,
                             (const double (*)[3])w, (const double (*)[3])u, s->J, s->J_inv, s->lqr_wn,
                             s->lqr_zeta))
        why = "its Riccati equation diverged";
    free(b);
    if (why) model_event(r, "periodic LQR at t = %s s: %s; the PD points for %g s", fmt_repr(t_text, tc), why,
                         LQR_RETRY);
    return 0;
}

/* ------------------------------------------------------------------ wheels */

/* the wheel configuration of the failure flags `failed` (a bit per wheel): three-axis when
   the usable axes span 3-D, x-y when they reach body x and y (and J_B is diagonal), else
   none; the allocator set to the usable wheels */
static void wheel_config(ModelState *s, int failed)
{
    if (failed == s->wheels_failed) return;
    s->wheels_failed = failed;
    const int active = ~failed & ((1 << s->n_w) - 1);
    fsw_alloc_configure(&s->alloc, active);
    if (s->alloc.rank == 3) {
        s->wheels = FSW_WHEELS_3AXIS;
        return;
    }
    int xy = s->xy_ok && active != 0;
    const double *e[2] = {E_X, E_Y};
    for (int j = 0; j < 2 && xy; j++) {
        /* the body torque delivered for a request along e */
        double tau[FSW_MAX_WHEELS], t[3];
        for (int k = 0; k < s->n_w; k++) tau[k] = rot_dot(s->alloc.rows[k], e[j]);
        fsw_alloc_body_torque(&s->alloc, tau, t);
        xy = rot_dot(t, e[j]) > 1.0 - 1e-9;
    }
    s->wheels = xy ? FSW_WHEELS_XY : FSW_WHEELS_NONE;
}

/* the wheel test of this cycle (fdir.c), each declared failure logged with its cause */
static void wheel_fdir(ModelData *d, double tc, const double w_B[3], Report *r)
{
    ModelState *s = &d->m;
    const double *omega = d->v + V_tach_w_wheel;
    double h[FSW_MAX_WHEELS];
    for (int k = 0; k < s->n_w; k++) h[k] = s->wheel_J[k] * (omega[k] + rot_dot(s->axes[k], w_B));
    const int declared = fsw_wheel_fdir_update(&s->wheel_fdir, s->n_w, h, omega, d->v + V_tau_w_cmd, s->h_max, s->P);
    for (int k = 0; k < s->n_w; k++)
        if (declared & (1 << k)) {
            char t_text[NUM_TEXT];
            model_event(r, "t = %s s: wheel %d failed (%s: delivered %.3f of its commanded impulse over the "
                        "last window)", fmt_repr(t_text, tc), k + 1,
                        fsw_wheel_health_name(s->wheel_fdir.health[k]), s->wheel_fdir.rho[k]);
        }
}

static int sensor_ok(const ModelState *s, int i)
{
    return s->sensor_fdir.s[i].health == FSW_SENSOR_OK;
}

/* sunlight from the onboard orbit and sun: outside the Earth's cylindrical shadow widened by
   `margin` (m) */
static int model_sunlit(const ModelState *s, double margin)
{
    double x[3];
    rot_cross(s->r, s->sun_I, x);
    return rot_dot(s->r, s->sun_I) > 0.0 || rot_norm(x) > R_EARTH + margin;
}

/* the gate's counts from zero: a new or restarted estimate */
static void restart_gate(ModelState *s)
{
    s->n_gated = 0;
    for (int i = 0; i < 3; i++) s->n_blame[i] = 0;
}

/* The MEKF's attitude restarted from the single-frame attitude q_meas with the initial
   uncertainty mekf_P0_q, its correlations cleared: the estimate has been carried by what can no
   longer be trusted (a faulty gyro before its declaration, or updates the gate left out) */
static void restart_attitude(ModelState *s, const double q_meas[4])
{
    fsw_mekf_restart_attitude(&s->mekf, q_meas, s->mekf_P0_q);
    restart_gate(s);
}

/* the angle between the measured direction v_B and the reference v_I seen through q (rad) */
static double residual_angle(const double q[4], const double v_I[3], const double v_B[3])
{
    double p[3], a[3], b[3], c[3];
    rot_rotate(q, v_I, p);
    rot_unit(p, a);
    rot_unit(v_B, b);
    rot_cross(a, b, c);
    return atan2(rot_norm(c), rot_dot(a, b));
}

/* the sensor tests of this cycle (fdir.c); each declaration logged with its cause. A gyro left
   out restarts the filter's bias state with its initial uncertainty (it will be the error of
   the substitute rate) and its attitude from the single-frame one: over the seconds before the
   declaration the faulty gyro turned the estimate, and the bias state would take that turn
   as its own (1e4-1e5 deg/h in the gyro bias-jump campaign) */
static void sensor_fdir(ModelData *d, double tc, const double B_I[3], const double *q_meas, const double s_B[3],
                        int css_lit, Report *r)
{
    ModelState *s = &d->m;
    const double *tau1 = d->v + V_tau_w_cmd;
    double dt_B[3] = {0.0, 0.0, 0.0}, d2[3], w_prev[3];
    for (int k = 0; k < s->n_w; k++)
        for (int i = 0; i < 3; i++) dt_B[i] -= s->axes[k][i] * (tau1[k] - s->tau_prev2[k]) * s->P;
    rot_mv(s->J_inv, dt_B, d2);   /* the torque step's share of the gyro's second difference */
    for (int i = 0; i < 3; i++) w_prev[i] = s->gyro_prev[i] - s->mekf.b[i];
    /* the drift test's residuals: in NOMINAL's steady pointing (a slew's timing errors between
       the vectors and the estimate reach degrees), while both vectors are measured, the filter
       has converged and they are what updates it (a valid star tracker's attitude is better) */
    const int residuals = q_meas && s->logic.mode == FSW_NOMINAL && d->v[V_st_valid] == 0.0
                          && fsw_mekf_converged(&s->mekf, s->conv_deg);
    const FswSensorInputs in = {d->v + V_gyro_w_B, d->v + V_mag_B_B, d->v + V_css_I, d2, q_meas,
                                s->has_gyro_prev ? w_prev : NULL,
                                residuals ? residual_angle(s->mekf.q, s->sun_I, s_B) : -1.0,
                                residuals ? residual_angle(s->mekf.q, B_I, d->v + V_mag_B_B) : -1.0,
                                s->n_blame, rot_norm(B_I), s->P, model_sunlit(s, SUNLIT_MARGIN), css_lit,
                                fsw_css_is_cube(s->css_normals)};
    const int declared = fsw_sensor_fdir_update(&s->sensor_fdir, &in);
    for (int i = 0; i < FSW_N_SENSORS; i++)
        if (declared & (1 << i)) {
            char t_text[NUM_TEXT];
            model_event(r, "t = %s s: %s faulty (%s), left out of attitude determination", fmt_repr(t_text, tc),
                        fsw_sensor_name(i), fsw_sensor_health_name(s->sensor_fdir.s[i].health));
        }
    if (declared & (1 << FSW_GYRO)) {
        fsw_mekf_restart_bias(&s->mekf, s->gyroless_P0_b);
        if (q_meas) restart_attitude(s, q_meas);
        /* the wheel PID slowed to the estimated rate's pace: kp = J wn^2, kd = 2 zeta J wn,
           ki = kp wn / 10 (J the mean principal inertia, zeta 0.85) */
        const double J = (s->J[0] + s->J[4] + s->J[8]) / 3.0, wn = s->gyroless_wn, i_torque = s->pid.i_max * s->pid.ki;
        s->pid.kp = J * wn * wn;
        s->pid.kd = 2.0 * 0.85 * J * wn;
        s->pid.ki = 0.1 * s->pid.kp * wn;
        s->pid.i_max = s->pid.ki > 0.0 ? i_torque / s->pid.ki : 0.0;
        for (int i = 0; i < 3; i++) s->pid.integral[i] = 0.0;
    }
}

/* ------------------------------------------------------------------ control */

/* the body's rate relative to the target frame, w_BT = w - C(q_BI) w_TI_I (T turns with the
   orbit frame, at w_OI_I) */
static void rate_wrt_target(const double q_BI[4], const double w[3], const double w_OI_I[3], double w_BT[3])
{
    double rq[3];
    rot_rotate(q_BI, w_OI_I, rq);
    for (int i = 0; i < 3; i++) w_BT[i] = w[i] - rq[i];
}

/* magnetic PD (eq. 30) on the error theta of the MEKF's q_BT with the gyro rate w_BT relative
   to the target frame */
static void mekf_mag_pd(const ModelState *s, const double theta[3], const double q_BT[4], const double w_BT[3],
                        const double B_B[3], double kp, double kd, const double bias[3], double m[3], double m_pd[3])
{
    fsw_mag_pd_dipole(theta, rot_rotation_angle(q_BT), w_BT, B_B, kp, kd, s->deadzone, s->projection, s->m_max,
                      s->clip_axes, bias, m, m_pd);
}

/* m = law + bias, clipped as the magnetic laws clip (per axis or the whole vector) */
static void add_clipped(const ModelState *s, const double law[3], const double bias[3], double m[3])
{
    const double v[3] = {law[0] + bias[0], law[1] + bias[1], law[2] + bias[2]};
    if (s->clip_axes) fsw_clip_axes(v, s->m_max, m);
    else fsw_clip_vector(v, s->m_max, 3, m);
}

/* the periodic LQR on the MEKF's error theta and the gyro rate w_BT relative to the target
   frame, plus the constant dipole `bias`, clipped; m_lqr the LQR's dipole before them */
static void mekf_lqr(const ModelState *s, double tc, const double theta[3], const double w_BT[3],
                     const double B_B[3], const double bias[3], double m[3], double m_lqr[3])
{
    fsw_lqr_dipole(&s->lqr, tc, theta, w_BT, B_B, m_lqr);
    add_clipped(s, m_lqr, bias, m);
}

/* the large-angle MPC on the MEKF's q_BT and the gyro rate w_BT relative to the target frame,
   planned again every segment inside the box the constant dipole `bias` leaves, plus `bias`,
   clipped; m_mpc the plan's dipole */
static void mekf_mpc(ModelState *s, double tc, const double q_BT[4], const double w_BT[3], const double bias[3],
                     double m[3], double m_mpc[3])
{
    double lim[3];
    for (int i = 0; i < 3; i++) lim[i] = fmax(0.0, s->m_max[i] - fabs(bias[i]));
    if (!s->mpc.valid || tc >= s->mpc.t_plan + FSW_MPC_SEGMENT_S - 0.5 * s->P)
        fsw_mpc_plan(&s->mpc, &s->lqr, s->J, s->J_inv, lim, tc, q_BT, w_BT);
    fsw_mpc_dipole(&s->mpc, lim, tc, m_mpc);
    add_clipped(s, m_mpc, bias, m);
}

/* TWO_AXIS: the wheel torques and the dipole (B_B NULL: no usable magnetorquer).

   With magnetorquers: PD on x and y (wheels, the NOMINAL gains), PD on z made by the coils,
   and the x-y wheel momentum dumped through the coils along the one direction normal to B and
   z (two_axis_magnetic_assist_dipole); the wheels cancel the dipole's x-y torque, so that
   torque goes into their momentum, not into the attitude. Steady pointing with stored
   momentum needs exactly this: a momentum component along the orbit normal (the failed
   wheel's, say) is inertially fixed and compatible with it, while the x-y wheels carry the
   rest as it turns in the body at the orbit rate. Without magnetorquers: the slew planner
   (Goliat). */
static void two_axis(ModelState *s, double tc, const double q_BT[4], const double w_BT[3], const double *B_B,
                     const double h_k[], double tau[FSW_MAX_WHEELS], double m[3])
{
    double txy[2];
    m[0] = m[1] = m[2] = 0.0;
    if (s->mtq) {
        two_axis_fine_pointing_xy(q_BT, w_BT, s->xy_kp, s->xy_kd, s->xy_tmax, txy);
        if (B_B) {
            const double u_z = two_axis_fine_pointing_z(q_BT, w_BT, s->kp_z, s->kd_z);
            double dxy[2] = {0.0, 0.0}, leak[3];
            if (s->dump_on) {
                double hx = 0.0, hy = 0.0;
                for (int k = 0; k < s->n_w; k++)
                    if (s->alloc.active & (1 << k)) {
                        hx += s->axes[k][0] * h_k[k];
                        hy += s->axes[k][1] * h_k[k];
                    }
                dxy[0] = -s->dump_gain * hx;
                dxy[1] = -s->dump_gain * hy;
            }
            two_axis_magnetic_assist_dipole(u_z, dxy, B_B, s->m_max, m);
            rot_cross(m, B_B, leak);
            txy[0] = txy[0] - leak[0];
            txy[1] = txy[1] - leak[1];
        }
    } else {
        if (s->two_axis_fresh) {
            two_axis_reset(&s->planner, tc, q_BT, w_BT);
            s->two_axis_fresh = 0;
        }
        two_axis_command(&s->planner, tc, q_BT, w_BT, txy);
    }
    const double u[3] = {txy[0], txy[1], 0.0};
    fsw_alloc_allocate(&s->alloc, u, tau);
}

/* ------------------------------------------------------------------ the MEKF's vector updates */

static void diagonal(double x, double m[9])
{
    for (int i = 0; i < 9; i++) m[i] = 0.0;
    m[0] = m[4] = m[8] = x;
}

/* The spec tuning's covariance of the sun vector's error from the currents the filter expects at
   its predicted sun C(q-) s_I, not the measured ones css (those only where the expected ones give
   no vector): a weight made of the sample's own noise correlates with its error, and the estimate
   averaged that into a bias of order sigma_tau^2 on the axis normal to the sun in the sensors'
   plane (its error's mean square 1.2-1.4 times the filter's variance over conasat-nominal) */
static void expected_sun_covariance(const ModelState *s, const double css[6], double S[9])
{
    double s_pred[3], c_pred[6];
    rot_rotate(s->mekf.q, s->sun_I, s_pred);
    fsw_css_expected(s_pred, s->css_normals, c_pred);
    if (!fsw_sun_covariance(c_pred, s->css_normals, s->css_min, s->spec_css, S))
        fsw_sun_covariance(css, s->css_normals, s->css_min, s->spec_css, S);
}

/* The MEKF's vector update of the sun direction s_B (unit, body axes) with the covariance R of its
   error normal to it (mekf.c, fsw_mekf_update_vector). Along s_B the residual is of second order
   and H has no column: R gets the mean of its normal variances there, so that it stays regular. */
static int sun_update(ModelState *s, const double s_B[3], const double S[9])
{
    double R[9];
    const double along = 0.5 * (S[0] + S[4] + S[8]);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) R[3 * i + j] = S[3 * i + j] + along * s_B[i] * s_B[j];
    return fsw_mekf_update_vector(&s->mekf, s->sun_I, s_B, R, NULL, NULL, s->gate);
}

/* The MEKF's vector update of the calibrated field direction, var (rad^2) per axis normal to it;
   with the consider terms, its error (I - b b^T) e / |B| from an error e of the field in body
   axes: e = p, the magnetometer-bias estimate's error, and e = C(q-) c, the field model's (mekf.c) */
static int field_update(ModelState *s, const double B_I[3], const double B_B[3], double var)
{
    double b_I[3], b_B[3], G[9], Gc[9], C[9], R[9];
    const double B = rot_norm(B_B);
    rot_unit(B_I, b_I);
    rot_unit(B_B, b_B);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) G[3 * i + j] = ((i == j ? 1.0 : 0.0) - b_B[i] * b_B[j]) / B;
    rot_dcm(s->mekf.q, C);
    rot_mm(G, C, Gc);
    diagonal(var, R);
    return fsw_mekf_update_vector(&s->mekf, b_I, b_B, R, s->mekf.consider ? G : NULL,
                                  s->mekf.field_consider ? Gc : NULL, s->gate);
}

/* The spacecraft's angular momentum H = J w + h (body axes, h the tachometers' wheel momentum),
   for the rate without the gyro, w = J^-1 (H - h). Euler's equation (Carrara et al., eq. 7)
   integrated over each cycle the MEKF runs:
       H' = tau - w x H,   tau = (m + m_res) x B + 3 mu / |r|^5 (r_B x J r_B)
   with the last cycle's dipole m, the residual dipole m_res estimated while the gyro is healthy,
   the measured field B, the gravity gradient on the onboard orbit r (r_B = C(q) r) and the
   filter's rate in w x H. While the gyro is healthy H is also pulled towards J (gyro - b) + h
   with the time constant H_TRACK_S: a faulty gyro moves it only by its share over the seconds
   before the FDIR declares it, and the body's motion in that time (a PID turning the wheels
   against a biased rate) is in h, not in H. Without the gyro the MEKF's bias state is the error
   of J^-1 (H - h): the unmodelled torques (aerodynamics, the residual dipole's error) integrated,
   far slower than the body's own motion. Starts from the gyro's rate, or the body turning with
   the orbit frame. Writes the rate to gyro when the gyro is left out. */
static void momentum_update(ModelState *s, const double *v, int gyro_ok, const double w_OI_I[3],
                            const double B_B[3], const double h_B[3], double gyro[3])
{
    double w[3], x[3], y[3], tau[3], r_B[3], Jr[3];
    if (gyro_ok) {
        rot_sub(gyro, s->mekf.b, w);
    } else {
        rot_sub(s->H_B, h_B, y);
        rot_mv(s->J_inv, y, x);
        rot_sub(x, s->mekf.b, w);
    }
    if (!s->H_on) {
        if (!gyro_ok) rot_rotate(s->mekf.q, w_OI_I, w);
        rot_mv(s->J, w, y);
        rot_add(y, h_B, s->H_B);
        s->H_on = 1;
    } else {
        for (int i = 0; i < 3; i++) x[i] = v[V_m_cmd_B + i] - s->m_comp[i] + (s->mres_on ? s->mres.estimate[i] : 0.0);
        rot_cross(x, B_B, tau);
        rot_rotate(s->mekf.q, s->r, r_B);
        const double r2 = rot_dot(r_B, r_B), g = 3.0 * MU_EARTH / (r2 * r2 * sqrt(r2));
        rot_mv(s->J, r_B, Jr);
        rot_cross(r_B, Jr, y);
        rot_cross(w, s->H_B, x);
        for (int i = 0; i < 3; i++) s->H_B[i] += s->P * (tau[i] + g * y[i] - x[i]);
        if (gyro_ok) {
            rot_mv(s->J, w, y);
            const double k = s->P / H_TRACK_S;
            for (int i = 0; i < 3; i++) s->H_B[i] += k * (y[i] + h_B[i] - s->H_B[i]);
        }
    }
    if (!gyro_ok) {
        rot_sub(s->H_B, h_B, y);
        rot_mv(s->J_inv, y, gyro);
    }
}

/* One cycle of the residual-dipole estimator with the dipole commanded m: it estimates what the
   calibration (m_comp) leaves over. 1 (an error reported) when its normal equations are singular. */
static int feed_mres(ModelState *s, double tc, const double w[3], const double m[3], const double B_B[3],
                     const double h_B[3], Report *r)
{
    double m_left[3];
    char t_text[NUM_TEXT];
    for (int i = 0; i < 3; i++) m_left[i] = m[i] - s->m_comp[i];
    if (fsw_mres_update(&s->mres, w, m_left, B_B, h_B))
        return model_error(r, "the residual-dipole estimator at t = %s s: its normal equations are singular "
                           "(the field summed to zero over every block)", fmt_repr(t_text, tc));
    return 0;
}

/* ------------------------------------------------------------------ one cycle */

static int cycle(ModelData *d, int64_t k, Report *r)
{
    ModelState *s = &d->m;
    double *v = d->v;
    const double tc = s->t0 + (double)k * s->P;
    const double *css = v + V_css_I;
    char t_text[NUM_TEXT];
    /* 1. onboard orbit */
    const int fix = take_fix(d, tc, 0, r);
    if (fix < 0) return 1;
    if (!fix && fsw_propagate_orbit(s->r, s->v, tc - s->t_orbit, s->P, s->onboard_j2) > 0) s->t_orbit = tc;
    /* 2. references */
    double B_I[3];
    if (field_I(d, k, s->jd0 + tc / SECONDS_PER_DAY, B_I, r)) return 1;
    /* 1, 3: frames, measurements, single-frame attitude */
    double c[9], q_OI[4], q_TI[4], w_OI_I[3], s_B[3], q_meas[4], C_BO[9], qc[4], tmp[4];
    frames_orbit_frame(s->r, s->v, c);
    rot_quat_from_dcm(c, q_OI);
    if (s->target == 0) {
        copy(q_TI, q_OI, 4);
    } else {
        frames_lvlh_frame(s->r, s->v, c);
        rot_quat_from_dcm(c, q_TI);
    }
    {   /* rate of O (and L) w.r.t. I: (r x v) / |r|^2 */
        const double x = s->r[0], y = s->r[1], z = s->r[2], vx = s->v[0], vy = s->v[1], vz = s->v[2];
        const double f = 1.0 / (x * x + y * y + z * z);
        w_OI_I[0] = f * (y * vz - z * vy);
        w_OI_I[1] = f * (z * vx - x * vz);
        w_OI_I[2] = f * (x * vy - y * vx);
    }
    double gyro[3];
    copy(gyro, v + V_gyro_w_B, 3);
    int sun_valid = fsw_sun_vector(css, s->css_normals, s->css_min, s_B);
    int ecl = fsw_eclipse(css, s->css_min);
    int mag_valid = rot_norm(v + V_mag_B_B) > s->mag_min;
    /* the field measurement, less the estimated bias (mag_cal.c: the sample enters first; none
       from a magnetometer the FDIR has left out) */
    double B_B[3];
    copy(B_B, v + V_mag_B_B, 3);
    const int consider = s->spec_tuning && s->mag_cal_on;   /* the MEKF's consider terms (mekf.c) */
    int cal_solved = 0;
    if (s->mag_cal_on && mag_valid && sensor_ok(s, FSW_MAG)) {
        cal_solved = 1;
        fsw_magcal_add(&s->magcal, B_B, rot_norm(B_I));
        if (fsw_magcal_solve(&s->magcal))
            return model_error(r, "the magnetometer-bias estimate at t = %s s: its normal matrix is singular",
                               fmt_repr(t_text, tc));
        for (int i = 0; i < 3; i++) B_B[i] = B_B[i] - s->magcal.b[i];
    }
    int meas = 0;
    if (sun_valid && mag_valid && sensor_ok(s, FSW_MAG) && sensor_ok(s, FSW_CSS)) {
        if (s->method == 0) {
            meas = s->sun_first ? fsw_triad(s_B, B_B, s->sun_I, B_I, c) : fsw_triad(B_B, s_B, B_I, s->sun_I, c);
        } else {
            const double b[6] = {s_B[0], s_B[1], s_B[2], B_B[0], B_B[1], B_B[2]};
            const double ref[6] = {s->sun_I[0], s->sun_I[1], s->sun_I[2], B_I[0], B_I[1], B_I[2]};
            meas = fsw_quest(2, b, ref, s->quest_w, tmp);
            if (meas) rot_dcm(tmp, c);
        }
        if (meas) rot_quat_from_dcm(c, q_meas);
    }
    /* sensor FDIR (fdir.c) while the MEKF runs: a faulty sensor is left out of determination */
    if (s->has_mekf) sensor_fdir(d, tc, B_I, meas ? q_meas : NULL, s_B, !ecl, r);
    const int gyro_ok = sensor_ok(s, FSW_GYRO), mag_ok = sensor_ok(s, FSW_MAG), css_ok = sensor_ok(s, FSW_CSS);
    if (!mag_ok || !css_ok) meas = 0;
    if (!mag_ok) mag_valid = 0;
    if (!css_ok) {   /* no sun vector; the eclipse from the onboard orbit and sun */
        sun_valid = 0;
        s_B[0] = s_B[1] = s_B[2] = 0.0;
        ecl = !model_sunlit(s, 0.0);
    }
    /* 5. the MEKF: propagated with the previous reading, updated when a measurement exists */
    int mekf_on = s->has_mekf;
    double innovation = 0.0;
    if (mekf_on) {
        /* with a sensor left out the paper's loose attitude noise would forget the attitude
           between single-vector updates (or, without the gyro, the rate) */
        if (!gyro_ok) fsw_mekf_set_noise(&s->mekf, s->gyroless_Q_q, s->gyroless_Q_b);
        else if (!mag_ok || !css_ok) fsw_mekf_set_noise(&s->mekf, s->one_vector_Q_q, s->mekf_Q_b);
        if (consider && cal_solved) fsw_mekf_consider(&s->mekf, s->magcal.P);
        if (s->has_gyro_prev) {
            /* the rate over the cycle: the mean of its two gyro samples (the trapezoid rule, exact
               for a rate changing linearly, as under a torque held over the cycle). The paper's
               held sample (eq. 10) errs by P/2 times the rate's change, 0.3 deg after a 1 rpm
               slew, which the bias estimate then took up and shed as 1/t. Without the gyro, its
               substitute of the last cycle, held. */
            double w_cycle[3];
            for (int i = 0; i < 3; i++) w_cycle[i] = gyro_ok ? 0.5 * (s->gyro_prev[i] + gyro[i]) : s->gyro_prev[i];
            fsw_mekf_propagate(&s->mekf, w_cycle, s->P);
        }
        double st[4];
        const double *q_upd = NULL;
        if (v[V_st_valid] != 0.0) {
            if (rot_qnorm(v + V_st_q_BI) == 0.0)
                return input_error(r, d, V_st_q_BI, "a non-zero quaternion while st_valid is true");
            /* the tracker holds its output between samples (st_period): a held sample taken
               again would pull the estimate back to where the body was */
            int held = s->st_new_only;
            for (int i = 0; i < 4; i++) held = held && v[V_st_q_BI + i] == s->st_prev[i];
            if (!held) {
                copy(s->st_prev, v + V_st_q_BI, 4);
                rot_qnormalize(v + V_st_q_BI, st);
                q_upd = st;
                if (s->spec_tuning) diagonal(s->mekf_R, s->mekf.R);
            }
        } else if (meas) {
            q_upd = q_meas;
        }
        if (q_upd) {
            rot_qconj(s->mekf.q, qc);
            rot_qmul(q_upd, qc, tmp);
            innovation = rot_rotation_angle(tmp);
        }
        int taken = -1, blamed = -1;   /* vector updates taken (-1: nothing measured); the gate's vote */
        if (q_upd == q_meas && s->spec_tuning) {
            /* the spec tuning: the two directions in turn, each with the covariance of its own
               error (the field's white part; the model's correlated error is the consider
               parameter c), not the attitude TRIAD or QUEST makes of them. Where a cell's current
               nears zero the sun's covariance vanishes in one direction; the TRIAD attitude's
               error there is of second order (the field's error composed with the filter's),
               which the filter then took as exact, and through its correlations it lost the
               attitude about the sun (NEES 23 over conasat-nominal with TRIAD's covariance as R) */
            double S_sun[9];
            expected_sun_covariance(s, css, S_sun);
            const int sun = sun_update(s, s_B, S_sun);
            const int field = field_update(s, B_I, B_B, s->spec_field_var / rot_dot(B_B, B_B));
            taken = sun + field;
            /* the gate's vote (fdir.c): with the gyro, one vector gated alone is its sensor's fault,
               both together the gyro's */
            blamed = !sun && !field ? FSW_GYRO : !field ? FSW_MAG : !sun ? FSW_CSS : -1;
        } else if (q_upd) {
            if (s->mekf.consider || s->mekf.field_consider) fsw_mekf_update_consider(&s->mekf, q_upd, NULL);
            else fsw_mekf_update(&s->mekf, q_upd);
            taken = 1;
        } else if (!mag_ok && sun_valid) {          /* the sun alone, var_sun per axis */
            double S[9];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) S[3 * i + j] = s->var_sun * ((i == j ? 1.0 : 0.0) - s_B[i] * s_B[j]);
            taken = sun_update(s, s_B, S);
        } else if ((!css_ok || !gyro_ok) && rot_norm(B_B) > s->mag_min) {   /* the field alone */
            taken = field_update(s, B_I, B_B, s->var_mag);
        }
        for (int i = 0; i < 3; i++) s->n_blame[i] = i == blamed ? s->n_blame[i] + 1 : 0;
        /* every update gated for GATE_RESTART_S: the estimate, not a sensor, is what is off (a
           sensor's fault leaves the other vector's update taken, and a gyro's is declared within
           seconds), so it restarts from the single-frame attitude */
        s->n_gated = taken == 0 ? s->n_gated + 1 : taken > 0 ? 0 : s->n_gated;
        if (meas && (double)s->n_gated * s->P >= GATE_RESTART_S) restart_attitude(s, q_meas);
    }
    if (!mag_ok && mekf_on) {   /* the control's field: the onboard model in the estimated body axes */
        rot_rotate(s->mekf.q, B_I, B_B);
        mag_valid = 1;
    }
    double h_B[3], h_k[FSW_MAX_WHEELS] = {0.0};
    fsw_wheel_momentum(s->axes, s->wheel_J, v + V_tach_w_wheel, s->n_w, h_B, h_k);
    /* the rate without the gyro (the filter's bias state, gyroless_Q_b, is its error): from the
       angular momentum, or the body turning with the orbit frame */
    if (mekf_on && s->gyroless_rate == 1) momentum_update(s, v, gyro_ok, w_OI_I, B_B, h_B, gyro);
    else if (!gyro_ok && mekf_on) rot_rotate(s->mekf.q, w_OI_I, gyro);
    if (!mekf_on) s->H_on = 0;
    double bias[3], w_gyro[3];
    copy(bias, mekf_on ? s->mekf.b : ZERO3, 3);
    for (int i = 0; i < 3; i++) w_gyro[i] = gyro[i] - bias[i];
    const double w_gyro_max = max_abs3(w_gyro);
    /* the attitude w.r.t. the orbit frame (finite-difference rate) and the target frame */
    if (meas) {
        rot_qconj(q_OI, qc);
        rot_qmul(q_meas, qc, tmp);
        rot_dcm(tmp, C_BO);
    }
    const int att = mekf_on || meas;   /* never a stale attitude */
    double q_att[4], q_BT[4], C_BT[9], angle_BT = 0.0;
    if (att) {
        copy(q_att, mekf_on ? s->mekf.q : q_meas, 4);
        rot_qconj(q_TI, qc);
        rot_qmul(q_att, qc, q_BT);
        rot_dcm(q_BT, C_BT);
        angle_BT = rot_rotation_angle(q_BT);
    }
    const int converged = mekf_on && fsw_mekf_converged(&s->mekf, s->conv_deg);
    /* wheel FDIR on the tachometers (fdir.c) with the previous cycle's commands (the outputs
       still hold them); a wheel failed by telecommand or detection is isolated alike */
    wheel_fdir(d, tc, w_gyro, r);
    int failed = 0;
    for (int i = 0; i < s->n_w; i++)
        if (v[V_wheel_failed_tc + i] != 0.0 || s->wheel_fdir.health[i] != FSW_WHEEL_OK) failed |= 1 << i;
    wheel_config(s, failed);
    double frac = 0.0;
    for (int i = 0; i < s->n_w; i++)
        if (s->alloc.active & (1 << i)) {
            const double f_i = fabs(h_k[i]) / s->h_max[i];
            if (f_i > frac) frac = f_i;
        }
    copy(s->gyro_prev, gyro, 3);
    s->has_gyro_prev = 1;
    const int use_mtq = mag_valid && s->mtq;
    /* the finite-difference rate of the body w.r.t. the orbit frame (eqs. 26-29) */
    double w_fd[3];
    int fd_ok = 0;
    if (meas) {
        fsw_rate_update(&s->fd, tc, C_BO, w_fd);
        fd_ok = s->fd.valid;
    } else {
        fsw_rate_reset(&s->fd);
    }
    /* 4. modes */
    const int rates_low = w_gyro_max < s->rate_thr && (!fd_ok || max_abs3(w_fd) < s->rate_thr);
    double att_err[3];
    if (att) rot_euler_from_dcm(123, C_BT, att_err);
    const double safe_err = s->logic.mode == FSW_TWO_AXIS ? s->safe_err_2ax : s->safe_err;
    const int request = (int)v[V_mode_request];
    /* the look-ahead only where it can decide: ACQUISITION, the filter converged */
    const int ecl_near = s->ecl_margin > 0.0 && s->logic.mode == FSW_ACQUISITION && converged && eclipse_near(s, tc);
    const int mode = fsw_modes_update(&s->logic, request, rates_low, converged, ecl_near, s->wheels,
                                      att && angle_BT > safe_err, frac >= s->sat_fraction, innovation > s->diverge,
                                      !mag_valid);
    if (mode != s->mode_prev) {
        char why[128];
        fsw_modes_reason(&s->logic, why, sizeof why);
        model_event(r, "t = %s s: mode %s -> %s (%s)", fmt_repr(t_text, tc), fsw_mode_name(s->mode_prev),
                    fsw_mode_name(mode), why);
        if (s->logic.last_faults & (1 << FSW_FAULT_FILTER)) s->has_mekf = mekf_on = 0;   /* restart it */
        for (int i = 0; i < 3; i++) s->pid.integral[i] = 0.0;
        s->dumping.active = 0;
        s->two_axis_fresh = 1;
        s->acq_bdot = s->bdot_rate > 0.0;
        s->ecl_bdot = 1;
    }
    s->mode_prev = mode;
    if (!s->has_mekf && meas
        && (mode == FSW_NOMINAL || mode == FSW_TWO_AXIS || (mode == FSW_ACQUISITION && rates_low))) {
        /* the first update on the next cycle */
        fsw_mekf_init(&s->mekf, q_meas, ZERO3, s->mekf_P0_q, s->mekf_P0_b, s->mekf_Q_q, s->mekf_Q_b, s->mekf_R);
        if (s->spec_tuning)
            fsw_mekf_field_error(&s->mekf, s->field_var_s, s->field_tau_s, s->field_var_n, s->field_w_n,
                                 s->field_zeta_n);
        if (consider) fsw_mekf_consider(&s->mekf, s->magcal.P);
        s->has_mekf = 1;
        restart_gate(s);
    }
    /* 6. control */
    double tau[FSW_MAX_WHEELS] = {0.0}, m[3] = {0.0, 0.0, 0.0}, m_pd[3], w_est[3];
    copy(w_est, w_gyro, 3);
    int mres_fed = 0, bdot_fed = 0;
    if (mode == FSW_ACQUISITION && use_mtq) {
        if (fd_ok && s->bdot_rate > 0.0)
            s->acq_bdot = max_abs3(w_fd) > (s->acq_bdot ? s->bdot_rate : 2.0 * s->bdot_rate);
        if (fd_ok) {
            double wr[3];
            rot_rotate(q_meas, w_OI_I, wr);
            for (int i = 0; i < 3; i++) w_est[i] = w_fd[i] + wr[i];
        }
        double bias_m[3];
        for (int i = 0; i < 3; i++) bias_m[i] = s->dipole_int.b[i] + s->m_comp[i];
        if (!meas && s->ecl_rate > 0.0)
            s->ecl_bdot = w_gyro_max > (s->ecl_bdot ? s->ecl_rate : 2.0 * s->ecl_rate);
        if (s->point_mekf && mekf_on) {
            double theta[3], w_BT[3];
            rate_wrt_target(s->mekf.q, w_gyro, w_OI_I, w_BT);
            if (s->mres_on)
                for (int i = 0; i < 3; i++) bias_m[i] = bias_m[i] - s->mres.estimate[i];
            fsw_attitude_error(q_BT, theta);
            /* the LQR within its linear reach (hysteresis 1 : 1.5), outside it the MPC (law 2)
               or the PD */
            const double angle = rot_rotation_angle(q_BT);
            s->lqr_on = s->point_law >= 1 && angle < (s->lqr_on ? 1.5 : 1.0) * s->lqr_angle;
            s->mpc_slow = max_abs3(w_BT) < (s->mpc_slow ? 2.0 : 1.0) * MPC_RATE_MAX;
            const int mpc_on = s->point_law == 2 && !s->lqr_on && s->mpc_slow;
            if ((s->lqr_on || mpc_on) && !fsw_lqr_covers(&s->lqr, tc) && tc >= s->lqr_retry && plan_lqr(d, tc, r))
                return 1;
            const int planned = fsw_lqr_covers(&s->lqr, tc);
            if (!mpc_on) s->mpc.valid = 0;   /* a fresh plan each time it takes over */
            if (s->lqr_on && planned) {
                mekf_lqr(s, tc, theta, w_BT, B_B, bias_m, m, m_pd);
            } else if (mpc_on && planned) {
                mekf_mpc(s, tc, q_BT, w_BT, bias_m, m, m_pd);
            } else {   /* law 2: the PD damps the rate until the MPC can plan */
                mekf_mag_pd(s, theta, q_BT, w_BT, B_B, s->point_kp, s->point_law == 2 ? s->damp_kd : s->point_kd,
                            bias_m, m, m_pd);
            }
            fsw_dipole_integral_update(&s->dipole_int, m_pd, s->P);
            if (s->mres_on) {
                if (feed_mres(s, tc, w_gyro, m, B_B, h_B, r)) return 1;
                mres_fed = 1;
            }
        } else if (s->acq_law == 1) {   /* detumbling laws other than the paper's, sunlight and eclipse */
            if (s->has_B_prev) {   /* the raw field, as the paper's B-dot below */
                fsw_bdot_filter(s->bdot_f, !s->bdot_f_ok, v + V_mag_B_B, s->B_prev, s->P, s->bdot_tau);
                fsw_bdot_bang_dipole(s->bdot_f, s->m_max, bias_m, m);
                bdot_fed = 1;
            }
        } else if (s->acq_law == 2) {
            fsw_rate_cross_dipole(w_gyro, B_B, s->bdot_gain, s->m_max, s->clip_axes, bias_m, m);
        } else if (s->acq_law == 3) {
            fsw_momentum_bang_dipole(s->J, w_gyro, B_B, s->m_max, bias_m, m);
        } else if (meas && !s->acq_bdot) {
            double q_BT_meas[4], theta[3];
            rot_qconj(q_TI, qc);
            rot_qmul(q_meas, qc, q_BT_meas);
            rot_euler_from_quat(123, q_BT_meas, theta);
            fsw_mag_pd_dipole(theta, rot_rotation_angle(q_BT_meas), fd_ok ? w_fd : ZERO3, B_B, s->mag_kp,
                              s->mag_kd, s->deadzone, s->projection, s->m_max, s->clip_axes, bias_m, m, m_pd);
            if (fd_ok) fsw_dipole_integral_update(&s->dipole_int, m_pd, s->P);
        } else if (!meas && !s->ecl_bdot) {
            /* eclipse at low rates: keep the attitude instead of B-dot's spin-up to ~2n */
            if (s->ecl_mekf_pd && mekf_on) {
                double theta[3], w_BT[3];
                rot_euler_from_quat(123, q_BT, theta);
                rate_wrt_target(s->mekf.q, w_gyro, w_OI_I, w_BT);
                mekf_mag_pd(s, theta, q_BT, w_BT, B_B, s->mag_kp, s->mag_kd, bias_m, m, m_pd);
            } else {
                fsw_clip_axes(bias_m, s->m_max, m);
            }
        } else if (s->has_B_prev) {
            /* the raw field: a bias cancels in the difference, an estimate that moves would not */
            fsw_bdot_dipole(v + V_mag_B_B, s->B_prev, s->P, s->bdot_gain, s->m_max, s->clip_axes, bias_m, m);
        }
    } else if (mode == FSW_NOMINAL && att) {
        /* wheel PID (eq. 25) on att_err, its derivative term on the rate w.r.t. the target
           frame (zero when pointing steadily), allocated to the active wheels; the
           momentum-dumping dipole when dumping */
        const int dump = s->dump_on && use_mtq && fsw_dumping_update(&s->dumping, frac);
        double w_BT[3], torque[3];
        rate_wrt_target(q_att, w_gyro, w_OI_I, w_BT);
        fsw_pid_command(&s->pid, att_err, w_BT, s->P, &s->alloc, torque);
        fsw_alloc_allocate(&s->alloc, torque, tau);
        if (dump) fsw_dump_dipole(h_B, B_B, s->dump_gain, s->m_max, m);
        if (s->mres_on && gyro_ok && mag_valid) {   /* for the rate without the gyro (momentum_update) */
            if (feed_mres(s, tc, w_gyro, m, B_B, h_B, r)) return 1;
            mres_fed = 1;
        }
    } else if (mode == FSW_TWO_AXIS && att) {
        if (!s->mtq && !s->xy_ok)   /* the reference has no planner here either (it fails) */
            return model_error(r, "TWO_AXIS at t = %s s: without magnetorquers it needs the x-y slew planner, "
                               "which needs a diagonal J_B and n_wheels >= 2", fmt_repr(t_text, tc));
        double w_BT[3];
        rate_wrt_target(q_att, w_gyro, w_OI_I, w_BT);
        two_axis(s, tc, q_BT, w_BT, use_mtq ? B_B : NULL, h_k, tau, m);
    }
    if (s->mres_on && !mres_fed) fsw_mres_reset(&s->mres);   /* a block must not span unseen cycles */
    s->bdot_f_ok = bdot_fed;   /* the field-rate filter restarts after any cycle without it */
    s->has_B_prev = mag_valid;
    if (mag_valid) copy(s->B_prev, v + V_mag_B_B, 3);
    /* 7. outputs */
    if (att) {
        copy(v + V_q_BI_est, q_att, 4);
        copy(v + V_att_err_euler123, att_err, 3);
    }
    copy(s->tau_prev2, v + V_tau_w_cmd, FSW_MAX_WHEELS);   /* the commands before these, for the gyro test */
    copy(v + V_tau_w_cmd, tau, FSW_MAX_WHEELS);
    copy(v + V_m_cmd_B, m, 3);
    v[V_mode] = mode;
    copy(v + V_w_BI_B_est, w_est, 3);
    copy(v + V_gyro_bias_est, bias, 3);
    if (mekf_on) {
        /* the filter's covariance (with the consider terms' share, mekf.c) */
        v[V_P_att_diag] = 4.0 * s->mekf.A[0];
        v[V_P_att_diag + 1] = 4.0 * s->mekf.A[4];
        v[V_P_att_diag + 2] = 4.0 * s->mekf.A[8];
        v[V_P_bias_diag] = s->mekf.D[0];
        v[V_P_bias_diag + 1] = s->mekf.D[4];
        v[V_P_bias_diag + 2] = s->mekf.D[8];
        v[V_P_att_offdiag] = 4.0 * s->mekf.A[1];
        v[V_P_att_offdiag + 1] = 4.0 * s->mekf.A[2];
        v[V_P_att_offdiag + 2] = 4.0 * s->mekf.A[5];
    }
    if (s->mag_cal_on) {
        copy(v + V_mag_bias_est, s->magcal.b, 3);
        for (int i = 0; i < 3; i++) v[V_P_mag_bias_diag + i] = s->magcal.P[4 * i];
    }
    if (s->mres_on) copy(v + V_m_residual_est_B, s->mres.estimate, 3);
    copy(v + V_sun_B_est, s_B, 3);
    v[V_sun_valid] = sun_valid;
    v[V_eclipse] = ecl;
    v[V_filter_converged] = converged;
    v[V_gyro_health] = s->sensor_fdir.s[FSW_GYRO].health;
    v[V_mag_health] = s->sensor_fdir.s[FSW_MAG].health;
    v[V_css_health] = s->sensor_fdir.s[FSW_CSS].health;
    for (int k = 0; k < FSW_MAX_WHEELS; k++)
        v[V_wheel_health + k] = s->wheel_fdir.health[k] != FSW_WHEEL_OK ? s->wheel_fdir.health[k]
                              : (k < s->n_w && v[V_wheel_failed_tc + k] != 0.0) ? FSW_WHEEL_TELECOMMAND : FSW_WHEEL_OK;
    return 0;
}

/* ------------------------------------------------------------------ contract */

#define PARAM(name) (d->v[V_##name])

/* x is a value of the parameter's range, else its error */
#define CHECK(name, ok, ...) do { const double x = PARAM(name); (void)x; \
        if (!(ok)) return parameter_error(r, d, V_##name, __VA_ARGS__); } while (0)

int model_init(ModelData *d, double t0, Report *r)
{
    ModelState *s = &d->m;
    double *v = d->v;
    memset(s, 0, sizeof *s);
    if (ts_jd_from_iso(d->s[S_epoch_utc], &s->jd0))
        return parameter_error(r, d, V_epoch_utc, "an ISO 8601 UTC time 'YYYY-MM-DDTHH:MM:SS[.fff]Z'");
    const double year = ts_decimal_year(s->jd0);
    if (!(GEO_YEAR_MIN <= year && year <= GEO_YEAR_MAX))
        return parameter_error(r, d, V_epoch_utc, "a date within the onboard field model's range %.0f to %.0f",
                               GEO_YEAR_MIN, GEO_YEAR_MAX);
    /* a microsecond at least: the cycle counts (ref_model_period / P, ...) stay finite integers */
    CHECK(fsw_period, 1e-6 <= x && x <= 10.0, "1e-6 s <= fsw_period <= 10 s");
    const double P = s->P = PARAM(fsw_period);
    /* ---- spacecraft knowledge */
    const double *J = v + V_J_B;
    int sym = 1;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) sym = sym && fabs(J[3 * i + j] - J[3 * j + i]) <= 1e-12 * fabs(J[4 * i]);
    if (!(sym && J[0] > 0.0 && J[0] * J[4] - py_pow(J[1], 2.0) > 0.0 && rot_det3(J) > 0.0))
        return parameter_error(r, d, V_J_B, "a symmetric positive-definite matrix");
    copy(s->J, J, 9);
    rot_inv3(J, s->J_inv);
    CHECK(n_wheels, 0.0 <= x && x <= FSW_MAX_WHEELS, "0 .. %d", FSW_MAX_WHEELS);
    const int nw = s->n_w = (int)PARAM(n_wheels);
    for (int k = 0; k < nw; k++) {
        const double *a = v + V_wheel_axis_B + 3 * k, n = rot_norm(a);
        if (!(n > 1e-6)) return parameter_error(r, d, V_wheel_axis_B, "non-zero axes for the %d fitted wheels", nw);
        const double f = 1.0 / n;
        for (int i = 0; i < 3; i++) s->axes[k][i] = f * a[i];
    }
    const int positive[3] = {V_wheel_J, V_wheel_torque_max, V_wheel_h_max};
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < nw; k++)
            if (!(v[positive[i] + k] > 0.0)) return parameter_error(r, d, positive[i], "positive values");
    copy(s->wheel_J, v + V_wheel_J, FSW_MAX_WHEELS);
    copy(s->h_max, v + V_wheel_h_max, FSW_MAX_WHEELS);
    const double *m_max = v + V_mtq_dipole_max;
    if (!((m_max[0] > 0.0 && m_max[1] > 0.0 && m_max[2] > 0.0) || (m_max[0] == 0.0 && m_max[1] == 0.0 && m_max[2] == 0.0)))
        return parameter_error(r, d, V_mtq_dipole_max, "three positive values, or three zeros (no magnetorquers fitted)");
    copy(s->m_max, m_max, 3);
    s->mtq = m_max[0] > 0.0;
    /* ---- reference models and determination */
    CHECK(field_model, is_01(x), "0 (IGRF) or 1 (tilted dipole)");
    CHECK(igrf_degree, 1.0 <= x && x <= GEO_MAX_DEGREE, "1 .. %d", GEO_MAX_DEGREE);
    geo_init(&s->field, (int)PARAM(field_model), (int)PARAM(igrf_degree));
    CHECK(ref_model_period, 0.0 <= x && x <= 86400.0, "0 to 86400 s");
    const double n_ref = py_round(PARAM(ref_model_period) / P);
    s->n_ref = n_ref > 1.0 ? (int64_t)n_ref : 1;
    s->onboard_j2 = PARAM(onboard_j2) != 0.0;
    CHECK(attitude_method, is_01(x), "0 (TRIAD) or 1 (QUEST)");
    s->method = (int)PARAM(attitude_method);
    CHECK(triad_primary, is_01(x), "0 (sun) or 1 (magnetic field)");
    s->sun_first = PARAM(triad_primary) == 0.0;
    /* 1/sigma^2 neither overflows nor underflows */
    CHECK(quest_sigma_sun_deg, 1e-6 <= x && x <= 180.0, "1e-6 to 180 deg");
    const double ws = 1.0 / py_pow(PARAM(quest_sigma_sun_deg) * FSW_DEG, 2.0);
    CHECK(quest_sigma_mag_deg, 1e-6 <= x && x <= 180.0, "1e-6 to 180 deg");
    const double wm = 1.0 / py_pow(PARAM(quest_sigma_mag_deg) * FSW_DEG, 2.0);
    s->var_sun = py_pow(PARAM(quest_sigma_sun_deg) * FSW_DEG, 2.0);   /* the MEKF's one-vector updates */
    s->var_mag = py_pow(PARAM(quest_sigma_mag_deg) * FSW_DEG, 2.0);
    s->quest_w[0] = ws / (ws + wm);
    s->quest_w[1] = wm / (ws + wm);
    CHECK(css_min_current, x >= 0.0, ">= 0");
    s->css_min = PARAM(css_min_current);
    for (int k = 0; k < 6; k++)
        if (!(fabs(rot_norm(v + V_css_normals_B + 3 * k) - 1.0) < 1e-6))
            return parameter_error(r, d, V_css_normals_B, "six unit vectors");
    copy(s->css_normals, v + V_css_normals_B, 18);
    CHECK(mekf_R, x > 0.0, "> 0");
    CHECK(mekf_P0_q, x > 0.0, "> 0");
    CHECK(mekf_P0_b, x > 0.0, "> 0");
    CHECK(mekf_Q_q, x >= 0.0, ">= 0");
    CHECK(mekf_Q_b, x >= 0.0, ">= 0");
    s->mekf_R = PARAM(mekf_R);
    s->mekf_P0_q = PARAM(mekf_P0_q);
    s->mekf_P0_b = PARAM(mekf_P0_b);
    /* with the gyro left out the bias state becomes the error of its substitute, no gyro's bias:
       the paper's wide P0_b in either tuning */
    s->gyroless_P0_b = s->mekf_P0_b;
    s->mekf_Q_q = PARAM(mekf_Q_q);
    s->mekf_Q_b = PARAM(mekf_Q_b);
    CHECK(mekf_tuning, is_01(x), "0 (mekf_Q_q, mekf_Q_b, mekf_R) or 1 (from the sensor specifications)");
    s->spec_tuning = PARAM(mekf_tuning) == 1.0;
    CHECK(spec_gyro_noise_deg_h, x >= 0.0, ">= 0 deg/h");
    CHECK(spec_gyro_arw, x >= 0.0, ">= 0 rad/sqrt(s)");
    CHECK(spec_gyro_rrw, x >= 0.0, ">= 0 rad/s/sqrt(s)");
    CHECK(spec_gyro_bias_deg_h, x > 0.0, "> 0 deg/h");
    /* a positive sun-sensor or field error: the measurement covariance must not vanish */
    CHECK(spec_css_noise, x > 0.0, "> 0");
    CHECK(spec_mag_noise_nT, x > 0.0, "> 0 nT");
    CHECK(spec_field_model_nT, x >= 0.0, ">= 0 nT");
    CHECK(spec_field_model_period_s, x >= 0.0, ">= 0 s");
    CHECK(spec_field_model_damping, x > 0.0, "> 0");
    CHECK(spec_field_model_offset_nT, x >= 0.0, ">= 0 nT");
    CHECK(spec_field_model_corr_s, x >= 0.0, ">= 0 s");
    if (s->spec_tuning) {
        /* the angle of a cycle gains sigma_v^2 P^2 + N^2 P (white rate noise held over P, plus
           the ARW), per second sigma_v^2 P + N^2; a quaternion component a quarter of that */
        const double sv = PARAM(spec_gyro_noise_deg_h) * FSW_DEG / 3600.0, arw = PARAM(spec_gyro_arw);
        s->mekf_Q_q = 0.25 * (sv * sv * P + arw * arw);
        s->mekf_Q_b = py_pow(PARAM(spec_gyro_rrw), 2.0);
        /* the bias before any estimate: the gyro's specified bias as a 1-sigma. The paper's
           P0_b (0.001 rad2/s2, 6500 deg/h) lets the attitude about the sun, which only the field
           observes, wander while the magnetometer is not yet calibrated */
        const double sb = PARAM(spec_gyro_bias_deg_h) * FSW_DEG / 3600.0;
        s->mekf_P0_b = sb * sb;
    }
    s->spec_css = PARAM(spec_css_noise);
    CHECK(spec_innovation_gate, x >= 0.0, ">= 0");
    s->gate = s->spec_tuning ? PARAM(spec_innovation_gate) : 0.0;
    {   /* the field error per cycle: the white noise; the model's correlated error is the MEKF's
           consider parameter c = c_s + c_n (mekf.c), a part white where its time is 0. TWOSTEP
           takes it as the white noise of the same low-frequency power, the spectral density at
           zero frequency per cycle: sigma_s^2 (2 tau_s) / P and sigma_n^2 (4 zeta_n / w_n) / P */
        const double sm = PARAM(spec_mag_noise_nT) * 1e-9, sn = PARAM(spec_field_model_nT) * 1e-9;
        const double ss = PARAM(spec_field_model_offset_nT) * 1e-9, T_n = PARAM(spec_field_model_period_s);
        s->field_tau_s = PARAM(spec_field_model_corr_s);
        s->field_zeta_n = PARAM(spec_field_model_damping);
        s->field_w_n = T_n > 0.0 ? 2.0 * ROT_PI / T_n : 0.0;
        s->field_var_s = s->field_tau_s > 0.0 ? ss * ss : 0.0;
        s->field_var_n = T_n > 0.0 ? sn * sn : 0.0;
        s->spec_field_var = sm * sm + (ss * ss - s->field_var_s) + (sn * sn - s->field_var_n);
        const double var_lf = (s->field_var_s * 2.0 * s->field_tau_s
                               + (T_n > 0.0 ? s->field_var_n * 4.0 * s->field_zeta_n / s->field_w_n : 0.0)) / P;
        s->mag_cal_on = PARAM(mag_cal_on) != 0.0;
        CHECK(mag_cal_prior_nT, x > 0.0, "> 0 nT");
        fsw_magcal_init(&s->magcal, sm, sqrt(var_lf), PARAM(mag_cal_prior_nT) * 1e-9);
    }
    s->st_new_only = PARAM(st_new_samples_only) != 0.0;
    CHECK(mekf_converged_deg, x > 0.0, "> 0 deg");
    s->conv_deg = PARAM(mekf_converged_deg);
    CHECK(mekf_diverge_deg, 0.0 < x && x <= 180.0, "0 < x <= 180 deg");
    s->diverge = PARAM(mekf_diverge_deg) * FSW_DEG;
    /* > 0 once in radians (a subnormal number of degrees is 0 rad) */
    CHECK(fd_dtheta_deg, x * FSW_DEG > 0.0, "> 0 deg");
    fsw_rate_init(&s->fd, PARAM(fd_dtheta_deg) * FSW_DEG, FD_MAX_INTERVAL);
    CHECK(mag_min_field, x >= 0.0, ">= 0 T");
    s->mag_min = PARAM(mag_min_field);
    /* ---- control laws */
    CHECK(bdot_gain, x >= 0.0, ">= 0 (a gain)");
    CHECK(mag_kp, x >= 0.0, ">= 0 (a gain)");
    CHECK(mag_kd, x >= 0.0, ">= 0 (a gain)");
    CHECK(pid_kp, x >= 0.0, ">= 0 (a gain)");
    CHECK(pid_kd, x >= 0.0, ">= 0 (a gain)");
    CHECK(pid_ki, x >= 0.0, ">= 0 (a gain)");
    CHECK(dump_gain, x >= 0.0, ">= 0 (a gain)");
    s->bdot_gain = PARAM(bdot_gain);
    s->mag_kp = PARAM(mag_kp);
    s->mag_kd = PARAM(mag_kd);
    CHECK(mag_deadzone_deg, 0.0 <= x && x < 180.0, "0 <= x < 180 deg");
    s->deadzone = PARAM(mag_deadzone_deg) * FSW_DEG;
    CHECK(mag_projection, is_01(x), "0 (B x u / |B|^2) or 1 (B x u / |B|)");
    s->projection = (int)PARAM(mag_projection);
    CHECK(mag_clip, is_01(x), "0 (scale the dipole) or 1 (clip each axis)");
    s->clip_axes = PARAM(mag_clip) == 1.0;
    /* B-dot also in sunlight while the finite-difference rate is high (hysteresis 1 : 2) */
    CHECK(acq_bdot_rate_rpm, x >= 0.0, ">= 0 rpm (0: never in sunlight)");
    s->bdot_rate = PARAM(acq_bdot_rate_rpm) * FSW_RPM;
    s->acq_bdot = s->bdot_rate > 0.0;
    for (int i = 0; i < 3; i++) s->m_comp[i] = -v[V_m_residual_comp_B + i];   /* the dipole that cancels it */
    for (int i = 0; i < 3; i++)
        if (!(fabs(s->m_comp[i]) <= m_max[i]))
            return parameter_error(r, d, V_m_residual_comp_B,
                                   "|m_i| <= mtq_dipole_max_i (the coils must be able to cancel it)");
    /* eclipse: B-dot only while the gyro rate is high (hysteresis 1 : 2) */
    CHECK(acq_eclipse_bdot_rpm, x >= 0.0, ">= 0 rpm (0: B-dot throughout)");
    s->ecl_rate = PARAM(acq_eclipse_bdot_rpm) * FSW_RPM;
    s->ecl_bdot = 1;
    s->ecl_mekf_pd = PARAM(acq_eclipse_mekf_pd) != 0.0;
    /* pointing once the MEKF runs: gyro-aided PD in sunlight and eclipse, its own gains */
    s->point_mekf = PARAM(acq_point_mekf) != 0.0;
    CHECK(acq_point_kp, x >= 0.0, ">= 0 (a gain)");
    CHECK(acq_point_kd, x >= 0.0, ">= 0 (a gain)");
    s->point_kp = PARAM(acq_point_kp);
    s->point_kd = PARAM(acq_point_kd);
    CHECK(acq_point_law, x == 0.0 || x == 1.0 || x == 2.0,
          "0 (PD, eq. 30), 1 (periodic LQR, the PD beyond) or 2 (periodic LQR, the MPC beyond)");
    s->point_law = (int)PARAM(acq_point_law);
    CHECK(acq_damp_kd, x >= 0.0, ">= 0 (a gain)");
    s->damp_kd = PARAM(acq_damp_kd);
    CHECK(acq_lqr_wn, x > 0.0 && x <= 0.1, "> 0 to 0.1 rad/s");
    CHECK(acq_lqr_zeta, x > 0.0 && x <= 10.0, "> 0 to 10");
    s->lqr_wn = PARAM(acq_lqr_wn);
    s->lqr_zeta = PARAM(acq_lqr_zeta);
    CHECK(acq_lqr_angle_deg, x > 0.0 && x <= 180.0, "> 0 to 180 deg");
    s->lqr_angle = PARAM(acq_lqr_angle_deg) * FSW_DEG;
    CHECK(acq_law, 0.0 <= x && x <= 3.0,
          "0 .. 3 (0 the paper's, 1 bang-bang B-dot, 2 gyro w x B, 3 gyro box-optimal)");
    s->acq_law = (int)PARAM(acq_law);
    CHECK(acq_bdot_tau, x >= 0.0 && x <= 1e4, "0 to 1e4 s (0: the raw difference)");
    s->bdot_tau = PARAM(acq_bdot_tau);
    s->mres_on = PARAM(acq_mres_estimate) != 0.0;
    if (s->mres_on) {
        const double n_block = py_round(MRES_BLOCK_S / P);
        fsw_mres_init(&s->mres, J, P, n_block > 1.0 ? (int64_t)n_block : 1, MRES_MIN_BLOCKS, MRES_FORGET,
                      MRES_RATE_MAX);
    }
    CHECK(mag_ki_dipole, x >= 0.0, ">= 0 1/s (a gain)");
    s->dipole_int.k = PARAM(mag_ki_dipole);
    for (int i = 0; i < 3; i++) s->dipole_int.lim[i] = 0.5 * m_max[i];
    s->alloc.n = nw;
    for (int k = 0; k < nw; k++) {
        copy(s->alloc.axes[k], s->axes[k], 3);
        s->alloc.tmax[k] = v[V_wheel_torque_max + k];
    }
    CHECK(pid_int_torque_max, x >= 0.0, ">= 0 N.m");
    s->pid.kp = PARAM(pid_kp);
    s->pid.ki = PARAM(pid_ki);
    s->pid.kd = PARAM(pid_kd);
    s->pid.i_max = s->pid.ki > 0.0 ? PARAM(pid_int_torque_max) / s->pid.ki : 0.0;
    s->dump_on = PARAM(dump_on) != 0.0;
    CHECK(dump_threshold, 0.0 < x && x <= 1.0, "0 < x <= 1");
    s->dumping.on_level = PARAM(dump_threshold);
    s->dumping.off_level = 0.5 * PARAM(dump_threshold);
    s->dump_gain = PARAM(dump_gain);
    CHECK(target_frame, x == 0.0 || x == 2.0, "0 (orbit frame) or 2 (LVLH)");
    s->target = (int)PARAM(target_frame);
    CHECK(wheel_sat_fraction, 0.0 < x && x <= 1.0, "0 < x <= 1");
    s->sat_fraction = PARAM(wheel_sat_fraction);
    CHECK(two_axis_kp_z, x >= 0.0, ">= 0 (a gain)");
    CHECK(two_axis_kd_z, x >= 0.0, ">= 0 (a gain)");
    s->kp_z = PARAM(two_axis_kp_z);
    s->kd_z = PARAM(two_axis_kd_z);
    for (int i = 0; i < 2; i++) {
        s->xy_kp[i] = PARAM(pid_kp);
        s->xy_kd[i] = PARAM(pid_kd);
        s->xy_tmax[i] = v[V_wheel_torque_max + i];
    }
    /* x-y fine pointing with magnetic z help when magnetorquers are fitted, else the planner,
       which needs principal body axes and the x and y wheels (1 and 2) */
    s->xy_ok = nw >= 2 && J[1] == 0.0 && J[2] == 0.0 && J[3] == 0.0 && J[5] == 0.0 && J[6] == 0.0 && J[7] == 0.0;
    if (s->xy_ok && !s->mtq) {
        const double r0 = v[V_wheel_h_max] / J[0], r1 = v[V_wheel_h_max + 1] / J[4];
        TwoAxisOptions o;
        two_axis_options(&o);
        o.rate_max = 0.8 * (r1 < r0 ? r1 : r0);
        o.bandwidth = 0.3 / P < 1.5 ? 0.3 / P : 1.5;
        CHECK(two_axis_replan_deg, x > 0.0, "> 0 deg");
        o.replan_deg = PARAM(two_axis_replan_deg);
        char error[TWO_AXIS_ERROR_MAX];
        if (two_axis_init(&s->planner, J, s->xy_tmax, P, &o, error, sizeof error)) return model_error(r, "%s", error);
    }
    s->two_axis_fresh = 1;
    /* ---- wheel FDIR: sigma_h = Jw sigma_tach of the smallest rotor (the strictest threshold) */
    CHECK(fdir_tach_sigma, x > 0.0, "> 0 rad/s");
    CHECK(fdir_wheel_window, P <= x && x <= 1e4, "fsw_period to 1e4 s");
    CHECK(fdir_wheel_window_max, PARAM(fdir_wheel_window) <= x && x <= 1e5, "fdir_wheel_window to 1e5 s");
    CHECK(fdir_wheel_k_sigma, x > 0.0, "> 0");
    CHECK(fdir_wheel_ratio, 0.0 < x && x <= 1.0, "0 < x <= 1");
    CHECK(fdir_wheel_persistence, 1.0 <= x && x <= 1e6, "1 to 1e6 windows");
    CHECK(fdir_wheel_stuck_speed, x >= 0.0, ">= 0 rad/s");
    double jw_min = v[V_wheel_J];
    for (int k = 1; k < nw; k++)
        if (v[V_wheel_J + k] < jw_min) jw_min = v[V_wheel_J + k];
    fsw_wheel_fdir_init(&s->wheel_fdir, PARAM(fdir_wheels) != 0.0, fsw_cycles(PARAM(fdir_wheel_window), P),
                        fsw_cycles(PARAM(fdir_wheel_window_max), P), (int)PARAM(fdir_wheel_persistence), jw_min * PARAM(fdir_tach_sigma),
                        PARAM(fdir_wheel_k_sigma), PARAM(fdir_wheel_ratio), PARAM(fdir_wheel_stuck_speed));
    /* ---- sensor FDIR */
    CHECK(fdir_one_vector_Q_q, x > 0.0, "> 0 1/s");
    CHECK(fdir_gyroless_Q_q, x > 0.0, "> 0 1/s");
    CHECK(fdir_gyroless_Q_b, x > 0.0, "> 0 rad2/s3");
    CHECK(fdir_gyroless_wn, x > 0.0, "> 0 rad/s");
    s->gyroless_wn = PARAM(fdir_gyroless_wn);
    s->one_vector_Q_q = PARAM(fdir_one_vector_Q_q);
    s->gyroless_Q_q = PARAM(fdir_gyroless_Q_q);
    s->gyroless_Q_b = PARAM(fdir_gyroless_Q_b);
    CHECK(fdir_gyroless_rate, x == 0.0 || x == 1.0, "0 or 1");
    s->gyroless_rate = (int)PARAM(fdir_gyroless_rate);
    CHECK(fdir_frozen_time, P <= x && x <= 1e4, "fsw_period to 1e4 s");
    CHECK(fdir_sensor_window, 3.0 * P <= x && x <= 1e4, "3 fsw_period to 1e4 s");
    CHECK(fdir_sensor_persistence, 1.0 <= x && x <= 1e6, "1 to 1e6 windows");
    CHECK(fdir_noise_ratio, x > 1.0, "> 1");
    CHECK(fdir_gyro_sigma_deg_h, x > 0.0, "> 0 deg/h");
    CHECK(fdir_mag_sigma_nT, x > 0.0, "> 0 nT");
    CHECK(fdir_css_sigma, x > 0.0, "> 0");
    CHECK(fdir_mag_norm_tol_nT, x > 0.0, "> 0 nT");
    CHECK(fdir_css_pair_tol, x > 0.0, "> 0");
    CHECK(fdir_gyro_rate_tol, x > 0.0, "> 0 rad/s");
    CHECK(fdir_gyro_drift_deg, x > 0.0, "> 0 deg");
    CHECK(fdir_gyro_drift_window, P <= x && x <= 1e4, "fsw_period to 1e4 s");
    const double sigma[FSW_N_SENSORS] = {PARAM(fdir_gyro_sigma_deg_h) * FSW_DEG / 3600.0,
                                         PARAM(fdir_mag_sigma_nT) * 1e-9, PARAM(fdir_css_sigma)};
    fsw_sensor_fdir_init(&s->sensor_fdir, PARAM(fdir_sensors) != 0.0, fsw_cycles(PARAM(fdir_frozen_time), P),
                         fsw_cycles(PARAM(fdir_sensor_window), P), (int)PARAM(fdir_sensor_persistence),
                         PARAM(fdir_noise_ratio), sigma, PARAM(fdir_mag_norm_tol_nT) * 1e-9,
                         PARAM(fdir_css_pair_tol), PARAM(fdir_gyro_rate_tol),
                         fsw_cycles(PARAM(fdir_gyro_drift_window), P), PARAM(fdir_gyro_drift_deg) * FSW_DEG);
    /* ---- modes */
    CHECK(mode_initial, 0.0 <= x && x <= 3.0, "0 .. 3 (STANDBY, ACQUISITION, NOMINAL, TWO_AXIS)");
    CHECK(separation_delay, 0.0 <= x && x <= 1e9, "0 to 1e9 s");   /* counted in cycles */
    CHECK(acq_persistence, 0.0 <= x && x <= 1e9, "0 to 1e9 s");
    CHECK(safe_persistence, 0.0 <= x && x <= 1e9, "0 to 1e9 s");
    CHECK(acq_eclipse_margin, 0.0 <= x && x <= 86400.0, "0 to 86400 s");
    s->ecl_margin = PARAM(acq_eclipse_margin);
    s->ecl_refresh = -INFINITY;
    CHECK(acq_rate_threshold_rpm, x > 0.0, "> 0 rpm");
    s->rate_thr = PARAM(acq_rate_threshold_rpm) * FSW_RPM;
    CHECK(safe_error_deg, 0.0 < x && x <= 180.0, "0 < x <= 180 deg");
    s->safe_err = PARAM(safe_error_deg) * FSW_DEG;
    CHECK(two_axis_safe_error_deg, 0.0 < x && x <= 180.0, "0 < x <= 180 deg");
    s->safe_err_2ax = PARAM(two_axis_safe_error_deg) * FSW_DEG;
    CHECK(two_axis_safe_persistence, 0.0 <= x && x <= 1e9, "0 to 1e9 s");
    const int mode0 = (int)PARAM(mode_initial);
    fsw_modes_init(&s->logic, P, mode0, PARAM(separation_delay), PARAM(acq_persistence), PARAM(safe_persistence),
                   PARAM(two_axis_safe_persistence));
    /* ---- state */
    s->t0 = t0;
    s->t_orbit = t0;
    s->mode_prev = mode0;
    s->wheels_failed = -1;
    if (check_inputs(d, r)) return 1;
    if (take_fix(d, t0, 1, r) < 0) return 1;   /* the start values are a state */
    if (!s->has_fix)
        return input_error(r, d, V_gnss_r_I, "a position farther than %.0f m from the Earth's centre at "
                           "initialisation (the onboard orbit needs a start)", MIN_FIX_RADIUS);
    if (s->ecl_margin > 0.0) {
        /* a margin the orbit's sunlit arcs never reach would keep ACQUISITION for ever: the
           shortest arc is a circular orbit's at beta = 0, its period less the cylindrical
           shadow's 2 asin(R_E / a) of it (a from vis-viva at the start) */
        const double rn = rot_norm(s->r), vn = rot_norm(s->v), a = 1.0 / (2.0 / rn - vn * vn / MU_EARTH);
        const double arc = a > R_EARTH ? 2.0 * FSW_PI * sqrt(a * a * a / MU_EARTH) * (1.0 - asin(R_EARTH / a) / FSW_PI)
                                       : 0.0;
        if (!(s->ecl_margin < arc))
            return parameter_error(r, d, V_acq_eclipse_margin, "0 <= x < %.0f s, the orbit's shortest sunlit arc "
                                   "(its period less the longest eclipse at a = %.0f km)", arc, a / 1e3);
    }
    /* ---- outputs before the first cycle */
    static const double IDENTITY_Q[4] = {0.0, 0.0, 0.0, 1.0};
    for (int i = V_tau_w_cmd; i < V_wheel_health + FSW_MAX_WHEELS; i++) v[i] = 0.0;
    v[V_mode] = mode0;
    copy(v + V_q_BI_est, IDENTITY_Q, 4);
    return 0;
}

int model_step(ModelData *d, double t, double h, Report *r)
{
    ModelState *s = &d->m;
    if (check_inputs(d, r)) return 1;
    /* the cycles at instants in [t, t + h); the indices are integers, so the rounding of t
       never adds or drops a cycle */
    const double P = s->P, eps = 1e-9, x_end = (t + h - s->t0) / P - eps;
    if (x_end - (double)s->k > MAX_CYCLES_PER_STEP) {
        char a[NUM_TEXT], b[NUM_TEXT];
        return model_error(r, "communication step size %s s must be at most %d x fsw_period = %s s (cycles one "
                           "doStep may run)", fmt_repr(a, h), MAX_CYCLES_PER_STEP, fmt_repr(b, P));
    }
    const double first = ceil((t - s->t0) / P - eps);
    int64_t k = first > (double)s->k ? (int64_t)first : s->k;
    const int64_t k_end = (int64_t)ceil(x_end);
    for (; k < k_end; k++)
        if (cycle(d, k, r)) return 1;
    s->k = k;
    return 0;
}
