/* pyco FMI glue: instance, state machine, logging, memory and value access. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "instance.h"

static char *copy_string(const Memory *memory, const char *s) {
    size_t n = strlen(s) + 1;
    char *c = (char *)memory->allocate(n, 1);
    if (c) memcpy(c, s, n);
    return c;
}

static void logf_status(Instance *inst, Status status, const char *category, const char *fmt, ...) {
    char message[1024];
    va_list ap;
    if (!inst || !inst->log) return;
    if (status == STATUS_OK && !inst->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(message, sizeof(message), fmt, ap);
    va_end(ap);
    inst->log(inst, status, category, message);
}

static int instance_init(Instance *inst, const char *name, InterfaceType type, LogFunction log,
                         int logging_on, Memory memory, int time_declared) {
    memset(inst, 0, sizeof(*inst));
    inst->memory = memory;
    inst->name = copy_string(&inst->memory, name);
    if (!inst->name) return -1;
    inst->type = type;
    inst->log = log;
    inst->logging_on = logging_on;
    inst->log_categories = LOG_DEFAULT;
    inst->time_declared = time_declared;
    instance_reset(inst);
    return 0;
}

static void instance_free(Instance *inst) {
    inst->memory.release(inst->name);
    inst->name = NULL;
}

static void instance_reset(Instance *inst) {
    model_defaults(&inst->m);
    memset(&inst->solver, 0, sizeof(inst->solver));
    inst->tolerance = DEFAULT_TOLERANCE;
    inst->start_time = 0.0;
    inst->stop_time_defined = 0;
    inst->stop_time = 0.0;
    inst->state = ST_INSTANTIATED;
}

static const char *state_name(MachineState s) {
    switch (s) {
    case ST_INSTANTIATED: return "Instantiated";
    case ST_INITIALIZATION: return "InitializationMode";
    case ST_EVENT: return "EventMode";
    case ST_CONTINUOUS: return "ContinuousTimeMode";
    case ST_STEP: return "StepMode";
    case ST_TERMINATED: return "Terminated";
    case ST_ERROR: return "Error";
    case ST_CONFIGURATION: return "ConfigurationMode";
    }
    return "?";
}

static int instance_allowed(Instance *inst, const char *function, unsigned allowed_states) {
    if (!inst) return 0;
    if (inst->state & allowed_states) {
        log_call(inst, "%s", function);
        return 1;
    }
    log_error(inst, "%s must not be called in state %s", function, state_name(inst->state));
    return 0;
}

static Status instance_set_logging(Instance *inst, const char *function, int logging_on,
                                   size_t n, const char *const *categories) {
    size_t i;
    unsigned enabled = 0;
    if (n == 0) {
        inst->logging_on = logging_on;
        inst->log_categories = LOG_DEFAULT;
        return STATUS_OK;
    }
    if (!categories) {
        log_error(inst, "%s: categories must not be NULL (%u categories)", function, (unsigned)n);
        return STATUS_ERROR;
    }
    for (i = 0; i < n; i++) {
        if (!categories[i]) {
            log_error(inst, "%s: category %u is NULL", function, (unsigned)i);
            return STATUS_ERROR;
        }
        if (!strcmp(categories[i], "logStatusError")) enabled |= LOG_ERROR;
        else if (!strcmp(categories[i], "logStatusWarning")) enabled |= LOG_WARNING;
        else if (!strcmp(categories[i], "logCalls")) enabled |= LOG_CALLS;
        else if (!strcmp(categories[i], "logAll")) enabled |= LOG_ALL;
        else {
            log_error(inst, "%s: unknown log category (see <LogCategories>)", function);
            return STATUS_ERROR;
        }
    }
    inst->logging_on = logging_on;
    inst->log_categories = enabled;
    return STATUS_OK;
}

/* kind of a value reference as the model description declares it */
static VariableKind declared_kind(const Instance *inst, unsigned vr) {
    VariableKind k = model_kind(vr);
    return k == KIND_TIME && !inst->time_declared ? KIND_NONE : k;
}

/* values of calculated variables, evaluated on demand.  Model Exchange evaluates each kink
   on the branch its indicator selects at the point asked for (an importer that handles
   events stops at the indicator's root; one that only evaluates the right-hand side, such
   as a linearization, gets the equations as written); Co-Simulation keeps the branches
   its solver switched at the located roots, until an input is set at the communication
   point: then the branches are those the next doStep starts from (it updates them from the
   indicators at its start), so an output read after the inputs (a direct feedthrough such as
   the effective thrust) is computed from the same inputs and state as the step. */
static void refresh(Instance *inst) {
    if (inst->state == ST_INITIALIZATION) model_start_states(&inst->m);
    if (inst->type == INTERFACE_ME || inst->state == ST_INITIALIZATION || inst->inputs_set) {
        model_update_modes(&inst->m);
        inst->inputs_set = 0;
    }
    model_update(&inst->m);
}

/* 0 if every calculated value is finite, else logs the first that is not */
static int check_finite(Instance *inst, const char *function) {
    unsigned vr;
    for (vr = VR_X0; vr < NVR; vr++) {
        if (!isfinite(inst->m.r[vr])) {
            log_error(inst, "%s: %s is not finite (%g) at t = %.17g: check the parameters",
                      function, model_variable_name(vr), inst->m.r[vr], inst->m.r[VR_TIME]);
            return -1;
        }
    }
    return 0;
}

static Status instance_get_real(Instance *inst, const char *function, const unsigned *vr,
                                size_t n, double *value) {
    size_t i;
    int calculated = 0;
    if (n > 0 && (!vr || !value)) {
        log_error(inst, "%s: NULL value reference or value array", function);
        return STATUS_ERROR;
    }
    for (i = 0; i < n; i++) {
        VariableKind k = declared_kind(inst, vr[i]);
        if (k == KIND_NONE) {
            log_error(inst, "%s: unknown value reference %u", function, vr[i]);
            return STATUS_ERROR;
        }
        if (k >= KIND_STATE) calculated = 1;
    }
    if (calculated && inst->state == ST_INSTANTIATED) {
        log_error(inst, "%s: calculated variables cannot be read before initialization mode",
                  function);
        return STATUS_ERROR;
    }
    if (calculated) refresh(inst);
    for (i = 0; i < n; i++) value[i] = inst->m.r[vr[i]];
    for (i = 0; i < n; i++) {
        if (!isfinite(value[i])) {
            log_error(inst, "%s: %s is not finite (%g) at t = %.17g: check the parameters",
                      function, model_variable_name(vr[i]), value[i], inst->m.r[VR_TIME]);
            return STATUS_ERROR;
        }
    }
    return STATUS_OK;
}

static Status instance_set_real(Instance *inst, const char *function, const unsigned *vr,
                                size_t n, const double *value) {
    size_t i;
    char why[256];
    if (n > 0 && (!vr || !value)) {
        log_error(inst, "%s: NULL value reference or value array", function);
        return STATUS_ERROR;
    }
    for (i = 0; i < n; i++) {
        VariableKind k = declared_kind(inst, vr[i]);
        switch (k) {
        case KIND_PARAMETER:
            if (!(inst->state & (ST_INSTANTIATED | ST_INITIALIZATION))) {
                log_error(inst, "%s: parameter %s (fixed) can only be set before the end of "
                          "initialization", function, model_variable_name(vr[i]));
                return STATUS_ERROR;
            }
            break;
        case KIND_INPUT:
            if (!(inst->state & (ST_INSTANTIATED | ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
                                 | ST_STEP))) {
                log_error(inst, "%s: input %s cannot be set in state %s", function,
                          model_variable_name(vr[i]), state_name(inst->state));
                return STATUS_ERROR;
            }
            break;
        case KIND_NONE:
            log_error(inst, "%s: unknown value reference %u", function, vr[i]);
            return STATUS_ERROR;
        default:
            log_error(inst, "%s: variable %s (value reference %u) is not settable", function,
                      model_variable_name(vr[i]), vr[i]);
            return STATUS_ERROR;
        }
        if (!isfinite(value[i])) {
            log_error(inst, "%s: non-finite value for %s", function, model_variable_name(vr[i]));
            return STATUS_ERROR;
        }
        if (model_check_value(vr[i], value[i], why, sizeof(why))) {
            log_error(inst, "%s: %s", function, why);
            return STATUS_ERROR;
        }
    }
    for (i = 0; i < n; i++) {
        inst->m.r[vr[i]] = value[i];
        if (inst->type == INTERFACE_CS && inst->state == ST_STEP
            && declared_kind(inst, vr[i]) == KIND_INPUT) {
            inst->inputs_set = 1;
        }
    }
    if (n > 0) {
        inst->m.dirty = 1;
        if (inst->state & (ST_INSTANTIATED | ST_INITIALIZATION)) model_start_states(&inst->m);
    }
    return STATUS_OK;
}

static Status instance_enter_initialization(Instance *inst, const char *function,
                                            int tolerance_defined, double tolerance,
                                            double start_time, int stop_time_defined,
                                            double stop_time) {
    if (tolerance_defined) {
        if (!(tolerance > 0.0) || !isfinite(tolerance)) {
            log_error(inst, "%s: invalid tolerance %g", function, tolerance);
            return STATUS_ERROR;
        }
        inst->tolerance = tolerance;
    }
    if (!isfinite(start_time) || (stop_time_defined && !(stop_time >= start_time))) {
        log_error(inst, "%s: invalid experiment: start time %g, stop time %g", function,
                  start_time, stop_time);
        return STATUS_ERROR;
    }
    inst->start_time = start_time;
    inst->stop_time_defined = stop_time_defined;
    inst->stop_time = stop_time;
    inst->m.r[VR_TIME] = start_time;
    inst->state = ST_INITIALIZATION;
    model_start_states(&inst->m);
    return STATUS_OK;
}

static Status instance_exit_initialization(Instance *inst, const char *function) {
    refresh(inst);
    if (check_finite(inst, function)) return STATUS_ERROR;  /* stays in initialization mode */
    inst->solver.h = 0.0;
    inst->state = inst->type == INTERFACE_CS ? ST_STEP : ST_EVENT;
    return STATUS_OK;
}

static Status instance_do_step(Instance *inst, const char *function, double current, double step) {
    char message[256];
    const double t = inst->m.r[VR_TIME];
    const double t1 = current + step;
    if (!(step >= 0.0) || !isfinite(step)) {
        log_error(inst, "%s: invalid communication step size %g", function, step);
        return STATUS_ERROR;
    }
    if (!isfinite(current) || fabs(current - t) > 1e-9 * fmax(1.0, fabs(t))) {
        log_error(inst, "%s: current communication point %.17g differs from the time of "
                  "the FMU %.17g", function, current, t);
        return STATUS_ERROR;
    }
    if (inst->stop_time_defined && t1 > inst->stop_time * (1.0 + 1e-12) + 1e-12) {
        log_error(inst, "%s: step to %.17g goes beyond the stop time %.17g", function, t1,
                  inst->stop_time);
        return STATUS_ERROR;
    }
    /* the inputs may have jumped at the communication point: branches from the indicators */
    model_update_modes(&inst->m);
    inst->inputs_set = 0;
    if (solver_integrate(&inst->m, &inst->solver, current, t1, inst->tolerance, message,
                         sizeof(message))) {
        log_error(inst, "%s from t = %.17g to %.17g failed: %s", function, current, t1, message);
        inst->state = ST_ERROR;
        return STATUS_ERROR;
    }
    inst->m.r[VR_TIME] = t1;  /* exactly the end of the communication step */
    inst->m.dirty = 1;
    return STATUS_OK;
}

static Status instance_set_time(Instance *inst, const char *function, double time) {
    if (!isfinite(time)) {
        log_error(inst, "%s: non-finite time", function);
        return STATUS_ERROR;
    }
    inst->m.r[VR_TIME] = time;
    inst->m.dirty = 1;
    return STATUS_OK;
}

static int check_array(Instance *inst, const char *function, const void *a, size_t n,
                       size_t expected, const char *what) {
    if (n != expected) {
        log_error(inst, "%s: expected %u %s, got %u", function, (unsigned)expected, what,
                  (unsigned)n);
        return -1;
    }
    if (n > 0 && !a) {
        log_error(inst, "%s: the array of %s is NULL", function, what);
        return -1;
    }
    return 0;
}

static Status instance_set_states(Instance *inst, const char *function, const double *x, size_t n) {
    size_t i;
    if (check_array(inst, function, x, n, NX, "states")) return STATUS_ERROR;
    for (i = 0; i < n; i++) {
        if (!isfinite(x[i])) {
            log_error(inst, "%s: non-finite value for %s", function,
                      model_variable_name((unsigned)(VR_X0 + i)));
            return STATUS_ERROR;
        }
    }
    for (i = 0; i < n; i++) inst->m.r[VR_X0 + i] = x[i];
    inst->m.dirty = 1;
    return STATUS_OK;
}

static Status instance_get_states(Instance *inst, const char *function, double *x, size_t n) {
    size_t i;
    if (check_array(inst, function, x, n, NX, "states")) return STATUS_ERROR;
    if (inst->state == ST_INITIALIZATION) model_start_states(&inst->m);
    for (i = 0; i < n; i++) x[i] = inst->m.r[VR_X0 + i];
    return STATUS_OK;
}

static Status instance_get_derivatives(Instance *inst, const char *function, double *dx, size_t n) {
    size_t i;
    if (check_array(inst, function, dx, n, NX, "derivatives")) return STATUS_ERROR;
    refresh(inst);
    for (i = 0; i < n; i++) {
        dx[i] = inst->m.r[VR_DX0 + i];
        if (!isfinite(dx[i])) {
            log_error(inst, "%s: der(%s) is not finite at t = %.17g", function,
                      model_variable_name((unsigned)(VR_X0 + i)), inst->m.r[VR_TIME]);
            return STATUS_ERROR;
        }
    }
    return STATUS_OK;
}

static Status instance_get_indicators(Instance *inst, const char *function, double *z, size_t n) {
    size_t i;
    if (check_array(inst, function, z, n, NZ, "event indicators")) return STATUS_ERROR;
    refresh(inst);
#if NZ > 0
    for (i = 0; i < n; i++) z[i] = inst->m.r[VR_Z0 + i];
#else
    (void)i;
#endif
    return STATUS_OK;
}

static Status instance_get_nominals(Instance *inst, const char *function, double *nominals,
                                    size_t n) {
    size_t i;
    if (check_array(inst, function, nominals, n, NX, "states")) return STATUS_ERROR;
    for (i = 0; i < n; i++) nominals[i] = 1.0;
    return STATUS_OK;
}

static Status instance_directional(Instance *inst, const char *function, const unsigned *unknowns,
                                   size_t n_unknowns, const unsigned *knowns, size_t n_knowns,
                                   const double *seed, double *sensitivity) {
    size_t bad, i;
    if ((n_unknowns > 0 && (!unknowns || !sensitivity)) || (n_knowns > 0 && (!knowns || !seed))) {
        log_error(inst, "%s: NULL argument", function);
        return STATUS_ERROR;
    }
    for (i = 0; i < n_knowns; i++) {
        if (declared_kind(inst, knowns[i]) == KIND_NONE) {
            log_error(inst, "%s: unknown value reference %u", function, knowns[i]);
            return STATUS_ERROR;
        }
    }
    for (i = 0; i < n_unknowns; i++) {
        if (declared_kind(inst, unknowns[i]) == KIND_NONE) {
            log_error(inst, "%s: unknown value reference %u", function, unknowns[i]);
            return STATUS_ERROR;
        }
    }
    refresh(inst);
    bad = model_directional_derivative(&inst->m, unknowns, n_unknowns, knowns, n_knowns, seed,
                                       sensitivity);
    if (bad) {
        unsigned vr = bad <= n_knowns ? knowns[bad - 1] : unknowns[bad - n_knowns - 1];
        log_error(inst, "%s: value reference %u (%s) cannot be a %s", function, vr,
                  model_variable_name(vr), bad <= n_knowns ? "known" : "unknown");
        return STATUS_ERROR;
    }
    return STATUS_OK;
}

static Status instance_update_discrete(Instance *inst, int *changed) {
    double before[PYCO_DIM(NZ)];
    memcpy(before, inst->m.mode, sizeof(before));
    model_update_modes(&inst->m);
    model_update(&inst->m);
    *changed = memcmp(before, inst->m.mode, sizeof(before)) != 0;
    return STATUS_OK;
}

/* ---------------------------------------------------------------- FMU states */
static void snapshot_fill(Snapshot *s, const Instance *inst) {
    memset(s, 0, sizeof(*s));
    s->magic = SNAPSHOT_MAGIC;
    s->size = (unsigned)sizeof(Snapshot);
    strncpy(s->token, INSTANTIATION_TOKEN, TOKEN_SIZE - 1);
    s->type = (int)inst->type;
    s->state = inst->state;
    s->m = inst->m;
    s->solver = inst->solver;
    s->tolerance = inst->tolerance;
    s->start_time = inst->start_time;
    s->stop_time_defined = inst->stop_time_defined;
    s->stop_time = inst->stop_time;
    s->inputs_set = inst->inputs_set;
}

static const char *interface_name(int type) {
    return type == INTERFACE_CS ? "Co-Simulation" : type == INTERFACE_ME ? "Model Exchange" : "?";
}

/* 0 if s (of size bytes, 0 = unknown) is a state this instance can restore, else logs why */
static int snapshot_check(Instance *inst, const char *function, const Snapshot *s, size_t size) {
    if (!s) {
        log_error(inst, "%s: the FMU state is NULL", function);
        return -1;
    }
    if (size && size < offsetof(Snapshot, state)) {
        log_error(inst, "%s: %u bytes are not an FMU state of this FMU (%u expected)", function,
                  (unsigned)size, (unsigned)sizeof(Snapshot));
        return -1;
    }
    if (s->magic != SNAPSHOT_MAGIC || !memchr(s->token, '\0', TOKEN_SIZE)) {
        log_error(inst, "%s: not an FMU state of this FMU", function);
        return -1;
    }
    if (strcmp(s->token, INSTANTIATION_TOKEN)) {
        log_error(inst, "%s: the FMU state belongs to another model (instantiation token %s, "
                  "this model's is %s)", function, s->token, INSTANTIATION_TOKEN);
        return -1;
    }
    if (s->type != (int)inst->type) {
        log_error(inst, "%s: the FMU state was saved by a %s instance and cannot be restored in "
                  "a %s instance", function, interface_name(s->type), interface_name(inst->type));
        return -1;
    }
    if (s->size != sizeof(Snapshot) || (size && size != sizeof(Snapshot))) {
        log_error(inst, "%s: the FMU state has %u bytes, %u expected", function,
                  (unsigned)(size ? size : s->size), (unsigned)sizeof(Snapshot));
        return -1;
    }
    return 0;
}

static Status snapshot_get(Instance *inst, const char *function, void **state) {
    Snapshot *s;
    if (!state) {
        log_error(inst, "%s: the pointer to the FMU state is NULL", function);
        return STATUS_ERROR;
    }
    if (*state) {  /* reuse a state of this instance */
        if (snapshot_check(inst, function, (const Snapshot *)*state, 0)) return STATUS_ERROR;
        snapshot_fill((Snapshot *)*state, inst);
        return STATUS_OK;
    }
    s = (Snapshot *)inst->memory.allocate(1, sizeof(Snapshot));
    if (!s) {
        log_error(inst, "%s: out of memory", function);
        return STATUS_ERROR;
    }
    snapshot_fill(s, inst);
    *state = s;
    return STATUS_OK;
}

static Status snapshot_set(Instance *inst, const char *function, const void *state) {
    const Snapshot *s = (const Snapshot *)state;
    if (snapshot_check(inst, function, s, 0)) return STATUS_ERROR;
    inst->state = s->state;
    inst->m = s->m;
    inst->solver = s->solver;
    inst->tolerance = s->tolerance;
    inst->start_time = s->start_time;
    inst->stop_time_defined = s->stop_time_defined;
    inst->stop_time = s->stop_time;
    inst->inputs_set = s->inputs_set;
    return STATUS_OK;
}

static Status snapshot_free(Instance *inst, const char *function, void **state) {
    if (!state) {
        log_error(inst, "%s: the pointer to the FMU state is NULL", function);
        return STATUS_ERROR;
    }
    if (!*state) return STATUS_OK;  /* nothing to free */
    if (snapshot_check(inst, function, (const Snapshot *)*state, 0)) return STATUS_ERROR;
    inst->memory.release(*state);
    *state = NULL;
    return STATUS_OK;
}

static Status snapshot_size(Instance *inst, const char *function, const void *state, size_t *size) {
    if (!size) {
        log_error(inst, "%s: size must not be NULL", function);
        return STATUS_ERROR;
    }
    if (snapshot_check(inst, function, (const Snapshot *)state, 0)) return STATUS_ERROR;
    *size = sizeof(Snapshot);
    return STATUS_OK;
}

static Status snapshot_serialize(Instance *inst, const char *function, const void *state,
                                 unsigned char *buffer, size_t size) {
    if (snapshot_check(inst, function, (const Snapshot *)state, 0)) return STATUS_ERROR;
    if (!buffer || size < sizeof(Snapshot)) {
        log_error(inst, "%s: the buffer is NULL or smaller than %u bytes", function,
                  (unsigned)sizeof(Snapshot));
        return STATUS_ERROR;
    }
    memcpy(buffer, state, sizeof(Snapshot));
    return STATUS_OK;
}

static Status snapshot_deserialize(Instance *inst, const char *function,
                                   const unsigned char *buffer, size_t size, void **state) {
    Snapshot header, *s;
    if (!buffer || !state) {
        log_error(inst, "%s: the serialized state or the pointer to the FMU state is NULL",
                  function);
        return STATUS_ERROR;
    }
    /* copy first: the buffer need not be aligned, and may be shorter than a Snapshot */
    memset(&header, 0, sizeof(header));
    memcpy(&header, buffer, size < sizeof(header) ? size : sizeof(header));
    if (size < offsetof(Snapshot, state)) {
        log_error(inst, "%s: %u bytes are not an FMU state of this FMU (%u expected)", function,
                  (unsigned)size, (unsigned)sizeof(Snapshot));
        return STATUS_ERROR;
    }
    if (snapshot_check(inst, function, &header, size)) return STATUS_ERROR;
    s = (Snapshot *)inst->memory.allocate(1, sizeof(Snapshot));
    if (!s) {
        log_error(inst, "%s: out of memory", function);
        return STATUS_ERROR;
    }
    memcpy(s, &header, sizeof(Snapshot));
    *state = s;
    return STATUS_OK;
}
