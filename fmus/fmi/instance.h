/* instance.h: one FMU instance, whatever the FMI version (fmi2.c and fmi3.c translate).

   The same functions, exported as adcs_*, are the C core's own API: the Python flavour
   (fmus/core.py, pythonfmu) and the in-process engine call them through ctypes, so every way
   of running a model goes through this one file.

   States (FMI 2.0 co-simulation, FMI 3.0 co-simulation without event mode):
     INSTANTIATED -enter_init-> INIT -exit_init-> STEP -terminate-> TERMINATED
   A failed exit_init or do_step leaves the instance in ERROR, where only gets, reset,
   set_state and free are accepted. reset goes back to INSTANTIATED with the start values
   from any state. A call that its state does not allow is refused with ADCS_ERROR and a
   message naming the call and the state. */
#ifndef ADCS_INSTANCE_H
#define ADCS_INSTANCE_H

#include <stddef.h>

#include "model.h"

/* statuses, numbered as fmi2Status and fmi3Status */
enum { ADCS_OK = 0, ADCS_WARNING = 1, ADCS_DISCARD = 2, ADCS_ERROR = 3, ADCS_FATAL = 4 };

typedef enum { INSTANTIATED, INIT, STEP, TERMINATED, ERROR } Phase;

/* log categories, as declared in the modelDescription */
enum { LOG_ERROR = 1, LOG_WARNING = 2, LOG_EVENTS = 4, LOG_CALLS = 8 };
#define LOG_CATEGORIES {"logStatusError", "logStatusWarning", "logEvents", "logCalls"}

#if defined(_WIN32)
#define ADCS_EXPORT __declspec(dllexport)
#else
#define ADCS_EXPORT __attribute__((visibility("default")))
#endif

typedef void (*adcs_logger)(void *env, int status, const char *category, const char *message);

/* What an FMU state holds: everything that changes after instantiation. */
typedef struct {
    uint64_t magic, guid_hash, size;   /* checked when a serialised state is read back */
    Phase phase;
    int outputs_stale;                 /* in INIT: outputs to recompute before a get */
    double start_time, time;
    ModelData d;
} InstanceData;

typedef struct {
    char name[STRING_MAX];
    adcs_logger logger;
    void *env;
    unsigned categories;               /* LOG_* enabled; errors are logged whenever there is a logger */
    InstanceData x;
} Instance;

ADCS_EXPORT Instance *adcs_new(const char *instance_name, adcs_logger logger, void *env, int logging_on);
ADCS_EXPORT void adcs_free(Instance *in);
ADCS_EXPORT int adcs_set_logging(Instance *in, int logging_on, size_t n, const char *const categories[]);
ADCS_EXPORT int adcs_reset(Instance *in);
ADCS_EXPORT int adcs_setup(Instance *in, double start_time);
ADCS_EXPORT int adcs_enter_init(Instance *in);
ADCS_EXPORT int adcs_exit_init(Instance *in);
ADCS_EXPORT int adcs_do_step(Instance *in, double t, double h);
ADCS_EXPORT int adcs_terminate(Instance *in);

ADCS_EXPORT int adcs_get_real(Instance *in, const unsigned vr[], size_t n, double value[]);
ADCS_EXPORT int adcs_get_integer(Instance *in, const unsigned vr[], size_t n, int value[]);
ADCS_EXPORT int adcs_get_boolean(Instance *in, const unsigned vr[], size_t n, int value[]);
ADCS_EXPORT int adcs_get_string(Instance *in, const unsigned vr[], size_t n, const char *value[]);
ADCS_EXPORT int adcs_set_real(Instance *in, const unsigned vr[], size_t n, const double value[]);
ADCS_EXPORT int adcs_set_integer(Instance *in, const unsigned vr[], size_t n, const int value[]);
ADCS_EXPORT int adcs_set_boolean(Instance *in, const unsigned vr[], size_t n, const int value[]);
ADCS_EXPORT int adcs_set_string(Instance *in, const unsigned vr[], size_t n, const char *const value[]);

/* FMU state: a copy of InstanceData, which is also its serialised form */
ADCS_EXPORT size_t adcs_state_size(void);
ADCS_EXPORT int adcs_get_state(Instance *in, void *state);
ADCS_EXPORT int adcs_set_state(Instance *in, const void *state);
ADCS_EXPORT int adcs_check_state(Instance *in, const void *state, size_t size);

/* the value array, for a loop that copies values itself (the in-process engine) */
ADCS_EXPORT double *adcs_values(Instance *in);
ADCS_EXPORT double adcs_time(Instance *in);

/* for the FMI translations */
void adcs_log(Instance *in, int status, unsigned category, const char *fmt, ...);
int adcs_refuse(Instance *in, const char *call);   /* a call the phase does not allow */
int adcs_state_get(Instance *in, void **state, const char *call);
int adcs_state_put(Instance *in, const void *state, const char *call);
void adcs_state_free(void **state);
int adcs_state_serialize(Instance *in, const void *state, void *bytes, size_t size, const char *call);
int adcs_state_deserialize(Instance *in, const void *bytes, size_t size, void **state, const char *call);

#endif
