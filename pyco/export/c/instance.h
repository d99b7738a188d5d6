/* pyco FMI glue: the instance shared by the FMI 2 and FMI 3 layers.
 *
 * It holds the model data, the Co-Simulation integrator, the state of the
 * FMI state machine, the logger and the memory functions (FMI 2: the
 * importer's allocateMemory/freeMemory; FMI 3: calloc/free).  The FMI layers
 * (fmi2.c, fmi3.c) map their API onto these functions; every API function
 * first checks its arguments and that it is allowed in the current state,
 * and logs an error otherwise.
 */
#ifndef PYCO_INSTANCE_H
#define PYCO_INSTANCE_H

#include <stddef.h>
#include "model.h"
#include "solver.h"

typedef enum { STATUS_OK = 0, STATUS_WARNING, STATUS_DISCARD, STATUS_ERROR, STATUS_FATAL } Status;

typedef enum { INTERFACE_ME = 1, INTERFACE_CS = 2 } InterfaceType;

/* states of the FMI state machine (as bit masks, to test membership) */
typedef enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INITIALIZATION = 1 << 1,
    ST_EVENT = 1 << 2,          /* Model Exchange event mode */
    ST_CONTINUOUS = 1 << 3,     /* Model Exchange continuous-time mode */
    ST_STEP = 1 << 4,           /* Co-Simulation step mode / step complete */
    ST_TERMINATED = 1 << 5,
    ST_ERROR = 1 << 6,
    ST_CONFIGURATION = 1 << 7   /* FMI 3 configuration mode (unused: no structural parameters) */
} MachineState;

#define ST_ANY (ST_INSTANTIATED | ST_INITIALIZATION | ST_EVENT | ST_CONTINUOUS | ST_STEP \
                | ST_TERMINATED | ST_ERROR)
#define ST_INITIALIZED (ST_EVENT | ST_CONTINUOUS | ST_STEP | ST_TERMINATED | ST_ERROR)

/* log categories: bit masks */
#define LOG_ERROR 1u
#define LOG_WARNING 2u
#define LOG_CALLS 4u
#define LOG_ALL (LOG_ERROR | LOG_WARNING | LOG_CALLS)
/* what loggingOn alone (or fmi2SetDebugLogging with no category) enables: errors and warnings;
   the trace of calls only when logCalls (or logAll) is named */
#define LOG_DEFAULT (LOG_ERROR | LOG_WARNING)

/* memory functions: calloc and free semantics */
typedef struct {
    void *(*allocate)(size_t n, size_t size);
    void (*release)(void *p);
} Memory;

struct Instance;
typedef void (*LogFunction)(struct Instance *inst, Status status, const char *category,
                            const char *message);

typedef struct Instance {
    char *name;
    InterfaceType type;
    MachineState state;
    LogFunction log;
    Memory memory;
    unsigned log_categories;   /* enabled debug categories */
    int logging_on;
    int time_declared;         /* value reference 0 (time) is a declared variable (FMI 3) */
    int inputs_set;            /* Co-Simulation: an input was set since the last doStep */
    ModelData m;
    Solver solver;
    double tolerance;          /* relative = absolute tolerance of the CS integrator */
    double start_time;
    int stop_time_defined;
    double stop_time;
} Instance;

#define TOKEN_SIZE 64

/* the part of an instance an FMU state (fmiGetFMUstate) saves; the first four members
   have the same layout in every pyco FMU, so that a state of another model is recognised */
typedef struct {
    unsigned magic;
    unsigned size;             /* sizeof(Snapshot) of the model that saved it */
    char token[TOKEN_SIZE];    /* instantiation token of the model that saved it */
    int type;                  /* InterfaceType of the instance that saved it */
    MachineState state;
    ModelData m;
    Solver solver;
    double tolerance;
    double start_time;
    int stop_time_defined;
    double stop_time;
    int inputs_set;
} Snapshot;

#define SNAPSHOT_MAGIC 0x70796331u /* "pyc1" */

static int instance_init(Instance *inst, const char *name, InterfaceType type, LogFunction log,
                         int logging_on, Memory memory, int time_declared);
static void instance_free(Instance *inst);
static void instance_reset(Instance *inst);

static void logf_status(Instance *inst, Status status, const char *category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
#define log_error(inst, ...) logf_status((inst), STATUS_ERROR, "logStatusError", __VA_ARGS__)
#define log_warning(inst, ...) logf_status((inst), STATUS_WARNING, "logStatusWarning", __VA_ARGS__)
#define log_call(inst, ...) \
    do { if ((inst)->logging_on && ((inst)->log_categories & LOG_CALLS)) \
        logf_status((inst), STATUS_OK, "logCalls", __VA_ARGS__); } while (0)

/* 1 if the call is allowed in the current state, else logs an error and returns 0 */
static int instance_allowed(Instance *inst, const char *function, unsigned allowed_states);
/* set the enabled categories; returns STATUS_ERROR on an unknown category */
static Status instance_set_logging(Instance *inst, const char *function, int logging_on,
                                   size_t n, const char *const *categories);

static Status instance_get_real(Instance *inst, const char *function, const unsigned *vr,
                                size_t n, double *value);
static Status instance_set_real(Instance *inst, const char *function, const unsigned *vr,
                                size_t n, const double *value);
static Status instance_enter_initialization(Instance *inst, const char *function,
                                            int tolerance_defined, double tolerance,
                                            double start_time, int stop_time_defined,
                                            double stop_time);
static Status instance_exit_initialization(Instance *inst, const char *function);
static Status instance_do_step(Instance *inst, const char *function, double current, double step);
static Status instance_set_time(Instance *inst, const char *function, double time);
static Status instance_set_states(Instance *inst, const char *function, const double *x, size_t n);
static Status instance_get_states(Instance *inst, const char *function, double *x, size_t n);
static Status instance_get_derivatives(Instance *inst, const char *function, double *dx, size_t n);
static Status instance_get_indicators(Instance *inst, const char *function, double *z, size_t n);
static Status instance_get_nominals(Instance *inst, const char *function, double *nominals,
                                    size_t n);
static Status instance_directional(Instance *inst, const char *function, const unsigned *unknowns,
                                   size_t n_unknowns, const unsigned *knowns, size_t n_knowns,
                                   const double *seed, double *sensitivity);
/* event mode: new branches of the kinks; *changed = 1 if one switched */
static Status instance_update_discrete(Instance *inst, int *changed);

/* FMU states: allocated with the instance's memory functions */
static Status snapshot_get(Instance *inst, const char *function, void **state);
static Status snapshot_set(Instance *inst, const char *function, const void *state);
static Status snapshot_free(Instance *inst, const char *function, void **state);
static Status snapshot_size(Instance *inst, const char *function, const void *state, size_t *size);
static Status snapshot_serialize(Instance *inst, const char *function, const void *state,
                                 unsigned char *buffer, size_t size);
static Status snapshot_deserialize(Instance *inst, const char *function,
                                   const unsigned char *buffer, size_t size, void **state);

#endif
