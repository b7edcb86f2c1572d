/* The linux64 binary of our FMUs: binaries/linux64/<modelIdentifier>.so.
 *
 * pythonfmu 0.7.0's binary (kept next to this one as pythonfmu-export.so) runs the model
 * in CPython but leaves every Python symbol unresolved, so it only loads into a process
 * that already holds libpython. This loader
 *   1. at the first fmi2Instantiate, when no Python is in the process, finds a CPython
 *      >= 3.11 (order in README.md: ADCS_FMU_PYTHON, resources/python_host.txt,
 *      python3 on PATH, libpython3.X.so.1.0 known to the dynamic linker), loads its
 *      libpython RTLD_GLOBAL (extension modules resolve against it) and starts it;
 *      failing that, fmi2Instantiate logs why through the host's logger and returns NULL;
 *   2. loads pythonfmu's binary RTLD_LOCAL and forwards every FMI 2.0 co-simulation call;
 *   3. reports an FmuError of our adapter as fmi2Error instead of pythonfmu's fmi2Fatal;
 *   4. never calls pythonfmu's instance again after a Python exception: pythonfmu has then
 *      released (without clearing) its Python objects, and any further call on that
 *      instance, fmi2FreeInstance included, would release them again and may crash.
 *      fmi2Reset and fmi2SetFMUstate re-create the instance instead;
 *   5. shuts pythonfmu's binary down before the process's exit handlers run (see
 *      unload_pythonfmu): otherwise it corrupts the heap at exit;
 *   6. runs pythonfmu's instance with logging on whatever the host asked: pythonfmu passes
 *      the model's messages (the cause of a rejected call among them) only when logging is on,
 *      and 3. and 4. depend on seeing them. The loader then passes on to the host what the
 *      host asked for (fmi2Instantiate's loggingOn, fmi2SetDebugLogging's switch and
 *      categories), and every error whatever the switch.
 * Python, once started here, stays loaded until the process exits (extension modules such as numpy cannot be
 * initialised twice in one process).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <wchar.h>

#include "fmi2Functions.h"

extern char **environ;

#define PYTHONFMU_BINARY "pythonfmu-export.so"
#define PY_EXCEPTION "Fatal py exception encountered: "
#define MSG_MAX 8192
#define MIN_MINOR 11 /* CPython 3.11 */
#define MAX_MINOR 20

/* ------------------------------------------------------------------ pythonfmu's functions */
#define FMI2_FUNCTIONS(X)                                                                     \
    X(SetDebugLogging) X(Instantiate) X(FreeInstance) X(SetupExperiment)                      \
    X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate)                         \
    X(GetReal) X(GetInteger) X(GetBoolean) X(GetString)                                       \
    X(SetReal) X(SetInteger) X(SetBoolean) X(SetString)                                       \
    X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize)                   \
    X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative)                   \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep) X(CancelStep)            \
    X(GetStatus) X(GetRealStatus) X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

static struct {
#define FIELD(n) fmi2##n##TYPE *n;
    FMI2_FUNCTIONS(FIELD)
#undef FIELD
} inner;

static void *pythonfmu_handle;
static pthread_mutex_t boot_lock = PTHREAD_MUTEX_INITIALIZER;
static unsigned generation;        /* counts loads of pythonfmu's binary */
static int python_started;         /* a usable Python is in the process */
static char final_failure[MSG_MAX]; /* Python was started but is unusable: no retry helps */

/* ------------------------------------------------------------------ small helpers */
/* Add one attempt's outcome to the list of what was tried. */
static void note(char *tried, size_t n, const char *what)
{
    size_t len = strlen(tried);
    if (len < n) snprintf(tried + len, n - len, "%s%s", len ? "; " : "", what);
}

static void self_anchor(void) {}

/* Directory of this loader (binaries/linux64 of the unzipped FMU). */
static int loader_dir(char *dir, size_t n)
{
    Dl_info info;
    char real[PATH_MAX];
    if (!dladdr((void *)&self_anchor, &info) || !info.dli_fname || !realpath(info.dli_fname, real))
        return 0;
    char *slash = strrchr(real, '/');
    if (!slash) return 0;
    *slash = '\0';
    return snprintf(dir, n, "%s", real) < (int)n;
}

static int is_executable_file(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISREG(st.st_mode) && access(p, X_OK) == 0;
}

/* ------------------------------------------------------------------ asking an interpreter */
typedef struct {
    char exe[PATH_MAX];     /* sys.executable */
    int major, minor;
    char libdir[PATH_MAX];  /* sysconfig LIBDIR */
    char soname[256];       /* sysconfig INSTSONAME, e.g. libpython3.11.so.1.0 */
    char sites[4096];       /* repr() of the site-packages directories */
} Interpreter;

static const char QUERY[] =
    "import sys, site, sysconfig\n"
    "v = sysconfig.get_config_var\n"
    "print(sys.executable)\n"
    "print('%d.%d' % sys.version_info[:2])\n"
    "print(v('LIBDIR') or '')\n"
    "print(v('INSTSONAME') or v('LDLIBRARY') or '')\n"
    "print(repr(site.getsitepackages()"
    " + ([site.getusersitepackages()] if site.ENABLE_USER_SITE else [])))\n";

/* Run `exe -c QUERY` (no shell) and parse its answer; 0 with `why` on failure. */
static int query_interpreter(const char *exe, Interpreter *it, char *why, size_t n)
{
    int fd[2];
    if (pipe2(fd, O_CLOEXEC) != 0) {
        snprintf(why, n, "pipe: %s", strerror(errno));
        return 0;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 1);
    posix_spawn_file_actions_adddup2(&fa, fd[1], 2);
    char *argv[] = {(char *)exe, "-c", (char *)QUERY, NULL};
    pid_t pid;
    int rc = posix_spawn(&pid, exe, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fd[1]);
    if (rc != 0) {
        close(fd[0]);
        snprintf(why, n, "cannot run %s: %s", exe, strerror(rc));
        return 0;
    }
    char out[8192];
    size_t len = 0;
    ssize_t got;
    while ((got = read(fd[0], out + len, sizeof out - 1 - len)) > 0 || (got < 0 && errno == EINTR))
        if (got > 0) len += (size_t)got;
    close(fd[0]);
    out[len] = '\0';
    int status = 0;
    int waited = waitpid(pid, &status, 0) == pid; /* a host that reaps children itself: rely on the output */
    char *lines[5] = {0};
    int count = 0;
    for (char *s = out, *nl; count < 5 && (nl = strchr(s, '\n')); s = nl + 1) {
        *nl = '\0';
        lines[count++] = s;
    }
    if ((waited && !(WIFEXITED(status) && WEXITSTATUS(status) == 0)) || count < 5 ||
        sscanf(lines[1], "%d.%d", &it->major, &it->minor) != 2) {
        snprintf(why, n, "%s did not answer the query (exit status %d): %.600s", exe,
                 WIFEXITED(status) ? WEXITSTATUS(status) : -1, out);
        return 0;
    }
    snprintf(it->exe, sizeof it->exe, "%s", lines[0]);
    snprintf(it->libdir, sizeof it->libdir, "%s", lines[2]);
    snprintf(it->soname, sizeof it->soname, "%s", lines[3]);
    snprintf(it->sites, sizeof it->sites, "%s", lines[4]);
    return 1;
}

/* ------------------------------------------------------------------ starting Python */
/* Run in the new interpreter; leaves "" or the reason it is unusable in sys._adcs_fmu_check. */
static const char CHECK[] =
    "import sys\n"
    "def _adcs_fmu_check(sites):\n"
    "    import site\n"
    "    for p in sites:\n"
    "        site.addsitedir(p)\n"
    "    if sys.version_info < (3, %d):\n"
    "        return 'Python %%d.%%d is too old: the FMU needs CPython >= 3.%d' %% sys.version_info[:2]\n"
    "    return ''\n"
    "sys._adcs_fmu_check = _adcs_fmu_check(%s)\n"
    "del _adcs_fmu_check\n";

/* Start the CPython whose symbols `lib` holds (RTLD_DEFAULT: the one already in the process).
 * 1 when usable; otherwise -1 (Python stays loaded: the failure is final for this process). */
static int start_python(void *lib, const Interpreter *it, char *why, size_t n)
{
    int (*is_initialized)(void) = (int (*)(void))dlsym(lib, "Py_IsInitialized");
    void (*initialize_ex)(int) = (void (*)(int))dlsym(lib, "Py_InitializeEx");
    int (*run_simple)(const char *) = (int (*)(const char *))dlsym(lib, "PyRun_SimpleString");
    void *(*sys_get)(const char *) = (void *(*)(const char *))dlsym(lib, "PySys_GetObject");
    const char *(*as_utf8)(void *) = (const char *(*)(void *))dlsym(lib, "PyUnicode_AsUTF8");
    void *(*save_thread)(void) = (void *(*)(void))dlsym(lib, "PyEval_SaveThread");
    void (*set_program_name)(const wchar_t *) =
        (void (*)(const wchar_t *))dlsym(lib, "Py_SetProgramName");
    wchar_t *(*decode_locale)(const char *, size_t *) =
        (wchar_t * (*)(const char *, size_t *)) dlsym(lib, "Py_DecodeLocale");
    if (!is_initialized || !initialize_ex || !run_simple || !sys_get || !as_utf8 || !save_thread) {
        snprintf(why, n, "the loaded libpython lacks the CPython API this FMU needs");
        return -1;
    }
    if (is_initialized()) return 1;
    /* As the interpreter itself would start: its sys.prefix, its venv, its site-packages.
     * The name must outlive Python: never freed. */
    if (it && set_program_name && decode_locale) {
        wchar_t *name = decode_locale(it->exe, NULL);
        if (name) set_program_name(name);
    }
    initialize_ex(0); /* 0: leave the host's signal handlers alone */
    char code[sizeof CHECK + sizeof it->sites + 64];
    snprintf(code, sizeof code, CHECK, MIN_MINOR, MIN_MINOR, it ? it->sites : "[]");
    const char *verdict = "the start-up check raised (traceback on stderr)";
    if (run_simple(code) == 0) {
        void *obj = sys_get("_adcs_fmu_check");
        const char *s = obj ? as_utf8(obj) : NULL;
        verdict = s ? s : "the start-up check gave no answer";
    }
    snprintf(why, n, "%s", verdict);
    run_simple("import sys\nif hasattr(sys, '_adcs_fmu_check'): del sys._adcs_fmu_check\n");
    save_thread(); /* release the GIL: pythonfmu takes it with PyGILState_Ensure in every call */
    return why[0] ? -1 : 1;
}

/* Try the interpreter at `path` (an executable, or a venv / prefix directory).
 * 1 started, 0 unusable but nothing loaded, -1 loaded and unusable (see start_python). */
static int try_interpreter(const char *label, const char *path, char *why, size_t n)
{
    char exe[PATH_MAX];
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
        snprintf(exe, sizeof exe, "%s/bin/python3", path);
        if (!is_executable_file(exe)) snprintf(exe, sizeof exe, "%s/bin/python", path);
    } else {
        snprintf(exe, sizeof exe, "%s", path);
    }
    if (!is_executable_file(exe)) {
        snprintf(why, n, "%s = %s: no such interpreter (give a python executable or a venv directory)",
                 label, path);
        return 0;
    }
    Interpreter it;
    char detail[MSG_MAX] = "";
    if (!query_interpreter(exe, &it, detail, sizeof detail)) {
        snprintf(why, n, "%s = %s: %s", label, path, detail);
        return 0;
    }
    if (it.major != 3 || it.minor < MIN_MINOR) {
        snprintf(why, n, "%s = %s: Python %d.%d is too old, the FMU needs CPython >= 3.%d", label, path,
                 it.major, it.minor, MIN_MINOR);
        return 0;
    }
    char lib[PATH_MAX];
    snprintf(lib, sizeof lib, "%s/%s", it.libdir, it.soname);
    void *h = it.soname[0] ? dlopen(lib, RTLD_NOW | RTLD_GLOBAL) : NULL;
    if (!h && it.soname[0]) h = dlopen(it.soname, RTLD_NOW | RTLD_GLOBAL);
    if (!h) {
        snprintf(why, n, "%s = %s: no shared libpython for %s (tried %s and %s): the FMU needs a "
                 "CPython built with --enable-shared", label, path, it.exe, lib, it.soname);
        return 0;
    }
    detail[0] = '\0';
    if (start_python(h, &it, detail, sizeof detail) < 0) {
        snprintf(why, n, "%s = %s: %s", label, path, detail);
        return -1;
    }
    return 1;
}

static int read_python_host(char *path, size_t n)
{
    char dir[PATH_MAX], file[PATH_MAX + 64];
    if (!loader_dir(dir, sizeof dir)) return 0;
    snprintf(file, sizeof file, "%s/../../resources/python_host.txt", dir);
    FILE *f = fopen(file, "r");
    if (!f) return 0;
    int ok = fgets(path, (int)n, f) != NULL;
    fclose(f);
    if (ok) path[strcspn(path, "\r\n")] = '\0';
    return ok && path[0];
}

static int find_on_path(const char *name, char *out, size_t n)
{
    const char *p = getenv("PATH");
    while (p && *p) {
        size_t len = strcspn(p, ":");
        if (len && (size_t)snprintf(out, n, "%.*s/%s", (int)len, p, name) < n && is_executable_file(out))
            return 1;
        p += len + (p[len] == ':');
    }
    return 0;
}

/* Make a usable CPython available in the process; 0 with the reason in `err`. */
static int python_ready(char *err, size_t n)
{
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized")) { /* a Python host, or another FMU of ours */
        if (start_python(RTLD_DEFAULT, NULL, err, n) > 0) return 1;
        snprintf(final_failure, sizeof final_failure, "the process's Python is unusable: %s", err);
        snprintf(err, n, "%s", final_failure);
        return 0;
    }
    char why[MSG_MAX], tried[MSG_MAX] = "", path[PATH_MAX];
    const char *env = getenv("ADCS_FMU_PYTHON");
    int rc;
    if (env && *env) { /* the user's explicit choice: no fallback */
        rc = try_interpreter("ADCS_FMU_PYTHON", env, why, sizeof why);
        if (rc > 0) return 1;
        note(tried, sizeof tried, why);
        if (rc < 0) goto final;
    } else {
        if (read_python_host(path, sizeof path)) {
            rc = try_interpreter("resources/python_host.txt", path, why, sizeof why);
            if (rc > 0) return 1;
            note(tried, sizeof tried, why);
            if (rc < 0) goto final;
        }
        if (find_on_path("python3", path, sizeof path)) {
            rc = try_interpreter("python3 on PATH", path, why, sizeof why);
            if (rc > 0) return 1;
            note(tried, sizeof tried, why);
            if (rc < 0) goto final;
        } else {
            note(tried, sizeof tried, "no python3 on PATH");
        }
        for (int minor = MAX_MINOR; minor >= MIN_MINOR; --minor) {
            char name[64];
            snprintf(name, sizeof name, "libpython3.%d.so.1.0", minor);
            void *h = dlopen(name, RTLD_NOW | RTLD_GLOBAL);
            if (!h) continue;
            why[0] = '\0';
            if (start_python(h, NULL, why, sizeof why) > 0) return 1;
            char what[MSG_MAX];
            snprintf(what, sizeof what, "%s: %s", name, why);
            note(tried, sizeof tried, what);
            goto final;
        }
        note(tried, sizeof tried, "no libpython3.11-3.20 (libpython3.X.so.1.0) known to the dynamic linker");
    }
    snprintf(err, n, "cannot start Python for this FMU, which needs CPython >= 3.%d (shared libpython)"
             ": %s. Set ADCS_FMU_PYTHON to a python executable or venv directory.",
             MIN_MINOR, tried);
    return 0;
final:
    snprintf(final_failure, sizeof final_failure, "cannot use Python for this FMU: %s", tried);
    snprintf(err, n, "%s", final_failure);
    return 0;
}

/* pythonfmu's library destructor resets its static PyState, which exit() has already
 * destroyed by then (heap corruption at exit). dlclose cannot run it earlier: the library's
 * STB_GNU_UNIQUE symbols make it NODELETE. So reset it here, first; its destructor then
 * finds it empty. */
static void unload_pythonfmu(void)
{
    if (!pythonfmu_handle) return;
    void (*finalize)(void) = (void (*)(void))dlsym(pythonfmu_handle, "finalizePythonInterpreter");
    if (finalize) finalize();
    dlclose(pythonfmu_handle);
    pythonfmu_handle = NULL; /* from now on every call fails cleanly (late exit handlers) */
}

static int load_pythonfmu(char *err, size_t n)
{
    char dir[PATH_MAX], lib[PATH_MAX + 32];
    if (!loader_dir(dir, sizeof dir)) {
        snprintf(err, n, "cannot locate the FMU's binaries directory");
        return 0;
    }
    snprintf(lib, sizeof lib, "%s/" PYTHONFMU_BINARY, dir);
    void *h = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        snprintf(err, n, "cannot load pythonfmu's binary: %s", dlerror());
        return 0;
    }
#define RESOLVE(name)                                                                 \
    if (!(inner.name = (fmi2##name##TYPE *)dlsym(h, "fmi2" #name))) {                 \
        snprintf(err, n, "%s lacks fmi2" #name, lib);                                 \
        dlclose(h);                                                                   \
        return 0;                                                                     \
    }
    FMI2_FUNCTIONS(RESOLVE)
#undef RESOLVE
    pythonfmu_handle = h;
    ++generation;
    /* Registered after pythonfmu's static destructors, so it runs before them; the
     * atexit handler of a shared object also runs when that object is dlclosed. */
    static int registered;
    if (!registered) registered = atexit(unload_pythonfmu) == 0;
    return 1;
}

static int bootstrap(char *err, size_t n)
{
    pthread_mutex_lock(&boot_lock);
    if (!python_started && final_failure[0])
        snprintf(err, n, "%s", final_failure);
    else if (!python_started)
        python_started = python_ready(err, n);
    int ok = python_started && (pythonfmu_handle || load_pythonfmu(err, n));
    pthread_mutex_unlock(&boot_lock);
    return ok;
}

/* ------------------------------------------------------------------ one instance */
typedef struct {
    fmi2Component inner;        /* pythonfmu's instance; NULL after a failed re-creation */
    unsigned generation;        /* of the pythonfmu load that created `inner` */
    fmi2CallbackFunctions host; /* the host's callbacks */
    fmi2CallbackFunctions ours; /* given to pythonfmu: relay_log with this Instance as env */
    char *name, *guid, *resources;
    fmi2Boolean visible, logging_on;
    const char *call;           /* the FMI function in progress, for messages */
    int error_logged;           /* the model logged at fmi2Error during this call */
    int py_exception;           /* pythonfmu reported a Python exception during this call */
    fmi2Status exception_status;
    fmi2Status broken;          /* fmi2OK, or the status that took `inner` out of use */
    char broken_in[64];
    size_t n_categories;        /* the host's fmi2SetDebugLogging categories (0: all) */
    char categories[8][32];
} Instance;

static void host_log(const fmi2CallbackFunctions *f, fmi2String name, fmi2Status s,
                     fmi2String category, const char *message)
{
    /* The message goes as an argument: a '%' in a model message is text, not a format. */
    if (f->logger) f->logger(f->componentEnvironment, name, s, category, "%s", message);
}

/* Whether the host asked for messages of this category. */
static int wanted(const Instance *in, const char *category)
{
    if (!in->logging_on) return 0;
    if (!in->n_categories) return 1;
    for (size_t i = 0; i < in->n_categories; i++)
        if (category && strcmp(in->categories[i], category) == 0) return 1;
    return 0;
}

/* pythonfmu's logger; its messages are plain text (it never passes format arguments). */
static void relay_log(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                      fmi2String category, fmi2String message, ...)
{
    Instance *in = (Instance *)env;
    if (!message) message = "";
    if (status == fmi2Error) in->error_logged = 1;
    if (status == fmi2Fatal && strncmp(message, PY_EXCEPTION, strlen(PY_EXCEPTION)) == 0) {
        /* An FmuError of our adapter: AdcsSlave._fail logs its cause at fmi2Error first
         * (pythonfmu then loses the exception itself: its text reads "unknown error"). */
        const char *nl = strchr(message, '\n');
        int fmu_error = in->error_logged || (nl && strncmp(nl + 1, "FmuError(", 9) == 0);
        in->py_exception = 1;
        in->exception_status = fmu_error ? fmi2Error : fmi2Fatal;
        const char *cause = nl ? nl + 1 : "";
        if (strcmp(cause, "unknown error") == 0) cause = "";
        char text[MSG_MAX];
        snprintf(text, sizeof text,
                 "%s failed (%s): %s%s%s; the instance now accepts only fmi2Reset, fmi2SetFMUstate "
                 "and fmi2FreeInstance", in->call, fmu_error ? "fmi2Error" : "fmi2Fatal",
                 fmu_error ? "the model rejected the call, cause logged above"
                           : "unexpected Python exception",
                 cause[0] ? ": " : "", cause);
        for (char *c = text; *c; ++c)
            if (*c == '\n') *c = ' ';
        host_log(&in->host, name, in->exception_status,
                 fmu_error ? "logStatusError" : "logStatusFatal", text);
        return;
    }
    if (status >= fmi2Error || wanted(in, category)) host_log(&in->host, name, status, category, message);
}

static void begin(Instance *in, const char *call)
{
    in->call = call;
    in->error_logged = 0;
    in->py_exception = 0;
}

static fmi2Status finish(Instance *in, fmi2Status s)
{
    if (in->py_exception) { /* pythonfmu's instance released its Python objects: retire it */
        in->broken = in->exception_status;
        snprintf(in->broken_in, sizeof in->broken_in, "%s", in->call);
        return in->exception_status;
    }
    return s;
}

/* Whether `inner` may be called: not retired, and its library still loaded. */
static int usable(Instance *in)
{
    if (in->broken == fmi2OK && !(pythonfmu_handle && in->generation == generation)) {
        in->broken = fmi2Error;
        snprintf(in->broken_in, sizeof in->broken_in, "process exit (pythonfmu unloaded)");
    }
    return in->broken == fmi2OK;
}

static fmi2Status refuse(Instance *in, const char *call)
{
    char text[512];
    snprintf(text, sizeof text, "%s refused: the instance failed in %s; call fmi2Reset, "
             "fmi2SetFMUstate or fmi2FreeInstance", call, in->broken_in);
    host_log(&in->host, in->name, in->broken, in->broken == fmi2Error ? "logStatusError" : "logStatusFatal",
             text);
    return in->broken;
}

static int create_inner(Instance *in)
{
    in->generation = generation;
    in->inner = inner.Instantiate(in->name, fmi2CoSimulation, in->guid, in->resources, &in->ours,
                                  in->visible, fmi2True);
    return in->inner != NULL;
}

/* A fresh pythonfmu instance (fmi2Reset, or fmi2SetFMUstate after an error). */
static fmi2Status recreate(Instance *in, const char *call)
{
    if (in->inner && usable(in)) inner.FreeInstance(in->inner);
    in->inner = NULL; /* a retired instance is leaked on purpose (see 4. above) */
    if (!pythonfmu_handle) return fmi2Error;
    begin(in, call);
    if (create_inner(in)) {
        in->broken = fmi2OK;
        return fmi2OK;
    }
    in->broken = fmi2Error;
    snprintf(in->broken_in, sizeof in->broken_in, "%s", call);
    return fmi2Error;
}

static void free_instance(Instance *in)
{
    free(in->name);
    free(in->guid);
    free(in->resources);
    free(in);
}

static char *dup_or_empty(const char *s) { return strdup(s ? s : ""); }

/* ------------------------------------------------------------------ the FMI 2.0 API */
FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                          fmi2String resources, const fmi2CallbackFunctions *f,
                                          fmi2Boolean visible, fmi2Boolean logging_on)
{
    char err[MSG_MAX] = "";
    if (!f) return NULL;
    if (type != fmi2CoSimulation) {
        host_log(f, name, fmi2Error, "logStatusError", "this FMU supports co-simulation only");
        return NULL;
    }
    if (!bootstrap(err, sizeof err)) {
        host_log(f, name, fmi2Error, "logStatusError", err);
        return NULL;
    }
    Instance *in = calloc(1, sizeof *in);
    if (!in) return NULL;
    in->host = *f;
    in->ours = *f;
    in->ours.logger = relay_log;
    in->ours.stepFinished = NULL;
    in->ours.componentEnvironment = in;
    in->name = dup_or_empty(name);
    in->guid = dup_or_empty(guid);
    in->resources = dup_or_empty(resources);
    in->visible = visible;
    in->logging_on = logging_on;
    begin(in, "fmi2Instantiate");
    if (!in->name || !in->guid || !in->resources || !create_inner(in)) {
        free_instance(in);
        return NULL;
    }
    return in;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c)
{
    Instance *in = (Instance *)c;
    if (!in) return;
    if (in->inner && usable(in)) inner.FreeInstance(in->inner);
    free_instance(in);
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c)
{
    return c ? recreate((Instance *)c, "fmi2Reset") : fmi2Error;
}

FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    Instance *in = (Instance *)c;
    if (!in) return fmi2Error;
    if (!usable(in) && recreate(in, "fmi2SetFMUstate") != fmi2OK) return fmi2Error;
    begin(in, "fmi2SetFMUstate");
    return finish(in, inner.SetFMUstate(in->inner, state));
}

/* The host's switch and categories filter what relay_log passes on; pythonfmu's instance keeps
 * logging everything (6. above). */
FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                           const fmi2String categories[])
{
    Instance *in = (Instance *)c;
    if (!in) return fmi2Error;
    if (n > sizeof in->categories / sizeof in->categories[0]) {
        host_log(&in->host, in->name, fmi2Error, "logStatusError", "fmi2SetDebugLogging: more categories than this FMU has");
        return fmi2Error;
    }
    in->logging_on = on;
    in->n_categories = on ? n : 0;
    for (size_t i = 0; i < in->n_categories; i++)
        snprintf(in->categories[i], sizeof in->categories[i], "%s", categories[i] ? categories[i] : "");
    return fmi2OK;
}

/* Calls that touch the Python instance: refused once it is retired. */
#define FORWARD(fn, params, args)                                 \
    FMI2_Export fmi2Status fmi2##fn params                        \
    {                                                             \
        Instance *in = (Instance *)c;                             \
        if (!in) return fmi2Error;                                \
        if (!usable(in)) return refuse(in, "fmi2" #fn);           \
        begin(in, "fmi2" #fn);                                    \
        return finish(in, inner.fn args);                         \
    }

FORWARD(ExitInitializationMode, (fmi2Component c), (in->inner))
FORWARD(SetupExperiment, (fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                          fmi2Boolean stop_defined, fmi2Real stop),
        (in->inner, tol_defined, tol, start, stop_defined, stop))
FORWARD(EnterInitializationMode, (fmi2Component c), (in->inner))
FORWARD(Terminate, (fmi2Component c), (in->inner))
FORWARD(GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]),
        (in->inner, vr, n, v))
FORWARD(GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]),
        (in->inner, vr, n, v))
FORWARD(GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]),
        (in->inner, vr, n, v))
FORWARD(GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]),
        (in->inner, vr, n, v))
FORWARD(SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]),
        (in->inner, vr, n, v))
FORWARD(SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]),
        (in->inner, vr, n, v))
FORWARD(SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]),
        (in->inner, vr, n, v))
FORWARD(SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]),
        (in->inner, vr, n, v))
FORWARD(GetFMUstate, (fmi2Component c, fmi2FMUstate *state), (in->inner, state))
FORWARD(SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate state, size_t *size),
        (in->inner, state, size))
FORWARD(SerializeFMUstate, (fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size),
        (in->inner, state, bytes, size))
FORWARD(DeSerializeFMUstate, (fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state),
        (in->inner, bytes, size, state))
FORWARD(GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                   const fmi2ValueReference k[], size_t nk, const fmi2Real dk[],
                                   fmi2Real du[]),
        (in->inner, u, nu, k, nk, dk, du))
FORWARD(SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                  const fmi2Integer order[], const fmi2Real v[]),
        (in->inner, vr, n, order, v))
FORWARD(GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Integer order[], fmi2Real v[]),
        (in->inner, vr, n, order, v))
FORWARD(DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior_state),
        (in->inner, t, h, no_prior_state))
FORWARD(CancelStep, (fmi2Component c), (in->inner))

/* Calls that stay in pythonfmu's C++ layer (status queries, releasing a state object):
 * safe on a retired instance, which is still allocated. */
#define FORWARD_ALWAYS(fn, params, args)                          \
    FMI2_Export fmi2Status fmi2##fn params                        \
    {                                                             \
        Instance *in = (Instance *)c;                             \
        if (!in || !in->inner || !pythonfmu_handle ||             \
            in->generation != generation) return fmi2Error;       \
        return inner.fn args;                                     \
    }

FORWARD_ALWAYS(FreeFMUstate, (fmi2Component c, fmi2FMUstate *state), (in->inner, state))
FORWARD_ALWAYS(GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *v), (in->inner, s, v))
FORWARD_ALWAYS(GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *v), (in->inner, s, v))
FORWARD_ALWAYS(GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *v),
               (in->inner, s, v))
FORWARD_ALWAYS(GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v),
               (in->inner, s, v))
FORWARD_ALWAYS(GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *v),
               (in->inner, s, v))
