/* A minimal FMI 2.0 co-simulation host in C, unrelated to any simulation library: it loads
 * one unzipped FMU's linux64 binary RTLD_LOCAL and drives one instance.
 *
 *   mini_host UNZIPDIR MODEL_ID GUID STEP NSTEPS [TOKEN...]
 *     r:VR=X  i:VR=N  b:VR=0|1  s:VR=TEXT   set in initialization mode
 *     R:VR    I:VR    B:VR                  print after initialization and every step
 *
 * Output lines: "LOG status category message" (newlines as \n), "STATUS call code" for any
 * call not returning fmi2OK, "OUT t v..." (%.17g), "TIME instantiate seconds",
 * "INSTANTIATE_NULL", "DONE". The step k runs from t = k * STEP. Exit status 0 unless the
 * host itself is misused: an FMU failing is reported, not a host failure.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

static const char *STATUS[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    (void)instance;
    char text[16384];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    printf("LOG %s %s ", status <= fmi2Pending ? STATUS[status] : "?", category ? category : "-");
    for (const char *c = text; *c; ++c)
        if (*c == '\n') fputs("\\n", stdout); else putchar(*c);
    putchar('\n');
}

static void *load(void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "mini_host: %s missing\n", name);
        exit(2);
    }
    return f;
}
#define LOAD(name) fmi2##name##TYPE *name = (fmi2##name##TYPE *)load(lib, "fmi2" #name)

static int check(const char *call, fmi2Status s)
{
    if (s != fmi2OK) printf("STATUS %s %d\n", call, (int)s);
    return s == fmi2OK || s == fmi2Warning;
}

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: mini_host UNZIPDIR MODEL_ID GUID STEP NSTEPS [TOKEN...]\n");
        return 2;
    }
    const char *dir = argv[1], *id = argv[2], *guid = argv[3];
    double h = atof(argv[4]);
    int nsteps = atoi(argv[5]);
    char path[4096], resources[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "mini_host: %s\n", dlerror());
        return 2;
    }
    LOAD(Instantiate); LOAD(FreeInstance); LOAD(SetupExperiment); LOAD(EnterInitializationMode);
    LOAD(ExitInitializationMode); LOAD(Terminate); LOAD(DoStep);
    LOAD(GetReal); LOAD(GetInteger); LOAD(GetBoolean);
    LOAD(SetReal); LOAD(SetInteger); LOAD(SetBoolean); LOAD(SetString);

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    fmi2Component c = Instantiate("instance", fmi2CoSimulation, guid, resources, &cb, fmi2False, fmi2True);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("TIME instantiate %.6f\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec));
    if (!c) {
        puts("INSTANTIATE_NULL");
        puts("DONE");
        dlclose(lib);
        return 0;
    }
    int ok = check("fmi2SetupExperiment", SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0)) &&
             check("fmi2EnterInitializationMode", EnterInitializationMode(c));
    char kinds[argc];
    fmi2ValueReference outs[argc];
    int nout = 0;
    for (int k = 6; ok && k < argc; ++k) {
        char kind = argv[k][0];
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[k] + 2, NULL, 10);
        const char *value = strchr(argv[k], '=');
        value = value ? value + 1 : "";
        if (kind == 'R' || kind == 'I' || kind == 'B') {
            kinds[nout] = kind;
            outs[nout++] = vr;
        } else if (kind == 'r') {
            fmi2Real x = strtod(value, NULL);
            ok = check("fmi2SetReal", SetReal(c, &vr, 1, &x));
        } else if (kind == 'i') {
            fmi2Integer x = atoi(value);
            ok = check("fmi2SetInteger", SetInteger(c, &vr, 1, &x));
        } else if (kind == 'b') {
            fmi2Boolean x = atoi(value) != 0;
            ok = check("fmi2SetBoolean", SetBoolean(c, &vr, 1, &x));
        } else if (kind == 's') {
            ok = check("fmi2SetString", SetString(c, &vr, 1, &value));
        }
    }
    ok = ok && check("fmi2ExitInitializationMode", ExitInitializationMode(c));
    for (int step = 0; ok && step <= nsteps; ++step) {
        if (step > 0) ok = check("fmi2DoStep", DoStep(c, (step - 1) * h, h, fmi2True));
        if (!ok) break;
        printf("OUT %.17g", step * h);
        for (int j = 0; ok && j < nout; ++j) {
            if (kinds[j] == 'R') {
                fmi2Real x;
                if ((ok = check("fmi2GetReal", GetReal(c, &outs[j], 1, &x)))) printf(" %.17g", x);
            } else if (kinds[j] == 'I') {
                fmi2Integer x;
                if ((ok = check("fmi2GetInteger", GetInteger(c, &outs[j], 1, &x)))) printf(" %d", x);
            } else {
                fmi2Boolean x;
                if ((ok = check("fmi2GetBoolean", GetBoolean(c, &outs[j], 1, &x)))) printf(" %d", x != 0);
            }
        }
        putchar('\n');
    }
    if (ok) check("fmi2Terminate", Terminate(c));
    FreeInstance(c);
    puts("DONE");
    return 0;
}
