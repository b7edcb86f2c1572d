/* instance.c: one FMU instance, whatever the FMI version (see instance.h). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"

#define STATE_MAGIC 0x3145544154534441ULL   /* "ADSTATE1" */
#define ALL_CATEGORIES (LOG_ERROR | LOG_WARNING | LOG_EVENTS | LOG_CALLS)
/* what loggingOn at instantiation turns on: a trace of every call (logCalls) slows a host's
   logger down at every step, so it takes fmi2SetDebugLogging (all categories, or by name) */
#define DEFAULT_CATEGORIES (LOG_ERROR | LOG_WARNING | LOG_EVENTS)
#define TIME_TOLERANCE 1e-9                 /* relative: a doStep must start where the last ended */

static const char *const PHASE[] = {"instantiated", "initialisation mode", "step mode", "terminated",
                                    "error (reset the instance)"};
static const char *const CATEGORY[] = LOG_CATEGORIES;
static const char *const TYPE[] = {"Real", "Integer", "Boolean", "String"};

static uint64_t guid_hash(void)
{
    uint64_t h = 1469598103934665603ULL;   /* FNV-1a */
    for (const char *p = MODEL_GUID; *p; p++) h = (h ^ (unsigned char)*p) * 1099511628211ULL;
    return h;
}

/* ------------------------------------------------------------------ logging */

static const char *category_name(unsigned category)
{
    for (int k = 0; k < 4; k++)
        if (category == (1u << k)) return CATEGORY[k];
    return "logAll";
}

void adcs_log(Instance *in, int status, unsigned category, const char *fmt, ...)
{
    /* errors reach every host that has a logger, whatever its debug-logging switch */
    if (!in->logger || !(category == LOG_ERROR || (in->categories & category))) return;
    char text[MESSAGE_MAX + STRING_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    in->logger(in->env, status, category_name(category), text);
}

static void log_event(void *context, const char *text)
{
    Instance *in = context;
    adcs_log(in, ADCS_OK, LOG_EVENTS, "%s: %s", in->name, text);
}

static void new_report(Instance *in, Report *r)
{
    r->error[0] = 0;
    r->event = (in->categories & LOG_EVENTS) ? log_event : NULL;
    r->context = in;
}

static int fail(Instance *in, Report *r)
{
    in->x.phase = ERROR;
    adcs_log(in, ADCS_ERROR, LOG_ERROR, "%s: %s", in->name, r->error);
    return ADCS_ERROR;
}

static int error(Instance *in, const char *fmt, ...)
{
    char text[MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    adcs_log(in, ADCS_ERROR, LOG_ERROR, "%s: %s", in->name, text);
    return ADCS_ERROR;
}

int adcs_refuse(Instance *in, const char *call)
{
    return error(in, "%s is not allowed in %s", call, PHASE[in->x.phase]);
}

/* ------------------------------------------------------------------ life cycle */

static void start_values(InstanceData *x)
{
    memset(x, 0, sizeof *x);
    x->magic = STATE_MAGIC;
    x->guid_hash = guid_hash();
    x->size = sizeof *x;
    x->phase = INSTANTIATED;
    x->outputs_stale = 1;
    memcpy(x->d.v, START, sizeof x->d.v);
    for (int k = 0; k < N_STRINGS; k++) snprintf(x->d.s[k], STRING_MAX, "%s", START_STRING[k]);
}

Instance *adcs_new(const char *instance_name, adcs_logger logger, void *env, int logging_on)
{
    Instance *in = calloc(1, sizeof *in);
    if (!in) return NULL;
    snprintf(in->name, sizeof in->name, "%s", instance_name ? instance_name : "");
    in->logger = logger;
    in->env = env;
    in->categories = logging_on ? DEFAULT_CATEGORIES : 0;
    start_values(&in->x);
    return in;
}

void adcs_free(Instance *in) { free(in); }

int adcs_set_logging(Instance *in, int logging_on, size_t n, const char *const categories[])
{
    if (n == 0) {
        in->categories = logging_on ? ALL_CATEGORIES : 0;
        return ADCS_OK;
    }
    unsigned mask = 0;
    for (size_t i = 0; i < n; i++) {
        int k = 0;
        while (k < 4 && (!categories[i] || strcmp(categories[i], CATEGORY[k]) != 0)) k++;
        if (k == 4)
            return error(in, "unknown log category %s (known: logStatusError, logStatusWarning, logEvents, "
                         "logCalls)", categories[i] ? categories[i] : "(null)");
        mask |= 1u << k;
    }
    in->categories = logging_on ? (in->categories | mask) : (in->categories & ~mask);
    return ADCS_OK;
}

int adcs_reset(Instance *in)
{
    start_values(&in->x);
    return ADCS_OK;
}

int adcs_setup(Instance *in, double start_time)
{
    if (in->x.phase != INSTANTIATED) return adcs_refuse(in, "setting up the experiment");
    if (!isfinite(start_time)) {
        char t[NUM_TEXT];
        return error(in, "start time %s s must be a finite number", fmt_repr(t, start_time));
    }
    in->x.start_time = in->x.time = start_time;
    return ADCS_OK;
}

int adcs_enter_init(Instance *in)
{
    if (in->x.phase != INSTANTIATED) return adcs_refuse(in, "entering initialisation mode");
    in->x.phase = INIT;
    in->x.outputs_stale = 1;
    return ADCS_OK;
}

/* the checks that are the same for every model. The fast test of each runs over the Real
   scalars once, with no branch per value: x * 0 is 0 for a finite x and NaN for an infinite or
   NaN one, so the sum is 0 exactly when every value is finite; only then is the first
   non-finite value looked for, to name it. */
static int all_finite(const double *v, const Run *runs, int n)
{
    double acc = 0.0;
    for (int k = 0; k < n; k++)
        for (int i = 0; i < runs[k].size; i++) acc += v[runs[k].first + i] * 0.0;
    return acc == 0.0;
}

static int check_parameters(const ModelData *d, Report *r)
{
    if (all_finite(d->v, REAL_PARAMETER_RUNS, N_REAL_PARAMETER_RUNS)) return 0;
    for (int g = 0; g < N_GROUPS; g++) {
        const Group *G = &GROUPS[g];
        if (G->causality != C_PARAMETER || G->type != T_REAL) continue;
        for (int i = 0; i < G->size; i++)
            if (!isfinite(d->v[G->first + i])) return parameter_error(r, d, G->first, "finite numbers");
    }
    return 0;
}

static int check_inputs(const ModelData *d, Report *r)
{
    if (all_finite(d->v, REAL_INPUT_RUNS, N_REAL_INPUT_RUNS)) return 0;
    for (int g = 0; g < N_GROUPS; g++) {
        const Group *G = &GROUPS[g];
        if (G->causality != C_INPUT || G->type != T_REAL) continue;
        for (int i = 0; i < G->size; i++) {
            double x = d->v[G->first + i];
            if (!isfinite(x)) return input_value_error(r, G->name, x, "a finite number");
        }
    }
    return 0;
}

/* where: "at initialisation", or NULL for "after doStep at t = <t> s" (formatted only on an error) */
static int check_outputs(const ModelData *d, Report *r, const char *where, double t)
{
    if (all_finite(d->v, REAL_OUTPUT_RUNS, N_REAL_OUTPUT_RUNS)) return 0;
    for (int g = 0; g < N_GROUPS; g++) {
        const Group *G = &GROUPS[g];
        if (G->causality != C_OUTPUT || G->type != T_REAL) continue;
        for (int i = 0; i < G->size; i++) {
            double x = d->v[G->first + i];
            if (isfinite(x)) continue;
            char a[NUM_TEXT], b[NUM_TEXT], after[2 * NUM_TEXT];
            if (!where) snprintf(after, sizeof after, "after doStep at t = %s s", fmt_repr(b, t));
            return model_error(r, "output %s = %s is not finite %s: the model overflowed or diverged "
                               "(check the parameters, the inputs and the step size)",
                               G->name, fmt_repr(a, x), where ? where : after);
        }
    }
    return 0;
}

static int initialise(ModelData *d, double t0, Report *r)
{
    return check_parameters(d, r) || check_inputs(d, r) || model_init(d, t0, r)
           || check_outputs(d, r, "at initialisation", t0);
}

int adcs_exit_init(Instance *in)
{
    if (in->x.phase != INIT) return adcs_refuse(in, "exiting initialisation mode");
    Report r;
    new_report(in, &r);
    if (initialise(&in->x.d, in->x.start_time, &r)) return fail(in, &r);
    in->x.phase = STEP;
    in->x.outputs_stale = 0;
    in->x.time = in->x.start_time;
    return ADCS_OK;
}

int adcs_do_step(Instance *in, double t, double h)
{
    InstanceData *x = &in->x;
    if (x->phase != STEP) return adcs_refuse(in, "doStep");
    Report r;
    new_report(in, &r);
    char a[NUM_TEXT], b[NUM_TEXT];
    if (!(h > 0.0 && h < INFINITY)) {
        model_error(&r, "communication step size %s s must be a finite number > 0", fmt_repr(a, h));
        return fail(in, &r);
    }
    if (!(fabs(t - x->time) <= TIME_TOLERANCE * fmax(1.0, fabs(t)))) {
        model_error(&r, "doStep at t = %s s but the instance is at t = %s s", fmt_repr(a, t), fmt_repr(b, x->time));
        return fail(in, &r);
    }
    if (check_inputs(&x->d, &r) || model_step(&x->d, t, h, &r) || check_outputs(&x->d, &r, NULL, t))
        return fail(in, &r);
    x->time = t + h;
    return ADCS_OK;
}

int adcs_terminate(Instance *in)
{
    if (in->x.phase == INSTANTIATED || in->x.phase == TERMINATED) return adcs_refuse(in, "terminate");
    in->x.phase = TERMINATED;
    return ADCS_OK;
}

/* ------------------------------------------------------------------ values */

/* outputs read in initialisation mode are those of the values set so far (importers such as
   libcosim pass them between components before exitInitializationMode); a model that cannot
   be built yet keeps its start values, and exitInitializationMode reports the cause */
static void refresh_outputs(Instance *in)
{
    InstanceData *x = &in->x;
    x->outputs_stale = 0;
    ModelData *d = malloc(sizeof *d);
    if (!d) return;
    memcpy(d, &x->d, sizeof *d);
    Report r = {.event = NULL};
    if (!initialise(d, x->start_time, &r))
        for (int g = 0; g < N_GROUPS; g++)
            if (GROUPS[g].causality == C_OUTPUT)
                memcpy(&x->d.v[GROUPS[g].first], &d->v[GROUPS[g].first], GROUPS[g].size * sizeof(double));
    free(d);
}

static void scalar_name(char *buf, size_t n, unsigned vr)
{
    const Group *G = &GROUPS[GROUP_OF[vr]];
    int k = (int)vr - G->first;
    if (!G->rows) snprintf(buf, n, "%s", G->name);
    else if (!G->cols) snprintf(buf, n, "%s[%d]", G->name, k + 1);
    else snprintf(buf, n, "%s[%d,%d]", G->name, k / G->cols + 1, k % G->cols + 1);
}

/* 0 if vr names a scalar of this type, else the error */
static int check_vr(Instance *in, unsigned vr, int type, const char *call)
{
    if (vr >= N_VARS) return error(in, "%s: value reference %u does not exist (0 .. %d)", call, vr, N_VARS - 1);
    if (GROUPS[GROUP_OF[vr]].type != type) {
        char name[STRING_MAX];
        scalar_name(name, sizeof name, vr);
        return error(in, "%s: value reference %u is %s, a %s, not a %s", call, vr, name,
                     TYPE[GROUPS[GROUP_OF[vr]].type], TYPE[type]);
    }
    return 0;
}

static int check_get(Instance *in, const unsigned vr[], size_t n, int type, const char *call)
{
    for (size_t i = 0; i < n; i++)
        if (check_vr(in, vr[i], type, call)) return ADCS_ERROR;
    if (in->x.phase == INIT && in->x.outputs_stale) refresh_outputs(in);
    return ADCS_OK;
}

static int check_set(Instance *in, const unsigned vr[], size_t n, int type, const char *call)
{
    Phase p = in->x.phase;
    if (p == TERMINATED || p == ERROR) return adcs_refuse(in, call);
    for (size_t i = 0; i < n; i++) {
        if (check_vr(in, vr[i], type, call)) return ADCS_ERROR;
        const Group *G = &GROUPS[GROUP_OF[vr[i]]];
        char name[STRING_MAX];
        if (G->causality == C_OUTPUT) {
            scalar_name(name, sizeof name, vr[i]);
            return error(in, "%s: %s is an output: it cannot be set", call, name);
        }
        if (G->causality == C_PARAMETER && p == STEP) {
            scalar_name(name, sizeof name, vr[i]);
            return error(in, "%s: parameter %s is fixed: set it before exitInitializationMode", call, name);
        }
    }
    if (p != STEP) in->x.outputs_stale = 1;
    return ADCS_OK;
}

int adcs_get_real(Instance *in, const unsigned vr[], size_t n, double value[])
{
    if (check_get(in, vr, n, T_REAL, "getReal")) return ADCS_ERROR;
    for (size_t i = 0; i < n; i++) value[i] = in->x.d.v[vr[i]];
    return ADCS_OK;
}

int adcs_get_integer(Instance *in, const unsigned vr[], size_t n, int value[])
{
    if (check_get(in, vr, n, T_INTEGER, "getInteger")) return ADCS_ERROR;
    for (size_t i = 0; i < n; i++) value[i] = (int)in->x.d.v[vr[i]];
    return ADCS_OK;
}

int adcs_get_boolean(Instance *in, const unsigned vr[], size_t n, int value[])
{
    if (check_get(in, vr, n, T_BOOLEAN, "getBoolean")) return ADCS_ERROR;
    for (size_t i = 0; i < n; i++) value[i] = in->x.d.v[vr[i]] != 0.0;
    return ADCS_OK;
}

int adcs_get_string(Instance *in, const unsigned vr[], size_t n, const char *value[])
{
    if (check_get(in, vr, n, T_STRING, "getString")) return ADCS_ERROR;
    for (size_t i = 0; i < n; i++) value[i] = in->x.d.s[GROUPS[GROUP_OF[vr[i]]].slot];
    return ADCS_OK;
}

int adcs_set_real(Instance *in, const unsigned vr[], size_t n, const double value[])
{
    if (check_set(in, vr, n, T_REAL, "setReal")) return ADCS_ERROR;
    for (size_t i = 0; i < n; i++) in->x.d.v[vr[i]] = value[i];
    return ADCS_OK;
}

int adcs_set_integer(Instance *in, const unsigned vr[], size_t n, const int value[])
{
    if (check_set(in, vr, n, T_INTEGER, "setInteger")) return ADCS_ERROR;
    for (size_t i = 0; i < n; i++) in->x.d.v[vr[i]] = (double)value[i];
    return ADCS_OK;
}

int adcs_set_boolean(Instance *in, const unsigned vr[], size_t n, const int value[])
{
    if (check_set(in, vr, n, T_BOOLEAN, "setBoolean")) return ADCS_ERROR;
    for (size_t i = 0; i < n; i++) in->x.d.v[vr[i]] = value[i] ? 1.0 : 0.0;
    return ADCS_OK;
}

int adcs_set_string(Instance *in, const unsigned vr[], size_t n, const char *const value[])
{
    if (check_set(in, vr, n, T_STRING, "setString")) return ADCS_ERROR;
    for (size_t i = 0; i < n; i++) {
        char name[STRING_MAX];
        scalar_name(name, sizeof name, vr[i]);
        if (!value[i]) return error(in, "setString: %s: a NULL string", name);
        if (strlen(value[i]) >= STRING_MAX)
            return error(in, "setString: %s: a string of %zu bytes, more than the %d this FMU holds", name,
                         strlen(value[i]), STRING_MAX - 1);
        snprintf(in->x.d.s[GROUPS[GROUP_OF[vr[i]]].slot], STRING_MAX, "%s", value[i]);
    }
    return ADCS_OK;
}

/* ------------------------------------------------------------------ FMU state */

size_t adcs_state_size(void) { return sizeof(InstanceData); }

int adcs_get_state(Instance *in, void *state)
{
    memcpy(state, &in->x, sizeof in->x);
    return ADCS_OK;
}

int adcs_check_state(Instance *in, const void *state, size_t size)
{
    InstanceData head;
    if (size != sizeof head)
        return error(in, "an FMU state of %zu bytes, where this FMU's are %zu: not one of its states", size,
                     sizeof head);
    memcpy(&head, state, sizeof head);
    if (head.magic != STATE_MAGIC || head.size != sizeof head || head.guid_hash != guid_hash())
        return error(in, "an FMU state that this FMU (%s) did not write", MODEL_GUID);
    return ADCS_OK;
}

int adcs_set_state(Instance *in, const void *state)
{
    if (adcs_check_state(in, state, sizeof in->x)) return ADCS_ERROR;
    memcpy(&in->x, state, sizeof in->x);
    return ADCS_OK;
}

/* The FMI translations' FMU states: a host's state is an InstanceData in memory of the wrapper's
   (malloc); `call` is the FMI function's name, for the messages. */
int adcs_state_get(Instance *in, void **state, const char *call)
{
    if (!state) return error(in, "%s with a NULL pointer", call);
    if (!*state && !(*state = malloc(sizeof in->x))) return error(in, "%s: out of memory", call);
    return adcs_get_state(in, *state);
}

int adcs_state_put(Instance *in, const void *state, const char *call)
{
    if (!state) return error(in, "%s with a NULL state", call);
    return adcs_set_state(in, state);
}

void adcs_state_free(void **state)
{
    if (state) {
        free(*state);
        *state = NULL;
    }
}

int adcs_state_serialize(Instance *in, const void *state, void *bytes, size_t size, const char *call)
{
    if (!state || !bytes) return error(in, "%s with a NULL state or buffer", call);
    if (adcs_check_state(in, state, size)) return ADCS_ERROR;
    memcpy(bytes, state, size);
    return ADCS_OK;
}

int adcs_state_deserialize(Instance *in, const void *bytes, size_t size, void **state, const char *call)
{
    if (!state || !bytes) return error(in, "%s with a NULL state or buffer", call);
    if (adcs_check_state(in, bytes, size)) return ADCS_ERROR;
    if (!*state && !(*state = malloc(size))) return error(in, "%s: out of memory", call);
    memcpy(*state, bytes, size);
    return ADCS_OK;
}

double *adcs_values(Instance *in) { return in->x.d.v; }

double adcs_time(Instance *in) { return in->x.time; }
