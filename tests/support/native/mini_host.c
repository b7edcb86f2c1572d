/* A minimal FMI 2.0 co-simulation host in C, unrelated to any simulation library: it loads
 * one unzipped FMU's binary (linux64 with dlopen RTLD_LOCAL; win64 with LoadLibrary when built
 * with mingw-w64, to run under wine) and drives one instance.
 *
 *   mini_host UNZIPDIR MODEL_ID GUID STEP NSTEPS [TOKEN...]
 *     r:VR=X  i:VR=N  b:VR=0|1  s:VR=TEXT   set in initialization mode
 *     R:VR    I:VR    B:VR                  print after initialization and every step
 *     u:r:VR  u:i:VR  u:b:VR                an input set before every doStep from stdin: line k,
 *                                           for the step from k STEP, holds one number per u:
 *                                           token, in their order
 *
 * Output lines: "LOG status category message" (newlines as \n), "STATUS call code" for any
 * call not returning fmi2OK, "OUT t v..." (%.17g), "TIME instantiate seconds",
 * "INSTANTIATE_NULL", "DONE". The step k runs from t = k * STEP. Exit status 0 unless the
 * host itself is misused: an FMU failing is reported, not a host failure.
 */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#include <windows.h>
#define PLATFORM "win64"
#define EXT ".dll"
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *lib, const char *name) { return (void *)GetProcAddress((HMODULE)lib, name); }
static const char *library_error(void) { return "LoadLibrary failed"; }
#else
#include <dlfcn.h>
#define PLATFORM "linux64"
#define EXT ".so"
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *lib, const char *name) { return dlsym(lib, name); }
static const char *library_error(void) { return dlerror(); }
#endif

#ifdef _WIN32
static double now(void) { return 1e-3 * (double)GetTickCount64(); }
#else
static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
#endif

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
    void *f = symbol(lib, name);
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
    snprintf(path, sizeof path, "%s/binaries/" PLATFORM "/%s" EXT, dir, id);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    void *lib = open_library(path);
    if (!lib) {
        fprintf(stderr, "mini_host: %s: %s\n", path, library_error());
        return 2;
    }
    LOAD(Instantiate); LOAD(FreeInstance); LOAD(SetupExperiment); LOAD(EnterInitializationMode);
    LOAD(ExitInitializationMode); LOAD(Terminate); LOAD(DoStep);
    LOAD(GetReal); LOAD(GetInteger); LOAD(GetBoolean);
    LOAD(SetReal); LOAD(SetInteger); LOAD(SetBoolean); LOAD(SetString);

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    double t0 = now();
    fmi2Component c = Instantiate("instance", fmi2CoSimulation, guid, resources, &cb, fmi2False, fmi2True);
    printf("TIME instantiate %.6f\n", now() - t0);
    if (!c) {
        puts("INSTANTIATE_NULL");
        puts("DONE");
        return 0;
    }
    int ok = check("fmi2SetupExperiment", SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0)) &&
             check("fmi2EnterInitializationMode", EnterInitializationMode(c));
    char kinds[argc], in_kinds[argc];
    fmi2ValueReference outs[argc], ins[argc];
    int nout = 0, nin = 0;
    for (int k = 6; ok && k < argc; ++k) {
        char kind = argv[k][0];
        if (kind == 'u') {
            in_kinds[nin] = argv[k][2];
            ins[nin++] = (fmi2ValueReference)strtoul(argv[k] + 4, NULL, 10);
            continue;
        }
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
        for (int j = 0; ok && step > 0 && j < nin; ++j) {   /* line step - 1: the inputs of that doStep */
            double x;
            if (scanf("%lf", &x) != 1) {
                fprintf(stderr, "mini_host: stdin ended before step %d\n", step);
                return 2;
            }
            if (in_kinds[j] == 'r') {
                ok = check("fmi2SetReal", SetReal(c, &ins[j], 1, &x));
            } else {
                fmi2Integer n = (fmi2Integer)x;
                ok = check(in_kinds[j] == 'i' ? "fmi2SetInteger" : "fmi2SetBoolean",
                           (in_kinds[j] == 'i' ? SetInteger : SetBoolean)(c, &ins[j], 1, &n));
            }
        }
        if (step > 0) ok = ok && check("fmi2DoStep", DoStep(c, (step - 1) * h, h, fmi2True));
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
