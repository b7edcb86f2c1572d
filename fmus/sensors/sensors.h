/* sensors.h: the sensor suite's functions shared between its files, and called directly by
   the unit tests (tests/support/clib.py). What each file models is in its header comment and in
   fmus/sensors/README.md. */
#ifndef SENSORS_SENSORS_H
#define SENSORS_SENSORS_H

#include <stdint.h>

#include "model.h"
#include "rotation.h"

#define DEG_H (ROT_PI / 180.0 / 3600.0)   /* rad/s per deg/h */
#define ARCSEC (ROT_PI / 180.0 / 3600.0)  /* rad per arcsec */
#define NT 1e-9                           /* T per nT */
#define UNIT_TOL 1e-6                     /* allowed | |n| - 1 | of a unit-vector parameter or input */

/* fault codes (Integer inputs *_fault) */
enum { FAULT_NOMINAL, FAULT_STUCK, FAULT_ZERO, FAULT_BIAS_JUMP, FAULT_NOISE_INCREASE };
#define FAULT_RANGE "0 (nominal), 1 (stuck), 2 (zero output), 3 (bias jump) or 4 (noise increase)"

/* ------------------------------------------------------------------ noise.c */
/* the noise streams, one per source, in this fixed order (a new source is appended: the key of
   an existing stream, and so its numbers, never change) */
enum { NOISE_GYRO_WHITE, NOISE_GYRO_RRW, NOISE_MAG, NOISE_CSS, NOISE_GNSS, NOISE_TACH, NOISE_ST, N_STREAMS };

void sens_philox4x32_10(const uint32_t ctr[4], const uint32_t key[2], uint32_t out[4]);
void sens_normal_pair(uint32_t seed, uint32_t stream, int64_t k, uint32_t pair, double z[2]);
void sens_noise_rows(uint32_t seed, uint32_t stream, int64_t k, int64_t rows, int dim, double *out);

/* ------------------------------------------------------------------ checks.c */
int sens_positive(Report *r, const ModelData *d, int v, double *x);
int sens_non_negative(Report *r, const ModelData *d, int v, double *x);
int sens_unit_norm_ok(const double n[3]);

/* ------------------------------------------------------------------ sensor_errors.c */
double sens_clip(double x, double limit);
double sens_quantise(double x, double q);
int sens_measurement_matrix(Report *r, const ModelData *d, int v_scale, int v_misalignment, int *has_matrix,
                            double M[9]);

/* ------------------------------------------------------------------ sensors.c */
int64_t sens_last_sample(double t0, double period, int64_t *next, double t_end, double *span);

/* ------------------------------------------------------------------ one file per sensor */
/* each *_init checks the sensor's own parameters (after its period and noise factor, which
   sensors.c checks) and derives its constants; each *_measure takes sample k with fault code
   0, 3 or 4 from the inputs held over the step and writes the sensor's held output */
int sens_gyro_init(Gyro *g, const ModelData *d, double period, Report *r);
void sens_gyro_measure(Gyro *g, uint32_t seed, int64_t k, int code, const double w_BI_B[3]);

int sens_mag_init(Magnetometer *m, const ModelData *d, Report *r);
void sens_mag_measure(Magnetometer *m, uint32_t seed, int64_t k, int code, const double B_B[3],
                      const double m_cmd_B[3]);

int sens_css_init(SunSensors *c, const ModelData *d, Report *r);
void sens_css_measure(SunSensors *c, uint32_t seed, int64_t k, int code, const double sun_B[3],
                      double illumination);

int sens_gnss_init(Gnss *g, const ModelData *d, Report *r);
void sens_gnss_measure(Gnss *g, uint32_t seed, int64_t k, int code, const double r_I[3], const double v_I[3]);

int sens_tach_init(Tachometers *t, const ModelData *d, Report *r);
void sens_tach_measure(Tachometers *t, uint32_t seed, int64_t k, int code, const double w_wheel[MAX_WHEELS]);

void sens_boresight_triad(const double e3[3], double triad[9]);
int sens_st_init(StarTracker *s, const ModelData *d, Report *r);
void sens_st_measure(StarTracker *s, uint32_t seed, int64_t k, int code, const double q_BI[4]);

#endif
