/* Bad calls into one part FMU, compiled with its sources (part_fmi2.c includes config.h and the
   part's algorithm) under AddressSanitizer and UndefinedBehaviorSanitizer by
   tests/test_part_sanitizers.py:

       cc -fsanitize=address,undefined -fno-sanitize-recover=all -I SOURCES part_badcalls.c -lm

   Every call below is either refused (a status other than fmi2OK, as the FMI 2.0 standard and
   docs/parts.md say) or accepted where it is legal; the sanitizers abort on any memory error or
   undefined behaviour, and the importer's memory callbacks count the allocations: none may be
   outstanding at the end.  Prints "ok <calls>" and exits 0, else names the call and exits 1. */
#include "part_fmi2.c"

#include <float.h>
#include <stdlib.h>

static long live = 0, calls = 0;
static int failures = 0;

static void *allocate(size_t n, size_t size) {
    void *p = calloc(n, size);
    if (p) live++;
    return p;
}

static void release(void *p) {
    if (p) {
        live--;
        free(p);
    }
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    (void)name;
    (void)status;
    (void)category;
    (void)message;
}

#define EXPECT(ok, call)                                                              \
    do {                                                                              \
        fmi2Status st_ = (call);                                                      \
        calls++;                                                                      \
        if ((st_ == fmi2OK) != (ok)) {                                                \
            fprintf(stderr, "%s: %s returned %d\n", PART_NAME, #call, (int)st_);      \
            failures++;                                                               \
        }                                                                             \
    } while (0)
#define REFUSED(call) EXPECT(0, call)
#define ACCEPTED(call) EXPECT(1, call)

static const fmi2CallbackFunctions callbacks = {logger, allocate, release, NULL, NULL};

static fmi2Component make(void) {
    fmi2Component c = fmi2Instantiate("part", fmi2CoSimulation, INSTANTIATION_TOKEN, "",
                                      &callbacks, fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "%s: fmi2Instantiate refused valid arguments\n", PART_NAME);
        exit(1);
    }
    return c;
}

static void bad_instantiations(void) {
    const fmi2CallbackFunctions no_memory = {logger, NULL, NULL, NULL, NULL};
    const fmi2CallbackFunctions no_logger = {NULL, allocate, release, NULL, NULL};
    const char *token = INSTANTIATION_TOKEN;
    calls += 6;
    if (fmi2Instantiate(NULL, fmi2CoSimulation, token, "", &callbacks, 0, 1)
        || fmi2Instantiate("", fmi2CoSimulation, token, "", &callbacks, 0, 1)
        || fmi2Instantiate("p", fmi2ModelExchange, token, "", &callbacks, 0, 1)
        || fmi2Instantiate("p", fmi2CoSimulation, "{wrong}", "", &callbacks, 0, 1)
        || fmi2Instantiate("p", fmi2CoSimulation, token, "", &no_memory, 0, 1)
        || fmi2Instantiate("p", fmi2CoSimulation, token, "", &no_logger, 0, 1)
        || fmi2Instantiate("p", fmi2CoSimulation, NULL, "", NULL, 0, 1)) {
        fprintf(stderr, "%s: fmi2Instantiate accepted a bad argument\n", PART_NAME);
        failures++;
    }
}

static void null_instance(void) {
    fmi2ValueReference vr[1] = {0};
    fmi2Real r[1] = {0.0};
    fmi2FMUstate s = NULL;
    REFUSED(fmi2DoStep(NULL, 0.0, 0.01, 1));
    REFUSED(fmi2SetReal(NULL, vr, 1, r));
    REFUSED(fmi2GetReal(NULL, vr, 1, r));
    REFUSED(fmi2SetupExperiment(NULL, 0, 0.0, 0.0, 0, 0.0));
    REFUSED(fmi2GetFMUstate(NULL, &s));
    REFUSED(fmi2SetDebugLogging(NULL, 1, 0, NULL));
    fmi2FreeInstance(NULL);
}

static void bad_values(fmi2Component c) {
    fmi2ValueReference vr[2] = {100000, 0};
    fmi2Real r[2] = {0.0, 0.0};
    fmi2Integer i[1] = {0};
    fmi2Boolean b[1] = {0};
    fmi2String str[1] = {NULL};
    const char *unknown[1] = {"noSuchCategory"}, *null_category[1] = {NULL};
    unsigned k;
    REFUSED(fmi2SetReal(c, vr, 1, r));
    REFUSED(fmi2SetReal(c, NULL, 1, r));
    REFUSED(fmi2SetReal(c, vr + 1, 1, NULL));
    REFUSED(fmi2SetInteger(c, vr, 1, i));
    REFUSED(fmi2SetBoolean(c, vr, 1, b));
    REFUSED(fmi2SetString(c, vr + 1, 1, str));
    REFUSED(fmi2GetString(c, vr + 1, 1, str));
    REFUSED(fmi2SetDebugLogging(c, 1, 1, NULL));
    REFUSED(fmi2SetDebugLogging(c, 1, 1, unknown));
    REFUSED(fmi2SetDebugLogging(c, 1, 1, null_category));
    for (k = 0; k < NR; k++) {
        vr[0] = k;
        r[0] = NAN;
        REFUSED(fmi2SetReal(c, vr, 1, r));
        r[0] = -INFINITY;
        REFUSED(fmi2SetReal(c, vr, 1, r));
        if (r_min[k] > -DBL_MAX) {
            r[0] = nextafter(r_min[k], -INFINITY);
            REFUSED(fmi2SetReal(c, vr, 1, r));
        }
        if (r_max[k] < DBL_MAX) {
            r[0] = nextafter(r_max[k], INFINITY);
            REFUSED(fmi2SetReal(c, vr, 1, r));
        }
    }
    REFUSED(fmi2DoStep(c, 0.0, 0.01, 1)); /* not initialized */
    REFUSED(fmi2SetupExperiment(c, 0, 0.0, NAN, 0, 0.0));
    REFUSED(fmi2SetupExperiment(c, 0, 0.0, 1.0, 1, 0.5));
}

/* initialize with every input delayed by two periods (delay lines allocated) */
static double start(fmi2Component c, double start_time) {
    fmi2ValueReference vr[1];
    fmi2Real r[1];
    unsigned k;
    const double period = r_defaults[R_PERIOD];
    for (k = 0; k < NU; k++) {
        vr[0] = R_DELAY0 + k;
        r[0] = 2.0 * period;
        ACCEPTED(fmi2SetReal(c, vr, 1, r));
    }
    ACCEPTED(fmi2SetupExperiment(c, 0, 0.0, start_time, 0, 0.0));
    ACCEPTED(fmi2EnterInitializationMode(c));
    ACCEPTED(fmi2ExitInitializationMode(c));
    return period / 3.0;
}

/* FMU states: a round trip, then refusals of foreign, corrupted and truncated ones */
static void states(fmi2Component c, double h) {
    fmi2FMUstate s = NULL, t = NULL;
    size_t size = 0;
    fmi2Byte *bytes;
    int k;
    ACCEPTED(fmi2GetFMUstate(c, &s));
    ACCEPTED(fmi2GetFMUstate(c, &s)); /* overwritten */
    ACCEPTED(fmi2SerializedFMUstateSize(c, s, &size));
    bytes = (fmi2Byte *)calloc(size + 1, 1);
    REFUSED(fmi2SerializeFMUstate(c, s, bytes, size - 1));
    ACCEPTED(fmi2SerializeFMUstate(c, s, bytes, size));
    REFUSED(fmi2DeSerializeFMUstate(c, bytes, size - 1, &t));
    REFUSED(fmi2DeSerializeFMUstate(c, bytes, size + 1, &t));
    REFUSED(fmi2DeSerializeFMUstate(c, bytes, 3, &t));
    REFUSED(fmi2DeSerializeFMUstate(c, NULL, size, &t));
    bytes[sizeof(unsigned) + 5] ^= 1u; /* a byte of the token */
    REFUSED(fmi2DeSerializeFMUstate(c, bytes, size, &t));
    bytes[sizeof(unsigned) + 5] ^= 1u;
    bytes[0] ^= 1u; /* the magic number */
    REFUSED(fmi2DeSerializeFMUstate(c, bytes, size, &t));
    bytes[0] ^= 1u;
    ACCEPTED(fmi2DeSerializeFMUstate(c, bytes, size, &t));
    ACCEPTED(fmi2DoStep(c, h, h, 1));
    ACCEPTED(fmi2SetFMUstate(c, t));
    /* steps after a set state fire the part on the restored memory; then back to s */
    for (k = 1; k <= 4; k++) ACCEPTED(fmi2DoStep(c, k * h, h, 1));
    ACCEPTED(fmi2SetFMUstate(c, s));
    REFUSED(fmi2SetFMUstate(c, NULL));
    ACCEPTED(fmi2FreeFMUstate(c, &t));
    ACCEPTED(fmi2FreeFMUstate(c, &t)); /* NULL: nothing to free */
    ACCEPTED(fmi2FreeFMUstate(c, &s));
    REFUSED(fmi2FreeFMUstate(c, NULL));
    free(bytes);
}

static void bad_steps(fmi2Component c, double h) {
    const double steps[] = {0.0, -1.0, 1e-300, 5e-324, NAN, INFINITY, 1e300, 0.007};
    fmi2ValueReference vr[1] = {0};
    fmi2Real r[1];
    fmi2Status st;
    fmi2FMUstate s = NULL;
    size_t size = 0, k;
    for (k = 0; k < sizeof(steps) / sizeof(steps[0]); k++) REFUSED(fmi2DoStep(c, 0.0, steps[k], 1));
    for (k = 0; k < 3; k++) REFUSED(fmi2DoStep(c, 0.5, h, 1)); /* refused after the schedule */
    ACCEPTED(fmi2DoStep(c, 0.0, h, 1));
    REFUSED(fmi2DoStep(c, h, 2.0 * h, 1));
    REFUSED(fmi2DoStep(c, 5.0, h, 1));
    REFUSED(fmi2DoStep(c, NAN, h, 1));
    REFUSED(fmi2SetReal(c, vr, 1, r)); /* a parameter after initialization */
    states(c, h);
    REFUSED(fmi2GetFMUstate(c, NULL));
    REFUSED(fmi2SerializedFMUstateSize(c, s, &size));
    REFUSED(fmi2GetStatus(c, fmi2DoStepStatus, NULL));
    ACCEPTED(fmi2GetStatus(c, fmi2DoStepStatus, &st));
    REFUSED(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, NULL));
    REFUSED(fmi2CancelStep(c));
    REFUSED(fmi2SetTime(c, 0.0));
    REFUSED(fmi2GetDerivatives(c, NULL, 0));
}

/* extreme inputs on a running part: every step either accepted or refused, no UB */
static void extreme_inputs(double value) {
    fmi2Component c = make();
    double h = start(c, 1e6), t = 1e6;
    fmi2ValueReference vr[PART_DIM(NU)];
    fmi2Real r[PART_DIM(NU)];
    unsigned k, n;
    for (k = 0; k < NU; k++) {
        vr[k] = NR + k;
        r[k] = value;
    }
    for (n = 0; n < 100; n++) {
        if (NU > 0 && fmi2SetReal(c, vr, NU, r) != fmi2OK) break;
        calls++;
        if (fmi2DoStep(c, t, h, 1) != fmi2OK) break;
        t += h;
    }
    fmi2FreeInstance(c);
}

int main(void) {
    fmi2Component c;
    double h;
    const double extremes[] = {0.0, -0.0, 5e-324, -5e-324, 1e308, -1e308, 1.0, -1.0};
    size_t k;
    bad_instantiations();
    null_instance();
    c = make();
    bad_values(c);
    h = start(c, 0.0);
    bad_steps(c, h);
    ACCEPTED(fmi2Terminate(c));
    REFUSED(fmi2DoStep(c, h, h, 1));
    ACCEPTED(fmi2Reset(c));
    fmi2FreeInstance(c);
    c = make();
    fmi2FreeInstance(c); /* freed before initialization */
    for (k = 0; k < sizeof(extremes) / sizeof(extremes[0]); k++) extreme_inputs(extremes[k]);
    if (live != 0) {
        fprintf(stderr, "%s: %ld allocations outstanding\n", PART_NAME, live);
        return 1;
    }
    if (failures) return 1;
    printf("ok %ld\n", calls);
    return 0;
}
