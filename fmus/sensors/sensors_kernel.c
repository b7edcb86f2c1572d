/* sensors_kernel.c: the sensor suite's per-step hot path in C (fmus/common/kernels.py).

   The twin of SensorsModel._sample_python (model.py): the input checks of SensorsModel._check, every
   sensor's sample clock (sensor.py Sensor.last_sample), its faults (Sensor.update, Gnss.update)
   and its measurement (the measure methods of gyro.py, magnetometer.py, sun_sensors.py,
   gnss.py, tachometer.py, star_tracker.py, with sensor_errors.clip and quantise and
   rotation.mv, norm, quat_from_axis_angle, qmul). Same operations in the same order, so the
   same bits: each expression below is the Python one with its left-to-right grouping written
   out. Compiled as ISO C11 with -ffp-contract=off (no fused multiply-add) against the libm
   that Python's math module calls (sqrt, sin, cos, floor, ceil). tests/test_sensors_kernel.py
   compares the two with ==.

   The noise stays Python's: each stream (noise.py) draws its blocks with numpy, and the
   kernel reads the block's float64 buffer in place (rows[s], covering samples
   [base[s], end[s])). sens_run returns s + 1 when sample k = need_k of stream s lies beyond
   the block it holds; kernel.py draws the block holding k, points rows[s] at it and calls
   sens_run again, which resumes with the sensor it stopped at (a measurement writes its
   output only once all its rows are there, so redoing it is harmless).

   Anything rare goes back to the Python code, which then raises what it raises:
   SENS_FALLBACK (nothing changed: an input the checks reject, a clock that the Python refuses
   or cannot compute) makes kernel.py run the whole step in Python; SENS_PY_REST (the star
   tracker's rotation angle is infinite, where math.sin raises; kernel.py also hands back
   r_I or v_I it cannot pack) makes it run the updates from sensor `cur` on in Python, the
   kernel having done what the Python had done by then. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))

#define N_SENSORS 6       /* gyro, mag, css, gnss, tach, st: SensorsModel.sensors' order */
#define N_STREAMS 7       /* noise.STREAMS' order */
#define N_CSS 6           /* sun_sensors.N_CSS */
#define MAXW 4            /* interface.MAX_WHEELS */
#define OUT_BYTES 224     /* kernel.py _OUT ("@18d?4d4d?", 217 bytes) rounded up to 8 */
#define TOL 1e-6          /* sensor._TOL */
#define MAX_SAMPLES 10000000.0  /* sensor.MAX_SAMPLES_PER_STEP */
#define UNIT_TOL 1e-6     /* checks.UNIT_TOL */
#define QUANT_LIMIT 4503599627370496.0  /* sensor_errors.quantise: 2^52 */

enum { GYRO, MAG, CSS, GNSS, TACH, ST };
enum { S_GYRO_WHITE, S_GYRO_RRW, S_MAG, S_CSS, S_GNSS, S_TACH, S_ST };
enum { NOMINAL, STUCK, ZERO, BIAS_JUMP, NOISE_INCREASE };
enum { SENS_DONE = 0, SENS_FALLBACK = -1, SENS_PY_REST = -2, SENS_NEED_RV = 100 };

/* the inputs as kernel.py packs them, doubles from in[0]: every step in[0..22) (and q_BI with
   the star tracker fitted, m_cmd_B with a magnetorquer coupling), r_I and v_I only when a GNSS
   fix needs them (SENS_NEED_RV: kernel.py packs them with in[I_HAVE_RV] = 1) */
enum {
    I_T = 0,          /* t_end = t + h */
    I_W = 1,          /* w_BI_B */
    I_B = 4,          /* B_B */
    I_SUN = 7,        /* sun_B */
    I_ILL = 10,       /* illumination */
    I_WHEEL = 11,     /* w_wheel */
    I_OUTAGE = 15,    /* gnss_outage */
    I_FAULT = 16,     /* gyro_fault .. st_fault (interface order = sensor order) */
    I_Q = 22,         /* q_BI */
    I_R = 26,         /* r_I */
    I_V = 29,         /* v_I */
    I_HAVE_RV = 32,   /* r_I and v_I are this step's */
    I_MCMD = 33,      /* m_cmd_B */
    N_IN = 36
};

typedef struct {
    double in[N_IN];
    unsigned char out[OUT_BYTES]; /* the outputs in interface order, as struct "@18d?4d4d?" */
    /* noise streams: the block in use */
    const double *rows[N_STREAMS];
    int64_t base[N_STREAMS], end[N_STREAMS], dim[N_STREAMS];
    int64_t need_k;
    /* sample clocks */
    double t0, period[N_SENSORS], noise_factor[N_SENSORS];
    int64_t next[N_SENSORS], k[N_SENSORS];
    int32_t n_sensors, phase, cur, has_walk;
    int32_t gyro_has_matrix, mag_has_matrix, mag_has_coupling, gnss_valid;
    /* constants (kernel.py from the Python sensors) */
    double gyro_sigma, gyro_bias0[3], gyro_range, gyro_quantum, gyro_fault_bias[3], gyro_M[9];
    double mag_sigma, mag_bias[3], mag_quantum, mag_fault_bias[3], mag_M[9], mag_K[9];
    double css_normals[3 * N_CSS], css_sigma, css_cos_fov, css_fault_bias;
    double gnss_sigma_r, gnss_sigma_v, gnss_fault_bias;
    double tach_sigma, tach_quantum, tach_fault_bias;
    double st_triad[9], st_sigma_cross, st_sigma_about, st_fault_bias;
    int32_t st_on, spare;
    /* the held outputs (each Sensor.out) */
    double gyro_out[3], mag_out[3], css_out[N_CSS], gnss_r[3], gnss_v[3], tach_out[MAXW], st_out[4];
} sens_ws;

EXPORT int64_t sens_ws_size(void);
EXPORT int sens_run(sens_ws *w);
EXPORT void sens_pack(sens_ws *w);

int64_t sens_ws_size(void) { return (int64_t)sizeof(sens_ws); }

/* ------------------------------------------------------------ sensor_errors.py */
static double clip(double x, double limit) {
    return x > limit ? limit : (x < -limit ? -limit : x);
}

static double quantise(double x, double q) {
    if (q > 0.0) {
        double n = x / q;
        if (fabs(n) < QUANT_LIMIT) return q * floor(n + 0.5);  /* |n| < 2^52: int(floor) exact */
    }
    return x;
}

/* rotation.mv: (m00 w0 + m01 w1) + m02 w2 per row */
static void mv(const double *m, double x, double y, double z, double *o) {
    o[0] = m[0] * x + m[1] * y + m[2] * z;
    o[1] = m[3] * x + m[4] * y + m[5] * z;
    o[2] = m[6] * x + m[7] * y + m[8] * z;
}

/* noise.GaussianStream.row / RandomWalk.row: NULL (need_k set) when k is beyond the block */
static const double *row(sens_ws *w, int s, int64_t k) {
    if (k >= w->end[s]) {
        w->need_k = k;
        return NULL;
    }
    return w->rows[s] + (k - w->base[s]) * w->dim[s];
}

/* ------------------------------------------------------------ the sensors' measure */
/* a sensor's noise sigma under its fault code (NOISE_INCREASE: times noise_factor) */
static double fault_sigma(const sens_ws *w, int sensor, double sigma, int code) {
    return code == NOISE_INCREASE ? sigma * w->noise_factor[sensor] : sigma;
}

/* a 3-vector bias under the fault code (BIAS_JUMP: plus the fault bias) */
static void fault_bias3(const double *b, const double *fb, int code, double *out) {
    if (code == BIAS_JUMP) {
        out[0] = b[0] + fb[0]; out[1] = b[1] + fb[1]; out[2] = b[2] + fb[2];
    } else {
        out[0] = b[0]; out[1] = b[1]; out[2] = b[2];
    }
}

static int gyro_measure(sens_ws *w, int64_t k, int code) {
    const double *u = w->in;
    double m[3] = {u[I_W], u[I_W + 1], u[I_W + 2]};
    if (w->gyro_has_matrix) mv(w->gyro_M, u[I_W], u[I_W + 1], u[I_W + 2], m);
    const double *b = w->gyro_bias0;
    if (w->has_walk) {
        b = row(w, S_GYRO_RRW, k);
        if (!b) return 1 + S_GYRO_RRW;
    }
    double bb[3];
    fault_bias3(b, w->gyro_fault_bias, code, bb);
    const double s = fault_sigma(w, GYRO, w->gyro_sigma, code);
    const double *n = row(w, S_GYRO_WHITE, k);
    if (!n) return 1 + S_GYRO_WHITE;
    const double r = w->gyro_range, q = w->gyro_quantum;
    w->gyro_out[0] = quantise(clip((m[0] + bb[0]) + s * n[0], r), q);
    w->gyro_out[1] = quantise(clip((m[1] + bb[1]) + s * n[1], r), q);
    w->gyro_out[2] = quantise(clip((m[2] + bb[2]) + s * n[2], r), q);
    return 0;
}

static int mag_measure(sens_ws *w, int64_t k, int code) {
    const double *u = w->in;
    double m[3] = {u[I_B], u[I_B + 1], u[I_B + 2]};
    if (w->mag_has_matrix) mv(w->mag_M, u[I_B], u[I_B + 1], u[I_B + 2], m);
    if (w->mag_has_coupling) {  /* rot.add(m, rot.mv(K, m_cmd_B)) */
        double c[3];
        mv(w->mag_K, u[I_MCMD], u[I_MCMD + 1], u[I_MCMD + 2], c);
        m[0] = m[0] + c[0]; m[1] = m[1] + c[1]; m[2] = m[2] + c[2];
    }
    double bb[3];
    fault_bias3(w->mag_bias, w->mag_fault_bias, code, bb);
    const double s = fault_sigma(w, MAG, w->mag_sigma, code);
    const double *n = row(w, S_MAG, k);
    if (!n) return 1 + S_MAG;
    const double q = w->mag_quantum;
    w->mag_out[0] = quantise((m[0] + bb[0]) + s * n[0], q);
    w->mag_out[1] = quantise((m[1] + bb[1]) + s * n[1], q);
    w->mag_out[2] = quantise((m[2] + bb[2]) + s * n[2], q);
    return 0;
}

static int css_measure(sens_ws *w, int64_t k, int code) {
    const double *u = w->in;
    const double sx = u[I_SUN], sy = u[I_SUN + 1], sz = u[I_SUN + 2], a = u[I_ILL];
    const double s = fault_sigma(w, CSS, w->css_sigma, code);
    const double *n = row(w, S_CSS, k);
    if (!n) return 1 + S_CSS;
    const double cos_fov = w->css_cos_fov;
    for (int j = 0; j < N_CSS; j++) {
        const double *nj = w->css_normals + 3 * j;
        const double c = (nj[0] * sx + nj[1] * sy) + nj[2] * sz;
        double i = (c > 0.0 && c >= cos_fov) ? (c * a) * (1.0 + s * n[j]) : 0.0;
        if (code == BIAS_JUMP) i = i + w->css_fault_bias;
        w->css_out[j] = i > 0.0 ? i : 0.0;
    }
    return 0;
}

static int gnss_measure(sens_ws *w, int64_t k, int code) {
    const double *u = w->in, *r = u + I_R, *v = u + I_V;
    if (u[I_HAVE_RV] == 0.0) return SENS_NEED_RV;
    const double f = code == NOISE_INCREASE ? w->noise_factor[GNSS] : 1.0;
    const double sr = w->gnss_sigma_r * f, sv = w->gnss_sigma_v * f;
    const double b = code == BIAS_JUMP ? w->gnss_fault_bias : 0.0;
    const double *n = row(w, S_GNSS, k);
    if (!n) return 1 + S_GNSS;
    for (int i = 0; i < 3; i++) {
        w->gnss_r[i] = (r[i] + sr * n[i]) + b;
        w->gnss_v[i] = v[i] + sv * n[3 + i];
    }
    return 0;
}

static int tach_measure(sens_ws *w, int64_t k, int code) {
    const double *u = w->in;
    const double s = fault_sigma(w, TACH, w->tach_sigma, code);
    const double b = code == BIAS_JUMP ? w->tach_fault_bias : 0.0;
    const double q = w->tach_quantum;
    const double *n = row(w, S_TACH, k);
    if (!n) return 1 + S_TACH;
    for (int j = 0; j < MAXW; j++)
        w->tach_out[j] = quantise((u[I_WHEEL + j] + s * n[j]) + b, q);
    return 0;
}

static int st_measure(sens_ws *w, int64_t k, int code) {
    const double f = code == NOISE_INCREASE ? w->noise_factor[ST] : 1.0;
    const double *n = row(w, S_ST, k);
    if (!n) return 1 + S_ST;
    const double a = (w->st_sigma_cross * f) * n[0], b = (w->st_sigma_cross * f) * n[1];
    const double c = (w->st_sigma_about * f) * n[2];
    const double *e1 = w->st_triad, *e2 = w->st_triad + 3, *e3 = w->st_triad + 6;
    double t0 = (a * e1[0] + b * e2[0]) + c * e3[0];
    double t1 = (a * e1[1] + b * e2[1]) + c * e3[1];
    double t2 = (a * e1[2] + b * e2[2]) + c * e3[2];
    if (code == BIAS_JUMP) {
        const double fb = w->st_fault_bias;
        t0 = t0 + fb; t1 = t1 + fb; t2 = t2 + fb;
    }
    const double angle = sqrt((t0 * t0 + t1 * t1) + t2 * t2);  /* rot.norm */
    double q1 = 0.0, q2 = 0.0, q3 = 0.0, q4 = 1.0;           /* rot.IDENTITY_Q */
    if (angle > 0.0) {                                        /* rot.quat_from_axis_angle */
        if (isinf(angle)) return SENS_PY_REST;                /* math.sin(inf) raises ValueError */
        const double s = sin(0.5 * angle);
        const double nn = sqrt((t0 * t0 + t1 * t1) + t2 * t2);  /* rot.unit's own norm */
        q1 = (t0 / nn) * s; q2 = (t1 / nn) * s; q3 = (t2 / nn) * s;
        q4 = cos(0.5 * angle);
    }
    const double *p = w->in + I_Q;                            /* rot.qmul(dq, q_BI) */
    const double p1 = p[0], p2 = p[1], p3 = p[2], p4 = p[3];
    w->st_out[0] = (q4 * p1 + p4 * q1) - (q2 * p3 - q3 * p2);
    w->st_out[1] = (q4 * p2 + p4 * q2) - (q3 * p1 - q1 * p3);
    w->st_out[2] = (q4 * p3 + p4 * q3) - (q1 * p2 - q2 * p1);
    w->st_out[3] = q4 * p4 - ((q1 * p1 + q2 * p2) + q3 * p3);
    return 0;
}

/* Sensor.update (and Gnss.update): sample k with fault code `code` */
static int update(sens_ws *w, int i, int64_t k, int code) {
    if (i == GNSS) {
        w->gnss_valid = !(w->in[I_OUTAGE] != 0.0);  /* not u["gnss_outage"] */
        if (!w->gnss_valid) return 0;
    }
    if (code == STUCK) return 0;
    if (code == ZERO) {
        switch (i) {
        case GYRO: memset(w->gyro_out, 0, sizeof w->gyro_out); break;
        case MAG: memset(w->mag_out, 0, sizeof w->mag_out); break;
        case CSS: memset(w->css_out, 0, sizeof w->css_out); break;
        case GNSS: memset(w->gnss_r, 0, sizeof w->gnss_r); memset(w->gnss_v, 0, sizeof w->gnss_v); break;
        case TACH: memset(w->tach_out, 0, sizeof w->tach_out); break;
        default: w->st_out[0] = w->st_out[1] = w->st_out[2] = 0.0; w->st_out[3] = 1.0; break;
        }
        return 0;
    }
    switch (i) {
    case GYRO: return gyro_measure(w, k, code);
    case MAG: return mag_measure(w, k, code);
    case CSS: return css_measure(w, k, code);
    case GNSS: return gnss_measure(w, k, code);
    case TACH: return tach_measure(w, k, code);
    default: return st_measure(w, k, code);
    }
}

/* SensorsModel._check, without raising: 0 when the Python would raise */
static int inputs_ok(const sens_ws *w) {
    const double *u = w->in;
    for (int i = 0; i < N_SENSORS; i++) {  /* sensor.check_fault, all six codes */
        const double c = u[I_FAULT + i];
        if (!(c == 0.0 || c == 1.0 || c == 2.0 || c == 3.0 || c == 4.0)) return 0;
    }
    const double *s = u + I_SUN;
    if (fabs(((s[0] * s[0] + s[1] * s[1]) + s[2] * s[2]) - 1.0) > 2.0 * UNIT_TOL) return 0;
    const double a = u[I_ILL];
    if (!(0.0 <= a && a <= 1.0)) return 0;
    if (w->st_on) {
        const double *q = u + I_Q;
        if (fabs((((q[0] * q[0] + q[1] * q[1]) + q[2] * q[2]) + q[3] * q[3]) - 1.0) > 2.0 * UNIT_TOL) return 0;
    }
    return 1;
}

/* Pack the held outputs into out, in the interface's order (step_flat's list), laid out as
   Python's struct lays out "@18d?4d4d?" (native: the doubles after the bool 8-aligned). */
void sens_pack(sens_ws *w) {
    unsigned char *o = w->out;
    memcpy(o, w->gyro_out, 24);
    memcpy(o + 24, w->mag_out, 24);
    memcpy(o + 48, w->css_out, 48);
    memcpy(o + 96, w->gnss_r, 24);
    memcpy(o + 120, w->gnss_v, 24);
    o[144] = (unsigned char)(w->gnss_valid != 0);
    memset(o + 145, 0, 7);
    memcpy(o + 152, w->tach_out, 32);
    memcpy(o + 184, w->st_out, 32);
    o[216] = (unsigned char)(w->st_on != 0);
}

/* One communication step ending at in[I_T], inputs in in[]: SENS_DONE (outputs packed),
   s + 1 (stream s needs the block holding sample need_k: refill, call again), SENS_NEED_RV
   (the GNSS fix needs r_I and v_I: pack them, call again), SENS_FALLBACK
   (nothing done: the Python runs the step) or SENS_PY_REST (the Python runs the updates of
   sensors cur.. with the samples k[]; the clocks of those after cur are not yet committed). */
int sens_run(sens_ws *w) {
    if (w->phase == 0) {
        if (!inputs_ok(w)) return SENS_FALLBACK;
        /* Sensor.last_sample of every sensor, first all checked (the Python raises at the
           first that fails, after updating the sensors before it: it redoes the step), then
           each committed where the Python commits it, just before the sensor's update */
        const double t_end = w->in[I_T];
        for (int i = 0; i < w->n_sensors; i++) {
            const double x = (t_end - w->t0) / w->period[i] - TOL;
            const double next = (double)w->next[i];
            if (!isfinite(x) || x - next > MAX_SAMPLES) return SENS_FALLBACK;
            const double c = ceil(x);
            w->k[i] = c <= next ? -1 : (int64_t)c - 1;
        }
        w->in[I_HAVE_RV] = 0.0;
        w->phase = 1;
        w->cur = 0;
    }
    for (; w->cur < w->n_sensors; w->cur++) {
        const int i = w->cur;
        if (w->k[i] < 0) continue;
        w->next[i] = w->k[i] + 1;
        const int rc = update(w, i, w->k[i], (int)w->in[I_FAULT + i]);
        if (rc == SENS_PY_REST) {
            w->phase = 0;
            return rc;
        }
        if (rc) return rc;
    }
    w->phase = 0;
    sens_pack(w);
    return SENS_DONE;
}

/* One communication step for orchestration/fused_loop.c: kernel.py's step with the
   interface's inputs in[] (w_BI_B, B_B, sun_B, illumination, r_I, v_I, q_BI, w_wheel,
   m_cmd_B, gnss_outage, the six fault codes) and every output scalar into out[] (Booleans as
   0/1). A fix's r_I and v_I are given when sens_run asks (SENS_NEED_RV). Returns 0 when done,
   s + 1 when noise stream s needs its next block (kernel.py refills it; call again to go on),
   SENS_FALLBACK or SENS_PY_REST when the Python must run the step or its rest (model.py
   fused_resolve). */
EXPORT int sens_fused_step(sens_ws *w, double t, double h, const double *in, double *out);

enum { F_W = 0, F_B = 3, F_SUN = 6, F_ILL = 9, F_R = 10, F_V = 13, F_Q = 16, F_WHEEL = 20, F_MCMD = 24,
       F_OUTAGE = 27, F_FAULT = 28 };

int sens_fused_step(sens_ws *w, double t, double h, const double *in, double *out) {
    double *u = w->in;
    if (w->phase == 0) {  /* a new step (not a resumed one): its inputs, as kernel.py packs them */
        u[I_T] = t + h;
        for (int i = 0; i < 3; i++) {
            u[I_W + i] = in[F_W + i];
            u[I_B + i] = in[F_B + i];
            u[I_SUN + i] = in[F_SUN + i];
            u[I_MCMD + i] = in[F_MCMD + i];
        }
        u[I_ILL] = in[F_ILL];
        for (int i = 0; i < 4; i++) {
            u[I_WHEEL + i] = in[F_WHEEL + i];
            u[I_Q + i] = in[F_Q + i];
        }
        u[I_OUTAGE] = in[F_OUTAGE];
        for (int i = 0; i < N_SENSORS; i++) u[I_FAULT + i] = in[F_FAULT + i];
    }
    int rc;
    while ((rc = sens_run(w)) == SENS_NEED_RV) {
        for (int i = 0; i < 3; i++) {
            u[I_R + i] = in[F_R + i];
            u[I_V + i] = in[F_V + i];
        }
        u[I_HAVE_RV] = 1.0;
    }
    if (rc) return rc;
    /* sens_pack's layout: 18 doubles, gnss_valid, 4 + 4 doubles, st_valid */
    const unsigned char *o = w->out;
    memcpy(out, o, 144);
    out[18] = o[144];
    memcpy(out + 19, o + 152, 64);
    out[27] = o[216];
    return 0;
}
