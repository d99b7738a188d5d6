/* pyco FMI glue: the FMI 3.0 API (Model Exchange and Co-Simulation).
 *
 * The only translation unit of the glue of an FMI 3 FMU: it includes the
 * model, the solver and the instance, whose functions are all static.  With
 * FMI3_FUNCTION_PREFIX defined (source FMUs compiled into one program), the
 * standard header prefixes the FMI functions and exports none.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "model.c"
#include "solver.c"
#include "instance.c"

typedef struct {
    Instance base;               /* first member: an Fmi3Instance* is an Instance* */
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
} Fmi3Instance;

static void log_fmi3(Instance *inst, Status status, const char *category, const char *message) {
    Fmi3Instance *i3 = (Fmi3Instance *)inst;
    if (i3->log_message) i3->log_message(i3->environment, (fmi3Status)status, category, message);
}

#define INSTANCE(c) ((Instance *)(c))
#define CHECK(c, function, states) \
    do { if (!(c)) return fmi3Error; \
         if (!instance_allowed(INSTANCE(c), function, (states))) return fmi3Error; } while (0)
#define ME_ONLY(c, function) \
    do { if (INSTANCE(c)->type != INTERFACE_ME) { \
        log_error(INSTANCE(c), "%s is a Model Exchange function", function); return fmi3Error; } \
    } while (0)
#define CS_ONLY(c, function) \
    do { if (INSTANCE(c)->type != INTERFACE_CS) { \
        log_error(INSTANCE(c), "%s is a Co-Simulation function", function); return fmi3Error; } \
    } while (0)
#define NOT_NULL(c, function, p) \
    do { if (!(p)) { log_error(INSTANCE(c), "%s: %s must not be NULL", function, #p); \
                     return fmi3Error; } } while (0)
#define UNSUPPORTED(c, function, why) \
    do { CHECK(c, function, ST_ANY); log_error(INSTANCE(c), "%s: %s", function, why); \
         return fmi3Error; } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    CHECK(instance, "fmi3SetDebugLogging", ST_ANY);
    return (fmi3Status)instance_set_logging(INSTANCE(instance), "fmi3SetDebugLogging", loggingOn,
                                            nCategories, categories);
}

static void release(void *p) { free(p); }

static void log_instantiate_error(fmi3InstanceEnvironment environment,
                                  fmi3LogMessageCallback logMessage, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void log_instantiate_error(fmi3InstanceEnvironment environment,
                                  fmi3LogMessageCallback logMessage, const char *fmt, ...) {
    char message[1024];
    va_list ap;
    if (!logMessage) return;
    va_start(ap, fmt);
    vsnprintf(message, sizeof(message), fmt, ap);
    va_end(ap);
    logMessage(environment, fmi3Error, "logStatusError", message);
}

static fmi3Instance instantiate(const char *function, InterfaceType type,
                                fmi3String instanceName, fmi3String instantiationToken,
                                fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                fmi3LogMessageCallback logMessage) {
    Fmi3Instance *c;
    Memory memory;
    if (!instanceName || !instanceName[0]) {
        log_instantiate_error(instanceEnvironment, logMessage,
                              "%s: the instance name must not be NULL or empty", function);
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, INSTANTIATION_TOKEN)) {
        log_instantiate_error(instanceEnvironment, logMessage, "%s: instantiation token %.80s "
                              "does not match the binary's %s", function,
                              instantiationToken ? instantiationToken : "(NULL)",
                              INSTANTIATION_TOKEN);
        return NULL;
    }
    c = (Fmi3Instance *)calloc(1, sizeof(Fmi3Instance));
    if (!c) {
        log_instantiate_error(instanceEnvironment, logMessage, "%s: out of memory", function);
        return NULL;
    }
    c->environment = instanceEnvironment;
    c->log_message = logMessage;
    memory.allocate = calloc;
    memory.release = release;
    if (instance_init(&c->base, instanceName, type, log_fmi3, loggingOn, memory, 1)) {
        log_instantiate_error(instanceEnvironment, logMessage, "%s: out of memory", function);
        free(c);
        return NULL;
    }
    log_call(&c->base, "fmi3Instantiate%s(%s)",
             type == INTERFACE_CS ? "CoSimulation" : "ModelExchange", c->base.name);
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return instantiate("fmi3InstantiateModelExchange", INTERFACE_ME, instanceName,
                       instantiationToken, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)intermediateUpdate;
    if (eventModeUsed) {
        log_instantiate_error(instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation: "
                              "event mode is not supported (hasEventMode=false)");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        /* no variable is declared with intermediateUpdate="true": name every one refused */
        char list[512];
        size_t i, used = 0;
        list[0] = '\0';
        if (!requiredIntermediateVariables) {
            log_instantiate_error(instanceEnvironment, logMessage,
                                  "fmi3InstantiateCoSimulation: %u required intermediate "
                                  "variables but their array is NULL",
                                  (unsigned)nRequiredIntermediateVariables);
            return NULL;
        }
        for (i = 0; i < nRequiredIntermediateVariables && used + 1 < sizeof(list); i++) {
            fmi3ValueReference vr = requiredIntermediateVariables[i];
            int k = snprintf(list + used, sizeof(list) - used, "%s%s (value reference %u)",
                             i ? ", " : "", model_kind(vr) == KIND_NONE ? "unknown"
                             : model_variable_name(vr), (unsigned)vr);
            if (k < 0) break;
            used += (size_t)k;
        }
        log_instantiate_error(instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation: "
                              "cannot provide the required intermediate variables %s: no "
                              "variable has intermediateUpdate=\"true\" (the FMU calls no "
                              "intermediate update)", list);
        return NULL;
    }
    return instantiate("fmi3InstantiateCoSimulation", INTERFACE_CS, instanceName,
                       instantiationToken, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "Scheduled Execution is not supported");
    }
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    log_call(INSTANCE(instance), "fmi3FreeInstance");
    instance_free(INSTANCE(instance));
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    CHECK(instance, "fmi3EnterInitializationMode", ST_INSTANTIATED);
    return (fmi3Status)instance_enter_initialization(INSTANCE(instance),
                                                     "fmi3EnterInitializationMode", toleranceDefined,
                                                     tolerance, startTime, stopTimeDefined,
                                                     stopTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK(instance, "fmi3ExitInitializationMode", ST_INITIALIZATION);
    return (fmi3Status)instance_exit_initialization(INSTANCE(instance),
                                                    "fmi3ExitInitializationMode");
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    CHECK(instance, "fmi3EnterEventMode", ST_EVENT | ST_CONTINUOUS);
    ME_ONLY(instance, "fmi3EnterEventMode");
    INSTANCE(instance)->state = ST_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK(instance, "fmi3Terminate", ST_EVENT | ST_CONTINUOUS | ST_STEP | ST_ERROR);
    INSTANCE(instance)->state = ST_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK(instance, "fmi3Reset", ST_ANY);
    instance_reset(INSTANCE(instance));
    return fmi3OK;
}

/* ---------------------------------------------------------------- values */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    CHECK(instance, "fmi3GetFloat64", ST_INSTANTIATED | ST_INITIALIZATION | ST_INITIALIZED);
    if (nValues != nValueReferences) {
        log_error(INSTANCE(instance), "fmi3GetFloat64: %u values for %u value references "
                  "(all variables are scalars)", (unsigned)nValues, (unsigned)nValueReferences);
        return fmi3Error;
    }
    return (fmi3Status)instance_get_real(INSTANCE(instance), "fmi3GetFloat64", valueReferences,
                                         nValueReferences, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    CHECK(instance, "fmi3SetFloat64", ST_INSTANTIATED | ST_INITIALIZATION | ST_EVENT
          | ST_CONTINUOUS | ST_STEP);
    if (nValues != nValueReferences) {
        log_error(INSTANCE(instance), "fmi3SetFloat64: %u values for %u value references "
                  "(all variables are scalars)", (unsigned)nValues, (unsigned)nValueReferences);
        return fmi3Error;
    }
    return (fmi3Status)instance_set_real(INSTANCE(instance), "fmi3SetFloat64", valueReferences,
                                         nValueReferences, values);
}

static fmi3Status no_variables(fmi3Instance instance, const char *function,
                               const fmi3ValueReference *vr, size_t nvr) {
    CHECK(instance, function, ST_ANY);
    if (nvr > 0) {
        if (!vr) log_error(INSTANCE(instance), "%s: NULL value reference array", function);
        else log_error(INSTANCE(instance), "%s: unknown value reference %u (the model has no "
                       "variables of this type)", function, (unsigned)vr[0]);
        return fmi3Error;
    }
    return fmi3OK;
}

#define NO_GETTER(Name, Type) \
    fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, Type values[], size_t nValues) { \
        (void)values; (void)nValues; \
        return no_variables(instance, "fmi3Get" #Name, valueReferences, nValueReferences); }
#define NO_SETTER(Name, Type) \
    fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, const Type values[], size_t nValues) { \
        (void)values; (void)nValues; \
        return no_variables(instance, "fmi3Set" #Name, valueReferences, nValueReferences); }

NO_GETTER(Float32, fmi3Float32)
NO_GETTER(Int8, fmi3Int8)
NO_GETTER(UInt8, fmi3UInt8)
NO_GETTER(Int16, fmi3Int16)
NO_GETTER(UInt16, fmi3UInt16)
NO_GETTER(Int32, fmi3Int32)
NO_GETTER(UInt32, fmi3UInt32)
NO_GETTER(Int64, fmi3Int64)
NO_GETTER(UInt64, fmi3UInt64)
NO_GETTER(Boolean, fmi3Boolean)
NO_GETTER(String, fmi3String)
NO_SETTER(Float32, fmi3Float32)
NO_SETTER(Int8, fmi3Int8)
NO_SETTER(UInt8, fmi3UInt8)
NO_SETTER(Int16, fmi3Int16)
NO_SETTER(UInt16, fmi3UInt16)
NO_SETTER(Int32, fmi3Int32)
NO_SETTER(UInt32, fmi3UInt32)
NO_SETTER(Int64, fmi3Int64)
NO_SETTER(UInt64, fmi3UInt64)
NO_SETTER(Boolean, fmi3Boolean)
NO_SETTER(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    return no_variables(instance, "fmi3GetBinary", valueReferences, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    return no_variables(instance, "fmi3SetBinary", valueReferences, nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)values;
    return no_variables(instance, "fmi3GetClock", valueReferences, nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)values;
    return no_variables(instance, "fmi3SetClock", valueReferences, nValueReferences);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    UNSUPPORTED(instance, "fmi3GetNumberOfVariableDependencies",
                "not provided (providesPerElementDependencies=false); see ModelStructure");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    UNSUPPORTED(instance, "fmi3GetVariableDependencies",
                "not provided (providesPerElementDependencies=false); see ModelStructure");
}

/* ---------------------------------------------------------------- FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK(instance, "fmi3GetFMUState", ST_ANY);
    return (fmi3Status)snapshot_get(INSTANCE(instance), "fmi3GetFMUState", FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK(instance, "fmi3SetFMUState", ST_ANY);
    return (fmi3Status)snapshot_set(INSTANCE(instance), "fmi3SetFMUState", FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK(instance, "fmi3FreeFMUState", ST_ANY);
    return (fmi3Status)snapshot_free(INSTANCE(instance), "fmi3FreeFMUState", FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    CHECK(instance, "fmi3SerializedFMUStateSize", ST_ANY);
    return (fmi3Status)snapshot_size(INSTANCE(instance), "fmi3SerializedFMUStateSize", FMUState,
                                     size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    CHECK(instance, "fmi3SerializeFMUState", ST_ANY);
    return (fmi3Status)snapshot_serialize(INSTANCE(instance), "fmi3SerializeFMUState", FMUState,
                                          serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    CHECK(instance, "fmi3DeserializeFMUState", ST_ANY);
    return (fmi3Status)snapshot_deserialize(INSTANCE(instance), "fmi3DeserializeFMUState",
                                            serializedState, size, FMUState);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    CHECK(instance, "fmi3GetDirectionalDerivative", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_STEP | ST_TERMINATED);
    if (nSeed != nKnowns || nSensitivity != nUnknowns) {
        log_error(INSTANCE(instance), "fmi3GetDirectionalDerivative: seed/sensitivity sizes "
                  "must equal the numbers of knowns/unknowns (all variables are scalars)");
        return fmi3Error;
    }
    return (fmi3Status)instance_directional(INSTANCE(instance), "fmi3GetDirectionalDerivative",
                                            unknowns, nUnknowns, knowns, nKnowns, seed,
                                            sensitivity);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    UNSUPPORTED(instance, "fmi3GetAdjointDerivative",
                "not provided (providesAdjointDerivatives=false)");
}

/* ---------------------------------------------------------------- clocks, configuration */
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    UNSUPPORTED(instance, "fmi3EnterConfigurationMode", "the model has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    UNSUPPORTED(instance, "fmi3ExitConfigurationMode", "the model has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    UNSUPPORTED(instance, "fmi3GetIntervalDecimal", "the model has no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    (void)qualifiers;
    UNSUPPORTED(instance, "fmi3GetIntervalFraction", "the model has no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    UNSUPPORTED(instance, "fmi3GetShiftDecimal", "the model has no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    UNSUPPORTED(instance, "fmi3GetShiftFraction", "the model has no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals;
    UNSUPPORTED(instance, "fmi3SetIntervalDecimal", "the model has no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    UNSUPPORTED(instance, "fmi3SetIntervalFraction", "the model has no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    UNSUPPORTED(instance, "fmi3SetShiftDecimal", "the model has no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    UNSUPPORTED(instance, "fmi3SetShiftFraction", "the model has no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    CHECK(instance, "fmi3EvaluateDiscreteStates", ST_EVENT | ST_CONTINUOUS | ST_STEP);
    return fmi3OK;  /* no discrete states */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    int changed;
    CHECK(instance, "fmi3UpdateDiscreteStates", ST_EVENT);
    NOT_NULL(instance, "fmi3UpdateDiscreteStates", discreteStatesNeedUpdate);
    NOT_NULL(instance, "fmi3UpdateDiscreteStates", terminateSimulation);
    NOT_NULL(instance, "fmi3UpdateDiscreteStates", nominalsOfContinuousStatesChanged);
    NOT_NULL(instance, "fmi3UpdateDiscreteStates", valuesOfContinuousStatesChanged);
    NOT_NULL(instance, "fmi3UpdateDiscreteStates", nextEventTimeDefined);
    NOT_NULL(instance, "fmi3UpdateDiscreteStates", nextEventTime);
    instance_update_discrete(INSTANCE(instance), &changed);
    log_call(INSTANCE(instance), "fmi3UpdateDiscreteStates: %s",
             changed ? "a branch switched" : "no change");
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Model Exchange */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    CHECK(instance, "fmi3EnterContinuousTimeMode", ST_EVENT);
    ME_ONLY(instance, "fmi3EnterContinuousTimeMode");
    /* the branches hold from here on as event mode last evaluated them (inputs set since) */
    model_update_modes(&INSTANCE(instance)->m);
    INSTANCE(instance)->state = ST_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(instance, "fmi3CompletedIntegratorStep", ST_CONTINUOUS);
    ME_ONLY(instance, "fmi3CompletedIntegratorStep");
    NOT_NULL(instance, "fmi3CompletedIntegratorStep", enterEventMode);
    NOT_NULL(instance, "fmi3CompletedIntegratorStep", terminateSimulation);
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    CHECK(instance, "fmi3SetTime", ST_EVENT | ST_CONTINUOUS);
    ME_ONLY(instance, "fmi3SetTime");
    return (fmi3Status)instance_set_time(INSTANCE(instance), "fmi3SetTime", time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    CHECK(instance, "fmi3SetContinuousStates", ST_EVENT | ST_CONTINUOUS);
    ME_ONLY(instance, "fmi3SetContinuousStates");
    return (fmi3Status)instance_set_states(INSTANCE(instance), "fmi3SetContinuousStates",
                                           continuousStates,
                                           nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    CHECK(instance, "fmi3GetContinuousStateDerivatives", ST_INITIALIZATION | ST_EVENT
          | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR);
    ME_ONLY(instance, "fmi3GetContinuousStateDerivatives");
    return (fmi3Status)instance_get_derivatives(INSTANCE(instance),
                                                "fmi3GetContinuousStateDerivatives", derivatives,
                                                nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    CHECK(instance, "fmi3GetEventIndicators", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_TERMINATED | ST_ERROR);
    ME_ONLY(instance, "fmi3GetEventIndicators");
    return (fmi3Status)instance_get_indicators(INSTANCE(instance), "fmi3GetEventIndicators",
                                               eventIndicators, nEventIndicators);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    CHECK(instance, "fmi3GetContinuousStates", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_TERMINATED | ST_ERROR);
    ME_ONLY(instance, "fmi3GetContinuousStates");
    return (fmi3Status)instance_get_states(INSTANCE(instance), "fmi3GetContinuousStates",
                                           continuousStates,
                                           nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    CHECK(instance, "fmi3GetNominalsOfContinuousStates", ST_ANY);
    ME_ONLY(instance, "fmi3GetNominalsOfContinuousStates");
    return (fmi3Status)instance_get_nominals(INSTANCE(instance),
                                             "fmi3GetNominalsOfContinuousStates", nominals,
                                             nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    CHECK(instance, "fmi3GetNumberOfEventIndicators", ST_ANY);
    NOT_NULL(instance, "fmi3GetNumberOfEventIndicators", nEventIndicators);
    *nEventIndicators = NZ;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    CHECK(instance, "fmi3GetNumberOfContinuousStates", ST_ANY);
    NOT_NULL(instance, "fmi3GetNumberOfContinuousStates", nContinuousStates);
    *nContinuousStates = NX;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Co-Simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    CHECK(instance, "fmi3EnterStepMode", ST_STEP);
    CS_ONLY(instance, "fmi3EnterStepMode");
    return fmi3OK;  /* without event mode the FMU is in step mode after initialization */
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues) {
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    UNSUPPORTED(instance, "fmi3GetOutputDerivatives", "not provided (maxOutputDerivativeOrder=0)");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    fmi3Status status;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK(instance, "fmi3DoStep", ST_STEP);
    CS_ONLY(instance, "fmi3DoStep");
    NOT_NULL(instance, "fmi3DoStep", eventHandlingNeeded);
    NOT_NULL(instance, "fmi3DoStep", terminateSimulation);
    NOT_NULL(instance, "fmi3DoStep", earlyReturn);
    NOT_NULL(instance, "fmi3DoStep", lastSuccessfulTime);
    status = (fmi3Status)instance_do_step(INSTANCE(instance), "fmi3DoStep",
                                          currentCommunicationPoint, communicationStepSize);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = INSTANCE(instance)->m.r[VR_TIME];
    return status;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    UNSUPPORTED(instance, "fmi3ActivateModelPartition", "Scheduled Execution is not supported");
}
