/* fmi3.c: the FMI 3.0 co-simulation functions over instance.c.

   Value references: 0 is `time` (the independent variable); k >= 1 is the k-th variable of the
   interface table, a scalar or an array whose elements are the FMI 2.0 scalars of that
   variable in the same order (row-major). The FMU has Float64, Int32, Boolean and String
   variables; a call for any other type, model exchange, event mode, clocks, configuration
   mode or derivatives returns fmi3Error with a message. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "instance.h"

typedef struct {
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} Host;

static void host_log(void *env, int status, const char *category, const char *message)
{
    const Host *h = env;
    h->log(h->env, (fmi3Status)status, category, message);
}

#define INSTANCE(i) Instance *in = (Instance *)(i); if (!in) return fmi3Error
/* the arguments are formatted only when the host asked for logCalls */
#define CALL(fmt, ...) \
    do { if (in->categories & LOG_CALLS) adcs_log(in, ADCS_OK, LOG_CALLS, "%s: " fmt, in->name, __VA_ARGS__); } while (0)

static fmi3Status not_provided(fmi3Instance instance, const char *what)
{
    INSTANCE(instance);
    adcs_log(in, ADCS_ERROR, LOG_ERROR, "%s: %s is not provided by this FMU", in->name, what);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    INSTANCE(instance);
    return (fmi3Status)adcs_set_logging(in, loggingOn, nCategories, categories);
}

static fmi3Instance refuse_instantiate(fmi3String instanceName, fmi3InstanceEnvironment env,
                                       fmi3LogMessageCallback log, const char *why)
{
    (void)instanceName;
    if (log) log(env, fmi3Error, "logStatusError", why);
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)resourcePath, (void)visible, (void)earlyReturnAllowed, (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables, (void)intermediateUpdate;
    if (eventModeUsed)
        return refuse_instantiate(instanceName, instanceEnvironment, logMessage,
                                  "this FMU has no event mode (hasEventMode is false)");
    if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID) != 0)
        return refuse_instantiate(instanceName, instanceEnvironment, logMessage,
                                  "the instantiation token is not this FMU's " MODEL_GUID);
    Host *host = NULL;
    if (logMessage) {
        if (!(host = malloc(sizeof *host))) return NULL;
        host->log = logMessage;
        host->env = instanceEnvironment;
    }
    Instance *in = adcs_new(instanceName, host ? host_log : NULL, host, loggingOn);
    if (!in) free(host);
    return in;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    return refuse_instantiate(instanceName, instanceEnvironment, logMessage, "this FMU supports co-simulation only");
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn, (void)clockUpdate;
    (void)lockPreemption, (void)unlockPreemption;
    return refuse_instantiate(instanceName, instanceEnvironment, logMessage, "this FMU supports co-simulation only");
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *in = instance;
    if (!in) return;
    free(in->env);
    adcs_free(in);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    INSTANCE(instance);
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    char a[NUM_TEXT];
    CALL("fmi3EnterInitializationMode(startTime = %s)", fmt_repr(a, startTime));
    if (in->x.phase != INSTANTIATED) return (fmi3Status)adcs_refuse(in, "entering initialisation mode");
    int s = adcs_setup(in, startTime);
    return (fmi3Status)(s ? s : adcs_enter_init(in));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    INSTANCE(instance);
    CALL("%s", "fmi3ExitInitializationMode");
    return (fmi3Status)adcs_exit_init(in);
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    INSTANCE(instance);
    CALL("%s", "fmi3Terminate");
    return (fmi3Status)adcs_terminate(in);
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    INSTANCE(instance);
    CALL("%s", "fmi3Reset");
    return (fmi3Status)adcs_reset(in);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return not_provided(instance, "event mode"); }

/* ------------------------------------------------------------------ values */

/* the group of an FMI 3.0 value reference of this type, or NULL with the error logged */
static const Group *group(Instance *in, fmi3ValueReference vr, int type, const char *call)
{
    static const char *const TYPE[] = {"Float64", "Int32", "Boolean", "String"};
    if (vr == 0 || vr > N_GROUPS) {
        adcs_log(in, ADCS_ERROR, LOG_ERROR, "%s: %s: value reference %u does not exist (1 .. %d%s)", in->name, call,
                 vr, N_GROUPS, vr == 0 && type != T_REAL ? "; 0 is the Float64 time" : "");
        return NULL;
    }
    const Group *G = &GROUPS[vr - 1];
    if (G->type != type) {
        adcs_log(in, ADCS_ERROR, LOG_ERROR, "%s: %s: value reference %u is %s, a %s, not a %s", in->name, call, vr,
                 G->name, TYPE[G->type], TYPE[type]);
        return NULL;
    }
    return G;
}

static int count(Instance *in, const fmi3ValueReference vr[], size_t n, size_t n_values, int type, const char *call)
{
    size_t total = 0;
    for (size_t i = 0; i < n; i++) {
        if (type == T_REAL && vr[i] == 0) {
            total++;
            continue;
        }
        const Group *G = group(in, vr[i], type, call);
        if (!G) return -1;
        total += G->size;
    }
    if (total != n_values) {
        adcs_log(in, ADCS_ERROR, LOG_ERROR, "%s: %s: %zu values for value references holding %zu", in->name, call,
                 n_values, total);
        return -1;
    }
    return 0;
}

/* one group's scalar value references, for instance.c's calls */
static size_t scalars(const Group *G, unsigned out[])
{
    for (int k = 0; k < G->size; k++) out[k] = G->first + (unsigned)k;
    return G->size;
}

#define MAX_GROUP 64

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Float64 values[],
                          size_t nValues)
{
    INSTANCE(instance);
    if (count(in, vr, n, nValues, T_REAL, "fmi3GetFloat64")) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) {
            *values++ = adcs_time(in);
            continue;
        }
        unsigned s[MAX_GROUP];
        size_t k = scalars(&GROUPS[vr[i] - 1], s);
        if (adcs_get_real(in, s, k, values)) return fmi3Error;
        values += k;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Float64 values[],
                          size_t nValues)
{
    INSTANCE(instance);
    for (size_t i = 0; i < n; i++)
        if (vr[i] == 0) return (fmi3Status)adcs_refuse(in, "fmi3SetFloat64 of the independent variable time");
    if (count(in, vr, n, nValues, T_REAL, "fmi3SetFloat64")) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        unsigned s[MAX_GROUP];
        size_t k = scalars(&GROUPS[vr[i] - 1], s);
        if (adcs_set_real(in, s, k, values)) return fmi3Error;
        values += k;
    }
    return fmi3OK;
}

/* Int32 and Boolean through instance.c's int arrays */
static fmi3Status get_ints(Instance *in, const fmi3ValueReference vr[], size_t n, size_t n_values, int type,
                           const char *call, int32_t *i32, bool *b)
{
    if (count(in, vr, n, n_values, type, call)) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        unsigned s[MAX_GROUP];
        int x[MAX_GROUP];
        size_t k = scalars(&GROUPS[vr[i] - 1], s);
        if ((type == T_INTEGER ? adcs_get_integer : adcs_get_boolean)(in, s, k, x)) return fmi3Error;
        for (size_t j = 0; j < k; j++) {
            if (i32) *i32++ = x[j];
            else *b++ = x[j] != 0;
        }
    }
    return fmi3OK;
}

static fmi3Status set_ints(Instance *in, const fmi3ValueReference vr[], size_t n, size_t n_values, int type,
                           const char *call, const int32_t *i32, const bool *b)
{
    if (count(in, vr, n, n_values, type, call)) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        unsigned s[MAX_GROUP];
        int x[MAX_GROUP];
        size_t k = scalars(&GROUPS[vr[i] - 1], s);
        for (size_t j = 0; j < k; j++) x[j] = i32 ? *i32++ : *b++;
        if ((type == T_INTEGER ? adcs_set_integer : adcs_set_boolean)(in, s, k, x)) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Int32 values[],
                        size_t nValues)
{
    INSTANCE(instance);
    return get_ints(in, vr, n, nValues, T_INTEGER, "fmi3GetInt32", values, NULL);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Int32 values[],
                        size_t nValues)
{
    INSTANCE(instance);
    return set_ints(in, vr, n, nValues, T_INTEGER, "fmi3SetInt32", values, NULL);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Boolean values[],
                          size_t nValues)
{
    INSTANCE(instance);
    return get_ints(in, vr, n, nValues, T_BOOLEAN, "fmi3GetBoolean", NULL, values);
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Boolean values[],
                          size_t nValues)
{
    INSTANCE(instance);
    return set_ints(in, vr, n, nValues, T_BOOLEAN, "fmi3SetBoolean", NULL, values);
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3String values[],
                         size_t nValues)
{
    INSTANCE(instance);
    if (count(in, vr, n, nValues, T_STRING, "fmi3GetString")) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        unsigned s[MAX_GROUP];
        size_t k = scalars(&GROUPS[vr[i] - 1], s);
        if (adcs_get_string(in, s, k, values)) return fmi3Error;
        values += k;
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3String values[],
                         size_t nValues)
{
    INSTANCE(instance);
    if (count(in, vr, n, nValues, T_STRING, "fmi3SetString")) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        unsigned s[MAX_GROUP];
        size_t k = scalars(&GROUPS[vr[i] - 1], s);
        if (adcs_set_string(in, s, k, values)) return fmi3Error;
        values += k;
    }
    return fmi3OK;
}

/* the types this FMU has no variables of */
#define NO_TYPE(Name, T)                                                                                        \
    fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, T values[],        \
                             size_t nValues)                                                                    \
    {                                                                                                           \
        (void)vr, (void)n, (void)values, (void)nValues;                                                         \
        return not_provided(instance, "a variable of type " #Name);                                             \
    }                                                                                                           \
    fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const T values[],  \
                             size_t nValues)                                                                    \
    {                                                                                                           \
        (void)vr, (void)n, (void)values, (void)nValues;                                                         \
        return not_provided(instance, "a variable of type " #Name);                                             \
    }
NO_TYPE(Float32, fmi3Float32)
NO_TYPE(Int8, fmi3Int8)
NO_TYPE(UInt8, fmi3UInt8)
NO_TYPE(Int16, fmi3Int16)
NO_TYPE(UInt16, fmi3UInt16)
NO_TYPE(UInt32, fmi3UInt32)
NO_TYPE(Int64, fmi3Int64)
NO_TYPE(UInt64, fmi3UInt64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)vr, (void)n, (void)valueSizes, (void)values, (void)nValues;
    return not_provided(instance, "a variable of type Binary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vr, (void)n, (void)valueSizes, (void)values, (void)nValues;
    return not_provided(instance, "a variable of type Binary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Clock values[])
{
    (void)vr, (void)n, (void)values;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Clock values[])
{
    (void)vr, (void)n, (void)values;
    return not_provided(instance, "a clock");
}

/* ------------------------------------------------------------------ FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    INSTANCE(instance);
    return (fmi3Status)adcs_state_get(in, state, "fmi3GetFMUState");
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state)
{
    INSTANCE(instance);
    return (fmi3Status)adcs_state_put(in, state, "fmi3SetFMUState");
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    INSTANCE(instance);
    adcs_state_free(state);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size)
{
    INSTANCE(instance);
    (void)state;
    *size = adcs_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte bytes[], size_t size)
{
    INSTANCE(instance);
    return (fmi3Status)adcs_state_serialize(in, state, bytes, size, "fmi3SerializeFMUState");
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size, fmi3FMUState *state)
{
    INSTANCE(instance);
    return (fmi3Status)adcs_state_deserialize(in, bytes, size, state, "fmi3DeserializeFMUState");
}

/* ------------------------------------------------------------------ co-simulation */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    INSTANCE(instance);
    (void)noSetFMUStatePriorToCurrentPoint;
    char a[NUM_TEXT], b[NUM_TEXT];
    CALL("fmi3DoStep(%s, %s)", fmt_repr(a, currentCommunicationPoint), fmt_repr(b, communicationStepSize));
    int s = adcs_do_step(in, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = false;
    if (terminateSimulation) *terminateSimulation = false;
    if (earlyReturn) *earlyReturn = false;
    if (lastSuccessfulTime) *lastSuccessfulTime = adcs_time(in);
    return (fmi3Status)s;
}

/* ------------------------------------------------------------------ not provided */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference, (void)nDependencies;
    return not_provided(instance, "variable dependency information");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent, (void)elementIndicesOfDependent, (void)independents, (void)elementIndicesOfIndependents;
    (void)dependencyKinds, (void)nDependencies;
    return not_provided(instance, "variable dependency information");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity;
    (void)nSensitivity;
    return not_provided(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed, (void)sensitivity;
    (void)nSensitivity;
    return not_provided(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return not_provided(instance, "configuration mode (no structural parameters)");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return not_provided(instance, "configuration mode (no structural parameters)");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)n, (void)intervals, (void)qualifiers;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)n, (void)counters, (void)resolutions, (void)qualifiers;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Float64 shifts[])
{
    (void)vr, (void)n, (void)shifts;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  const fmi3Float64 intervals[])
{
    (void)vr, (void)n, (void)intervals;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                               const fmi3Float64 shifts[])
{
    (void)vr, (void)n, (void)shifts;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return not_provided(instance, "a clock");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { return not_provided(instance, "event mode"); }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate, (void)terminateSimulation, (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged, (void)nextEventTimeDefined, (void)nextEventTime;
    return not_provided(instance, "event mode");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { return not_provided(instance, "model exchange"); }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx)
{
    (void)x, (void)nx;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nx)
{
    (void)derivatives, (void)nx;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t ni)
{
    (void)eventIndicators, (void)ni;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx)
{
    (void)x, (void)nx;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx)
{
    (void)nominals, (void)nx;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n)
{
    (void)n;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n)
{
    (void)n;
    return not_provided(instance, "model exchange");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return not_provided(instance, "event mode (step mode is entered at fmi3ExitInitializationMode)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)vr, (void)n, (void)orders, (void)values, (void)nValues;
    return not_provided(instance, "fmi3GetOutputDerivatives (maxOutputDerivativeOrder is 0)");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference, (void)activationTime;
    return not_provided(instance, "scheduled execution");
}
