/* state.h: everything the flight software remembers between calls (model.h's ModelState), as
   plain data, and the interfaces of its parts (one C file each):

     sun_sensing.c  sun vector and eclipse from the six coarse-sun-sensor currents
     attitude.c     single-frame attitude: TRIAD and QUEST
     mekf.c         the quaternion and gyro-bias Kalman filter
     mag_cal.c      the magnetometer-bias estimate (TWOSTEP)
     rate_fd.c      the safe mode's finite-difference rate
     control.c      B-dot, magnetic PD, wheel PID, allocation, dumping, the residual-dipole
                    estimator and the dipole integral
     modes.c        the operating-mode state machine
     fdir.c         failure detection and isolation of the wheels and sensors
     lqr.c          the ACQUISITION pointing's periodic LQR on the predicted field
     fsw.c          parameters, the onboard orbit and references, the cycle, the outputs

   Conventions (project README): quaternions scalar last, q_BA the attitude of B relative to A
   with v_B = C(q_BA) v_A; vectors double[3], matrices double[9] row-major. Each function is
   the C of the reference Python it is named after (fmus/adcs_fsw/README.md), with the same
   operations in the same order, so that the results have the same bits. */
#ifndef ADCS_FSW_STATE_H
#define ADCS_FSW_STATE_H

#include <stdint.h>

#include "geomagnetic.h"
#include "two_axis.h"

#define FSW_MAX_WHEELS 4     /* interface.MAX_WHEELS */
#define FSW_PI 3.141592653589793
#define FSW_DEG (FSW_PI / 180.0)
#define FSW_RPM (2.0 * FSW_PI / 60.0)

/* ------------------------------------------------------------------ sun_sensing.c */
/* the normals are the cube arrangement (+x, -x, +y, -y, +z, -z) */
int fsw_css_is_cube(const double normals[18]);
int fsw_eclipse(const double css[6], double min_current);
int fsw_sun_vector(const double css[6], const double normals[18], double min_current, double s[3]);
void fsw_css_expected(const double s[3], const double normals[18], double c[6]);
int fsw_sun_covariance(const double css[6], const double normals[18], double min_current, double sigma_tau,
                       double S[9]);

/* ------------------------------------------------------------------ attitude.c */
int fsw_triad_frame(const double v1[3], const double v2[3], double s[9]);
int fsw_triad(const double b1[3], const double b2[3], const double r1[3], const double r2[3], double c[9]);
int fsw_quest(int n, const double b[], const double r[], const double w[], double q[4]);

/* ------------------------------------------------------------------ mekf.c */
/* the filter: what propagate and update change, then its constants; 3x3 blocks row-major */
typedef struct {
    double q[4], b[3], A[9], B[9], D[9];
    double qd[9], qd_dt, w_meas[3];          /* Qd's diagonals for the step qd_dt (0: none yet) */
    double R[9], qq[3], qb[3];
    int consider;                            /* Schmidt terms on: Xa = cov(de, p), Xb = cov(db, p), Pp = cov(p) */
    double Xa[9], Xb[9], Pp[9];
    int field_consider;                      /* and for the field model's error c = c_s + c_n (0: none): */
    double Xsa[9], Xsb[9], var_s, tau_s;     /* cov(de, c_s), cov(db, c_s); cov(c_s) = var_s I, time constant tau_s */
    double Xna[9], Xnb[9], Xra[9], Xrb[9];   /* cov(de, c_n), cov(db, c_n), cov(de, r_n), cov(db, r_n), r_n = c_n' */
    double var_n, w_n, zeta_n;               /* cov(c_n) = var_n I, an oscillator of w_n (rad/s), damping zeta_n */
} FswMekf;

void fsw_mekf_init(FswMekf *f, const double q0[4], const double b0[3], double P0_q, double P0_b,
                   double Q_q, double Q_b, double R);
void fsw_mekf_propagate(FswMekf *f, const double w_meas[3], double dt);
void fsw_mekf_update(FswMekf *f, const double q_meas[4]);
void fsw_mekf_update_consider(FswMekf *f, const double q_meas[4], const double G[9]);
int fsw_mekf_update_vector(FswMekf *f, const double r_I[3], const double b_meas[3], const double Rm[9],
                           const double G[9], const double Gc[9], double gate);
void fsw_mekf_field_error(FswMekf *f, double var_s, double tau_s, double var_n, double w_n, double zeta_n);
void fsw_mekf_consider(FswMekf *f, const double Pp[9]);
void fsw_mekf_restart_attitude(FswMekf *f, const double q[4], double P0_q);
void fsw_mekf_restart_bias(FswMekf *f, double P0_b);
void fsw_mekf_set_noise(FswMekf *f, double Q_q, double Q_b);
int fsw_mekf_converged(const FswMekf *f, double sigma3_deg);

/* ------------------------------------------------------------------ mag_cal.c */
/* TWOSTEP's weighted sums, the noise variances (T^2), the prior information 1/sigma_0^2 (1/T^2),
   the estimate b (T) and its covariance P (T^2) */
typedef struct {
    double sw, sy, sB[3], syB[3], sBB[9];
    double var_m, var_e, info0;
    double b[3], P[9];
    int64_t n;
} FswMagCal;

void fsw_magcal_init(FswMagCal *c, double sigma_m, double sigma_c, double sigma_0);
void fsw_magcal_add(FswMagCal *c, const double B[3], double H_norm);
int fsw_magcal_solve(FswMagCal *c);

/* ------------------------------------------------------------------ rate_fd.c */
typedef struct {
    double dtheta, max_interval;
    int has_ref, valid, has_estimate;
    double t_ref, c_ref[9], w[3], interval, t_estimate;
} FswRate;

void fsw_rate_init(FswRate *fd, double dtheta, double max_interval);
void fsw_rate_reset(FswRate *fd);
double fsw_rate_required_interval(const FswRate *fd);
int fsw_rate_update(FswRate *fd, double t, const double c[9], double w[3]);

/* ------------------------------------------------------------------ control.c */
void fsw_clip_vector(const double *v, const double *limits, int n, double *out);
void fsw_clip_axes(const double v[3], const double limits[3], double out[3]);
void fsw_bdot_dipole(const double B[3], const double B_prev[3], double dt, double gain, const double m_max[3],
                     int per_axis, const double bias[3], double m[3]);
void fsw_torque_to_dipole(const double u[3], const double B[3], int projection, const double m_max[3],
                          int per_axis, double m[3]);
void fsw_bdot_filter(double bdot_f[3], int fresh, const double B[3], const double B_prev[3], double dt, double tau);
void fsw_bdot_bang_dipole(const double bdot[3], const double m_max[3], const double bias[3], double m[3]);
void fsw_rate_cross_dipole(const double w[3], const double B[3], double gain, const double m_max[3], int per_axis,
                           const double bias[3], double m[3]);
void fsw_momentum_bang_dipole(const double J[9], const double w[3], const double B[3], const double m_max[3],
                              const double bias[3], double m[3]);
void fsw_mag_pd_dipole(const double theta[3], double error_angle, const double w[3], const double B[3],
                       double kp, double kd, double deadzone, int projection, const double m_max[3],
                       int per_axis, const double bias[3], double m[3], double m_pd[3]);
void fsw_attitude_error(const double q[4], double theta[3]);
void fsw_dump_dipole(const double h_B[3], const double B[3], double gain, const double m_max[3], double m[3]);
void fsw_wheel_momentum(const double axes[][3], const double wheel_J[], const double w_wheel[], int n,
                        double h_B[3], double h_k[]);

/* ResidualDipoleEstimator: least squares of the residual dipole over blocks of n cycles */
typedef struct {
    double J[9], P, forget, rate_max;
    int64_t n, min_blocks, blocks, count;
    double M[9], c[3], estimate[3];
    int open, calm;                      /* a block is open (w0, h0, count, tau, S hold it) */
    double w0[3], h0[3], tau[3], S[3];
} FswMres;

void fsw_mres_init(FswMres *e, const double J[9], double period, int64_t block_cycles, int64_t min_blocks,
                   double forget, double rate_max);
void fsw_mres_reset(FswMres *e);
int fsw_mres_update(FswMres *e, const double w[3], const double m[3], const double B[3], const double h[3]);

/* DipoleIntegral: b <- b + k dt m_pd, each axis clamped to +-lim */
typedef struct {
    double k, lim[3], b[3];
} FswDipoleIntegral;

void fsw_dipole_integral_update(FswDipoleIntegral *di, const double m_pd[3], double dt);

/* MomentumDumping: hysteresis on the largest wheel-momentum fraction */
typedef struct {
    double on_level, off_level;
    int active;
} FswDumping;

int fsw_dumping_update(FswDumping *dm, double fraction);

/* Pid, eq. 25, with conditional integration and a clamped integral */
typedef struct {
    double kp, ki, kd, i_max, integral[3];
} FswPid;

/* WheelAllocator: tau = -pinv(A_active) u, scaled into the limits. rows and rank are those of
   the active set `active` (a bit per wheel) */
typedef struct {
    int n;
    double axes[FSW_MAX_WHEELS][3], tmax[FSW_MAX_WHEELS];
    int active, rank;
    double rows[FSW_MAX_WHEELS][3];
} FswAllocator;

void fsw_alloc_configure(FswAllocator *a, int active);
void fsw_alloc_raw(const FswAllocator *a, const double u[3], double tau[]);
int fsw_alloc_saturates(const FswAllocator *a, const double u[3]);
int fsw_alloc_allocate(const FswAllocator *a, const double u[3], double tau[FSW_MAX_WHEELS]);
void fsw_alloc_body_torque(const FswAllocator *a, const double tau[], double t[3]);
void fsw_pid_command(FswPid *pid, const double theta[3], const double w[3], double dt, const FswAllocator *a,
                     double u[3]);

/* ------------------------------------------------------------------ modes.c */
enum { FSW_STANDBY, FSW_ACQUISITION, FSW_NOMINAL, FSW_TWO_AXIS };
enum { FSW_WHEELS_3AXIS, FSW_WHEELS_XY, FSW_WHEELS_NONE };
/* faults of NOMINAL and TWO_AXIS (bits of FswModes.last_faults), in this order */
enum { FSW_FAULT_POINTING, FSW_FAULT_SATURATION, FSW_FAULT_FILTER, FSW_FAULT_SENSORS, FSW_N_FAULTS };
/* why the latest transition happened */
enum { FSW_WHY_INITIAL, FSW_WHY_TELECOMMAND, FSW_WHY_SEPARATION, FSW_WHY_ACQUIRED, FSW_WHY_NO_WHEELS,
       FSW_WHY_WHEELS_CHANGED, FSW_WHY_FAULT };

typedef struct {
    int64_t n, count;
} FswPersistence;

typedef struct {
    int mode, last_reason, last_faults;
    int64_t n_sep, cycles_in_mode;
    FswPersistence rates_low, faults[FSW_N_FAULTS], two_axis_pointing;
} FswModes;

int64_t fsw_cycles(double persistence, double period);
void fsw_modes_init(FswModes *lg, double period, int mode_initial, double separation_delay,
                    double acq_persistence, double safe_persistence, double two_axis_persistence);
/* eclipse_near: an eclipse under way or predicted within the margin (fsw.c); it holds back the
   entry to a wheel mode as filter_converged does, without restarting the rate persistence */
int fsw_modes_update(FswModes *lg, int request, int rates_low, int filter_converged, int eclipse_near, int wheels,
                     int pointing_fault, int wheel_saturation, int filter_fault, int sensor_fault);
const char *fsw_mode_name(int mode);
void fsw_modes_reason(const FswModes *lg, char *text, int size);

/* ------------------------------------------------------------------ fdir.c */
/* wheel health (the wheel_health output): the cause of a declared failure */
enum { FSW_WHEEL_OK, FSW_WHEEL_NO_TORQUE, FSW_WHEEL_STUCK, FSW_WHEEL_LOW_TORQUE, FSW_WHEEL_TELECOMMAND };

/* the wheels' momentum-residual test: a window of n cycles per wheel */
typedef struct {
    int on, persistence;
    int64_t n, n_max;                                 /* the shortest and the longest window */
    double c_min, sigma_d, ratio, stuck_speed;        /* the smallest commanded impulse tested, D's noise */
    int health[FSW_MAX_WHEELS], open[FSW_MAX_WHEELS], blocked[FSW_MAX_WHEELS], fails[FSW_MAX_WHEELS];
    int64_t count[FSW_MAX_WHEELS];
    double h0[FSW_MAX_WHEELS], cmd[FSW_MAX_WHEELS], speed[FSW_MAX_WHEELS], rho[FSW_MAX_WHEELS];
    double d_fail[FSW_MAX_WHEELS];                    /* sum of D sign(C) over the failing run */
} FswWheelFdir;

void fsw_wheel_fdir_init(FswWheelFdir *f, int on, int64_t n, int64_t n_max, int persistence, double sigma_h,
                         double k_sigma, double ratio, double stuck_speed);
/* one cycle: h the measured absolute wheel momenta, omega the tachometer speeds, tau_prev the
   previous cycle's commands; returns the bits of the wheels declared failed at this cycle */
int fsw_wheel_fdir_update(FswWheelFdir *f, int n_w, const double h[], const double omega[], const double tau_prev[],
                          const double h_max[], double P);
const char *fsw_wheel_health_name(int code);

/* sensor health (the <sensor>_health outputs): the sensors FMU's fault codes */
enum { FSW_GYRO, FSW_MAG, FSW_CSS, FSW_N_SENSORS };
enum { FSW_SENSOR_OK, FSW_SENSOR_STUCK, FSW_SENSOR_ZERO, FSW_SENSOR_BIAS, FSW_SENSOR_NOISE };

typedef struct {
    int health, n_hist, noise_fails, bias_fails, lit1, lit2;
    int64_t frozen, n_e, n_b;                 /* cycles frozen; cycles in the noise and bias windows */
    double x1[6], x2[6];                      /* the last two readings */
    double e2, ref, b_sum, ratio_last, bias_last;
} FswSensorTest;

typedef struct {
    int on, persistence, g_open;
    int64_t n_frozen, n_win, g_n;
    double ratio, var6[FSW_N_SENSORS], mag_norm_tol, css_pair_tol, gyro_rate_tol;
    FswSensorTest s[FSW_N_SENSORS];
    double q_g[4];                            /* the gyro-propagated attitude of the open window */
    int64_t n_drift, d_n;                     /* the drift test's window and its samples so far */
    double drift_tol, d_sun, d_field;         /* its threshold; the summed residual angles (rad) */
    int64_t d_rise;                           /* windows since the sun's mean was below half the threshold */
} FswSensorFdir;

/* one cycle's evidence; q_meas NULL without a single-frame attitude */
typedef struct {
    const double *gyro, *mag, *css, *gyro_d2, *q_meas, *w_prev;
    double sun_residual, field_residual;      /* measured against the converged filter's (rad); < 0: none */
    const int64_t *blame;                     /* the MEKF gate's votes (ModelState's n_blame) */
    double B_model_norm, P;
    int lit_model, css_lit, cube;
} FswSensorInputs;

void fsw_sensor_fdir_init(FswSensorFdir *f, int on, int64_t n_frozen, int64_t n_win, int persistence, double ratio,
                          const double sigma[FSW_N_SENSORS], double mag_norm_tol, double css_pair_tol,
                          double gyro_rate_tol, int64_t n_drift, double drift_tol);
/* one cycle; returns the bits (1 << FSW_GYRO, ...) of the sensors declared faulty at it */
int fsw_sensor_fdir_update(FswSensorFdir *f, const FswSensorInputs *in);
const char *fsw_sensor_health_name(int code);
const char *fsw_sensor_name(int i);

/* ------------------------------------------------------------------ lqr.c */
#define FSW_LQR_MAX_POINTS 400   /* an orbit of 8000 s on the 20 s grid */

/* the gain K = J^-1 (P_21, P_22) (3x6 row-major) at t0 + j h, j < n */
typedef struct {
    double t0, h;
    int32_t n;
    double K[FSW_LQR_MAX_POINTS][18];
    double b[FSW_LQR_MAX_POINTS][3], w_O[FSW_LQR_MAX_POINTS][3], u[FSW_LQR_MAX_POINTS][3];   /* the prediction */
} FswLqr;

/* the Riccati equation integrated backward over the n_steps + 1 grid points of the prediction
   (b the field, w_O the target frame's rate, u = sqrt(3 mu / r^3) r_hat, all in T axes), the
   first n_store gains kept; 0, or 1 (l unchanged) for a field of zero or a diverging P */
int fsw_lqr_plan(FswLqr *l, double t0, double h, int n_steps, int n_store, const double (*b)[3],
                 const double (*w_O)[3], const double (*u)[3], const double J[9], const double J_inv[9],
                 double wn, double zeta);
int fsw_lqr_covers(const FswLqr *l, double t);
/* m = -B x (K(t) x), x = (theta, w): K interpolated linearly on the grid (unclipped) */
void fsw_lqr_dipole(const FswLqr *l, double t, const double theta[3], const double w[3], const double B[3],
                    double m[3]);

/* ------------------------------------------------------------------ mpc.c */
#define FSW_MPC_SEGMENTS 10
#define FSW_MPC_SEGMENT_S 240.0   /* s: a horizon of 2400 s, about 0.4 orbit */
#define FSW_MPC_DT 30.0           /* s, the plan's RK4 step */

/* the plan: dipoles scaled to the box m_lim, one per segment from t_plan */
typedef struct {
    double x[3 * FSW_MPC_SEGMENTS], t_plan, cost;
    int32_t valid;
} FswMpc;

/* the cost of the scaled dipoles x from (q_BT, w_BT) at t along the LQR's prediction l */
double fsw_mpc_cost(const FswLqr *l, const double J[9], const double J_inv[9], const double m_lim[3], double t,
                    const double q0[4], const double w0[3], const double x[]);
/* a new plan from (q_BT, w_BT) at t, warm-started from p's */
void fsw_mpc_plan(FswMpc *p, const FswLqr *l, const double J[9], const double J_inv[9], const double m_lim[3],
                  double t, const double q[4], const double w[3]);
void fsw_mpc_dipole(const FswMpc *p, const double m_lim[3], double t, double m[3]);

/* ------------------------------------------------------------------ fsw.c */
int64_t fsw_propagate_orbit(double r[3], double v[3], double dt_total, double P, int j2_on);

/* the model's state */
typedef struct {
    /* ---- configuration (from the parameters, at initialisation) */
    double t0, jd0, P;
    double J[9], J_inv[9];
    int n_w, mtq, xy_ok;
    double axes[FSW_MAX_WHEELS][3], wheel_J[FSW_MAX_WHEELS], h_max[FSW_MAX_WHEELS], m_max[3];
    GeoField field;
    int64_t n_ref;
    int onboard_j2, method, sun_first, target, projection, clip_axes, ecl_mekf_pd, point_mekf, dump_on;
    int mres_on, st_new_only, acq_law, point_law;
    double quest_w[2], css_min, css_normals[18], mag_min, var_sun, var_mag;
    double mekf_P0_q, mekf_P0_b, mekf_Q_q, mekf_Q_b, mekf_R, conv_deg, diverge;
    double one_vector_Q_q, gyroless_Q_q, gyroless_Q_b, gyroless_wn;   /* the MEKF's noise with a sensor left out */
    double gyroless_P0_b;                 /* the bias state's variance when the gyro is left out */
    int gyroless_rate;                    /* the rate without the gyro: 0 the orbit frame's, 1 from H */
    int H_on;                             /* H_B is set (and propagated while the MEKF runs) */
    double H_B[3];                        /* the spacecraft's angular momentum J w + h, body axes */
    int mag_cal_on, spec_tuning;
    double spec_css, spec_field_var;      /* sun-sensor relative noise; field error variance (T^2) */
    double field_var_s, field_tau_s;      /* the field model's error (mekf.c): its slow part, variance (T^2) and time (s), */
    double field_var_n, field_w_n, field_zeta_n;   /* its narrowband part, variance, angular frequency (rad/s), damping */
    double gate;                          /* the vector updates' innovation gate (0: none) */
    int64_t n_gated;                      /* cycles in a row whose every vector update the gate left out */
    int64_t n_blame[3];                   /* cycles in a row the gate pointed at FSW_GYRO (both vectors
                                             left out), FSW_MAG or FSW_CSS (its vector alone) */
    double bdot_gain, mag_kp, mag_kd, deadzone, bdot_rate, m_comp[3], ecl_rate, point_kp, point_kd;
    double lqr_wn, lqr_zeta, lqr_angle, damp_kd;
    double dump_gain, sat_fraction, kp_z, kd_z, xy_kp[2], xy_kd[2], xy_tmax[2];
    double rate_thr, safe_err, safe_err_2ax, ecl_margin;
    /* ---- the cycle's state */
    int64_t k;                            /* index of the next cycle */
    double r[3], v[3], t_orbit;           /* onboard orbit at t_orbit */
    int has_fix;
    double fix[6];                        /* the last GNSS fix taken (r, v) */
    int n_refs;
    int64_t ref_k[2];                     /* cycles of the last two field evaluations, older first */
    double ref_B[2][3], sun_I[3];
    int has_mekf, has_gyro_prev, has_B_prev, bdot_f_ok;
    FswMekf mekf;
    FswMagCal magcal;
    double gyro_prev[3], B_prev[3], bdot_f[3], bdot_tau;
    double st_prev[4];                    /* the star-tracker sample the MEKF took last */
    int mode_prev, acq_bdot, ecl_bdot;
    int wheels, wheels_failed;            /* the wheel configuration of the failure flags wheels_failed */
    FswRate fd;
    FswModes logic;
    double ecl_next, ecl_refresh;         /* predicted next eclipse entry, and when to predict again */
    FswAllocator alloc;
    FswPid pid;
    FswDumping dumping;
    FswMres mres;
    FswDipoleIntegral dipole_int;
    FswLqr lqr;                           /* ACQUISITION pointing's gains (n = 0: none planned) */
    int lqr_on;                           /* the LQR points (else the PD or the MPC) */
    FswMpc mpc;                           /* ACQUISITION pointing's large-angle plan */
    int mpc_slow;                         /* the rates are low enough for the MPC */
    double lqr_retry;                     /* no plan before this time (one failed) */
    FswWheelFdir wheel_fdir;
    FswSensorFdir sensor_fdir;
    double tau_prev2[FSW_MAX_WHEELS];     /* the commands of the cycle before the last */
    int two_axis_fresh;                   /* the planner restarts on its next command */
    TwoAxis planner;                      /* TWO_AXIS without magnetorquers */
} ModelState;

#endif
