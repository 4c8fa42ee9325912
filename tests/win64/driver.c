/* A minimal FMI 2.0 and FMI 3.0 Co-Simulation master for comparing the FMU
 * library across platforms: the same source is compiled for Linux (dlopen)
 * and for win64 (LoadLibrary, run under Wine), so two runs differ only in the
 * binary under test. Test-only; see tests/fmu/windows.rs.
 *
 * driver LIBRARY GUID RESOURCE STEPS DT [options]
 *   --fmi3             drive the fmi3 functions: GUID is the instantiation
 *                      token and RESOURCE the native resource path (FMI 2.0:
 *                      the resource URI)
 *   -s VR=VALUE        set a real before initialization (parameters, starts)
 *   -i K:VR=VALUE      set a real at communication point K (inputs)
 *   -o VR,VR,...       the reals printed at every communication point
 *   --save K FILE      serialize the FMU state at communication point K
 *   --restore FILE K   after initialization, restore FILE and go on from K
 *
 * Communication point k is at t = k * DT. Every printed line is
 * "k t v1 v2 ..." with 17 significant digits; a step that does not return
 * OK prints "status S at k" and ends the run (exit code 0: the status is
 * part of the result); FMI 3.0 adds its terminateSimulation flag and
 * lastSuccessfulTime to that line. Usage and ABI failures exit with 2.
 */
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define LOAD(path) ((void *)LoadLibraryA(path))
#define SYM(lib, name) ((void *)GetProcAddress((HMODULE)(lib), name))
#else
#include <dlfcn.h>
#define LOAD(path) dlopen(path, RTLD_NOW | RTLD_LOCAL)
#define SYM(lib, name) dlsym(lib, name)
#endif

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;

typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *fmt, ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name ? name : "", status, category ? category : "");
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static void logger3(void *env, fmi2Status status, const char *category, const char *message) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", status, category ? category : "", message ? message : "");
}

static void die(const char *what) {
    fprintf(stderr, "driver: %s\n", what);
    exit(2);
}

static void *lib;
static void *need(const char *name) {
    void *f = SYM(lib, name);
    if (!f) {
        fprintf(stderr, "driver: the library does not export %s\n", name);
        exit(2);
    }
    return f;
}

#define MAXN 256
typedef struct {
    long k;
    fmi2ValueReference vr;
    double value;
} Set;

static void write_file(const char *path, const char *bytes, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(bytes, 1, n, f) != n || fclose(f) != 0) die("cannot write the state file");
}

static char *read_file(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    long len;
    char *buf;
    if (!f) die("cannot open the state file");
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc(len > 0 ? (size_t)len : 1);
    if (!buf || fread(buf, 1, (size_t)len, f) != (size_t)len) die("cannot read the state file");
    fclose(f);
    *n = (size_t)len;
    return buf;
}

/* The calls the run makes, with either version's functions behind them. */
static int fmi3;
static fmi2Status (*set_real2)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
static fmi2Status (*get_real2)(fmi2Component, const fmi2ValueReference *, size_t, double *);
static fmi2Status (*do_step2)(fmi2Component, double, double, int);
static fmi2Status (*set_real3)(fmi2Component, const fmi2ValueReference *, size_t, const double *, size_t);
static fmi2Status (*get_real3)(fmi2Component, const fmi2ValueReference *, size_t, double *, size_t);
static fmi2Status (*do_step3)(fmi2Component, double, double, bool, bool *, bool *, bool *, double *);

static fmi2Status set_real(fmi2Component c, const fmi2ValueReference *vr, size_t n, const double *v) {
    return fmi3 ? set_real3(c, vr, n, v, n) : set_real2(c, vr, n, v);
}

static fmi2Status get_real(fmi2Component c, const fmi2ValueReference *vr, size_t n, double *v) {
    return fmi3 ? get_real3(c, vr, n, v, n) : get_real2(c, vr, n, v);
}

/* One step; FMI 3.0's out-arguments are printed with a failed step's status. */
static fmi2Status do_step(fmi2Component c, double t, double dt, char *detail, size_t room) {
    bool event = false, terminate = false, early = false;
    double last = -1.0;
    fmi2Status st;
    detail[0] = 0;
    if (!fmi3) return do_step2(c, t, dt, 1);
    st = do_step3(c, t, dt, true, &event, &terminate, &early, &last);
    if (st) snprintf(detail, room, " terminateSimulation %d lastSuccessfulTime %.17g", terminate ? 1 : 0, last);
    return st;
}

int main(int argc, char **argv) {
    Set pre[MAXN], at[MAXN];
    fmi2ValueReference out[MAXN];
    int npre = 0, nat = 0, nout = 0, i;
    long steps, save_k = -1, from_k = 0, k;
    const char *save_file = NULL, *restore_file = NULL;
    double dt, values[MAXN];
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;

    if (argc < 6) die("usage: driver LIBRARY GUID RESOURCE_URI STEPS DT [options]");
    steps = atol(argv[4]);
    dt = atof(argv[5]);
    for (i = 6; i < argc; i++) {
        Set s;
        if (!strcmp(argv[i], "--fmi3")) {
            fmi3 = 1;
        } else if (!strcmp(argv[i], "-s") && i + 1 < argc) {
            if (npre == MAXN || sscanf(argv[++i], "%u=%lf", &s.vr, &s.value) != 2) die("bad -s");
            pre[npre++] = s;
        } else if (!strcmp(argv[i], "-i") && i + 1 < argc) {
            if (nat == MAXN || sscanf(argv[++i], "%ld:%u=%lf", &s.k, &s.vr, &s.value) != 3) die("bad -i");
            at[nat++] = s;
        } else if (!strcmp(argv[i], "-o") && i + 1 < argc) {
            char *p = argv[++i];
            while (*p) {
                if (nout == MAXN) die("too many -o");
                out[nout++] = (fmi2ValueReference)strtoul(p, &p, 10);
                if (*p == ',') p++;
                else if (*p) die("bad -o");
            }
        } else if (!strcmp(argv[i], "--save") && i + 2 < argc) {
            save_k = atol(argv[++i]);
            save_file = argv[++i];
        } else if (!strcmp(argv[i], "--restore") && i + 2 < argc) {
            restore_file = argv[++i];
            from_k = atol(argv[++i]);
        } else {
            die("unknown option");
        }
    }

    lib = LOAD(argv[1]);
    if (!lib) {
#ifdef _WIN32
        fprintf(stderr, "driver: LoadLibrary(%s) failed with error %lu\n", argv[1], GetLastError());
#else
        fprintf(stderr, "driver: %s\n", dlerror());
#endif
        return 2;
    }
    {
        const char *v = fmi3 ? "fmi3" : "fmi2";
        char name[64];
#define NEED(suffix2, suffix3) (snprintf(name, sizeof name, "%s%s", v, fmi3 ? suffix3 : suffix2), need(name))
        fmi2Status (*exit_init)(fmi2Component) = NEED("ExitInitializationMode", "ExitInitializationMode");
        fmi2Status (*get_state)(fmi2Component, fmi2FMUstate *) = NEED("GetFMUstate", "GetFMUState");
        fmi2Status (*set_state)(fmi2Component, fmi2FMUstate) = NEED("SetFMUstate", "SetFMUState");
        fmi2Status (*free_state)(fmi2Component, fmi2FMUstate *) = NEED("FreeFMUstate", "FreeFMUState");
        fmi2Status (*state_size)(fmi2Component, fmi2FMUstate, size_t *) =
            NEED("SerializedFMUstateSize", "SerializedFMUStateSize");
        fmi2Status (*serialize)(fmi2Component, fmi2FMUstate, char *, size_t) =
            NEED("SerializeFMUstate", "SerializeFMUState");
        fmi2Status (*deserialize)(fmi2Component, const char *, size_t, fmi2FMUstate *) =
            NEED("DeSerializeFMUstate", "DeserializeFMUState");
        fmi2Status (*terminate)(fmi2Component) = NEED("Terminate", "Terminate");
        void (*free_instance)(fmi2Component) = NEED("FreeInstance", "FreeInstance");
#undef NEED

        if (fmi3) {
            fmi2Component (*instantiate)(const char *, const char *, const char *, bool, bool, bool, bool,
                                         const fmi2ValueReference *, size_t, void *,
                                         void (*)(void *, fmi2Status, const char *, const char *), void *) =
                need("fmi3InstantiateCoSimulation");
            fmi2Status (*enter)(fmi2Component, bool, double, double, bool, double) =
                need("fmi3EnterInitializationMode");
            set_real3 = need("fmi3SetFloat64");
            get_real3 = need("fmi3GetFloat64");
            do_step3 = need("fmi3DoStep");
            c = instantiate("driver", argv[2], argv[3], false, false, false, false, NULL, 0, NULL, logger3, NULL);
            if (!c) die("fmi3InstantiateCoSimulation returned NULL");
            if (enter(c, false, 0.0, 0.0, false, 0.0)) die("fmi3EnterInitializationMode failed");
            for (i = 0; i < npre; i++)
                if (set_real(c, &pre[i].vr, 1, &pre[i].value)) die("fmi3SetFloat64 (-s) failed");
        } else {
            fmi2Component (*instantiate)(const char *, int, const char *, const char *,
                                         const fmi2CallbackFunctions *, int, int) = need("fmi2Instantiate");
            fmi2Status (*setup)(fmi2Component, int, double, double, int, double) = need("fmi2SetupExperiment");
            fmi2Status (*enter)(fmi2Component) = need("fmi2EnterInitializationMode");
            set_real2 = need("fmi2SetReal");
            get_real2 = need("fmi2GetReal");
            do_step2 = need("fmi2DoStep");
            c = instantiate("driver", 1, argv[2], argv[3], &cb, 0, 0);
            if (!c) die("fmi2Instantiate returned NULL");
            if (setup(c, 0, 0.0, 0.0, 0, 0.0)) die("fmi2SetupExperiment failed");
            for (i = 0; i < npre; i++)
                if (set_real(c, &pre[i].vr, 1, &pre[i].value)) die("fmi2SetReal (-s) failed");
            if (enter(c)) die("initialization failed");
        }
        if (exit_init(c)) die("initialization failed");
        if (restore_file) {
            size_t n;
            char *bytes = read_file(restore_file, &n);
            fmi2FMUstate s = NULL;
            if (deserialize(c, bytes, n, &s) || set_state(c, s) || free_state(c, &s))
                die("restoring the state failed");
            free(bytes);
        }
        for (k = from_k; k <= steps; k++) {
            double t = (double)k * dt;
            char detail[128];
            fmi2Status st;
            for (i = 0; i < nat; i++)
                if (at[i].k == k && set_real(c, &at[i].vr, 1, &at[i].value)) die("fmi2SetReal (-i) failed");
            if (get_real(c, out, (size_t)nout, values)) die("fmi2GetReal failed");
            printf("%ld %.17g", k, t);
            /* infinities and NaN spelt alike on both platforms (msvcrt writes 1.#INF) */
            for (i = 0; i < nout; i++) {
                if (isinf(values[i])) printf(values[i] > 0 ? " inf" : " -inf");
                else if (isnan(values[i])) printf(" NaN");
                else printf(" %.17g", values[i]);
            }
            printf("\n");
            if (k == save_k) {
                fmi2FMUstate s = NULL;
                size_t n = 0;
                char *bytes;
                if (get_state(c, &s) || state_size(c, s, &n)) die("fmi2GetFMUstate failed");
                bytes = malloc(n ? n : 1);
                if (!bytes || serialize(c, s, bytes, n) || free_state(c, &s)) die("fmi2SerializeFMUstate failed");
                write_file(save_file, bytes, n);
                free(bytes);
            }
            if (k == steps) break;
            st = do_step(c, t, dt, detail, sizeof detail);
            if (st) {
                printf("status %d at %ld%s\n", st, k, detail);
                break;
            }
        }
        terminate(c);
        free_instance(c);
    }
    return 0;
}
