/* pyco part glue: FMI 2.0 Co-Simulation for a self-timed discrete part.
 *
 * The part fires at t = offset + k period (k = 0, 1, ...) whatever communication step the
 * importer uses, as long as the step divides the period, the offset and every input delay:
 * a doStep from a communication point t_n that is a sample instant calls the algorithm with
 * the inputs set at t_n (each delayed input with the value it had at t_n - delay, or at the
 * start time before that), and the new outputs are visible after that doStep, at t_n + h.
 * Between sample instants the outputs are held (zero-order hold).  A communication step that
 * does not divide the period, the offset or a delay, or that changes during the run, is
 * refused (fmi2Error with a logged message).
 *
 * The state machine follows the FMI 2.0 standard for Co-Simulation; every call that is not
 * allowed in the current state, every unknown value reference, every non-finite value and
 * every parameter outside its range is refused with a logged error.
 *
 * One translation unit: it includes the part's algorithm (PART_SOURCE from config.h); every
 * other function is static, only the FMI functions are exported.
 */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "fmi2Functions.h"
#include "fmi2_log.h"
#include "part.h"
#include PART_SOURCE

/* ------------------------------------------------ the defaults of an algorithm (part.h) */
#ifndef PART_CHECK
static int part_check(const PartParams *p, char *why, size_t len) {
    (void)p;
    (void)why;
    (void)len;
    return 0;
}
#endif

#ifndef PART_RELOCATE
static void part_relocate(const PartParams *p, PartWork *work) {
    (void)p;
    (void)work;
}
#endif

#ifndef PART_WORK_SIZE
static size_t part_work_size(const PartParams *p) {
    (void)p;
#ifdef PART_STATE
    return sizeof(PART_STATE);
#else
    return 0;
#endif
}
#endif

#ifndef PART_RESET
static void part_reset(const PartParams *p, PartWork *work) {
    (void)p;
    if (work->w) memset(work->w, 0, work->bytes);
}
#endif

#ifndef PART_INITIAL_OUTPUTS
static void part_initial_outputs(const PartParams *p, double *y) {
    size_t i;
    (void)p;
    for (i = 0; i < (size_t)NY; i++) y[i] = 0.0;
}
#endif

typedef enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INITIALIZATION = 1 << 1,
    ST_STEP = 1 << 2,
    ST_TERMINATED = 1 << 3,
    ST_ERROR = 1 << 4
} MachineState;

#define ST_ANY (ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP | ST_TERMINATED | ST_ERROR)

#define LOG_ERROR 1u
#define LOG_WARNING 2u
#define LOG_CALLS 4u
#define LOG_ALL (LOG_ERROR | LOG_WARNING | LOG_CALLS)
/* what loggingOn alone enables: the trace of calls (logCalls) only when its category is named */
#define LOG_DEFAULT (LOG_ERROR | LOG_WARNING)

static const double r_defaults[PART_DIM(NR)] = R_DEFAULTS;
static const double r_min[PART_DIM(NR)] = R_MIN;
static const double r_max[PART_DIM(NR)] = R_MAX;
static const char *const r_names[PART_DIM(NR + NU + NY)] = R_NAMES;
static const double u_defaults[PART_DIM(NU)] = U_DEFAULTS;
#if NI > 0
static const int i_defaults[NI] = I_DEFAULTS;
static const int i_min[NI] = I_MIN;
static const int i_max[NI] = I_MAX;
static const char *const i_names[NI] = I_NAMES;
#endif
#if NB > 0
static const int b_defaults[NB] = B_DEFAULTS;
static const char *const b_names[NB] = B_NAMES;
#endif

typedef struct {
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    unsigned categories;
    MachineState state;
    PartParams p;
    double u[PART_DIM(NU)];
    double y[PART_DIM(NY)];
    double start_time;
    int stop_time_defined;
    double stop_time;
    /* the schedule, fixed at the first doStep */
    double h;
    long long n;               /* communication steps done */
    double t_last;             /* the last communication point */
    long long next_tick;       /* the next tick to fire */
    long long delay_steps[PART_DIM(NU)];
    size_t ring_offset[PART_DIM(NU)];
    double first[PART_DIM(NU)];
    double *ring;              /* the inputs of the last delay_steps + 1 communication points */
    PartWork work;
} Part;

/* ---------------------------------------------------------------- logging */
static void log_message(Part *c, fmi2Status status, const char *category, const char *message) {
    if (status == fmi2OK && !c->logging_on) return;
    fmi2_log_message(&c->cb, c->name, status, category, message);
}

static void logf_status(Part *c, fmi2Status status, const char *category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static void logf_status(Part *c, fmi2Status status, const char *category, const char *fmt, ...) {
    char message[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof(message), fmt, ap);
    va_end(ap);
    log_message(c, status, category, message);
}

#define log_error(c, ...) logf_status((c), fmi2Error, "logStatusError", __VA_ARGS__)
#define log_call(c, ...) \
    do { if ((c)->logging_on && ((c)->categories & LOG_CALLS)) \
        logf_status((c), fmi2OK, "logCalls", __VA_ARGS__); } while (0)

static const char *state_name(MachineState s) {
    switch (s) {
    case ST_INSTANTIATED: return "Instantiated";
    case ST_INITIALIZATION: return "InitializationMode";
    case ST_STEP: return "StepMode";
    case ST_TERMINATED: return "Terminated";
    case ST_ERROR: return "Error";
    }
    return "?";
}

static int allowed(Part *c, const char *function, unsigned states) {
    if (!c) return 0;
    if (c->state & states) {
        log_call(c, "%s", function);
        return 1;
    }
    log_error(c, "%s must not be called in state %s", function, state_name(c->state));
    return 0;
}

#define CHECK(c, function, states) \
    do { if (!(c)) return fmi2Error; \
         if (!allowed((Part *)(c), function, (states))) return fmi2Error; } while (0)

/* ---------------------------------------------------------------- life cycle */
static void release_buffers(Part *c) {
    if (c->ring) c->cb.freeMemory(c->ring);
    if (c->work.w) c->cb.freeMemory(c->work.w);
    c->ring = NULL;
    c->work.w = NULL;
    c->work.bytes = 0;
}

static void set_defaults(Part *c) {
    unsigned k;
    release_buffers(c);
    memset(&c->p, 0, sizeof(c->p));
    for (k = 0; k < NR; k++) c->p.r[k] = r_defaults[k];
#if NI > 0
    for (k = 0; k < NI; k++) c->p.i[k] = i_defaults[k];
#endif
#if NB > 0
    for (k = 0; k < NB; k++) c->p.b[k] = b_defaults[k];
#endif
    for (k = 0; k < NU; k++) c->u[k] = u_defaults[k];
    for (k = 0; k < NY; k++) c->y[k] = 0.0;
    c->start_time = 0.0;
    c->stop_time_defined = 0;
    c->stop_time = 0.0;
    c->h = 0.0;
    c->n = 0;
    c->state = ST_INSTANTIATED;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Part *c = (Part *)comp;
    size_t k;
    unsigned enabled = 0;
    CHECK(c, "fmi2SetDebugLogging", ST_ANY);
    if (nCategories == 0) {
        c->logging_on = loggingOn;
        c->categories = LOG_DEFAULT;
        return fmi2OK;
    }
    if (!categories) {
        log_error(c, "fmi2SetDebugLogging: categories must not be NULL");
        return fmi2Error;
    }
    for (k = 0; k < nCategories; k++) {
        if (!categories[k]) {
            log_error(c, "fmi2SetDebugLogging: category %u is NULL", (unsigned)k);
            return fmi2Error;
        }
        if (!strcmp(categories[k], "logStatusError")) enabled |= LOG_ERROR;
        else if (!strcmp(categories[k], "logStatusWarning")) enabled |= LOG_WARNING;
        else if (!strcmp(categories[k], "logCalls")) enabled |= LOG_CALLS;
        else if (!strcmp(categories[k], "logAll")) enabled |= LOG_ALL;
        else {
            log_error(c, "fmi2SetDebugLogging: unknown log category (see <LogCategories>)");
            return fmi2Error;
        }
    }
    c->logging_on = loggingOn;
    c->categories = enabled;
    return fmi2OK;
}

static void instantiate_error(const fmi2CallbackFunctions *cb, fmi2String name, const char *msg) {
    fmi2_log_message(cb, name ? name : "?", fmi2Error, "logStatusError", msg);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Part *c;
    size_t len;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!instanceName || !instanceName[0]) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: the instance name must not be NULL or empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: " PART_NAME " is a Co-Simulation FMU only (a "
                          "discrete part), fmuType must be fmi2CoSimulation");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN)) {
        instantiate_error(functions, instanceName,
                          "fmi2Instantiate: the GUID does not match the binary's "
                          INSTANTIATION_TOKEN);
        return NULL;
    }
    if (!functions->allocateMemory || !functions->freeMemory) {
        instantiate_error(functions, instanceName, "fmi2Instantiate: allocateMemory and "
                          "freeMemory must be given");
        return NULL;
    }
    c = (Part *)functions->allocateMemory(1, sizeof(Part));
    if (!c) {
        instantiate_error(functions, instanceName, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(c, 0, sizeof(*c));
    len = strlen(instanceName) + 1;
    c->name = (char *)functions->allocateMemory(len, 1);
    if (!c->name) {
        instantiate_error(functions, instanceName, "fmi2Instantiate: out of memory");
        functions->freeMemory(c);
        return NULL;
    }
    memcpy(c->name, instanceName, len);
    c->cb = *functions;
    c->logging_on = loggingOn;
    c->categories = LOG_DEFAULT;
    set_defaults(c);
    log_call(c, "fmi2Instantiate(%s)", instanceName);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Part *c = (Part *)comp;
    fmi2CallbackFreeMemory release;
    if (!c) return;
    log_call(c, "fmi2FreeInstance");
    release = c->cb.freeMemory;
    release_buffers(c);
    release(c->name);
    release(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Part *c = (Part *)comp;
    (void)toleranceDefined;
    (void)tolerance;  /* a discrete part has no integrator */
    CHECK(c, "fmi2SetupExperiment", ST_INSTANTIATED);
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        log_error(c, "fmi2SetupExperiment: invalid experiment: start time %g, stop time %g",
                  startTime, stopTime);
        return fmi2Error;
    }
    c->start_time = startTime;
    c->stop_time_defined = stopTimeDefined;
    c->stop_time = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2EnterInitializationMode", ST_INSTANTIATED);
    c->state = ST_INITIALIZATION;
    return fmi2OK;
}

/* 0 if the parameters allow a run, else logs why */
static int check_parameters(Part *c, const char *function) {
    char why[512];
    if (part_check(&c->p, why, sizeof(why))) {
        log_error(c, "%s: %s", function, why);
        return -1;
    }
    return 0;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Part *c = (Part *)comp;
    size_t n;
    CHECK(c, "fmi2ExitInitializationMode", ST_INITIALIZATION);
    if (check_parameters(c, "fmi2ExitInitializationMode")) return fmi2Error;
    n = part_work_size(&c->p);
    if (c->work.w) c->cb.freeMemory(c->work.w);
    c->work.w = c->cb.allocateMemory(n > 0 ? n : 1, 1);
    if (!c->work.w) {
        log_error(c, "fmi2ExitInitializationMode: out of memory (%u bytes)", (unsigned)n);
        return fmi2Error;
    }
    c->work.bytes = n;
    part_reset(&c->p, &c->work);
    part_initial_outputs(&c->p, c->y);
    c->n = 0;
    c->h = 0.0;
    c->state = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2Terminate", ST_STEP | ST_ERROR);
    c->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2Reset", ST_ANY);
    set_defaults(c);
    return fmi2OK;
}

/* ---------------------------------------------------------------- values */
static int check_vrs(Part *c, const char *function, const fmi2ValueReference vr[], size_t nvr,
                     const void *value, unsigned count) {
    size_t k;
    if (nvr > 0 && (!vr || !value)) {
        log_error(c, "%s: NULL value reference or value array", function);
        return -1;
    }
    for (k = 0; k < nvr; k++) {
        if (vr[k] >= count) {
            log_error(c, "%s: unknown value reference %u", function, vr[k]);
            return -1;
        }
    }
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Part *c = (Part *)comp;
    size_t k;
    CHECK(c, "fmi2GetReal", ST_INITIALIZATION | ST_STEP | ST_TERMINATED | ST_ERROR);
    if (check_vrs(c, "fmi2GetReal", vr, nvr, value, NR + NU + NY)) return fmi2Error;
    if (c->state == ST_INITIALIZATION) part_initial_outputs(&c->p, c->y);
    for (k = 0; k < nvr; k++) {
        unsigned v = vr[k];
        value[k] = v < NR ? c->p.r[v] : v < NR + NU ? c->u[v - NR] : c->y[v - NR - NU];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Part *c = (Part *)comp;
    size_t k;
    CHECK(c, "fmi2SetReal", ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP);
    if (check_vrs(c, "fmi2SetReal", vr, nvr, value, NR + NU + NY)) return fmi2Error;
    for (k = 0; k < nvr; k++) {
        unsigned v = vr[k];
        if (v >= NR + NU) {
            log_error(c, "fmi2SetReal: %s is an output, it cannot be set", r_names[v]);
            return fmi2Error;
        }
        if (v < NR && !(c->state & (ST_INSTANTIATED | ST_INITIALIZATION))) {
            log_error(c, "fmi2SetReal: parameter %s (fixed) can only be set before the end of "
                      "initialization", r_names[v]);
            return fmi2Error;
        }
        if (!isfinite(value[k])) {
            log_error(c, "fmi2SetReal: non-finite value for %s", r_names[v]);
            return fmi2Error;
        }
        if (v < NR && (value[k] < r_min[v] || value[k] > r_max[v])) {
            log_error(c, "fmi2SetReal: %s = %.17g is out of its range [%.17g, %.17g] (the "
                      "declared min and max)", r_names[v], value[k], r_min[v], r_max[v]);
            return fmi2Error;
        }
    }
    for (k = 0; k < nvr; k++) {
        if (vr[k] < NR) c->p.r[vr[k]] = value[k];
        else c->u[vr[k] - NR] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    Part *c = (Part *)comp;
    size_t k;
    CHECK(c, "fmi2GetInteger", ST_INITIALIZATION | ST_STEP | ST_TERMINATED | ST_ERROR);
    if (check_vrs(c, "fmi2GetInteger", vr, nvr, value, NI)) return fmi2Error;
    for (k = 0; k < nvr; k++) value[k] = c->p.i[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    Part *c = (Part *)comp;
    size_t k;
    CHECK(c, "fmi2SetInteger", ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP);
    if (check_vrs(c, "fmi2SetInteger", vr, nvr, value, NI)) return fmi2Error;
#if NI > 0
    for (k = 0; k < nvr; k++) {
        if (!(c->state & (ST_INSTANTIATED | ST_INITIALIZATION))) {
            log_error(c, "fmi2SetInteger: parameter %s (fixed) can only be set before the end "
                      "of initialization", i_names[vr[k]]);
            return fmi2Error;
        }
        if (value[k] < i_min[vr[k]] || value[k] > i_max[vr[k]]) {
            log_error(c, "fmi2SetInteger: %s = %d is out of its range [%d, %d]", i_names[vr[k]],
                      (int)value[k], i_min[vr[k]], i_max[vr[k]]);
            return fmi2Error;
        }
    }
    for (k = 0; k < nvr; k++) c->p.i[vr[k]] = value[k];
#else
    (void)k;
#endif
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    Part *c = (Part *)comp;
    size_t k;
    CHECK(c, "fmi2GetBoolean", ST_INITIALIZATION | ST_STEP | ST_TERMINATED | ST_ERROR);
    if (check_vrs(c, "fmi2GetBoolean", vr, nvr, value, NB)) return fmi2Error;
    for (k = 0; k < nvr; k++) value[k] = c->p.b[vr[k]] ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    Part *c = (Part *)comp;
    size_t k;
    CHECK(c, "fmi2SetBoolean", ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP);
    if (check_vrs(c, "fmi2SetBoolean", vr, nvr, value, NB)) return fmi2Error;
#if NB > 0
    for (k = 0; k < nvr; k++) {
        if (!(c->state & (ST_INSTANTIATED | ST_INITIALIZATION))) {
            log_error(c, "fmi2SetBoolean: parameter %s (fixed) can only be set before the end "
                      "of initialization", b_names[vr[k]]);
            return fmi2Error;
        }
    }
    for (k = 0; k < nvr; k++) c->p.b[vr[k]] = value[k] ? 1 : 0;
#else
    (void)k;
#endif
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2GetString", ST_ANY);
    return check_vrs(c, "fmi2GetString", vr, nvr, value, 0) ? fmi2Error : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2SetString", ST_ANY);
    return check_vrs(c, "fmi2SetString", vr, nvr, value, 0) ? fmi2Error : fmi2OK;
}

/* ---------------------------------------------------------------- the schedule */
/* The importer's clock.  A communication step h "fits" a length x (the period, the offset, a
 * delay) when x is a whole number j of steps within FIT_TOL per step: |x - j h| <= j FIT_TOL +
 * 4 eps x.  FIT_TOL is one nanosecond, the resolution of an integer-nanosecond clock
 * (libcosim truncates the base step to whole nanoseconds: 1/1020 s becomes 980392 ns, 17 of
 * which are 2.7 ns short of 1/60 s).  A step that fits nothing beyond that is refused. */
#define FIT_TOL 1e-9
/* the largest number of steps in a period, an offset or a delay (x / h is cast to an integer) */
#define MAX_STEPS 1e12

/* the whole number of steps h in x (s), or -1 if h does not fit x, -2 if x / h is too large */
static long long steps_of(double x, double h) {
    const double r = x / h;
    double k;
    if (!(r <= MAX_STEPS)) return -2;
    k = floor(r + 0.5);
    if (fabs(x - k * h) > k * FIT_TOL + 4.0 * DBL_EPSILON * x) return -1;
    return (long long)k;
}

/* TIME_TOL(t): how far a communication point may lie from the end of the previous step (the
 * last communication point plus its step): a clock of whole nanoseconds converted to seconds
 * and a clock that adds t += h in floating point both end each step within a few ulps of t;
 * one nanosecond more for an importer that rounds its clock to nanoseconds. */
#define TIME_TOL(t) (FIT_TOL + 8.0 * DBL_EPSILON * fabs(t))

static int schedule_error(Part *c, double h, double x, long long steps, const char *what) {
    if (steps == -2)
        log_error(c, "fmi2DoStep: the communication step %.15g s is too small for the %s %.15g s of "
                  "%s (more than %g steps)", h, what, x, PART_NAME, MAX_STEPS);
    else
        log_error(c, "fmi2DoStep: the communication step %.15g s does not divide the %s %.15g s of "
                  "%s (within %g s per step): use a step that divides the period, the offset and "
                  "every delay", h, what, x, PART_NAME, FIT_TOL);
    return -1;
}

/* fix the schedule at the first communication step h; 0 or logs why not (nothing allocated) */
static int make_schedule(Part *c, double h) {
    unsigned k;
    size_t total = 0;
    const double period = c->p.r[R_PERIOD], offset = c->p.r[R_OFFSET];
    const long long period_steps = steps_of(period, h), offset_steps = steps_of(offset, h);
    if (period_steps < 1) return schedule_error(c, h, period, period_steps, "period");
    if (offset_steps < 0) return schedule_error(c, h, offset, offset_steps, "offset");
    for (k = 0; k < NU; k++) {
        const double d = c->p.r[R_DELAY0 + k];
        c->delay_steps[k] = steps_of(d, h);
        if (c->delay_steps[k] < 0) {
            char what[128];
            snprintf(what, sizeof(what), "delay %s =", r_names[R_DELAY0 + k]);
            return schedule_error(c, h, d, c->delay_steps[k], what);
        }
        c->ring_offset[k] = total;
        if (c->delay_steps[k] > 0) total += (size_t)c->delay_steps[k] + 1;
    }
    if (c->ring) c->cb.freeMemory(c->ring);  /* a refused first step that is retried */
    c->ring = NULL;
    if (total > 0) {
        c->ring = (double *)c->cb.allocateMemory(total, sizeof(double));
        if (!c->ring) {
            log_error(c, "fmi2DoStep: out of memory (delay lines of %u values)", (unsigned)total);
            return -1;
        }
    }
    c->h = h;
    c->next_tick = 0;
    return 0;
}

/* the time of tick k: startTime + offset + k period */
static double tick_time(const Part *c, long long k) {
    return c->start_time + c->p.r[R_OFFSET] + (double)k * c->p.r[R_PERIOD];
}

/* 0 if a doStep from t over h continues the run, else logs why */
static int check_clock(Part *c, double t, double h) {
    const double expected = c->n == 0 ? c->start_time : c->t_last + c->h;
    if (c->n > 0 && fabs(h - c->h) > 1e-9 * c->h) {
        log_error(c, "fmi2DoStep: the communication step changed from %.15g s to %.15g s: a "
                  "self-timed part needs a fixed step", c->h, h);
        return -1;
    }
    if (!isfinite(t) || fabs(t - expected) > TIME_TOL(expected)) {
        log_error(c, "fmi2DoStep: current communication point %.17g differs from the time of "
                  "the FMU %.17g (the last communication point plus its step)", t, expected);
        return -1;
    }
    if (c->stop_time_defined && t + h > c->stop_time + TIME_TOL(c->stop_time)) {
        log_error(c, "fmi2DoStep: step to %.17g goes beyond the stop time %.17g", t + h,
                  c->stop_time);
        return -1;
    }
    return 0;
}

/* the inputs at this communication point: each delayed input as it was delay_steps points ago */
static void sample_inputs(Part *c, double *u) {
    unsigned k;
    for (k = 0; k < NU; k++) {
        const long long d = c->delay_steps[k];
        u[k] = c->u[k];
        if (d > 0) {
            double *ring = c->ring + c->ring_offset[k];
            ring[c->n % (d + 1)] = c->u[k];
            if (c->n == 0) c->first[k] = c->u[k];
            u[k] = c->n >= d ? ring[(c->n - d) % (d + 1)] : c->first[k];
        }
    }
}

/* fire the algorithm for tick `tick` at its time t; 0 or logs why (the part is then in error) */
static int fire(Part *c, double t, const double *u) {
    double y[PART_DIM(NY)];
    char why[512];
    unsigned k;
    if (part_step(&c->p, &c->work, t, u, y, why, sizeof(why))) {
        log_error(c, "fmi2DoStep at t = %.17g: %s", t, why);
        return -1;
    }
    for (k = 0; k < NY; k++) {
        if (!isfinite(y[k])) {
            log_error(c, "fmi2DoStep at t = %.17g: output %s is not finite (%g)", t,
                      r_names[NR + NU + k], y[k]);
            return -1;
        }
    }
    for (k = 0; k < NY; k++) c->y[k] = y[k];
    return 0;
}

/* A doStep from the communication point t fires the next tick k when t >= tick_time(k) - h / 2:
 * the part acts at the communication point nearest to each tick (the first one at or after it,
 * or up to half a step before), read on the importer's clock.  Where the clock represents the
 * tick (a step that divides the period exactly, in the clock's own arithmetic) that point is
 * the tick up to the clock's rounding; where it cannot (1/60 s in whole nanoseconds) the part
 * acts within h / 2 of each tick, and its outputs carry the tick's time as their stamp. */
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Part *c = (Part *)comp;
    const double h = communicationStepSize, t = currentCommunicationPoint;
    double u[PART_DIM(NU)];
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c, "fmi2DoStep", ST_STEP);
    if (!(h > 0.0) || !isfinite(h)) {
        log_error(c, "fmi2DoStep: invalid communication step size %g", h);
        return fmi2Error;
    }
    if (c->n == 0 && make_schedule(c, h)) return fmi2Error;
    if (check_clock(c, t, h)) return fmi2Error;
    sample_inputs(c, u);
    if (t >= tick_time(c, c->next_tick) - 0.5 * h) {
        if (fire(c, tick_time(c, c->next_tick), u)) {
            c->state = ST_ERROR;
            return fmi2Error;
        }
        c->next_tick++;
    }
    c->t_last = t;
    c->n++;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2CancelStep", ST_STEP);
    log_error(c, "fmi2CancelStep: doStep is synchronous, there is nothing to cancel");
    return fmi2Error;
}

/* ---------------------------------------------------------------- FMU states
 * A state is one block from the importer's allocateMemory, and its serialization the same bytes:
 * a header (a magic number, this binary's instantiation token, the block's size, the sizes of the
 * delay lines and of the algorithm's memory), the instance's values (parameters, inputs,
 * outputs, clock, schedule; no pointer) and the delay lines and memory.  A state of another
 * model, build or size is refused; so is one whose sizes do not add up. */
#define STATE_MAGIC 0x50594350u /* "PYCP" */
#define TOKEN_BYTES 64

typedef struct {
    unsigned magic;
    char token[TOKEN_BYTES];
    size_t bytes, ring_values, work_bytes;
} StateHeader;

typedef struct {
    MachineState state;
    PartParams p;
    double u[PART_DIM(NU)], y[PART_DIM(NY)], first[PART_DIM(NU)];
    double start_time, stop_time, h, t_last;
    int stop_time_defined;
    long long n, next_tick, delay_steps[PART_DIM(NU)];
    size_t ring_offset[PART_DIM(NU)];
} StateValues;

static size_t ring_values(const Part *c) {
    size_t total = 0;
    unsigned k;
    if (!c->ring) return 0;
    for (k = 0; k < NU; k++)
        if (c->delay_steps[k] > 0) total += (size_t)c->delay_steps[k] + 1;
    return total;
}

static size_t state_bytes(size_t ring, size_t work) {
    return sizeof(StateHeader) + sizeof(StateValues) + ring * sizeof(double) + work;
}

/* 0 if the block of `size` bytes is a state of this binary, else logs why */
static int check_state(Part *c, const char *function, const void *block, size_t size) {
    StateHeader h;
    if (!block || size < sizeof(h)) {
        log_error(c, "%s: not an FMU state of %s (NULL or %u bytes)", function, PART_NAME,
                  (unsigned)size);
        return -1;
    }
    memcpy(&h, block, sizeof(h));
    if (h.magic != STATE_MAGIC || strncmp(h.token, INSTANTIATION_TOKEN, TOKEN_BYTES)) {
        log_error(c, "%s: the FMU state is not one of this %s binary (" INSTANTIATION_TOKEN ")",
                  function, PART_NAME);
        return -1;
    }
    if (h.bytes != size || h.ring_values > ((size_t)-1) / 2 / sizeof(double)
        || h.work_bytes > ((size_t)-1) / 2 || state_bytes(h.ring_values, h.work_bytes) != size) {
        log_error(c, "%s: the FMU state's sizes do not add up (%u bytes)", function, (unsigned)size);
        return -1;
    }
    return 0;
}

static void *new_state(Part *c, const char *function, size_t bytes) {
    void *block = c->cb.allocateMemory(bytes, 1);
    if (!block) log_error(c, "%s: out of memory (%u bytes)", function, (unsigned)bytes);
    return block;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *s) {
    Part *c = (Part *)comp;
    StateHeader h;
    StateValues v;
    unsigned char *block;
    CHECK(c, "fmi2GetFMUstate", ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP | ST_TERMINATED);
    if (!s) {
        log_error(c, "fmi2GetFMUstate: the state pointer must not be NULL");
        return fmi2Error;
    }
    memset(&h, 0, sizeof(h));
    memset(&v, 0, sizeof(v));
    h.magic = STATE_MAGIC;
    strncpy(h.token, INSTANTIATION_TOKEN, TOKEN_BYTES - 1);
    h.ring_values = ring_values(c);
    h.work_bytes = c->work.w ? c->work.bytes : 0;
    h.bytes = state_bytes(h.ring_values, h.work_bytes);
    block = (unsigned char *)new_state(c, "fmi2GetFMUstate", h.bytes);
    if (!block) return fmi2Error;
    v.state = c->state;
    v.p = c->p;
    memcpy(v.u, c->u, sizeof(v.u));
    memcpy(v.y, c->y, sizeof(v.y));
    memcpy(v.first, c->first, sizeof(v.first));
    v.start_time = c->start_time;
    v.stop_time = c->stop_time;
    v.stop_time_defined = c->stop_time_defined;
    v.h = c->h;
    v.t_last = c->t_last;
    v.n = c->n;
    v.next_tick = c->next_tick;
    memcpy(v.delay_steps, c->delay_steps, sizeof(v.delay_steps));
    memcpy(v.ring_offset, c->ring_offset, sizeof(v.ring_offset));
    memcpy(block, &h, sizeof(h));
    memcpy(block + sizeof(h), &v, sizeof(v));
    if (h.ring_values) memcpy(block + sizeof(h) + sizeof(v), c->ring, h.ring_values * sizeof(double));
    if (h.work_bytes)
        memcpy(block + sizeof(h) + sizeof(v) + h.ring_values * sizeof(double), c->work.w, h.work_bytes);
    if (*s) c->cb.freeMemory(*s);  /* the importer's earlier state, overwritten */
    *s = block;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate s) {
    Part *c = (Part *)comp;
    StateHeader h;
    StateValues v;
    const unsigned char *block = (const unsigned char *)s;
    double *ring = NULL;
    void *work = NULL;
    CHECK(c, "fmi2SetFMUstate", ST_INSTANTIATED | ST_INITIALIZATION | ST_STEP | ST_TERMINATED
          | ST_ERROR);
    if (!block) {
        log_error(c, "fmi2SetFMUstate: the state must not be NULL");
        return fmi2Error;
    }
    memcpy(&h, block, sizeof(h));
    if (check_state(c, "fmi2SetFMUstate", block, h.bytes)) return fmi2Error;
    memcpy(&v, block + sizeof(h), sizeof(v));
    if (h.ring_values && !(ring = (double *)new_state(c, "fmi2SetFMUstate", h.ring_values * sizeof(double))))
        return fmi2Error;
    if (h.work_bytes && !(work = new_state(c, "fmi2SetFMUstate", h.work_bytes))) {
        if (ring) c->cb.freeMemory(ring);
        return fmi2Error;
    }
    release_buffers(c);
    if (ring) memcpy(ring, block + sizeof(h) + sizeof(v), h.ring_values * sizeof(double));
    if (work) memcpy(work, block + sizeof(h) + sizeof(v) + h.ring_values * sizeof(double), h.work_bytes);
    c->ring = ring;
    c->work.w = work;
    c->work.bytes = h.work_bytes;
    c->state = v.state;
    c->p = v.p;
    memcpy(c->u, v.u, sizeof(v.u));
    memcpy(c->y, v.y, sizeof(v.y));
    memcpy(c->first, v.first, sizeof(v.first));
    c->start_time = v.start_time;
    c->stop_time = v.stop_time;
    c->stop_time_defined = v.stop_time_defined;
    c->h = v.h;
    c->t_last = v.t_last;
    c->n = v.n;
    c->next_tick = v.next_tick;
    memcpy(c->delay_steps, v.delay_steps, sizeof(v.delay_steps));
    memcpy(c->ring_offset, v.ring_offset, sizeof(v.ring_offset));
    if (c->work.w) part_relocate(&c->p, &c->work); /* the copy's own pointers, into this block */
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *s) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2FreeFMUstate", ST_ANY);
    if (!s) {
        log_error(c, "fmi2FreeFMUstate: the state pointer must not be NULL");
        return fmi2Error;
    }
    if (*s) c->cb.freeMemory(*s);
    *s = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate s, size_t *size) {
    Part *c = (Part *)comp;
    StateHeader h;
    CHECK(c, "fmi2SerializedFMUstateSize", ST_ANY);
    if (!s || !size) {
        log_error(c, "fmi2SerializedFMUstateSize: the state and size must not be NULL");
        return fmi2Error;
    }
    memcpy(&h, s, sizeof(h));
    if (check_state(c, "fmi2SerializedFMUstateSize", s, h.bytes)) return fmi2Error;
    *size = h.bytes;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate s, fmi2Byte b[], size_t size) {
    Part *c = (Part *)comp;
    StateHeader h;
    CHECK(c, "fmi2SerializeFMUstate", ST_ANY);
    if (!s || !b) {
        log_error(c, "fmi2SerializeFMUstate: the state and buffer must not be NULL");
        return fmi2Error;
    }
    memcpy(&h, s, sizeof(h));
    if (check_state(c, "fmi2SerializeFMUstate", s, h.bytes)) return fmi2Error;
    if (size < h.bytes) {
        log_error(c, "fmi2SerializeFMUstate: the buffer has %u bytes, the state %u",
                  (unsigned)size, (unsigned)h.bytes);
        return fmi2Error;
    }
    memcpy(b, s, h.bytes);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte b[], size_t size,
                                   fmi2FMUstate *s) {
    Part *c = (Part *)comp;
    void *block;
    CHECK(c, "fmi2DeSerializeFMUstate", ST_ANY);
    if (!s) {
        log_error(c, "fmi2DeSerializeFMUstate: the state pointer must not be NULL");
        return fmi2Error;
    }
    if (check_state(c, "fmi2DeSerializeFMUstate", b, size)) return fmi2Error;
    block = new_state(c, "fmi2DeSerializeFMUstate", size);
    if (!block) return fmi2Error;
    memcpy(block, b, size);
    if (*s) c->cb.freeMemory(*s);
    *s = block;
    return fmi2OK;
}

/* ---------------------------------------------------------------- not provided */
static fmi2Status not_provided(fmi2Component comp, const char *function, const char *why) {
    Part *c = (Part *)comp;
    CHECK(c, function, ST_ANY);
    log_error(c, "%s: %s", function, why);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk,
                                        const fmi2Real dk[], fmi2Real du[]) {
    (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
    return not_provided(c, "fmi2GetDirectionalDerivative",
                        "a discrete part has no directional derivatives "
                        "(providesDirectionalDerivative=false)");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2SetRealInputDerivatives",
                        "inputs are sampled at the sample instants (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_provided(c, "fmi2GetRealOutputDerivatives",
                        "outputs are held between samples (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2GetStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    if (!value) {
        log_error(c, "fmi2GetStatus: value must not be NULL");
        return fmi2Error;
    }
    if (s == fmi2DoStepStatus) {
        *value = c->state == ST_ERROR ? fmi2Error : fmi2OK;
        return fmi2OK;
    }
    log_error(c, "fmi2GetStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2GetRealStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    if (!value) {
        log_error(c, "fmi2GetRealStatus: value must not be NULL");
        return fmi2Error;
    }
    if (s == fmi2LastSuccessfulTime) {
        *value = c->n > 0 ? c->t_last + c->h : c->start_time;
        return fmi2OK;
    }
    log_error(c, "fmi2GetRealStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    Part *c = (Part *)comp;
    (void)value;
    CHECK(c, "fmi2GetIntegerStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    log_error(c, "fmi2GetIntegerStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    Part *c = (Part *)comp;
    CHECK(c, "fmi2GetBooleanStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    if (!value) {
        log_error(c, "fmi2GetBooleanStatus: value must not be NULL");
        return fmi2Error;
    }
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    log_error(c, "fmi2GetBooleanStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    Part *c = (Part *)comp;
    (void)value;
    CHECK(c, "fmi2GetStringStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    log_error(c, "fmi2GetStringStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

/* Model Exchange: not this FMU's interface */
#define NOT_ME "a discrete part is a Co-Simulation FMU only"

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    return not_provided(c, "fmi2EnterEventMode", NOT_ME);
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    (void)e;
    return not_provided(c, "fmi2NewDiscreteStates", NOT_ME);
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    return not_provided(c, "fmi2EnterContinuousTimeMode", NOT_ME);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean n, fmi2Boolean *e,
                                       fmi2Boolean *t) {
    (void)n; (void)e; (void)t;
    return not_provided(c, "fmi2CompletedIntegratorStep", NOT_ME);
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    (void)time;
    return not_provided(c, "fmi2SetTime", NOT_ME);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return not_provided(c, "fmi2SetContinuousStates", NOT_ME);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    (void)dx; (void)nx;
    return not_provided(c, "fmi2GetDerivatives", NOT_ME);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t ni) {
    (void)z; (void)ni;
    return not_provided(c, "fmi2GetEventIndicators", NOT_ME);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return not_provided(c, "fmi2GetContinuousStates", NOT_ME);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return not_provided(c, "fmi2GetNominalsOfContinuousStates", NOT_ME);
}
