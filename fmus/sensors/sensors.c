/* sensors.c: the sensor suite's model core (model_init, model_step of fmus/fmi/model.h): six
   sampled sensors fed by the plant's truth, each with its faults.

   Sampling. Sensor s samples at t_k = t0 + k T_s (k = 0, 1, ...; T_s = `<s>_period`, t0 the
   start time) and holds its output between samples. A step from t to t + h takes every instant
   in [t, t + h), found with an integer counter and a tolerance of 1e-6 T_s for the rounding of
   t + h (never by comparing float times), with the inputs held at their values at t: all
   instants of one step see the same truth and the same fault code, so only the last of them
   decides the held output (the earlier ones are skipped; the noise of sample k is still sample
   k's, noise.c, so nothing depends on h). A sample taken at a communication point uses the
   truth at that very instant. At initialisation the outputs are sample 0 of the initial inputs;
   the first step takes sample 0 again, the same noise, with the inputs at t0.

   Faults (Integer inputs `*_fault`, read at each sample instant): 0 nominal, 1 stuck (the
   output keeps its value), 2 zero output (the star tracker: the identity quaternion), 3 bias
   jump (adds `*_fault_bias`), 4 noise increase (every noise sigma times
   `*_fault_noise_factor`); 3 and 4 are the measurements' (gyro.c .. star_tracker.c). GNSS
   outage: no fix at an instant where `gnss_outage` is true (`gnss_valid` false, the last fix
   held), whatever the fault code. The star tracker is sampled only when fitted (`st_on`);
   otherwise it outputs the identity quaternion and `st_valid` false.

   Checks beyond the wrapper's finiteness: the parameters of every sensor (its own file) and,
   at initialisation and at every step, the fault codes, sun_B a unit vector, the illumination
   in [0, 1] and, with the star tracker fitted, q_BI a unit quaternion; with the reference's
   conditions and messages. */
#include <math.h>
#include <string.h>

#include "rotation.h"
#include "sensors.h"

#define SAMPLE_TOL 1e-6                  /* in sample periods */
/* Samples one doStep may span (skipping one costs a few ns, a random-walk sample more): beyond,
   the host asked for an absurd step or period (h = 1e300, period = 1e-300) and gets an error
   instead of a hang. */
#define MAX_SAMPLES_PER_STEP 10000000.0

static const char *const PREFIX[N_SENSORS] = {"gyro", "mag", "css", "gnss", "tach", "st"};
static const int PERIOD[N_SENSORS] = {V_gyro_period, V_mag_period, V_css_period,
                                      V_gnss_period, V_tach_period, V_st_period};
static const int NOISE_FACTOR[N_SENSORS] = {V_gyro_fault_noise_factor, V_mag_fault_noise_factor,
                                            V_css_fault_noise_factor, V_gnss_fault_noise_factor,
                                            V_tach_fault_noise_factor, V_st_fault_noise_factor};
static const int FAULT[N_SENSORS] = {V_gyro_fault, V_mag_fault, V_css_fault, V_gnss_fault, V_tach_fault,
                                     V_st_fault};

/* The instants before t_end not yet taken: *next moves past them and the index of the last one
   is returned; -1 if there is none. *span is the number of instants the step reaches beyond
   *next; more than MAX_SAMPLES_PER_STEP returns -2 and leaves *next. */
int64_t sens_last_sample(double t0, double period, int64_t *next, double t_end, double *span)
{
    const double x = (t_end - t0) / period - SAMPLE_TOL;
    *span = x - (double)*next;
    if (*span > MAX_SAMPLES_PER_STEP) return -2;
    const double k_end = ceil(x);
    if (k_end <= (double)*next) return -1;
    *next = (int64_t)k_end;
    return *next - 1;
}

static int init_sensor(ModelState *m, const ModelData *d, int i, Report *r)
{
    switch (i) {
    case GYRO: return sens_gyro_init(&m->gyro, d, m->clock[GYRO].period, r);
    case MAG: return sens_mag_init(&m->mag, d, r);
    case CSS: return sens_css_init(&m->css, d, r);
    case GNSS: return sens_gnss_init(&m->gnss, d, r);
    case TACH: return sens_tach_init(&m->tach, d, r);
    default: return sens_st_init(&m->st, d, r);
    }
}

static int check_inputs(const ModelData *d, Report *r)
{
    const double *v = d->v;
    for (int i = 0; i < N_SENSORS; i++) {
        const double c = v[FAULT[i]];
        if (!(c == FAULT_NOMINAL || c == FAULT_STUCK || c == FAULT_ZERO || c == FAULT_BIAS_JUMP
              || c == FAULT_NOISE_INCREASE))
            return input_error(r, d, FAULT[i], "%s", FAULT_RANGE);
    }
    const double *s = v + V_sun_B;
    if (fabs(rot_dot(s, s) - 1.0) > 2.0 * UNIT_TOL)
        return input_error(r, d, V_sun_B, "a unit vector (| |s| - 1 | <= %g)", UNIT_TOL);
    const double a = v[V_illumination];
    if (!(0.0 <= a && a <= 1.0)) return input_error(r, d, V_illumination, "in [0, 1]");
    if (d->m.st.on) {
        const double *q = v + V_q_BI;
        if (fabs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0) > 2.0 * UNIT_TOL)
            return input_error(r, d, V_q_BI, "a unit quaternion (| |q| - 1 | <= %g)", UNIT_TOL);
    }
    return 0;
}

/* sample k of sensor i with fault code `code`: the output held until the next sample */
static void update(ModelState *m, const double *v, int i, int64_t k, int code)
{
    if (i == GNSS) {
        m->gnss.valid = v[V_gnss_outage] == 0.0;
        if (!m->gnss.valid) return;
    }
    if (code == FAULT_STUCK) return;
    if (code == FAULT_ZERO) {
        switch (i) {
        case GYRO: memset(m->gyro.out, 0, sizeof m->gyro.out); break;
        case MAG: memset(m->mag.out, 0, sizeof m->mag.out); break;
        case CSS: memset(m->css.out, 0, sizeof m->css.out); break;
        case GNSS:
            memset(m->gnss.r, 0, sizeof m->gnss.r);
            memset(m->gnss.v, 0, sizeof m->gnss.v);
            break;
        case TACH: memset(m->tach.out, 0, sizeof m->tach.out); break;
        default:
            m->st.out[0] = m->st.out[1] = m->st.out[2] = 0.0;
            m->st.out[3] = 1.0;
            break;
        }
        return;
    }
    const uint32_t seed = m->seed;
    switch (i) {
    case GYRO: sens_gyro_measure(&m->gyro, seed, k, code, v + V_w_BI_B); break;
    case MAG: sens_mag_measure(&m->mag, seed, k, code, v + V_B_B, v + V_m_cmd_B); break;
    case CSS: sens_css_measure(&m->css, seed, k, code, v + V_sun_B, v[V_illumination]); break;
    case GNSS: sens_gnss_measure(&m->gnss, seed, k, code, v + V_r_I, v + V_v_I); break;
    case TACH: sens_tach_measure(&m->tach, seed, k, code, v + V_w_wheel); break;
    default: sens_st_measure(&m->st, seed, k, code, v + V_q_BI); break;
    }
}

static void write_outputs(ModelData *d)
{
    const ModelState *m = &d->m;
    double *v = d->v;
    memcpy(v + V_gyro_w_B, m->gyro.out, sizeof m->gyro.out);
    memcpy(v + V_mag_B_B, m->mag.out, sizeof m->mag.out);
    memcpy(v + V_css_I, m->css.out, sizeof m->css.out);
    memcpy(v + V_gnss_r_I, m->gnss.r, sizeof m->gnss.r);
    memcpy(v + V_gnss_v_I, m->gnss.v, sizeof m->gnss.v);
    v[V_gnss_valid] = m->gnss.valid ? 1.0 : 0.0;
    memcpy(v + V_tach_w_wheel, m->tach.out, sizeof m->tach.out);
    memcpy(v + V_st_q_BI, m->st.out, sizeof m->st.out);
    v[V_st_valid] = m->st.on ? 1.0 : 0.0;
}

static int sampled(const ModelState *m, int i)
{
    return i != ST || m->st.on;
}

int model_init(ModelData *d, double t0, Report *r)
{
    ModelState *m = &d->m;
    memset(m, 0, sizeof *m);
    m->st.out[3] = 1.0;   /* outputs before any sample: zeros, the identity quaternion */
    const double seed = d->v[V_seed];
    if (!(0.0 <= seed && seed <= 2147483647.0)) return parameter_error(r, d, V_seed, "0 to 2147483647");
    m->seed = (uint32_t)seed;
    m->t0 = t0;
    double *noise_factor[N_SENSORS] = {&m->gyro.noise_factor, &m->mag.noise_factor, &m->css.noise_factor,
                                       &m->gnss.noise_factor, &m->tach.noise_factor, &m->st.noise_factor};
    for (int i = 0; i < N_SENSORS; i++)
        if (sens_positive(r, d, PERIOD[i], &m->clock[i].period)
            || sens_non_negative(r, d, NOISE_FACTOR[i], noise_factor[i]) || init_sensor(m, d, i, r))
            return 1;
    if (check_inputs(d, r)) return 1;
    for (int i = 0; i < N_SENSORS; i++)
        if (sampled(m, i)) update(m, d->v, i, 0, (int)d->v[FAULT[i]]);
    write_outputs(d);
    return 0;
}

int model_step(ModelData *d, double t, double h, Report *r)
{
    ModelState *m = &d->m;
    if (check_inputs(d, r)) return 1;
    const double t_end = t + h;
    for (int i = 0; i < N_SENSORS; i++) {
        if (!sampled(m, i)) continue;
        SampleClock *c = &m->clock[i];
        double span;
        const int64_t k = sens_last_sample(m->t0, c->period, &c->next, t_end, &span);
        if (k == -2) {
            char p[NUM_TEXT], te[NUM_TEXT];
            return model_error(r, "communication step size must be at most %.0f x %s_period = %s s: the step "
                               "ending at t = %s s spans %.3g samples", MAX_SAMPLES_PER_STEP, PREFIX[i],
                               fmt_repr(p, c->period), fmt_repr(te, t_end), span);
        }
        if (k >= 0) update(m, d->v, i, k, (int)d->v[FAULT[i]]);
    }
    write_outputs(d);
    return 0;
}
