/* pyco FMI glue: instance, state machine, logging and value access. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "instance.h"

static char *copy_string(const char *s) {
    size_t n = strlen(s) + 1;
    char *c = (char *)malloc(n);
    if (c) memcpy(c, s, n);
    return c;
}

void logf_status(Instance *inst, Status status, const char *category, const char *fmt, ...) {
    char message[1024];
    va_list ap;
    if (!inst || !inst->log) return;
    if (status == STATUS_OK && !inst->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(message, sizeof(message), fmt, ap);
    va_end(ap);
    inst->log(inst, status, category, message);
}

int instance_init(Instance *inst, const char *name, InterfaceType type, LogFunction log,
                  int logging_on) {
    memset(inst, 0, sizeof(*inst));
    inst->name = copy_string(name ? name : MODEL_IDENTIFIER_STRING);
    if (!inst->name) return -1;
    inst->type = type;
    inst->log = log;
    inst->logging_on = logging_on;
    inst->log_categories = LOG_ALL;
    instance_reset(inst);
    return 0;
}

void instance_free(Instance *inst) {
    free(inst->name);
    inst->name = NULL;
}

void instance_reset(Instance *inst) {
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

int instance_allowed(Instance *inst, const char *function, unsigned allowed_states) {
    if (!inst) return 0;
    if (inst->state & allowed_states) {
        log_call(inst, "%s", function);
        return 1;
    }
    log_error(inst, "%s must not be called in state %s", function, state_name(inst->state));
    return 0;
}

Status instance_set_logging(Instance *inst, int logging_on, size_t n, const char *const *categories) {
    size_t i;
    inst->logging_on = logging_on;
    if (n == 0) {
        inst->log_categories = LOG_ALL;
        return STATUS_OK;
    }
    inst->log_categories = 0;
    for (i = 0; i < n; i++) {
        if (!categories[i]) continue;
        if (!strcmp(categories[i], "logStatusError")) inst->log_categories |= LOG_ERROR;
        else if (!strcmp(categories[i], "logStatusWarning")) inst->log_categories |= LOG_WARNING;
        else if (!strcmp(categories[i], "logCalls")) inst->log_categories |= LOG_CALLS;
        else if (!strcmp(categories[i], "logAll")) inst->log_categories |= LOG_ALL;
        else {
            log_error(inst, "unknown log category \"%s\"", categories[i]);
            return STATUS_ERROR;
        }
    }
    return STATUS_OK;
}

/* values of calculated variables, evaluated on demand */
static void refresh(Instance *inst) {
    if (inst->state == ST_INITIALIZATION) {
        model_start_states(&inst->m);
    }
    model_update(&inst->m);
}

Status instance_get_real(Instance *inst, const char *function, const unsigned *vr, size_t n,
                         double *value) {
    size_t i;
    int calculated = 0;
    if (n > 0 && (!vr || !value)) {
        log_error(inst, "%s: NULL value reference or value array", function);
        return STATUS_ERROR;
    }
    for (i = 0; i < n; i++) {
        VariableKind k = model_kind(vr[i]);
        if (k == KIND_NONE) {
            log_error(inst, "%s: unknown value reference %u", function, vr[i]);
            return STATUS_ERROR;
        }
        if (k == KIND_STATE || k == KIND_DERIVATIVE || k == KIND_OUTPUT) calculated = 1;
    }
    if (calculated && inst->state == ST_INSTANTIATED) {
        log_error(inst, "%s: calculated variables cannot be read before initialization mode",
                  function);
        return STATUS_ERROR;
    }
    if (calculated) refresh(inst);
    for (i = 0; i < n; i++) value[i] = inst->m.r[vr[i]];
    return STATUS_OK;
}

Status instance_set_real(Instance *inst, const char *function, const unsigned *vr, size_t n,
                         const double *value) {
    size_t i;
    if (n > 0 && (!vr || !value)) {
        log_error(inst, "%s: NULL value reference or value array", function);
        return STATUS_ERROR;
    }
    for (i = 0; i < n; i++) {
        VariableKind k = model_kind(vr[i]);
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
    }
    for (i = 0; i < n; i++) inst->m.r[vr[i]] = value[i];
    if (n > 0) {
        inst->m.dirty = 1;
        if (inst->state & (ST_INSTANTIATED | ST_INITIALIZATION)) model_start_states(&inst->m);
    }
    return STATUS_OK;
}

Status instance_enter_initialization(Instance *inst, int tolerance_defined, double tolerance,
                                     double start_time, int stop_time_defined, double stop_time) {
    if (tolerance_defined) {
        if (!(tolerance > 0.0) || !isfinite(tolerance)) {
            log_error(inst, "invalid tolerance %g", tolerance);
            return STATUS_ERROR;
        }
        inst->tolerance = tolerance;
    }
    if (!isfinite(start_time) || (stop_time_defined && !(stop_time >= start_time))) {
        log_error(inst, "invalid experiment: start time %g, stop time %g", start_time, stop_time);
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

Status instance_exit_initialization(Instance *inst) {
    model_start_states(&inst->m);
    model_update(&inst->m);
    inst->solver.h = 0.0;
    inst->state = inst->type == INTERFACE_CS ? ST_STEP : ST_EVENT;
    return STATUS_OK;
}

Status instance_do_step(Instance *inst, double current, double step) {
    char message[256];
    const double t = inst->m.r[VR_TIME];
    const double t1 = current + step;
    if (!(step >= 0.0) || !isfinite(step)) {
        log_error(inst, "doStep: invalid communication step size %g", step);
        return STATUS_ERROR;
    }
    if (fabs(current - t) > 1e-9 * fmax(1.0, fabs(t))) {
        log_error(inst, "doStep: current communication point %.17g differs from the time of "
                  "the FMU %.17g", current, t);
        return STATUS_ERROR;
    }
    if (inst->stop_time_defined && t1 > inst->stop_time * (1.0 + 1e-12) + 1e-12) {
        log_error(inst, "doStep: step to %.17g goes beyond the stop time %.17g", t1,
                  inst->stop_time);
        return STATUS_ERROR;
    }
    if (solver_integrate(&inst->m, &inst->solver, current, t1, inst->tolerance, message,
                         sizeof(message))) {
        log_error(inst, "doStep from t = %.17g to %.17g failed: %s", current, t1, message);
        inst->state = ST_ERROR;
        return STATUS_ERROR;
    }
    inst->m.r[VR_TIME] = t1;  /* exactly the end of the communication step */
    inst->m.dirty = 1;
    return STATUS_OK;
}

Status instance_set_time(Instance *inst, double time) {
    if (!isfinite(time)) {
        log_error(inst, "SetTime: non-finite time");
        return STATUS_ERROR;
    }
    inst->m.r[VR_TIME] = time;
    inst->m.dirty = 1;
    return STATUS_OK;
}

Status instance_set_states(Instance *inst, const double *x, size_t n) {
    size_t i;
    if (n != NX || (n > 0 && !x)) {
        log_error(inst, "SetContinuousStates: expected %u states, got %u", (unsigned)NX,
                  (unsigned)n);
        return STATUS_ERROR;
    }
    for (i = 0; i < n; i++) inst->m.r[VR_X0 + i] = x[i];
    inst->m.dirty = 1;
    return STATUS_OK;
}

Status instance_get_states(Instance *inst, double *x, size_t n) {
    size_t i;
    if (n != NX || (n > 0 && !x)) {
        log_error(inst, "GetContinuousStates: expected %u states, got %u", (unsigned)NX,
                  (unsigned)n);
        return STATUS_ERROR;
    }
    if (inst->state == ST_INITIALIZATION) model_start_states(&inst->m);
    for (i = 0; i < n; i++) x[i] = inst->m.r[VR_X0 + i];
    return STATUS_OK;
}

Status instance_get_derivatives(Instance *inst, double *dx, size_t n) {
    size_t i;
    if (n != NX || (n > 0 && !dx)) {
        log_error(inst, "GetDerivatives: expected %u derivatives, got %u", (unsigned)NX,
                  (unsigned)n);
        return STATUS_ERROR;
    }
    refresh(inst);
    for (i = 0; i < n; i++) {
        dx[i] = inst->m.r[VR_DX0 + i];
        if (!isfinite(dx[i])) {
            log_error(inst, "GetDerivatives: der(%s) is not finite at t = %.17g",
                      model_variable_name((unsigned)(VR_X0 + i)), inst->m.r[VR_TIME]);
            return STATUS_ERROR;
        }
    }
    return STATUS_OK;
}

Status instance_get_nominals(Instance *inst, double *nominals, size_t n) {
    size_t i;
    if (n != NX || (n > 0 && !nominals)) {
        log_error(inst, "GetNominalsOfContinuousStates: expected %u states, got %u",
                  (unsigned)NX, (unsigned)n);
        return STATUS_ERROR;
    }
    for (i = 0; i < n; i++) nominals[i] = 1.0;
    return STATUS_OK;
}

Status instance_directional(Instance *inst, const char *function, const unsigned *unknowns,
                            size_t n_unknowns, const unsigned *knowns, size_t n_knowns,
                            const double *seed, double *sensitivity) {
    size_t bad;
    if ((n_unknowns > 0 && (!unknowns || !sensitivity)) || (n_knowns > 0 && (!knowns || !seed))) {
        log_error(inst, "%s: NULL argument", function);
        return STATUS_ERROR;
    }
    if (inst->state == ST_INITIALIZATION) model_start_states(&inst->m);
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

Snapshot *snapshot_new(const Instance *inst) {
    Snapshot *s = (Snapshot *)calloc(1, sizeof(Snapshot));
    if (s) snapshot_update(s, inst);
    return s;
}

void snapshot_update(Snapshot *s, const Instance *inst) {
    s->magic = SNAPSHOT_MAGIC;
    s->state = inst->state;
    s->m = inst->m;
    s->solver = inst->solver;
    s->tolerance = inst->tolerance;
    s->start_time = inst->start_time;
    s->stop_time_defined = inst->stop_time_defined;
    s->stop_time = inst->stop_time;
}

Status snapshot_restore(Instance *inst, const Snapshot *s) {
    if (!s || s->magic != SNAPSHOT_MAGIC) {
        log_error(inst, "invalid FMU state");
        return STATUS_ERROR;
    }
    inst->state = s->state;
    inst->m = s->m;
    inst->solver = s->solver;
    inst->tolerance = s->tolerance;
    inst->start_time = s->start_time;
    inst->stop_time_defined = s->stop_time_defined;
    inst->stop_time = s->stop_time;
    return STATUS_OK;
}
