/* state.h: what the sensor suite remembers between calls (the ModelState of fmus/fmi/model.h).

   Plain data, no pointers: an FMU state is a byte copy of it. Each sensor keeps the constants
   derived from its parameters at initialisation (sigmas in SI units, the measurement matrix,
   the star tracker's triad), its sample clock and its held output. The noise needs nothing but
   the seed: sample k of a stream is a pure function of (seed, stream, k) (noise.c), except the
   gyro's rate random walk, a running sum, whose value at the last sample it reached is kept. */
#ifndef SENSORS_STATE_H
#define SENSORS_STATE_H

#include <stdint.h>

#define N_SENSORS 6       /* the order of every per-sensor table: */
enum { GYRO, MAG, CSS, GNSS, TACH, ST };
#define N_CSS 6           /* sun sensors, one per face by default */
#define MAX_WHEELS 4      /* tachometer channels (interface.MAX_WHEELS) */

/* sample instants t0 + k period; next = the index of the first instant not yet taken */
typedef struct {
    double period;
    int64_t next;
} SampleClock;

typedef struct {
    double sigma;           /* white noise per sample, rad/s: sqrt(sigma_v^2 + N^2 / T) */
    double bias0[3];        /* b_0, rad/s */
    double range, quantum, fault_bias[3], noise_factor;
    int has_matrix;         /* M differs from the identity */
    double M[9];            /* diag(1 + s) C_SB(delta), row-major */
    int has_walk;           /* rate random walk K > 0 */
    double walk_sigma;      /* K sqrt(T), the walk's increment sigma per sample */
    int64_t walk_n;         /* the walk has been summed up to sample walk_n: */
    double walk_b[3];       /* b_(walk_n) */
    double out[3];          /* held output, rad/s */
} Gyro;

typedef struct {
    double sigma, bias[3], quantum, fault_bias[3], noise_factor;   /* T */
    int has_matrix, has_coupling;
    double M[9];            /* diag(1 + s) C_SB(delta) */
    double K[9];            /* magnetorquer coupling, T per A.m2 */
    double out[3];
} Magnetometer;

typedef struct {
    double normals[3 * N_CSS];   /* unit normals, body axes, one row per cell */
    double sigma, cos_fov, fault_bias, noise_factor;
    double out[N_CSS];
} SunSensors;

typedef struct {
    double sigma_r, sigma_v, fault_bias, noise_factor;
    int valid;              /* the last fix instant had no outage */
    double r[3], v[3];      /* held fix */
} Gnss;

typedef struct {
    double sigma, quantum, fault_bias, noise_factor;
    double out[MAX_WHEELS];
} Tachometers;

typedef struct {
    int on;                 /* fitted (st_on) */
    double triad[9];        /* rows e1, e2, e3 (e3 the boresight), body axes */
    double sigma_cross, sigma_about, fault_bias, noise_factor;   /* rad */
    double out[4];          /* held attitude, scalar last */
} StarTracker;

typedef struct {
    uint32_t seed;
    double t0;
    SampleClock clock[N_SENSORS];
    Gyro gyro;
    Magnetometer mag;
    SunSensors css;
    Gnss gnss;
    Tachometers tach;
    StarTracker st;
} ModelState;

#endif
