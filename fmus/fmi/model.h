/* model.h: what a model gives the FMI wrapper, and what the wrapper gives a model.

   A model is a folder fmus/<name>/ with
     interface.py   the variable table, the one source of every variable: fmus/codegen.py
                    writes vars.h / vars.c from it (value references, types, start values)
                    and the modelDescription;
     state.h        `typedef struct {...} ModelState;`: everything the model remembers
                    between calls, as plain data (no pointers: an FMU state is a byte copy);
     *.c            the equations, with model_init and model_step below. No FMI code.

   The wrapper (instance.c, fmi2.c, fmi3.c) owns the value array, the state machine, the
   logging, the FMU state and the checks that are the same for every model: parameters and
   inputs finite, outputs finite after each step, the step size and the time. A model only
   checks what is its own (a range, a unit vector), with the errors below. */
#ifndef ADCS_MODEL_H
#define ADCS_MODEL_H

#include <stddef.h>
#include <stdint.h>

#include "vars.h"
#include "state.h"

#define STRING_MAX 256     /* a String variable's capacity in bytes, with its terminating 0 */
#define MESSAGE_MAX 2048

/* Every variable of one instance. v holds each Real, Integer and Boolean scalar at its value
   reference (Integers and Booleans as exact doubles: 0.0 is false); s the Strings, at their
   slot S_<name>. Plain data: the wrapper copies it whole for an FMU state. */
typedef struct {
    double v[N_VARS];
    char s[N_STRINGS > 0 ? N_STRINGS : 1][STRING_MAX];
    ModelState m;
} ModelData;

/* Where a model reports: the error of a failed call, and events (mode changes, detected
   faults) that the wrapper logs under the category logEvents when the host asked for it. */
typedef struct {
    char error[MESSAGE_MAX];
    void (*event)(void *context, const char *text);
    void *context;
} Report;

/* Check the parameters (d->v, d->s), build the state d->m at the start time t0 from them and
   from the inputs, and write the outputs at t0 into d->v. 0 on success; otherwise the value
   of one of the error functions below. */
int model_init(ModelData *d, double t0, Report *r);

/* Advance the state from t to t + h (h > 0, finite) with the inputs held, and write the
   outputs at t + h. 0, or an error. On an error the wrapper refuses further steps: a model
   need not leave d in any particular state. */
int model_step(ModelData *d, double t, double h, Report *r);

/* Errors. Each writes the message and returns 1, so `return parameter_error(...)`.
   `v` is the first value reference of a variable (V_<name>); the message shows its whole
   value as the FMU's tables do: "parameter J_B = ((0.1, 0, 0), ...) is invalid: valid range
   is <valid>", "input sun_B = (1, 0, 0.5) is invalid: must be <valid>". `valid` is a printf
   format. Numbers in messages: %g-like with 9 digits (fmt_g9), or the shortest text that
   reads back to the same double (fmt_repr, as Python's repr). */
int parameter_error(Report *r, const ModelData *d, int v, const char *valid, ...);
int input_error(Report *r, const ModelData *d, int v, const char *valid, ...);
int input_value_error(Report *r, const char *name, double value, const char *valid, ...);
int model_error(Report *r, const char *fmt, ...);
void model_event(Report *r, const char *fmt, ...);

/* Number formatting for messages; each returns buf. */
#define NUM_TEXT 32
const char *fmt_g9(char buf[NUM_TEXT], double x);
const char *fmt_repr(char buf[NUM_TEXT], double x);

#endif
