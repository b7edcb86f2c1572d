/* plant.c: the plant model: parameters -> initial state (model_init), the communication step
   (model_step) and the outputs. Equations: dynamics.c (attitude, wheels, torques, RK4),
   wheels.c (wheel torque laws), grid.c (orbit, field, sun, shadow and density on a fixed grid,
   interpolated); the frames, orbit, field and sun models are fmus/common's. README.md has the
   full statement with the papers' equation numbers.

   Time. The state is at t = t0 + N dt + rem, dt = integrator_step, N whole sub-steps. A
   communication step h of n whole sub-steps (|h - n dt| <= 1e-9 h, which absorbs rounding such
   as 0.3 / 0.05 = 5.999...) taken from rem = 0 runs n sub-steps of dt, and the RK4 stages read
   the environment at u = j2 / (2m) of the grid's interval (j2 counted in half sub-steps), so
   nothing depends on how the master groups the sub-steps: any such h gives the same trajectory,
   bit for bit. Any other h > 0 runs n = ceil(h / dt) equal sub-steps of h / n, and the stages
   read the same interpolants at their own times, u = (t - t_k) / T; afterwards rem is what is
   left past the last whole sub-step (0 again, and the lattice taken up, when t is within 1e-9
   of one). Inputs are held over the step (zero-order hold).

   Per sub-step:
     * the wheel motor torques and the Coulomb friction sign are set at its start (wheels.c);
     * the attitude takes one RK4 step (dynamics.c), with the field, gravity-gradient and drag
       terms interpolated from the grid at the stage times (start, middle, end);
     * a rotor that Coulomb friction brought to rest is stopped (wheels.c).
   Without friction and away from the momentum limits the motor torques are the same at every
   sub-step: they are then computed once per step. tau_wheel is the motor torque averaged over
   the step.

   Initial attitude: q_BI = q_BA (x) q_AI with A the att0_frame frame (orbit frame, inertial,
   LVLH) at the initial orbit state, q_BA from att0_euler_deg (or q0), then turned by the
   rotation vector att0_offset_deg: q_BA <- q(offset) (x) q_BA. Initial rate: w0_BI_B_rpm, or with
   w0_relative_to_att0_frame w_BI = w_BA + C_BA w_AI, w_AI the frame's rate at t0 (that of the
   orbit frame for O and L, plant_orbit_frame_rate; 0 for I).

   Parameter checks and their messages are the reference Python model's, word for word. */
#include <math.h>
#include <string.h>

#include "dynamics.h"
#include "frames.h"
#include "geomagnetic.h"
#include "grid.h"
#include "model.h"
#include "orbit.h"
#include "pyfloat.h"
#include "rotation.h"
#include "shadow.h"
#include "timescales.h"
#include "wheels.h"

#define DEG (ROT_PI / 180.0)
#define RPM (2.0 * ROT_PI / 60.0)
#define HILL_RADIUS 1.5e9      /* the Earth's Hill sphere, a (m_E / 3 m_S)^(1/3), a = 1 AU: 1.5e9 m */
#define MULTIPLE 1e-9          /* relative tolerance on "h is a whole number of sub-steps" */
#define MAX_SUBSTEPS 1000000   /* per doStep: a bound on the work one call may do */
/* the grid's orbit RK4 step and interpolation interval: B_I is off by 1.9 nT at 10 s (T^2),
   the orbit by metres; beyond a minute the grid means nothing */
#define ENV_PERIOD_MAX 60.0
#define MAX_M 9007199254740992.0   /* 2^53: sub-steps per grid interval, counted exactly */

#define P(name) (d->v[V_##name])

/* ------------------------------------------------------------------ helpers */

/* n >= 1 with x = n unit to the relative tolerance MULTIPLE, else 0 (round: halves to even) */
static double whole_multiple(double x, double unit)
{
    const double ratio = x / unit;
    if (!(x > 0.0) || !isfinite(ratio)) return 0.0;
    const double n = py_round(ratio);
    return n >= 1.0 && fabs(x - n * unit) <= MULTIPLE * x ? n : 0.0;
}

/* Sylvester's criterion on a symmetric 3x3 matrix */
static int positive_definite(const double J[9])
{
    const double m1 = J[0], m2 = J[0] * J[4] - J[1] * J[3], m3 = rot_det3(J);
    return m1 > 0.0 && m2 > 0.0 && m3 > 0.0;
}

/* w_OI_O, the rate of the orbit frame (Carrara et al.) C_OI = (x, y, z) (x = r/|r|, z = h/|h|) in O
   axes: (|r| (a . z) / |h|, 0, |h| / |r|^2), a the gravitational acceleration (J2 tilts the
   orbit plane about x); from the frame, |h| = |r| (v . y) (y = z x x = (h x r) / (|h| |r|)) */
void plant_orbit_frame_rate(const double r[3], const double v[3], const double C_OI[9], int j2_on, double w[3])
{
    double a[3];
    orbit_gravity_accel(r, j2_on, a);
    const double rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const double vy = v[0] * C_OI[3] + v[1] * C_OI[4] + v[2] * C_OI[5];   /* |h| / |r| */
    w[0] = (a[0] * C_OI[6] + a[1] * C_OI[7] + a[2] * C_OI[8]) / vy;
    w[1] = 0.0;
    w[2] = vy / rn;
}

/* the message of a grid point outside the field model's years */
static int field_error(Report *r, const ModelState *s, int64_t k)
{
    char t[NUM_TEXT];
    const double year = ts_decimal_year(s->grid.jd0 + (double)k * s->grid.T / TS_SECONDS_PER_DAY);
    return model_error(r, "geomagnetic field at the environment grid point t - t0 = %lld x env_period = %s s: "
                       "date %.3f outside the IGRF-14 range %.0f .. %.0f", (long long)k,
                       fmt_repr(t, (double)k * s->grid.T), year, GEO_YEAR_MIN, GEO_YEAR_MAX);
}

/* ------------------------------------------------------------------ parameters */

static int check_inertia(const ModelData *d, Report *r, double J[9])
{
    for (int i = 0; i < 9; i++) J[i] = d->v[V_J_B + i];
    double scale = fabs(J[0]);
    for (int i = 1; i < 9; i++)
        if (fabs(J[i]) > scale) scale = fabs(J[i]);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            if (fabs(J[3 * i + j] - J[3 * j + i]) > 1e-12 * scale)
                return parameter_error(r, d, V_J_B, "a symmetric matrix (J_B[i,j] = J_B[j,i])");
    if (!positive_definite(J))
        return parameter_error(r, d, V_J_B, "a positive-definite matrix (all leading minors > 0)");
    /* a rigid body's principal moments obey the triangle inequality J1 <= J2 + J3, i.e. the
       second-moment matrix M = tr(J)/2 I - J = integral of r r^T dm is positive semi-definite */
    const double tr = J[0] + J[4] + J[8];
    double M[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) M[3 * i + j] = (i == j ? 0.5 * tr : 0.0) - J[3 * i + j];
    const double tol = 1e-9 * tr;
    const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    double min_diag = M[0], min_minor = 0.0;
    for (int i = 1; i < 3; i++)
        if (M[4 * i] < min_diag) min_diag = M[4 * i];
    for (int k = 0; k < 3; k++) {
        const int i = pairs[k][0], j = pairs[k][1];
        const double minor = M[4 * i] * M[4 * j] - M[3 * i + j] * M[3 * j + i];
        if (k == 0 || minor < min_minor) min_minor = minor;
    }
    if (min_diag < -tol || min_minor < -tol * tr || rot_det3(M) < -tol * tr * tr)
        return parameter_error(r, d, V_J_B, "a rigid body's inertia: each principal moment <= the sum of the other two");
    return 0;
}

/* the wheels' axes, inertias, limits and friction; J_p and the rotors' impulse responses */
static int check_wheels(const ModelData *d, Report *r, ModelState *s)
{
    PlantConfig *p = &s->cfg;
    const double nw = P(n_wheels);
    if (!(0.0 <= nw && nw <= PLANT_MAX_WHEELS)) return parameter_error(r, d, V_n_wheels, "0 to %d", PLANT_MAX_WHEELS);
    const int n = (int)nw;
    p->n = n;
    for (int i = 0; i < n; i++) {
        const double *a = d->v + V_wheel_axis_B + 3 * i;
        if (rot_norm(a) == 0.0)
            return parameter_error(r, d, V_wheel_axis_B, "a non-zero axis in each of the first %d rows", n);
    }
    for (int i = 0; i < n; i++) {
        double a[3];
        rot_unit(d->v + V_wheel_axis_B + 3 * i, a);
        p->ax[i] = a[0];
        p->ay[i] = a[1];
        p->az[i] = a[2];
    }
    const struct { int v; int strict; } limits[] = {{V_wheel_J, 1}, {V_wheel_torque_max, 0}, {V_wheel_h_max, 1},
                                                    {V_wheel_viscous, 0}, {V_wheel_coulomb, 0}};
    for (int k = 0; k < 5; k++)
        for (int i = 0; i < n; i++) {
            const double x = d->v[limits[k].v + i];
            if (x < 0.0 || (limits[k].strict && x == 0.0))
                return parameter_error(r, d, limits[k].v, "%s 0 for each of the first %d wheels",
                                       limits[k].strict ? ">" : ">=", n);
        }
    s->has_coulomb = 0;
    p->viscous = 0;
    for (int i = 0; i < n; i++) {
        p->jw[i] = d->v[V_wheel_J + i];
        p->visc[i] = d->v[V_wheel_viscous + i];
        s->tau_max[i] = d->v[V_wheel_torque_max + i];
        s->h_max[i] = d->v[V_wheel_h_max + i];
        s->coulomb[i] = d->v[V_wheel_coulomb + i];
        if (p->visc[i] != 0.0) p->viscous = 1;
        if (s->coulomb[i] != 0.0) s->has_coulomb = 1;
    }
    for (int i = 0; i < n; i++)
        if (fabs(d->v[V_wheel_h0 + i]) > s->h_max[i])
            return parameter_error(r, d, V_wheel_h0, "|h0| <= wheel_h_max for each wheel");
    const double *ax[3] = {p->ax, p->ay, p->az};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double sum = 0.0;
            for (int w = 0; w < n; w++) sum += p->jw[w] * ax[i][w] * ax[j][w];
            p->Jp[3 * i + j] = p->J[3 * i + j] - sum;
        }
    if (!positive_definite(p->Jp))
        return parameter_error(r, d, V_wheel_J, "small enough that J_B - sum Jw a a^T (the body without the "
                               "rotors' spin inertia) stays positive definite");
    rot_inv3(p->Jp, p->Jpi);
    for (int i = 0; i < n; i++) {
        const double a[3] = {p->ax[i], p->ay[i], p->az[i]};
        double Ja[3];
        rot_mv(p->Jpi, a, Ja);
        s->stick[i] = 1.0 / (1.0 / p->jw[i] + rot_dot(a, Ja));
    }
    s->has_friction = s->has_coulomb || p->viscous;
    return 0;
}

static int check_orbit(const ModelData *d, Report *r, double r0[3], double v0[3])
{
    const double a = P(orbit_a), e = P(orbit_e), inc = P(orbit_i_deg);
    if (!(0.0 <= e && e < 1.0)) return parameter_error(r, d, V_orbit_e, "0 <= e < 1");
    if (a <= 0.0 || a * (1.0 - e) <= R_EARTH)
        return parameter_error(r, d, V_orbit_a, "a (1 - e) > R_EARTH = %.0f m (perigee above the Earth's surface; "
                               "e = %g)", R_EARTH, e);
    if (a * (1.0 + e) >= HILL_RADIUS)
        return parameter_error(r, d, V_orbit_a, "a (1 + e) < %.3g m (apogee inside the Earth's Hill sphere, where a "
                               "two-body + J2 orbit means something; e = %g)", HILL_RADIUS, e);
    if (!(0.0 <= inc && inc <= 180.0)) return parameter_error(r, d, V_orbit_i_deg, "0 to 180 deg");
    orbit_elements_to_rv(a, e, inc * DEG, P(orbit_raan_deg) * DEG, P(orbit_argp_deg) * DEG, P(orbit_nu_deg) * DEG,
                         MU_EARTH, r0, v0);
    return 0;
}

/* q_BI and w_BI_B from att0_frame, att0_euler_seq, att0_euler_deg (or q0), w0_BI_B_rpm and
   w0_relative_to_att0_frame at the initial orbit state */
static int initial_attitude(const ModelData *d, Report *r, const double r0[3], const double v0[3], int j2_on,
                            double q_BI[4], double w[3])
{
    const double frame = P(att0_frame), seq = P(att0_euler_seq);
    if (!(frame == 0.0 || frame == 1.0 || frame == 2.0))
        return parameter_error(r, d, V_att0_frame, "0 (orbit frame), 1 (inertial) or 2 (LVLH)");
    double q_BA[4];
    if (seq == 0.0) {
        if (rot_qnorm(d->v + V_q0) == 0.0) return parameter_error(r, d, V_q0, "a non-zero quaternion (it is normalised)");
        rot_qnormalize(d->v + V_q0, q_BA);
    } else if (seq == (int)seq && rot_euler_valid((int)seq)) {
        double t[3];
        for (int i = 0; i < 3; i++) t[i] = d->v[V_att0_euler_deg + i] * DEG;
        rot_quat_from_euler((int)seq, t, q_BA);
    } else {
        return parameter_error(r, d, V_att0_euler_seq, "0 (use q0) or one of 123, 132, 213, 231, 312, 321, 121, 131, "
                               "212, 232, 313, 323");
    }
    double offset[3];
    for (int i = 0; i < 3; i++) offset[i] = d->v[V_att0_offset_deg + i] * DEG;
    const double angle = rot_norm(offset);
    if (angle > 0.0) {      /* a frame rotation about the offset's axis: C_BA <- C(q_off) C_BA */
        double q_off[4];
        rot_quat_from_axis_angle(offset, angle, q_off);
        rot_qmul(q_off, q_BA, q_BA);
    }
    for (int i = 0; i < 3; i++) w[i] = d->v[V_w0_BI_B_rpm + i] * RPM;
    if (frame == 1.0) {
        for (int i = 0; i < 4; i++) q_BI[i] = q_BA[i];
        return 0;
    }
    double C_OI[9], C_AI[9], q_AI[4];
    frames_orbit_frame(r0, v0, C_OI);
    if (frame == 0.0) memcpy(C_AI, C_OI, sizeof C_AI);
    else frames_lvlh_frame(r0, v0, C_AI);
    rot_quat_from_dcm(C_AI, q_AI);
    rot_qmul(q_BA, q_AI, q_BI);
    if (P(w0_relative_to_att0_frame) != 0.0) {
        /* w_BI = w_BA + C_BA w_AI: the frame turns with the orbit frame, w_OI in O axes; in L
           axes (x_L = y_O, y_L = -z_O, z_L = -x_O) the same vector is (w_y, -w_z, -w_x) */
        double w_OI[3], w_AI[3], C_BA[9], u[3];
        plant_orbit_frame_rate(r0, v0, C_OI, j2_on, w_OI);
        if (frame == 0.0) memcpy(w_AI, w_OI, sizeof w_AI);
        else {
            w_AI[0] = w_OI[1];
            w_AI[1] = -w_OI[2];
            w_AI[2] = -w_OI[0];
        }
        rot_dcm(q_BA, C_BA);
        rot_mv(C_BA, w_AI, u);
        rot_add(w, u, w);
    }
    return 0;
}

/* ------------------------------------------------------------------ outputs */

static void outputs(ModelData *d)
{
    const ModelState *s = &d->m;
    const PlantConfig *p = &s->cfg;
    const PlantGrid *g = &s->grid;
    const double *y = s->y;
    const int n = p->n;
    /* the output time in the grid's interval: on the lattice in half sub-steps (the points
       themselves at u = 0 and 1), else in seconds */
    const double u = s->rem == 0.0 ? (double)(2 * (s->N - g->k * g->m)) / (double)(2 * g->m)
                                   : ((double)(s->N - g->k * g->m) * s->dt + s->rem) / g->T;
    double r[3], v[3], B_I[3], r_sun[3];
    plant_grid_state(g, u, r, v, B_I, r_sun);
    double w[3], c[9], B_B[3], C_OI[9], bo[9], q_BO[4];
    plant_body_rate(p, y, w);
    rot_dcm(y, c);
    rot_mv(c, B_I, B_B);
    /* C_BO = C_BI C_OI^T */
    frames_orbit_frame(r, v, C_OI);
    rot_transpose(C_OI, bo);
    rot_mm(c, bo, bo);
    rot_quat_from_dcm(bo, q_BO);
    for (int i = 0; i < 4; i++) d->v[V_q_BI + i] = y[i];
    for (int i = 0; i < 3; i++) {
        d->v[V_w_BI_B + i] = w[i];
        d->v[V_r_I + i] = r[i];
        d->v[V_v_I + i] = v[i];
        d->v[V_B_B + i] = B_B[i];
    }
    const double sx = r_sun[0] - r[0], sy = r_sun[1] - r[1], sz = r_sun[2] - r[2];
    const double sn = sqrt(sx * sx + sy * sy + sz * sz);
    const double sun[3] = {sx / sn, sy / sn, sz / sn};
    rot_mv(c, sun, d->v + V_sun_B);
    d->v[V_illumination] = shadow_illumination(r, r_sun);
    double om[PLANT_MAX_WHEELS];
    plant_wheel_speeds(p, y, w, om);
    for (int i = 0; i < PLANT_MAX_WHEELS; i++) {
        d->v[V_w_wheel + i] = i < n ? om[i] : 0.0;
        d->v[V_h_wheel + i] = i < n ? y[PLANT_NB + i] : 0.0;
        d->v[V_tau_wheel + i] = i < n ? s->tau_avg[i] : 0.0;
    }
    for (int i = 0; i < 3; i++) d->v[V_m_B + i] = s->m_B[i];
    rot_cross(s->m_B, B_B, d->v + V_tau_mtq_B);
    plant_external_torque(p, c, s->e, s->m_res, d->v + V_tau_dist_B);
    rot_mtv(c, y + 4, d->v + V_H_I);
    d->v[V_E_kin] = plant_kinetic_energy(p, y, w);
    for (int i = 0; i < 4; i++) d->v[V_q_BO + i] = q_BO[i];
    rot_euler_from_dcm(123, bo, d->v + V_euler123_BO);
    double w_OI[3], w_OB[3];
    plant_orbit_frame_rate(r, v, C_OI, s->j2_on, w_OI);
    rot_mv(bo, w_OI, w_OB);
    rot_sub(w, w_OB, d->v + V_w_BO_B);
    rot_qmul(q_BO, s->q_OL, d->v + V_q_BL);
    rot_qpositive(d->v + V_q_BL, d->v + V_q_BL);
    /* C_BL = C_BO C_LO^T relabels the columns (x_L = y_O, y_L = -z_O, z_L = -x_O) */
    const double bl[9] = {bo[1], -bo[2], -bo[0], bo[4], -bo[5], -bo[3], bo[7], -bo[8], -bo[6]};
    rot_euler_from_dcm(121, bl, d->v + V_euler121_BL);
    /* nadir angle of the axis a: nadir = -x_O, and x_O in B (z) is C_BO's first column */
    const double *a = s->nadir, z[3] = {bo[0], bo[3], bo[6]};
    double nx[3];
    rot_cross(a, z, nx);
    d->v[V_nadir_angle] = atan2(sqrt(nx[0] * nx[0] + nx[1] * nx[1] + nx[2] * nx[2]),
                                -(a[0] * z[0] + a[1] * z[1] + a[2] * z[2]));
}

/* ------------------------------------------------------------------ init */

/* the motor torques for a sub-step of length hs: a degraded wheel delivers wheel_torque_scale
   times a healthy wheel's (the clipped command), a stuck one none (the lock holds its rotor) */
static void motor_torques(const ModelData *d, const ModelState *s, double hs, double tau[])
{
    for (int i = 0; i < s->cfg.n; i++) {
        const int off = d->v[V_wheel_failed + i] != 0.0 || d->v[V_wheel_stuck + i] != 0.0;
        const double cmd = d->v[V_wheel_torque_scale + i] * rot_clamp(d->v[V_tau_w_cmd + i], s->tau_max[i]);
        tau[i] = plant_motor_torque(cmd, off, s->tau_max[i], s->y[PLANT_NB + i], s->h_max[i], hs);
    }
}

/* A stuck rotor turns with the body: after every sub-step (and when the lock engages) the
   internal impulse dh = -Omega / (1/Jw + a^T J_p^-1 a) (wheels.c) brings its relative speed back
   to zero, H_B unchanged. The impulses are added to imp[] (for tau_wheel). With several stuck
   wheels each is stopped in turn: exact when their axes are J_p^-1-orthogonal (the CONASAT
   wheels), otherwise the others' small remainder is taken at the next sub-step. */
static int lock_stuck(const ModelData *d, ModelState *s, double imp[])
{
    const PlantConfig *p = &s->cfg;
    int any = 0;
    for (int k = 0; k < p->n; k++) {
        if (d->v[V_wheel_stuck + k] == 0.0) continue;
        double w[3], om[PLANT_MAX_WHEELS];
        plant_body_rate(p, s->y, w);
        plant_wheel_speeds(p, s->y, w, om);
        const double dh = plant_stick_impulse(om[k], s->stick[k]);
        s->y[PLANT_NB + k] += dh;
        imp[k] += dh;
        any = 1;
    }
    return any;
}

/* wheel_torque_scale in [0, 1] */
static int check_inputs(const ModelData *d, Report *r)
{
    for (int i = 0; i < PLANT_MAX_WHEELS; i++) {
        const double x = d->v[V_wheel_torque_scale + i];
        if (!(0.0 <= x && x <= 1.0)) return input_error(r, d, V_wheel_torque_scale, "0 to 1 (the fraction delivered)");
    }
    return 0;
}

static void dipole(const ModelData *d, ModelState *s)
{
    for (int i = 0; i < 3; i++) s->m_B[i] = rot_clamp(d->v[V_m_cmd_B + i], s->mtq_max[i]);
}

int model_init(ModelData *d, double t0, Report *r)
{
    (void)t0;   /* the model counts time from its start, whatever t0 */
    ModelState *s = &d->m;
    memset(s, 0, sizeof *s);
    PlantConfig *p = &s->cfg;
    if (check_inertia(d, r, p->J) || check_wheels(d, r, s)) return 1;
    for (int i = 0; i < 3; i++)
        if (d->v[V_mtq_dipole_max + i] < 0.0) return parameter_error(r, d, V_mtq_dipole_max, ">= 0 per axis");
    if (P(aero_area) < 0.0) return parameter_error(r, d, V_aero_area, ">= 0");
    if (P(aero_cd) < 0.0) return parameter_error(r, d, V_aero_cd, ">= 0");
    const double dt = P(integrator_step);
    if (!(dt > 0.0)) return parameter_error(r, d, V_integrator_step, "> 0 s");
    const double m = P(env_period) <= ENV_PERIOD_MAX ? whole_multiple(P(env_period), dt) : 0.0;
    if (m == 0.0)
        return parameter_error(r, d, V_env_period, "a whole multiple (1, 2, ...) of integrator_step = %g s, at most "
                               "%g s (the orbit's RK4 step and the interpolation interval)", dt, ENV_PERIOD_MAX);
    if (m > MAX_M)   /* sub-steps are counted in 64-bit integers, exactly up to 2^53 */
        return parameter_error(r, d, V_env_period, "at most 2^53 times integrator_step = %g s", dt);
    s->dt = dt;
    if (rot_norm(d->v + V_nadir_axis_B) == 0.0) return parameter_error(r, d, V_nadir_axis_B, "a non-zero vector");
    rot_unit(d->v + V_nadir_axis_B, s->nadir);
    double jd0;
    if (ts_jd_from_iso(d->s[S_epoch_utc], &jd0))
        return parameter_error(r, d, V_epoch_utc, "an ISO 8601 UTC time 'YYYY-MM-DDTHH:MM:SS[.fff]Z'");
    const double year = ts_decimal_year(jd0);
    if (!(GEO_YEAR_MIN <= year && year <= GEO_YEAR_MAX))
        return parameter_error(r, d, V_epoch_utc, "a date within the geomagnetic model's range %.0f to %.0f",
                               GEO_YEAR_MIN, GEO_YEAR_MAX);
    double r0[3], v0[3], q_BI[4], w0[3];
    if (check_orbit(d, r, r0, v0)) return 1;
    PlantGrid *g = &s->grid;
    const double kind = P(field_model), degree = P(igrf_degree);
    if (!(kind == 0.0 || kind == 1.0)) return parameter_error(r, d, V_field_model, "0 (IGRF) or 1 (tilted dipole)");
    if (!(1.0 <= degree && degree <= GEO_MAX_DEGREE))
        return parameter_error(r, d, V_igrf_degree, "1 to %d", GEO_MAX_DEGREE);
    geo_init(&g->field, (int)kind, (int)degree);
    s->j2_on = P(j2_on) != 0.0;
    if (initial_attitude(d, r, r0, v0, s->j2_on, q_BI, w0)) return 1;

    /* constants */
    for (int i = 0; i < 3; i++) {
        s->m_res[i] = P(residual_dipole_on) != 0.0 ? d->v[V_m_residual_B + i] : 0.0;
        s->mtq_max[i] = d->v[V_mtq_dipole_max + i];
        p->cp[i] = d->v[V_aero_cp_B + i];
    }
    const double aero_k = P(aero_on) != 0.0 ? 0.5 * P(aero_cd) * P(aero_area) : 0.0;
    p->gg_on = P(gravity_gradient_on) != 0.0;
    p->aero_on = aero_k != 0.0;
    p->J_diag = p->J[1] == 0.0 && p->J[2] == 0.0 && p->J[3] == 0.0 && p->J[5] == 0.0 && p->J[6] == 0.0 && p->J[7] == 0.0;
    p->Jp_diag = p->Jpi[1] == 0.0 && p->Jpi[2] == 0.0 && p->Jpi[3] == 0.0 && p->Jpi[5] == 0.0 && p->Jpi[6] == 0.0
                 && p->Jpi[7] == 0.0;
    p->gg_diag[0] = p->J[8] - p->J[4];
    p->gg_diag[1] = p->J[0] - p->J[8];
    p->gg_diag[2] = p->J[4] - p->J[0];
    /* LVLH relative to the orbit frame is a fixed relabelling: q_BL = q_BO (x) q_OL */
    const double C_LO[9] = {0.0, 1.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0};
    rot_quat_from_dcm(C_LO, s->q_OL);
    rot_qconj(s->q_OL, s->q_OL);

    /* the grid: its first interval */
    g->jd0 = jd0;
    g->m = (int64_t)m;
    g->T = m * dt;
    g->aero_k = aero_k;
    g->j2_on = s->j2_on;
    g->gg_on = p->gg_on;
    g->corotating = P(aero_corotating) != 0.0;
    double r1[3], v1[3];
    if (plant_grid_point(g, 0, r0, v0, &g->p0)) return field_error(r, s, 0);
    orbit_rk4_step(r0, v0, g->T, g->j2_on, r1, v1);
    if (plant_grid_point(g, 1, r1, v1, &g->p1)) return field_error(r, s, 1);
    plant_grid_coefficients(g);

    /* the state at t0 (a wheel stuck from the start is locked at once) */
    if (check_inputs(d, r)) return 1;
    plant_initial_state(p, q_BI, w0, d->v + V_wheel_h0, s->y);
    double imp[PLANT_MAX_WHEELS] = {0.0};
    lock_stuck(d, s, imp);
    memcpy(s->e, g->p0.env, sizeof s->e);
    motor_torques(d, s, dt, s->tau_avg);
    dipole(d, s);
    outputs(d);
    return 0;
}

/* ------------------------------------------------------------------ step */

int model_step(ModelData *d, double t, double h, Report *r)
{
    ModelState *s = &d->m;
    PlantConfig *p = &s->cfg;
    PlantGrid *g = &s->grid;
    const int n_w = p->n;
    const double dt = s->dt, whole = whole_multiple(h, dt);
    /* the lattice: whole sub-steps from a lattice point */
    const int lattice = whole > 0.0 && s->rem == 0.0;
    const double n_sub = whole > 0.0 ? whole : ceil(h / dt);
    if (n_sub > MAX_SUBSTEPS) {
        char a[NUM_TEXT];
        return input_value_error(r, "communication step size", h, "at most %d RK4 sub-steps of integrator_step = "
                                 "%g s (%s s)", MAX_SUBSTEPS, dt, fmt_g9(a, MAX_SUBSTEPS * dt));
    }
    const int64_t n = (int64_t)n_sub;
    const double hs = lattice ? dt : h / n_sub;
    if (check_inputs(d, r)) return 1;
    double imp[PLANT_MAX_WHEELS] = {0.0};
    const int stuck = lock_stuck(d, s, imp);   /* a lock engaged since the last step acts at once */
    dipole(d, s);
    double m_tot[3];
    rot_add(s->m_B, s->m_res, m_tot);
    double tau[PLANT_MAX_WHEELS], tau_w[PLANT_MAX_WHEELS], acc[PLANT_MAX_WHEELS] = {0.0};
    double om0[PLANT_MAX_WHEELS], om1[PLANT_MAX_WHEELS], w[3];
    motor_torques(d, s, hs, tau);
    /* Without friction a rotor's momentum changes by its motor torque alone; when no limit is
       reached within the step, the motor torque is the same at every sub-step. */
    int constant = !s->has_friction && !stuck;
    const double span = n_sub * hs;
    for (int i = 0; constant && i < n_w; i++)
        if (!(fabs(s->y[PLANT_NB + i] + span * tau[i]) < s->h_max[i] * (1.0 - 1e-9))) constant = 0;
    memcpy(tau_w, tau, sizeof tau_w);
    const int64_t N0 = s->N;
    const double rem0 = s->rem;
    for (int64_t i = 0; i < n; i++) {
        double e1[9], e2[9];
        if (lattice) {
            int64_t j = s->N - g->k * g->m;
            if (j == g->m) {
                if (plant_grid_advance(g)) return field_error(r, s, g->k + 2);
                j = 0;
            }
            plant_grid_env(g, (double)(2 * j + 2) / (double)(2 * g->m), e2);
            plant_grid_env(g, (double)(2 * j + 1) / (double)(2 * g->m), e1);
        } else {
            /* the stage times in the interval, in seconds: the middle and the end of sub-step i */
            const double x[2] = {(double)i * hs + 0.5 * hs, (double)(i + 1) * hs};
            double *e[2] = {e1, e2};
            for (int st = 0; st < 2; st++) {
                double tau_k = (double)(N0 - g->k * g->m) * dt + rem0 + x[st];
                if (tau_k > g->T) {
                    if (plant_grid_advance(g)) return field_error(r, s, g->k + 2);
                    tau_k = (double)(N0 - g->k * g->m) * dt + rem0 + x[st];
                }
                plant_grid_env(g, tau_k / g->T, e[st]);
            }
        }
        if (!constant) {
            motor_torques(d, s, hs, tau);
            for (int k = 0; k < n_w; k++) acc[k] += tau[k];
            if (s->has_coulomb) {  /* the friction sign frozen at the sub-step's start */
                plant_body_rate(p, s->y, w);
                plant_wheel_speeds(p, s->y, w, om0);
                for (int k = 0; k < n_w; k++) tau_w[k] = tau[k] + plant_coulomb_torque(om0[k], tau[k], s->coulomb[k]);
            } else {
                memcpy(tau_w, tau, sizeof tau_w);
            }
        }
        plant_rk4(p, s->y, hs, tau_w, m_tot, s->e, e1, e2);
        memcpy(s->e, e2, sizeof s->e);
        if (lattice) s->N += 1;
        if (stuck) lock_stuck(d, s, imp);
        if (s->has_coulomb) {  /* stop the rotors that friction brought to rest */
            plant_body_rate(p, s->y, w);
            plant_wheel_speeds(p, s->y, w, om1);
            for (int k = 0; k < n_w; k++)
                if (s->coulomb[k] != 0.0 && plant_sticks(om0[k], om1[k], tau[k], s->coulomb[k]))
                    s->y[PLANT_NB + k] += plant_stick_impulse(om1[k], s->stick[k]);
        }
    }
    if (!lattice) {
        /* the time reached, past the lattice point N0: back on the lattice within MULTIPLE */
        const double x = rem0 + h, q = x / dt, nq = py_round(q);
        if (fabs(x - nq * dt) <= MULTIPLE * x) {
            s->N = N0 + (int64_t)nq;
            s->rem = 0.0;
        } else {
            const double nf = floor(q);
            s->N = N0 + (int64_t)nf;
            s->rem = x - nf * dt;
        }
    }
    double sum = 0.0;
    for (int i = 0; i < PLANT_NB + n_w; i++) sum += s->y[i];
    if (!isfinite(sum)) {   /* diverged (e.g. a stiff friction or an absurd rate): say so */
        char a[NUM_TEXT], b[NUM_TEXT];
        return model_error(r, "parameter integrator_step = %s s is too large for this motion: the attitude "
                           "integration diverged in the step from t = %s s (reduce it, the wheel friction "
                           "wheel_viscous / wheel_coulomb or the initial rate w0_BI_B_rpm)",
                           fmt_repr(a, dt), fmt_repr(b, t));
    }
    /* a stuck rotor's torque is the lock's: its impulses over the step */
    for (int k = 0; k < n_w; k++) s->tau_avg[k] = constant ? tau[k] : imp[k] != 0.0 ? acc[k] / n_sub + imp[k] / span : acc[k] / n_sub;
    outputs(d);
    return 0;
}
