/* pyco FMI glue: the FMI 3.0 API (Model Exchange and Co-Simulation). */
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "instance.h"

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
#define UNSUPPORTED(c, function, why) \
    do { CHECK(c, function, ST_ANY); log_error(INSTANCE(c), "%s: %s", function, why); \
         return fmi3Error; } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    CHECK(instance, "fmi3SetDebugLogging", ST_ANY);
    return (fmi3Status)instance_set_logging(INSTANCE(instance), loggingOn, nCategories, categories);
}

static fmi3Instance instantiate(InterfaceType type, fmi3String instanceName,
                                fmi3String instantiationToken, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment instanceEnvironment,
                                fmi3LogMessageCallback logMessage) {
    Fmi3Instance *c;
    if (!instantiationToken || strcmp(instantiationToken, INSTANTIATION_TOKEN)) {
        if (logMessage) {
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "instantiation token does not match the binary's " INSTANTIATION_TOKEN);
        }
        return NULL;
    }
    c = (Fmi3Instance *)calloc(1, sizeof(Fmi3Instance));
    if (!c) return NULL;
    c->environment = instanceEnvironment;
    c->log_message = logMessage;
    if (instance_init(&c->base, instanceName, type, log_fmi3, loggingOn)) {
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
    return instantiate(INTERFACE_ME, instanceName, instantiationToken, loggingOn,
                       instanceEnvironment, logMessage);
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
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed || nRequiredIntermediateVariables > 0) {
        if (logMessage) {
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: event mode and intermediate variables are "
                       "not supported (hasEventMode=false)");
        }
        return NULL;
    }
    return instantiate(INTERFACE_CS, instanceName, instantiationToken, loggingOn,
                       instanceEnvironment, logMessage);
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
    return (fmi3Status)instance_enter_initialization(INSTANCE(instance), toleranceDefined,
                                                     tolerance, startTime, stopTimeDefined,
                                                     stopTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK(instance, "fmi3ExitInitializationMode", ST_INITIALIZATION);
    return (fmi3Status)instance_exit_initialization(INSTANCE(instance));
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

static fmi3Status no_variables(fmi3Instance instance, const char *function, size_t nvr) {
    CHECK(instance, function, ST_ANY);
    if (nvr > 0) {
        log_error(INSTANCE(instance), "%s: the model has no variables of this type", function);
        return fmi3Error;
    }
    return fmi3OK;
}

#define NO_GETTER(Name, Type) \
    fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, Type values[], size_t nValues) { \
        (void)valueReferences; (void)values; (void)nValues; \
        return no_variables(instance, "fmi3Get" #Name, nValueReferences); }
#define NO_SETTER(Name, Type) \
    fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, const Type values[], size_t nValues) { \
        (void)valueReferences; (void)values; (void)nValues; \
        return no_variables(instance, "fmi3Set" #Name, nValueReferences); }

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
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return no_variables(instance, "fmi3GetBinary", nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return no_variables(instance, "fmi3SetBinary", nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[]) {
    (void)valueReferences; (void)values;
    return no_variables(instance, "fmi3GetClock", nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[]) {
    (void)valueReferences; (void)values;
    return no_variables(instance, "fmi3SetClock", nValueReferences);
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
    if (!FMUState) return fmi3Error;
    if (*FMUState) {
        snapshot_update((Snapshot *)*FMUState, INSTANCE(instance));
        return fmi3OK;
    }
    *FMUState = snapshot_new(INSTANCE(instance));
    return *FMUState ? fmi3OK : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK(instance, "fmi3SetFMUState", ST_ANY);
    return (fmi3Status)snapshot_restore(INSTANCE(instance), (const Snapshot *)FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK(instance, "fmi3FreeFMUState", ST_ANY);
    if (FMUState) {
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)FMUState;
    CHECK(instance, "fmi3SerializedFMUStateSize", ST_ANY);
    *size = sizeof(Snapshot);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    CHECK(instance, "fmi3SerializeFMUState", ST_ANY);
    if (!FMUState || size < sizeof(Snapshot)) {
        log_error(INSTANCE(instance), "fmi3SerializeFMUState: invalid state or buffer too small");
        return fmi3Error;
    }
    memcpy(serializedState, FMUState, sizeof(Snapshot));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    Snapshot *s;
    CHECK(instance, "fmi3DeserializeFMUState", ST_ANY);
    if (size != sizeof(Snapshot) || ((const Snapshot *)(const void *)serializedState)->magic
                                        != SNAPSHOT_MAGIC) {
        log_error(INSTANCE(instance), "fmi3DeserializeFMUState: not a state of this FMU");
        return fmi3Error;
    }
    s = (Snapshot *)malloc(sizeof(Snapshot));
    if (!s) return fmi3Error;
    memcpy(s, serializedState, sizeof(Snapshot));
    *FMUState = s;
    return fmi3OK;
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
    CHECK(instance, "fmi3UpdateDiscreteStates", ST_EVENT);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = fmi3False;
    if (nextEventTimeDefined) *nextEventTimeDefined = fmi3False;
    if (nextEventTime) *nextEventTime = 0.0;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Model Exchange */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    CHECK(instance, "fmi3EnterContinuousTimeMode", ST_EVENT);
    ME_ONLY(instance, "fmi3EnterContinuousTimeMode");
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
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    CHECK(instance, "fmi3SetTime", ST_EVENT | ST_CONTINUOUS);
    ME_ONLY(instance, "fmi3SetTime");
    return (fmi3Status)instance_set_time(INSTANCE(instance), time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    CHECK(instance, "fmi3SetContinuousStates", ST_EVENT | ST_CONTINUOUS);
    ME_ONLY(instance, "fmi3SetContinuousStates");
    return (fmi3Status)instance_set_states(INSTANCE(instance), continuousStates,
                                           nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    CHECK(instance, "fmi3GetContinuousStateDerivatives", ST_INITIALIZATION | ST_EVENT
          | ST_CONTINUOUS | ST_TERMINATED | ST_ERROR);
    ME_ONLY(instance, "fmi3GetContinuousStateDerivatives");
    return (fmi3Status)instance_get_derivatives(INSTANCE(instance), derivatives,
                                                nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    (void)eventIndicators;
    CHECK(instance, "fmi3GetEventIndicators", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_TERMINATED | ST_ERROR);
    ME_ONLY(instance, "fmi3GetEventIndicators");
    if (nEventIndicators != 0) {
        log_error(INSTANCE(instance), "fmi3GetEventIndicators: the model has no event indicators");
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    CHECK(instance, "fmi3GetContinuousStates", ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS
          | ST_TERMINATED | ST_ERROR);
    ME_ONLY(instance, "fmi3GetContinuousStates");
    return (fmi3Status)instance_get_states(INSTANCE(instance), continuousStates,
                                           nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    CHECK(instance, "fmi3GetNominalsOfContinuousStates", ST_ANY);
    ME_ONLY(instance, "fmi3GetNominalsOfContinuousStates");
    return (fmi3Status)instance_get_nominals(INSTANCE(instance), nominals, nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    CHECK(instance, "fmi3GetNumberOfEventIndicators", ST_ANY);
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    CHECK(instance, "fmi3GetNumberOfContinuousStates", ST_ANY);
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
    status = (fmi3Status)instance_do_step(INSTANCE(instance), currentCommunicationPoint,
                                          communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = INSTANCE(instance)->m.r[VR_TIME];
    return status;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    UNSUPPORTED(instance, "fmi3ActivateModelPartition", "Scheduled Execution is not supported");
}
