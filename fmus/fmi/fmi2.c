/* fmi2.c: the FMI 2.0 co-simulation functions over instance.c.

   fmi2Component is the Instance. Every function checks for a NULL instance, and every call
   that its phase does not allow is refused by instance.c with a message. Model exchange,
   directional derivatives, input interpolation and asynchronous steps are not provided (the
   modelDescription says so): those functions return fmi2Error with a message. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

/* what the host gave at fmi2Instantiate: a copy of its callbacks (the host need not keep its
   struct alive) and its environment pointer */
typedef struct {
    fmi2CallbackFunctions cb;
    char name[STRING_MAX];
} Host;

/* the host's logger takes a printf format: a '%' of the message must reach it as "%%" */
static void host_log(void *env, int status, const char *category, const char *message)
{
    const Host *h = env;
    char text[2 * MESSAGE_MAX];
    size_t o = 0;
    for (const char *p = message; *p && o + 2 < sizeof text; p++) {
        if (*p == '%') text[o++] = '%';
        text[o++] = *p;
    }
    text[o] = 0;
    h->cb.logger(h->cb.componentEnvironment, h->name, (fmi2Status)status, category, text);
}

#define INSTANCE(c) Instance *in = (Instance *)(c); if (!in) return fmi2Error
/* the arguments are formatted only when the host asked for logCalls */
#define CALL(fmt, ...) \
    do { if (in->categories & LOG_CALLS) adcs_log(in, ADCS_OK, LOG_CALLS, "%s: " fmt, in->name, __VA_ARGS__); } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;
    (void)visible;
    const char *name = instanceName ? instanceName : "";
    Host *host = NULL;
    if (functions && functions->logger) {
        host = malloc(sizeof *host);
        if (!host) return NULL;
        host->cb = *functions;
        snprintf(host->name, sizeof host->name, "%s", name);
    }
    const char *why = NULL;
    if (fmuType != fmi2CoSimulation) why = "this FMU supports co-simulation only";
    else if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) why = "the GUID is not this FMU's " MODEL_GUID;
    Instance *in = why ? NULL : adcs_new(name, host ? host_log : NULL, host, loggingOn);
    if (!in) {
        if (host) {
            host->cb.logger(host->cb.componentEnvironment, name, fmi2Error, "logStatusError",
                            why ? why : "out of memory");
            free(host);
        }
        return NULL;
    }
    return in;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *in = c;
    if (!in) return;
    free(in->env);
    adcs_free(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_set_logging(in, loggingOn, nCategories, categories);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    INSTANCE(c);
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    char a[NUM_TEXT];
    CALL("fmi2SetupExperiment(startTime = %s)", fmt_repr(a, startTime));
    return (fmi2Status)adcs_setup(in, startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    INSTANCE(c);
    CALL("%s", "fmi2EnterInitializationMode");
    return (fmi2Status)adcs_enter_init(in);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    INSTANCE(c);
    CALL("%s", "fmi2ExitInitializationMode");
    return (fmi2Status)adcs_exit_init(in);
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    INSTANCE(c);
    CALL("%s", "fmi2Terminate");
    return (fmi2Status)adcs_terminate(in);
}

fmi2Status fmi2Reset(fmi2Component c)
{
    INSTANCE(c);
    CALL("%s", "fmi2Reset");
    return (fmi2Status)adcs_reset(in);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_get_real(in, vr, n, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_get_integer(in, vr, n, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_get_boolean(in, vr, n, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_get_string(in, vr, n, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_set_real(in, vr, n, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_set_integer(in, vr, n, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_set_boolean(in, vr, n, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[])
{
    INSTANCE(c);
    return (fmi2Status)adcs_set_string(in, vr, n, value);
}

/* ------------------------------------------------------------------ FMU state */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    INSTANCE(c);
    return (fmi2Status)adcs_state_get(in, state, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    INSTANCE(c);
    return (fmi2Status)adcs_state_put(in, state, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    INSTANCE(c);
    adcs_state_free(state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    INSTANCE(c);
    (void)state;
    *size = adcs_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    INSTANCE(c);
    return (fmi2Status)adcs_state_serialize(in, state, bytes, size, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    INSTANCE(c);
    return (fmi2Status)adcs_state_deserialize(in, bytes, size, state, "fmi2DeSerializeFMUstate");
}

/* ------------------------------------------------------------------ co-simulation */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    INSTANCE(c);
    (void)noSetFMUStatePriorToCurrentPoint;
    char a[NUM_TEXT], b[NUM_TEXT];
    CALL("fmi2DoStep(%s, %s)", fmt_repr(a, currentCommunicationPoint), fmt_repr(b, communicationStepSize));
    return (fmi2Status)adcs_do_step(in, currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    INSTANCE(c);
    if (s != fmi2LastSuccessfulTime) return (fmi2Status)adcs_refuse(in, "fmi2GetRealStatus of a kind other than fmi2LastSuccessfulTime");
    *value = adcs_time(in);
    return fmi2OK;
}

/* ------------------------------------------------------------------ not provided */

static fmi2Status not_provided(fmi2Component c, const char *what)
{
    INSTANCE(c);
    adcs_log(in, ADCS_ERROR, LOG_ERROR, "%s: %s is not provided by this FMU", in->name, what);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return not_provided(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return not_provided(c, "fmi2SetRealInputDerivatives (canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return not_provided(c, "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder is 0)");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return not_provided(c, "fmi2CancelStep (doStep is synchronous)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s, (void)value;
    return not_provided(c, "fmi2GetStatus (doStep is synchronous)");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s, (void)value;
    return not_provided(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)s, (void)value;
    return not_provided(c, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s, (void)value;
    return not_provided(c, "fmi2GetStringStatus");
}

/* model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { return not_provided(c, "model exchange"); }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    (void)info;
    return not_provided(c, "model exchange");
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return not_provided(c, "model exchange"); }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    return not_provided(c, "model exchange");
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    (void)time;
    return not_provided(c, "model exchange");
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    (void)x, (void)nx;
    return not_provided(c, "model exchange");
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    (void)derivatives, (void)nx;
    return not_provided(c, "model exchange");
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    (void)eventIndicators, (void)ni;
    return not_provided(c, "model exchange");
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    (void)x, (void)nx;
    return not_provided(c, "model exchange");
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    (void)x_nominal, (void)nx;
    return not_provided(c, "model exchange");
}
