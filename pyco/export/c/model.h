/* pyco FMI glue: the model interface the FMI layers use.
 *
 * The model-specific facts (identifier, token, sizes, value references,
 * defaults, ranges) come from the generated "config.h"; the equations from
 * the CasADi-generated "<Model>_equations.c", which contains no FMI call.
 * Every Real value lives in one array indexed by its value reference:
 *   0 time | parameters | inputs | states | derivatives | outputs | event indicators
 *
 * Each kink of the equations (a max or min of two expressions) is evaluated
 * on a branch held in mode[], with an event indicator whose sign selects the
 * branch.  The Co-Simulation solver holds the branches between the roots it
 * locates (the equations it integrates are smooth); Model Exchange takes the
 * branch the indicator selects at each evaluation, and declares the
 * indicators so that the importer's integrator stops at their roots.
 *
 * The glue is compiled as one translation unit (fmi2.c or fmi3.c includes
 * model.c, solver.c and instance.c): every function here is static, so that
 * several FMUs link into one program and only the FMI functions are exported.
 */
#ifndef PYCO_MODEL_H
#define PYCO_MODEL_H

#include <stddef.h>
#include "config.h"

#define PYCO_DIM(n) ((n) > 0 ? (n) : 1)

#define VR_TIME 0u
#define VR_P0   1u
#define VR_U0   (VR_P0 + NP)
#define VR_X0   (VR_U0 + NU)
#define VR_DX0  (VR_X0 + NX)
#define VR_Y0   (VR_DX0 + NX)
#define VR_Z0   (VR_Y0 + NY)
#define NVR     (VR_Z0 + NZ)

typedef enum {
    KIND_TIME, KIND_PARAMETER, KIND_INPUT, KIND_STATE, KIND_DERIVATIVE, KIND_OUTPUT,
    KIND_INDICATOR, KIND_NONE
} VariableKind;

typedef struct {
    double r[NVR];              /* every Real value, by value reference */
    double mode[PYCO_DIM(NZ)];  /* branch of each kink: 1 = indicator > 0 */
    int dirty;                  /* derivatives, outputs and indicators are out of date */
} ModelData;

static VariableKind model_kind(unsigned vr);
static const char *model_variable_name(unsigned vr);

/* parameters and inputs to their defaults, time to 0, states to their start */
static void model_defaults(ModelData *m);
/* states = start(parameters) */
static void model_start_states(ModelData *m);
/* dx = f(t, x, u, p) on the branches in m->mode, inputs and parameters held in m */
static void model_rhs(const ModelData *m, double t, const double *x, double *dx);
/* event indicators at (t, x) on the branches in m->mode */
#if NZ > 0
static void model_indicators(const ModelData *m, double t, const double *x, double *z);
#endif
/* branches from the signs of the indicators at the current time and states */
static void model_update_modes(ModelData *m);
/* derivatives, outputs and indicators from the current time, states, inputs, parameters */
static void model_update(ModelData *m);
/* 0 if the parameter or input vr may take value, else writes why into why (of size len) */
static int model_check_value(unsigned vr, double value, char *why, size_t len);
/* sensitivity[i] = sum_j d unknowns[i] / d knowns[j] * seed[j]; 0 on success,
   else the index (1-based) of the first value reference that is not allowed */
static size_t model_directional_derivative(ModelData *m, const unsigned *unknowns,
                                           size_t n_unknowns, const unsigned *knowns,
                                           size_t n_knowns, const double *seed,
                                           double *sensitivity);

#endif
