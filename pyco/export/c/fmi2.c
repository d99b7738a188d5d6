/* pyco FMI glue: the FMI 2.0 API (Model Exchange and Co-Simulation).
 *
 * The only translation unit of the glue of an FMI 2 FMU: it includes the
 * model, the solver and the instance, whose functions are all static.  With
 * FMI2_FUNCTION_PREFIX defined (source FMUs compiled into one program), the
 * standard header prefixes the FMI functions and exports none.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "fmi2Functions.h"
#include "fmi2_log.h"
#include "model.c"
#include "solver.c"
#include "instance.c"

typedef struct {
    Instance base;               /* first member: an Fmi2Instance* is an Instance* */
    fmi2CallbackFunctions callbacks;
} Fmi2Instance;

static void log_fmi2(Instance *inst, Status status, const char *category, const char *message) {
    fmi2_log_message(&((Fmi2Instance *)inst)->callbacks, inst->name, (fmi2Status)status, category,
                message);
}

/* an error before the instance exists */
static void log_instantiate_error(const fmi2CallbackFunctions *cb, fmi2String name,
                                  const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void log_instantiate_error(const fmi2CallbackFunctions *cb, fmi2String name,
                                  const char *fmt, ...) {
    char message[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof(message), fmt, ap);
    va_end(ap);
    fmi2_log_message(cb, name ? name : "?", fmi2Error, "logStatusError", message);
}

#define INSTANCE(c) ((Instance *)(c))
#define CHECK(c, function, states) \
    do { if (!(c)) return fmi2Error; \
         if (!instance_allowed(INSTANCE(c), function, (states))) return fmi2Error; } while (0)
#define NOT_NULL(c, function, p) \
    do { if (!(p)) { log_error(INSTANCE(c), "%s: %s must not be NULL", function, #p); \
                     return fmi2Error; } } while (0)
#define ME_ONLY(c, function) \
    do { if (INSTANCE(c)->type != INTERFACE_ME) { \
        log_error(INSTANCE(c), "%s is a Model Exchange function", function); return fmi2Error; } \
    } while (0)
#define CS_ONLY(c, function) \
    do { if (INSTANCE(c)->type != INTERFACE_CS) { \
        log_error(INSTANCE(c), "%s is a Co-Simulation function", function); return fmi2Error; } \
    } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK(c, "fmi2SetDebugLogging", ST_ANY);
    return (fmi2Status)instance_set_logging(INSTANCE(c), "fmi2SetDebugLogging", loggingOn,
                                            nCategories, categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Fmi2Instance *c;
    Memory memory;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions) return NULL;  /* no logger to tell */
    if (!functions->logger) return NULL;
    if (!instanceName || !instanceName[0]) {
        log_instantiate_error(functions, instanceName,
                              "fmi2Instantiate: the instance name must not be NULL or empty");
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        log_instantiate_error(functions, instanceName, "fmi2Instantiate: unknown fmuType %d "
                              "(fmi2ModelExchange = 0, fmi2CoSimulation = 1)", (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN)) {
        log_instantiate_error(functions, instanceName, "fmi2Instantiate: GUID %.80s does not "
                              "match the binary's %s", fmuGUID ? fmuGUID : "(NULL)",
                              INSTANTIATION_TOKEN);
        return NULL;
    }
    if (!functions->allocateMemory || !functions->freeMemory) {
        log_instantiate_error(functions, instanceName, "fmi2Instantiate: allocateMemory and "
                              "freeMemory must be given (canNotUseMemoryManagementFunctions="
                              "false)");
        return NULL;
    }
    c = (Fmi2Instance *)functions->allocateMemory(1, sizeof(Fmi2Instance));
    if (!c) {
        log_instantiate_error(functions, instanceName, "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(c, 0, sizeof(*c));
    c->callbacks = *functions;
    memory.allocate = functions->allocateMemory;
    memory.release = functions->freeMemory;
    if (instance_init(&c->base, instanceName,
                      fmuType == fmi2CoSimulation ? INTERFACE_CS : INTERFACE_ME, log_fmi2,
                      loggingOn, memory, 0)) {
        log_instantiate_error(functions, instanceName, "fmi2Instantiate: out of memory");
        functions->freeMemory(c);
        return NULL;
    }
    log_call(&c->base, "fmi2Instantiate(%s, %s)", instanceName,
             fmuType == fmi2CoSimulation ? "CoSimulation" : "ModelExchange");
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    fmi2CallbackFreeMemory release;
    if (!c) return;
    log_call(INSTANCE(c), "fmi2FreeInstance");
    release = ((Fmi2Instance *)c)->callbacks.freeMemory;
    instance_free(INSTANCE(c));
    release(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = INSTANCE(c);
    CHECK(c, "fmi2SetupExperiment", ST_INSTANTIATED);
    if (toleranceDefined && (!(tolerance > 0.0) || !isfinite(tolerance))) {
        log_error(inst, "fmi2SetupExperiment: invalid tolerance %g", tolerance);
        return fmi2Error;
    }
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        log_error(inst, "fmi2SetupExperiment: invalid experiment: start time %g, stop time %g",
                  startTime, stopTime);
        return fmi2Error;
    }
    if (toleranceDefined) inst->tolerance = tolerance;
    inst->start_time = startTime;
    inst->stop_time_defined = stopTimeDefined;
    inst->stop_time = stopTime;
    inst->m.r[VR_TIME] = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = INSTANCE(c);
    CHECK(c, "fmi2EnterInitializationMode", ST_INSTANTIATED);
    return (fmi2Status)instance_enter_initialization(inst, "fmi2EnterInitializationMode", 0, 0.0,
                                                     inst->start_time, inst->stop_time_defined,
                                                     inst->stop_time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK(c, "fmi2ExitInitializationMode", ST_INITIALIZATION);
    return (fmi2Status)instance_exit_initialization(INSTANCE(c), "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK(c, "fmi2Terminate", ST_EVENT | ST_CONTINUOUS | ST_STEP | ST_ERROR);
    INSTANCE(c)->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK(c, "fmi2Reset", ST_ANY);
    instance_reset(INSTANCE(c));
    return fmi2OK;
}

/* ---------------------------------------------------------------- values */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    CHECK(c, "fmi2GetReal", ST_INITIALIZATION | ST_INITIALIZED);
    return (fmi2Status)instance_get_real(INSTANCE(c), "fmi2GetReal", vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    CHECK(c, "fmi2SetReal", ST_INSTANTIATED | ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_STEP);
    return (fmi2Status)instance_set_real(INSTANCE(c), "fmi2SetReal", vr, nvr, value);
}

static fmi2Status no_variables(fmi2Component c, const char *function, const void *vr,
                               size_t nvr) {
    CHECK(c, function, ST_ANY);
    if (nvr > 0) {
        if (!vr) log_error(INSTANCE(c), "%s: NULL value reference array", function);
        else log_error(INSTANCE(c), "%s: unknown value reference %u (the model has no variables "
                       "of this type)", function, *(const fmi2ValueReference *)vr);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)value;
    return no_variables(c, "fmi2GetInteger", vr, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)value;
    return no_variables(c, "fmi2GetBoolean", vr, nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)value;
    return no_variables(c, "fmi2GetString", vr, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)value;
    return no_variables(c, "fmi2SetInteger", vr, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)value;
    return no_variables(c, "fmi2SetBoolean", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    return no_variables(c, "fmi2SetString", vr, nvr);
}

/* ---------------------------------------------------------------- FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK(c, "fmi2GetFMUstate", ST_ANY);
    return (fmi2Status)snapshot_get(INSTANCE(c), "fmi2GetFMUstate", FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK(c, "fmi2SetFMUstate", ST_ANY);
    return (fmi2Status)snapshot_set(INSTANCE(c), "fmi2SetFMUstate", FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK(c, "fmi2FreeFMUstate", ST_ANY);
    return (fmi2Status)snapshot_free(INSTANCE(c), "fmi2FreeFMUstate", FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CHECK(c, "fmi2SerializedFMUstateSize", ST_ANY);
    return (fmi2Status)snapshot_size(INSTANCE(c), "fmi2SerializedFMUstateSize", FMUstate, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    CHECK(c, "fmi2SerializeFMUstate", ST_ANY);
    return (fmi2Status)snapshot_serialize(INSTANCE(c), "fmi2SerializeFMUstate", FMUstate,
                                          (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK(c, "fmi2DeSerializeFMUstate", ST_ANY);
    return (fmi2Status)snapshot_deserialize(INSTANCE(c), "fmi2DeSerializeFMUstate",
                                            (const unsigned char *)serializedState, size,
                                            FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    CHECK(c, "fmi2GetDirectionalDerivative", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_STEP | ST_TERMINATED);
    return (fmi2Status)instance_directional(INSTANCE(c), "fmi2GetDirectionalDerivative",
                                            vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown,
                                            dvUnknown);
}

/* ---------------------------------------------------------------- Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK(c, "fmi2EnterEventMode", ST_EVENT | ST_CONTINUOUS);
    ME_ONLY(c, "fmi2EnterEventMode");
    INSTANCE(c)->state = ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    int changed;
    CHECK(c, "fmi2NewDiscreteStates", ST_EVENT);
    ME_ONLY(c, "fmi2NewDiscreteStates");
    NOT_NULL(c, "fmi2NewDiscreteStates", eventInfo);
    instance_update_discrete(INSTANCE(c), &changed);
    log_call(INSTANCE(c), "fmi2NewDiscreteStates: %s", changed ? "a branch switched" : "no change");
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK(c, "fmi2EnterContinuousTimeMode", ST_EVENT);
    ME_ONLY(c, "fmi2EnterContinuousTimeMode");
    /* the branches hold from here on as event mode last evaluated them (inputs set since) */
    model_update_modes(&INSTANCE(c)->m);
    INSTANCE(c)->state = ST_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c, "fmi2CompletedIntegratorStep", ST_CONTINUOUS);
    ME_ONLY(c, "fmi2CompletedIntegratorStep");
    NOT_NULL(c, "fmi2CompletedIntegratorStep", enterEventMode);
    NOT_NULL(c, "fmi2CompletedIntegratorStep", terminateSimulation);
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK(c, "fmi2SetTime", ST_EVENT | ST_CONTINUOUS);
    ME_ONLY(c, "fmi2SetTime");
    return (fmi2Status)instance_set_time(INSTANCE(c), "fmi2SetTime", time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CHECK(c, "fmi2SetContinuousStates", ST_EVENT | ST_CONTINUOUS);
    ME_ONLY(c, "fmi2SetContinuousStates");
    return (fmi2Status)instance_set_states(INSTANCE(c), "fmi2SetContinuousStates", x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    CHECK(c, "fmi2GetDerivatives", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS | ST_TERMINATED
          | ST_ERROR);
    ME_ONLY(c, "fmi2GetDerivatives");
    return (fmi2Status)instance_get_derivatives(INSTANCE(c), "fmi2GetDerivatives", derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    CHECK(c, "fmi2GetEventIndicators", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_TERMINATED | ST_ERROR);
    ME_ONLY(c, "fmi2GetEventIndicators");
    return (fmi2Status)instance_get_indicators(INSTANCE(c), "fmi2GetEventIndicators",
                                               eventIndicators, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CHECK(c, "fmi2GetContinuousStates", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_TERMINATED | ST_ERROR);
    ME_ONLY(c, "fmi2GetContinuousStates");
    return (fmi2Status)instance_get_states(INSTANCE(c), "fmi2GetContinuousStates", x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    CHECK(c, "fmi2GetNominalsOfContinuousStates", ST_ANY);
    ME_ONLY(c, "fmi2GetNominalsOfContinuousStates");
    return (fmi2Status)instance_get_nominals(INSTANCE(c), "fmi2GetNominalsOfContinuousStates",
                                             x_nominal, nx);
}

/* ---------------------------------------------------------------- Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    CHECK(c, "fmi2SetRealInputDerivatives", ST_ANY);
    log_error(INSTANCE(c), "fmi2SetRealInputDerivatives: inputs are held constant over a step "
              "(canInterpolateInputs=false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    CHECK(c, "fmi2GetRealOutputDerivatives", ST_ANY);
    log_error(INSTANCE(c), "fmi2GetRealOutputDerivatives: not provided "
              "(maxOutputDerivativeOrder=0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(c, "fmi2DoStep", ST_STEP);
    CS_ONLY(c, "fmi2DoStep");
    return (fmi2Status)instance_do_step(INSTANCE(c), "fmi2DoStep", currentCommunicationPoint,
                                        communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK(c, "fmi2CancelStep", ST_STEP);
    log_error(INSTANCE(c), "fmi2CancelStep: doStep is synchronous, there is nothing to cancel");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    CHECK(c, "fmi2GetStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    CS_ONLY(c, "fmi2GetStatus");
    NOT_NULL(c, "fmi2GetStatus", value);
    if (s == fmi2DoStepStatus) {
        *value = INSTANCE(c)->state == ST_ERROR ? fmi2Error : fmi2OK;
        return fmi2OK;
    }
    log_error(INSTANCE(c), "fmi2GetStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK(c, "fmi2GetRealStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    CS_ONLY(c, "fmi2GetRealStatus");
    NOT_NULL(c, "fmi2GetRealStatus", value);
    if (s == fmi2LastSuccessfulTime) {
        *value = INSTANCE(c)->m.r[VR_TIME];
        return fmi2OK;
    }
    log_error(INSTANCE(c), "fmi2GetRealStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    CHECK(c, "fmi2GetIntegerStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    CS_ONLY(c, "fmi2GetIntegerStatus");
    NOT_NULL(c, "fmi2GetIntegerStatus", value);
    log_error(INSTANCE(c), "fmi2GetIntegerStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK(c, "fmi2GetBooleanStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    CS_ONLY(c, "fmi2GetBooleanStatus");
    NOT_NULL(c, "fmi2GetBooleanStatus", value);
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    log_error(INSTANCE(c), "fmi2GetBooleanStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    CHECK(c, "fmi2GetStringStatus", ST_STEP | ST_TERMINATED | ST_ERROR);
    CS_ONLY(c, "fmi2GetStringStatus");
    NOT_NULL(c, "fmi2GetStringStatus", value);
    log_error(INSTANCE(c), "fmi2GetStringStatus: status kind %d is not provided", (int)s);
    return fmi2Discard;
}
