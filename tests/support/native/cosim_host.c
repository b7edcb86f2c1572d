/* An FMI 2.0 host built on libcosim's C API (libcosimc, shipped in the libcosimpy wheel):
 * it runs one FMU alone, or an SSP system, in a process that never loads Python itself.
 *
 *   cosim_host fmu PATH.fmu STEP NSTEPS [TOKEN...]
 *     r:VR=X  i:VR=N  b:VR=0|1  s:VR=TEXT   initial values
 *     R:VR    I:VR    B:VR                  printed after every step
 *     o:VR=X                                real value overridden after the first step
 *   cosim_host ssp SSPDIR STEP NSTEPS [SLAVE:R:VR ...]
 *
 * Output lines: "OUT t v..." (%.17g) after every step, "TIME add_slave seconds" (the FMU
 * is instantiated there), "ERROR call: message", "DONE". libcosim steps from
 * t_k = k * STEP_ns / 1e9 with h_k = t_{k+1} - t_k (its time points are integer ns).
 * Exit status 0 unless the host is misused: an FMU failing is reported, not a failure.
 */
#define _GNU_SOURCE
#include <stdbool.h>
#include <stddef.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* The few declarations of libcosimc's cosim.h this host uses (the wheel ships no header). */
typedef int64_t cosim_time_point;
typedef int64_t cosim_duration;
typedef uint32_t cosim_value_reference;
typedef int cosim_slave_index;
typedef struct cosim_execution_s cosim_execution;
typedef struct cosim_slave_s cosim_slave;
typedef struct cosim_observer_s cosim_observer;
typedef struct cosim_manipulator_s cosim_manipulator;
enum { COSIM_VARIABLE_TYPE_REAL, COSIM_VARIABLE_TYPE_INTEGER, COSIM_VARIABLE_TYPE_STRING,
       COSIM_VARIABLE_TYPE_BOOLEAN };
enum { COSIM_LOG_SEVERITY_TRACE, COSIM_LOG_SEVERITY_DEBUG, COSIM_LOG_SEVERITY_INFO };
const char *cosim_last_error_message(void);
cosim_execution *cosim_execution_create(cosim_time_point startTime, cosim_duration stepSize);
cosim_execution *cosim_ssp_fixed_step_execution_create(const char *sspDir, bool startTimeDefined,
                                                       cosim_time_point startTime, cosim_duration stepSize);
int cosim_execution_destroy(cosim_execution *execution);
cosim_slave *cosim_local_slave_create(const char *fmuPath, const char *instanceName);
cosim_slave_index cosim_execution_add_slave(cosim_execution *execution, cosim_slave *slave);
int cosim_execution_set_real_initial_value(cosim_execution *e, cosim_slave_index s, cosim_value_reference vr, double v);
int cosim_execution_set_integer_initial_value(cosim_execution *e, cosim_slave_index s, cosim_value_reference vr, int v);
int cosim_execution_set_boolean_initial_value(cosim_execution *e, cosim_slave_index s, cosim_value_reference vr, bool v);
int cosim_execution_set_string_initial_value(cosim_execution *e, cosim_slave_index s, cosim_value_reference vr, char *v);
int cosim_execution_step(cosim_execution *execution, size_t numSteps);
cosim_observer *cosim_last_value_observer_create(void);
int cosim_execution_add_observer(cosim_execution *execution, cosim_observer *observer);
int cosim_observer_slave_get_real(cosim_observer *o, cosim_slave_index s, const cosim_value_reference vr[], size_t n, double v[]);
int cosim_observer_slave_get_integer(cosim_observer *o, cosim_slave_index s, const cosim_value_reference vr[], size_t n, int v[]);
int cosim_observer_slave_get_boolean(cosim_observer *o, cosim_slave_index s, const cosim_value_reference vr[], size_t n, bool v[]);
cosim_manipulator *cosim_override_manipulator_create(void);
int cosim_execution_add_manipulator(cosim_execution *execution, cosim_manipulator *manipulator);
int cosim_manipulator_slave_set_real(cosim_manipulator *m, cosim_slave_index s, const cosim_value_reference vr[], size_t n, const double v[]);
int cosim_log_setup_simple_console_logging(void);
void cosim_log_set_output_level(int level);

static int fail(const char *call)
{
    printf("ERROR %s: ", call);
    for (const char *c = cosim_last_error_message(); *c; ++c)
        if (*c == '\n') fputs("\\n", stdout); else putchar(*c);
    printf("\nDONE\n");
    return 0;
}

typedef struct { cosim_slave_index slave; char kind; cosim_value_reference vr; } Output;

int main(int argc, char **argv)
{
    if (argc < 5 || (strcmp(argv[1], "fmu") != 0 && strcmp(argv[1], "ssp") != 0)) {
        fprintf(stderr, "usage: cosim_host fmu|ssp PATH STEP NSTEPS [TOKEN...]\n");
        return 2;
    }
    int ssp = strcmp(argv[1], "ssp") == 0;
    cosim_duration h = (cosim_duration)llround(atof(argv[3]) * 1e9);
    long nsteps = atol(argv[4]);
    setvbuf(stdout, NULL, _IOLBF, 0);
    cosim_log_setup_simple_console_logging();
    cosim_log_set_output_level(COSIM_LOG_SEVERITY_INFO);

    struct timespec t0, t1;
    cosim_execution *ex;
    cosim_slave_index index = 0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    if (ssp) {
        ex = cosim_ssp_fixed_step_execution_create(argv[2], true, 0, h);
        if (!ex) return fail("cosim_ssp_fixed_step_execution_create");
    } else {
        ex = cosim_execution_create(0, h);
        if (!ex) return fail("cosim_execution_create");
        cosim_slave *slave = cosim_local_slave_create(argv[2], "instance");
        if (!slave) return fail("cosim_local_slave_create");
        index = cosim_execution_add_slave(ex, slave);
        if (index < 0) return fail("cosim_execution_add_slave");
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("TIME add_slave %.6f\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec));

    Output *outs = calloc((size_t)argc, sizeof *outs), *overrides = calloc((size_t)argc, sizeof *outs);
    double *override_values = calloc((size_t)argc, sizeof *override_values);
    int nout = 0, nover = 0;
    for (int k = 5; k < argc; ++k) {
        const char *tok = argv[k];
        cosim_slave_index slave = index;
        if (ssp) {
            slave = (cosim_slave_index)strtol(tok, (char **)&tok, 10);
            ++tok; /* the ':' */
        }
        char kind = tok[0];
        cosim_value_reference vr = (cosim_value_reference)strtoul(tok + 2, NULL, 10);
        const char *value = strchr(tok, '=');
        value = value ? value + 1 : "";
        int rc = 0;
        if (kind == 'R' || kind == 'I' || kind == 'B') {
            outs[nout++] = (Output){slave, kind, vr};
        } else if (kind == 'o') {
            override_values[nover] = strtod(value, NULL);
            overrides[nover++] = (Output){slave, kind, vr};
        } else if (kind == 'r') {
            rc = cosim_execution_set_real_initial_value(ex, slave, vr, strtod(value, NULL));
        } else if (kind == 'i') {
            rc = cosim_execution_set_integer_initial_value(ex, slave, vr, atoi(value));
        } else if (kind == 'b') {
            rc = cosim_execution_set_boolean_initial_value(ex, slave, vr, atoi(value) != 0);
        } else if (kind == 's') {
            rc = cosim_execution_set_string_initial_value(ex, slave, vr, (char *)value);
        }
        if (rc < 0) return fail("cosim_execution_set_initial_value");
    }
    cosim_observer *obs = cosim_last_value_observer_create();
    if (!obs || cosim_execution_add_observer(ex, obs) < 0) return fail("cosim_execution_add_observer");
    cosim_manipulator *manipulator = cosim_override_manipulator_create();
    if (!manipulator || cosim_execution_add_manipulator(ex, manipulator) < 0)
        return fail("cosim_execution_add_manipulator");

    for (long step = 1; step <= nsteps; ++step) {
        for (int j = 0; step == 2 && j < nover; ++j)
            if (cosim_manipulator_slave_set_real(manipulator, overrides[j].slave, &overrides[j].vr, 1,
                                                 &override_values[j]) < 0)
                return fail("cosim_manipulator_slave_set_real");
        if (cosim_execution_step(ex, 1) < 0) return fail("cosim_execution_step");
        printf("OUT %.17g", (double)(step * h) / 1e9);
        for (int j = 0; j < nout; ++j) {
            const Output *o = &outs[j];
            if (o->kind == 'R') {
                double x;
                if (cosim_observer_slave_get_real(obs, o->slave, &o->vr, 1, &x) < 0) return fail("get_real");
                printf(" %.17g", x);
            } else if (o->kind == 'I') {
                int x;
                if (cosim_observer_slave_get_integer(obs, o->slave, &o->vr, 1, &x) < 0) return fail("get_integer");
                printf(" %d", x);
            } else {
                bool x;
                if (cosim_observer_slave_get_boolean(obs, o->slave, &o->vr, 1, &x) < 0) return fail("get_boolean");
                printf(" %d", (int)x);
            }
        }
        putchar('\n');
    }
    cosim_execution_destroy(ex);
    puts("DONE");
    return 0;
}
