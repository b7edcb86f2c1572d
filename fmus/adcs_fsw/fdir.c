/* fdir.c: failure detection and isolation of the reaction wheels and of the gyro, the
   magnetometer and the sun sensors (README, "Failure detection, isolation and recovery").

   ------------------------------------------------------------------ wheels

   A wheel's absolute spin momentum is measured as h = Jw (Omega_tach + a . w), Omega_tach the
   tachometer's speed relative to the body, w the body rate (gyro minus estimated bias). The
   motor torque is its rate, dh/dt = tau (the plant's law), and the command of cycle j acts over
   [t_j, t_j + P) (zero-order hold). So over a window of n cycles from t_0 to t_n the residual
   of the mean of r_j = (h_(j+1) - h_j) / P - tau_cmd,j is the difference of two impulses:

       D = h(t_n) - h(t_0)  (delivered),     C = sum_j tau_cmd,j P  (commanded),

   without a derivative of the noisy speed. D's noise is sqrt(2) sigma_h, sigma_h = Jw sigma_tach
   (a tachometer reading's noise), whatever the window's length. A window is tested only when
   |C| >= k sqrt(2) sigma_h (the command large enough to see: the ratio below is then known to
   1/k), and when no reading of it came within 2 % of h_max (the plant's momentum limit cuts the
   torque there). It closes after n cycles if C is that large by then, else when it is, or
   untested after n_max cycles: a small steady command (holding the attitude against a
   disturbance) is tested over a longer window. Then rho = D / C, the fraction delivered.
   rho < `ratio` fails the window, a tested window at or above it clears the count, and
   `persistence` failing windows in a row declare the wheel
   failed, with the cause: stuck when the last window's mean |Omega_tach| is below
   `stuck_speed` (a rotor locked to the body), else no torque when the fraction delivered over
   the m failing windows together, rho_m = sum D sign(C) / sum |C| (one window's rho is known only
   to 1/k), is within 3 sigma of zero, sigma = sqrt(m) sqrt(2) sigma_h / sum |C| (so: sum D sign(C)
   below 3 sqrt(m) sqrt(2) sigma_h), else below half its command (a wheel delivering 30 % is then
   told from a dead one at the smallest tested command with m = 3: 2.2 sigma from the threshold,
   not the 0.5 sigma of one window against 1/4). A declared failure holds (a ground decision
   clears it, not the software). */
#include <math.h>

#include "rotation.h"
#include "state.h"

#define H_MARGIN 0.98           /* of h_max: readings above it block the window */
#define NO_TORQUE_SIGMA 3.0     /* rho_m within this many sigma of zero: no torque */
#define DRIFT_RISE_WINDOWS 60   /* the gyro drift test's: from half its threshold to beyond it */

void fsw_wheel_fdir_init(FswWheelFdir *f, int on, int64_t n, int64_t n_max, int persistence, double sigma_h,
                         double k_sigma, double ratio, double stuck_speed)
{
    f->on = on;
    f->n = n;
    f->n_max = n_max;
    f->persistence = persistence;
    f->sigma_d = sqrt(2.0) * sigma_h;
    f->c_min = k_sigma * f->sigma_d;
    f->ratio = ratio;
    f->stuck_speed = stuck_speed;
    for (int k = 0; k < FSW_MAX_WHEELS; k++) {
        f->health[k] = FSW_WHEEL_OK;
        f->open[k] = 0;
        f->fails[k] = 0;
        f->rho[k] = 1.0;
        f->d_fail[k] = 0.0;
    }
}

/* the window of wheel k starts at this reading */
static void start(FswWheelFdir *f, int k, double h)
{
    f->open[k] = 1;
    f->count[k] = 0;
    f->blocked[k] = 0;
    f->h0[k] = h;
    f->cmd[k] = 0.0;
    f->speed[k] = 0.0;
}

int fsw_wheel_fdir_update(FswWheelFdir *f, int n_w, const double h[], const double omega[], const double tau_prev[],
                          const double h_max[], double P)
{
    int declared = 0;
    if (!f->on) return 0;
    for (int k = 0; k < n_w; k++) {
        if (f->health[k] != FSW_WHEEL_OK) continue;
        if (!f->open[k]) {
            start(f, k, h[k]);
            continue;
        }
        f->cmd[k] += tau_prev[k] * P;
        f->speed[k] += fabs(omega[k]);
        f->count[k] += 1;
        if (fabs(h[k]) > H_MARGIN * h_max[k]) f->blocked[k] = 1;
        const double C = f->cmd[k], D = h[k] - f->h0[k];
        const int large = fabs(C) >= f->c_min;
        if (f->count[k] < f->n || (!large && f->count[k] < f->n_max)) continue;
        if (!f->blocked[k] && large) {
            f->rho[k] = D / C;
            if (f->rho[k] >= f->ratio) {
                f->fails[k] = 0;
                f->d_fail[k] = 0.0;
            } else {
                f->d_fail[k] += C > 0.0 ? D : -D;   /* sum |C| rho: the windows' rho weighted by |C| */
                if (++f->fails[k] >= f->persistence) {
                    f->health[k] = f->speed[k] / (double)f->count[k] < f->stuck_speed ? FSW_WHEEL_STUCK
                                 : f->d_fail[k] < NO_TORQUE_SIGMA * f->sigma_d * sqrt((double)f->fails[k])
                                     ? FSW_WHEEL_NO_TORQUE
                                 : FSW_WHEEL_LOW_TORQUE;
                    declared |= 1 << k;
                }
            }
        }
        start(f, k, h[k]);
    }
    return declared;
}

const char *fsw_wheel_health_name(int code)
{
    static const char *const NAMES[] = {"ok", "no torque", "stuck", "below half its command", "telecommanded"};
    return code >= 0 && code <= FSW_WHEEL_TELECOMMAND ? NAMES[code] : "?";
}

/* ------------------------------------------------------------------ sensors

   The gyro, the magnetometer and the six sun sensors (README, "Sensor FDIR"). Each has its own
   tests, run while the MEKF runs; the first that declares gives the cause, with the sensors
   FMU's fault codes:

   - frozen (1 stuck, 2 zero): the reading bit for bit the previous one for n_frozen cycles
     (a noisy sensor never repeats itself); all components zero is the zero output. All six sun
     currents at zero count only while the onboard orbit and sun put the spacecraft in deep
     sunlight (zeros are the eclipse's reading otherwise);
   - noise increase (4): over a window of n_win cycles, the mean square second difference
     e_k = x_k - 2 x_(k-1) + x_(k-2) (minus, for the gyro, what the commanded wheel torques
     explain: the rate's own change is smooth, a torque step is not) against its white-noise
     value 6 sigma^2 (6 sigma^2 I_j^2 for a sun current, whose noise is relative): a ratio
     above `ratio` fails the window;
   - bias jump (3): the magnetometer's window mean of |B_meas| - |B_model| beyond mag_norm_tol;
     the sun sensors' window mean of the largest min(I_+, I_-) of an opposite pair (a single
     sun lights at most one face of a pair; cube normals only) beyond css_pair_tol; the gyro's
     attitude, propagated over the window from one single-frame attitude to the next, off the
     second by more than gyro_rate_tol x the window's length (only while the magnetometer and
     the sun sensors pass their own tests); and, faster, the gyro's drift: the measured sun and
     field directions both turned away from the converged filter's attitude (below).
   `persistence` failing windows in a row declare; a window that passes clears the count. */

static void sensor_reset_windows(FswSensorTest *t)
{
    t->e2 = t->ref = t->b_sum = 0.0;
    t->n_e = t->n_b = 0;
}

void fsw_sensor_fdir_init(FswSensorFdir *f, int on, int64_t n_frozen, int64_t n_win, int persistence, double ratio,
                          const double sigma[FSW_N_SENSORS], double mag_norm_tol, double css_pair_tol,
                          double gyro_rate_tol, int64_t n_drift, double drift_tol)
{
    f->on = on;
    f->n_frozen = n_frozen;
    f->n_win = n_win;
    f->persistence = persistence;
    f->ratio = ratio;
    for (int i = 0; i < FSW_N_SENSORS; i++) {
        FswSensorTest *t = &f->s[i];
        f->var6[i] = 6.0 * sigma[i] * sigma[i];
        t->health = FSW_SENSOR_OK;
        t->frozen = t->n_hist = t->noise_fails = t->bias_fails = 0;
        sensor_reset_windows(t);
    }
    f->mag_norm_tol = mag_norm_tol;
    f->css_pair_tol = css_pair_tol;
    f->gyro_rate_tol = gyro_rate_tol;
    f->g_open = 0;
    f->n_drift = n_drift;
    f->drift_tol = drift_tol;
    f->d_n = 0;
    f->d_sun = f->d_field = 0.0;
    f->d_rise = 0;
}

/* a window's verdict: 1 declared (persistence reached) */
static int verdict(int failed, int *fails, int persistence)
{
    *fails = failed ? *fails + 1 : 0;
    return *fails >= persistence;
}

/* the frozen test of a reading x of n components; 1 declared (t->health set) */
static int frozen_test(FswSensorFdir *f, FswSensorTest *t, const double *x, int n, int zeros_allowed)
{
    int same = t->n_hist > 0, zero = 1;
    for (int i = 0; i < n; i++) {
        same = same && x[i] == t->x1[i];
        zero = zero && x[i] == 0.0;
    }
    t->frozen = same && !(zero && zeros_allowed) ? t->frozen + 1 : 0;
    if (t->frozen < f->n_frozen) return 0;
    t->health = zero ? FSW_SENSOR_ZERO : FSW_SENSOR_STUCK;
    return 1;
}

/* the second-difference noise test; `rel` scales the noise by each component (sun currents);
   expected: the part of the second difference that is not noise (NULL: none) */
static int noise_test(FswSensorFdir *f, int i, const double *x, int n, int rel, int usable, const double *expected)
{
    FswSensorTest *t = &f->s[i];
    if (usable && t->n_hist >= 2) {
        for (int j = 0; j < n; j++) {
            double e = x[j] - 2.0 * t->x1[j] + t->x2[j];
            if (expected) e -= expected[j];
            t->e2 += e * e;
            t->ref += f->var6[i] * (rel ? x[j] * x[j] : 1.0);
        }
        t->n_e += 1;
    }
    if (t->n_e < f->n_win) return 0;
    const int failed = t->e2 > f->ratio * t->ref;
    t->ratio_last = t->ref > 0.0 ? t->e2 / t->ref : 0.0;
    t->e2 = t->ref = 0.0;
    t->n_e = 0;
    if (!verdict(failed, &t->noise_fails, f->persistence)) return 0;
    t->health = FSW_SENSOR_NOISE;
    return 1;
}

/* a bias test's window of the per-cycle statistic x against tol (|mean| > tol fails) */
static int bias_test(FswSensorFdir *f, FswSensorTest *t, double x, double tol)
{
    t->b_sum += x;
    t->n_b += 1;
    if (t->n_b < f->n_win) return 0;
    const double mean = t->b_sum / (double)t->n_b;
    t->b_sum = 0.0;
    t->n_b = 0;
    t->bias_last = mean;
    if (!verdict(fabs(mean) > tol, &t->bias_fails, f->persistence)) return 0;
    t->health = FSW_SENSOR_BIAS;
    return 1;
}

static void remember(FswSensorTest *t, const double *x, int n)
{
    for (int j = 0; j < n; j++) {
        t->x2[j] = t->x1[j];
        t->x1[j] = x[j];
    }
    if (t->n_hist < 2) t->n_hist += 1;
}

int fsw_sensor_fdir_update(FswSensorFdir *f, const FswSensorInputs *in)
{
    if (!f->on) return 0;
    int declared = 0;
    FswSensorTest *g = &f->s[FSW_GYRO], *m = &f->s[FSW_MAG], *c = &f->s[FSW_CSS];
    if (g->health == FSW_SENSOR_OK) {
        if (frozen_test(f, g, in->gyro, 3, 0) || noise_test(f, FSW_GYRO, in->gyro, 3, 0, 1, in->gyro_d2))
            declared |= 1 << FSW_GYRO;
        remember(g, in->gyro, 3);
    }
    if (m->health == FSW_SENSOR_OK) {
        const double norm = rot_norm(in->mag);
        if (frozen_test(f, m, in->mag, 3, 0) || noise_test(f, FSW_MAG, in->mag, 3, 0, 1, NULL)
            || (norm > 0.0 && bias_test(f, m, norm - in->B_model_norm, f->mag_norm_tol)))
            declared |= 1 << FSW_MAG;
        remember(m, in->mag, 3);
    }
    if (c->health == FSW_SENSOR_OK) {
        double pair = 0.0;
        for (int j = 0; j < 3; j++) {
            const double low = in->css[2 * j] < in->css[2 * j + 1] ? in->css[2 * j] : in->css[2 * j + 1];
            if (low > pair) pair = low;
        }
        const int frozen = frozen_test(f, c, in->css, 6, !in->lit_model);
        /* frozen currents that no single sun lights (two opposite faces) are a bias in the dark,
           where the cells' relative noise vanishes, not a stuck sensor */
        if (frozen && in->cube && pair > f->css_pair_tol) c->health = FSW_SENSOR_BIAS;
        if (frozen || noise_test(f, FSW_CSS, in->css, 6, 1, in->css_lit && c->lit1 && c->lit2, NULL)
            || (in->cube && bias_test(f, c, pair, f->css_pair_tol)))
            declared |= 1 << FSW_CSS;
        remember(c, in->css, 6);
        c->lit2 = c->lit1;
        c->lit1 = in->css_lit;
    }
    /* the MEKF's gate: with the gyro healthy, a vector left out alone while the other is taken,
       for as long as the bias tests' windows take to declare (n_win x persistence cycles), is
       its sensor's bias: the gyro and the other vector agree on an attitude it does not fit. It
       sees what the norm test cannot, a magnetometer bias normal to the field */
    const int64_t n_vote = f->n_win * (int64_t)f->persistence;
    if (g->health == FSW_SENSOR_OK && m->health == FSW_SENSOR_OK && in->blame[FSW_MAG] >= n_vote) {
        m->health = FSW_SENSOR_BIAS;
        declared |= 1 << FSW_MAG;
    }
    if (g->health == FSW_SENSOR_OK && c->health == FSW_SENSOR_OK && in->blame[FSW_CSS] >= n_vote) {
        c->health = FSW_SENSOR_BIAS;
        declared |= 1 << FSW_CSS;
    }
    /* gyro against the single-frame attitudes, while the magnetometer and sun sensors pass */
    const int vectors_ok = m->health == FSW_SENSOR_OK && c->health == FSW_SENSOR_OK && !m->noise_fails
                           && !m->bias_fails && !c->noise_fails && !c->bias_fails;
    if (g->health != FSW_SENSOR_OK || !vectors_ok || !in->q_meas || !in->w_prev) {
        f->g_open = 0;
    } else if (f->g_open) {
        const double *w = in->w_prev, th = rot_norm(w) * in->P;
        if (th > 0.0) {
            double dq[4];
            rot_quat_from_axis_angle(w, th, dq);
            rot_qmul(dq, f->q_g, f->q_g);
        }
        if (++f->g_n >= f->n_win) {
            double qc[4], e[4];
            rot_qconj(f->q_g, qc);
            rot_qmul(in->q_meas, qc, e);
            g->bias_last = rot_rotation_angle(e) / ((double)f->g_n * in->P);
            if (verdict(g->bias_last > f->gyro_rate_tol, &g->bias_fails, f->persistence)) {
                g->health = FSW_SENSOR_BIAS;
                declared |= 1 << FSW_GYRO;
            }
            f->g_open = 0;
        }
    }
    /* the gyro's drift: the measured sun and field directions against those of the converged
       filter's attitude, which the gyro carries between updates. A rotation of the estimate
       away from the body (a gyro bias) turns both away; a fault of one vector sensor, only its
       own. Both residuals' means over n_drift cycles beyond drift_tol declare a bias jump, if the
       sun's mean was below half of it at most DRIFT_RISE_WINDOWS windows before: a jump that
       matters turns the estimate within seconds, while a vector sensor's undeclared fault (a
       magnetometer bias along no field direction yet) pulls the filter's estimate off the sun
       over hundreds of seconds, and blaming the gyro then loses the attitude. Faster still, the
       MEKF's innovation gate leaving out both vectors for n_drift cycles: a consistent filter
       gates one update in 270 000, and a vector sensor's fault gates only its own. */
    const int drift_on = g->health == FSW_SENSOR_OK && vectors_ok && in->sun_residual >= 0.0
                         && in->field_residual >= 0.0;
    if (drift_on && in->blame[FSW_GYRO] >= f->n_drift) {
        g->health = FSW_SENSOR_BIAS;
        declared |= 1 << FSW_GYRO;
    } else if (drift_on) {
        f->d_sun += in->sun_residual;
        f->d_field += in->field_residual;
        if (++f->d_n >= f->n_drift) {
            const double n = (double)f->d_n;
            if (f->d_sun / n > f->drift_tol && f->d_field / n > f->drift_tol && f->d_rise <= DRIFT_RISE_WINDOWS) {
                g->health = FSW_SENSOR_BIAS;
                declared |= 1 << FSW_GYRO;
            }
            f->d_rise = f->d_sun / n < 0.5 * f->drift_tol ? 0 : f->d_rise + 1;
            f->d_n = 0;
            f->d_sun = f->d_field = 0.0;
        }
    } else {
        f->d_n = 0;
        f->d_sun = f->d_field = 0.0;
        f->d_rise = 0;
    }
    if (g->health == FSW_SENSOR_OK && vectors_ok && in->q_meas && in->w_prev && !f->g_open) {
        for (int j = 0; j < 4; j++) f->q_g[j] = in->q_meas[j];
        f->g_n = 0;
        f->g_open = 1;
    }
    return declared;
}

const char *fsw_sensor_health_name(int code)
{
    static const char *const NAMES[] = {"ok", "stuck", "zero output", "bias jump", "noise increase"};
    return code >= 0 && code <= FSW_SENSOR_NOISE ? NAMES[code] : "?";
}

const char *fsw_sensor_name(int i)
{
    static const char *const NAMES[FSW_N_SENSORS] = {"gyro", "magnetometer", "sun sensors"};
    return NAMES[i];
}
