/* A minimal FMI 2 / FMI 3 Co-Simulation importer for the platform tests.

   The same source is compiled natively (dlopen of the Linux .so) and with
   MinGW-w64 (LoadLibrary of the Windows .dll, run under Wine), so that the two
   binaries of one FMU can be compared through the real FMI API:

       fmu_harness LIBRARY FMI_VERSION TOKEN STEP N [p VR VALUE]... [u VR TIME VALUE]... [y VR]...

   p VR VALUE       set a parameter before initialization
   u VR TIME VALUE  from communication time TIME on (set before the step that
                    starts there), the input VR is VALUE: a piecewise-constant input
   y VR             an output, printed at every communication point

   It instantiates the Co-Simulation interface, steps N times by STEP from 0
   (time t_n = n * STEP, never accumulated) and prints one line per
   communication point: the time and every output, with %.17g.  Any FMI status
   other than OK prints a message to stderr and exits with status 1.

   The harness computes nothing itself (no libm call): the input values are
   given, so any difference between two runs comes from the FMU binaries. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(Library lib, const char *name) {
    return (void *)(size_t)GetProcAddress(lib, name);
}
static void close_library(Library lib) { FreeLibrary(lib); }
#else
#include <dlfcn.h>
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(Library lib, const char *name) { return dlsym(lib, name); }
static void close_library(Library lib) { dlclose(lib); }
#endif

#define MAX_ITEMS 64

typedef struct { unsigned int vr; double value; } Parameter;
typedef struct { unsigned int vr; double time; double value; int applied; } InputChange;

static Library library;

static void *need(const char *name) {
    void *f = symbol(library, name);
    if (!f) {
        fprintf(stderr, "fmu_harness: the library does not export %s\n", name);
        exit(1);
    }
    return f;
}

#define LOAD(type, name) type *name = (type *)need(#name)

static void fail(const char *call, int status) {
    fprintf(stderr, "fmu_harness: %s returned status %d\n", call, status);
    exit(1);
}

static void logger2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                    fmi2String category, fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] %d %s: %s\n", instance ? instance : "?", (int)status,
            category ? category : "", message ? message : "");
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message) {
    (void)env;
    fprintf(stderr, "[fmi3] %d %s: %s\n", (int)status, category ? category : "",
            message ? message : "");
}

static void print_row(double t, const double *y, size_t ny) {
    size_t i;
    printf("%.17g", t);
    for (i = 0; i < ny; i++) printf(" %.17g", y[i]);
    printf("\n");
}

/* the input changes due at time t that are not applied yet (in any order) */
static void apply_inputs(InputChange *u, size_t nu, double t, unsigned int *vr, double *value,
                         size_t *n) {
    size_t i;
    *n = 0;
    for (i = 0; i < nu; i++) {
        if (!u[i].applied && u[i].time <= t) {
            vr[*n] = u[i].vr;
            value[*n] = u[i].value;
            (*n)++;
            u[i].applied = 1;
        }
    }
}

static int run_fmi2(const char *token, double h, long steps, const Parameter *p, size_t np,
                    InputChange *u, size_t nu, const unsigned int *y, size_t ny) {
    LOAD(fmi2InstantiateTYPE, fmi2Instantiate);
    LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode);
    LOAD(fmi2SetRealTYPE, fmi2SetReal);
    LOAD(fmi2GetRealTYPE, fmi2GetReal);
    LOAD(fmi2DoStepTYPE, fmi2DoStep);
    LOAD(fmi2TerminateTYPE, fmi2Terminate);
    LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance);
    fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    fmi2Component c;
    fmi2ValueReference vrs[MAX_ITEMS];
    fmi2Real values[MAX_ITEMS], out[MAX_ITEMS];
    size_t i, n;
    int status;
    long k;

    c = fmi2Instantiate("harness", fmi2CoSimulation, token, "file:///nonexistent/resources",
                        &callbacks, fmi2False, fmi2False);
    if (!c) fail("fmi2Instantiate", -1);
    if ((status = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, h * (double)steps)))
        fail("fmi2SetupExperiment", status);
    for (i = 0; i < np; i++) {
        vrs[i] = p[i].vr;
        values[i] = p[i].value;
    }
    if (np && (status = fmi2SetReal(c, vrs, np, values))) fail("fmi2SetReal", status);
    if ((status = fmi2EnterInitializationMode(c))) fail("fmi2EnterInitializationMode", status);
    apply_inputs(u, nu, 0.0, vrs, values, &n);
    if (n && (status = fmi2SetReal(c, vrs, n, values))) fail("fmi2SetReal", status);
    if ((status = fmi2ExitInitializationMode(c))) fail("fmi2ExitInitializationMode", status);
    for (k = 0;; k++) {
        double t = (double)k * h;
        if (k > 0) {
            apply_inputs(u, nu, t, vrs, values, &n);
            if (n && (status = fmi2SetReal(c, vrs, n, values))) fail("fmi2SetReal", status);
        }
        if ((status = fmi2GetReal(c, y, ny, out))) fail("fmi2GetReal", status);
        print_row(t, out, ny);
        if (k == steps) break;
        if ((status = fmi2DoStep(c, t, h, fmi2True))) fail("fmi2DoStep", status);
    }
    if ((status = fmi2Terminate(c))) fail("fmi2Terminate", status);
    fmi2FreeInstance(c);
    return 0;
}

static int run_fmi3(const char *token, double h, long steps, const Parameter *p, size_t np,
                    InputChange *u, size_t nu, const unsigned int *y, size_t ny) {
    LOAD(fmi3InstantiateCoSimulationTYPE, fmi3InstantiateCoSimulation);
    LOAD(fmi3EnterInitializationModeTYPE, fmi3EnterInitializationMode);
    LOAD(fmi3ExitInitializationModeTYPE, fmi3ExitInitializationMode);
    LOAD(fmi3SetFloat64TYPE, fmi3SetFloat64);
    LOAD(fmi3GetFloat64TYPE, fmi3GetFloat64);
    LOAD(fmi3DoStepTYPE, fmi3DoStep);
    LOAD(fmi3TerminateTYPE, fmi3Terminate);
    LOAD(fmi3FreeInstanceTYPE, fmi3FreeInstance);
    fmi3Instance c;
    fmi3ValueReference vrs[MAX_ITEMS];
    fmi3Float64 values[MAX_ITEMS], out[MAX_ITEMS];
    fmi3Boolean event_needed, terminate, early_return;
    fmi3Float64 last_time;
    size_t i, n;
    int status;
    long k;

    c = fmi3InstantiateCoSimulation("harness", token, NULL, fmi3False, fmi3False, fmi3False,
                                    fmi3False, NULL, 0, NULL, logger3, NULL);
    if (!c) fail("fmi3InstantiateCoSimulation", -1);
    for (i = 0; i < np; i++) {
        vrs[i] = p[i].vr;
        values[i] = p[i].value;
    }
    if (np && (status = fmi3SetFloat64(c, vrs, np, values, np))) fail("fmi3SetFloat64", status);
    if ((status = fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True,
                                              h * (double)steps)))
        fail("fmi3EnterInitializationMode", status);
    apply_inputs(u, nu, 0.0, vrs, values, &n);
    if (n && (status = fmi3SetFloat64(c, vrs, n, values, n))) fail("fmi3SetFloat64", status);
    if ((status = fmi3ExitInitializationMode(c))) fail("fmi3ExitInitializationMode", status);
    for (k = 0;; k++) {
        double t = (double)k * h;
        if (k > 0) {
            apply_inputs(u, nu, t, vrs, values, &n);
            if (n && (status = fmi3SetFloat64(c, vrs, n, values, n)))
                fail("fmi3SetFloat64", status);
        }
        if ((status = fmi3GetFloat64(c, y, ny, out, ny))) fail("fmi3GetFloat64", status);
        print_row(t, out, ny);
        if (k == steps) break;
        status = fmi3DoStep(c, t, h, fmi3True, &event_needed, &terminate, &early_return,
                            &last_time);
        if (status) fail("fmi3DoStep", status);
        if (terminate || early_return) fail("fmi3DoStep (terminate or early return)", -1);
    }
    if ((status = fmi3Terminate(c))) fail("fmi3Terminate", status);
    fmi3FreeInstance(c);
    return 0;
}

static double number(const char *s) {
    char *end;
    double x = strtod(s, &end);
    if (end == s || *end) {
        fprintf(stderr, "fmu_harness: not a number: %s\n", s);
        exit(2);
    }
    return x;
}

int main(int argc, char **argv) {
    Parameter p[MAX_ITEMS];
    InputChange u[MAX_ITEMS];
    unsigned int y[MAX_ITEMS];
    size_t np = 0, nu = 0, ny = 0;
    int version, i, rc;
    double h;
    long steps;

    if (argc < 6) {
        fprintf(stderr, "usage: fmu_harness LIBRARY FMI_VERSION TOKEN STEP N "
                        "[p VR VALUE]... [u VR TIME VALUE]... [y VR]...\n");
        return 2;
    }
    version = atoi(argv[2]);
    h = number(argv[4]);
    steps = atol(argv[5]);
    for (i = 6; i < argc;) {
        if (!strcmp(argv[i], "p") && i + 2 < argc && np < MAX_ITEMS) {
            p[np].vr = (unsigned int)atol(argv[i + 1]);
            p[np++].value = number(argv[i + 2]);
            i += 3;
        } else if (!strcmp(argv[i], "u") && i + 3 < argc && nu < MAX_ITEMS) {
            u[nu].vr = (unsigned int)atol(argv[i + 1]);
            u[nu].time = number(argv[i + 2]);
            u[nu].applied = 0;
            u[nu++].value = number(argv[i + 3]);
            i += 4;
        } else if (!strcmp(argv[i], "y") && i + 1 < argc && ny < MAX_ITEMS) {
            y[ny++] = (unsigned int)atol(argv[i + 1]);
            i += 2;
        } else {
            fprintf(stderr, "fmu_harness: bad argument %s\n", argv[i]);
            return 2;
        }
    }
    library = open_library(argv[1]);
    if (!library) {
        fprintf(stderr, "fmu_harness: cannot load %s\n", argv[1]);
        return 1;
    }
    if (version == 2) {
        rc = run_fmi2(argv[3], h, steps, p, np, u, nu, y, ny);
    } else if (version == 3) {
        rc = run_fmi3(argv[3], h, steps, p, np, u, nu, y, ny);
    } else {
        fprintf(stderr, "fmu_harness: FMI version must be 2 or 3, not %s\n", argv[2]);
        rc = 2;
    }
    fflush(stdout);
    close_library(library);
    return rc;
}
