/* pyco FMI glue: the model interface the FMI layers use.
 *
 * The model-specific facts (identifier, token, sizes, value references,
 * defaults) come from the generated "config.h"; the equations from the
 * CasADi-generated "<Model>_equations.c", which contains no FMI call.
 * Every Real value lives in one array indexed by its value reference:
 *   0 time | parameters | inputs | states | derivatives | outputs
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
#define NVR     (VR_Y0 + NY)

typedef enum {
    KIND_TIME, KIND_PARAMETER, KIND_INPUT, KIND_STATE, KIND_DERIVATIVE, KIND_OUTPUT, KIND_NONE
} VariableKind;

typedef struct {
    double r[NVR];  /* every Real value, by value reference */
    int dirty;      /* derivatives and outputs are out of date */
} ModelData;

VariableKind model_kind(unsigned vr);
const char *model_variable_name(unsigned vr);

/* parameters and inputs to their defaults, time to 0, states to their start */
void model_defaults(ModelData *m);
/* states = start(parameters) */
void model_start_states(ModelData *m);
/* dx = f(t, x, u, p) with the inputs and parameters held in m */
void model_rhs(const ModelData *m, double t, const double *x, double *dx);
/* derivatives and outputs from the current time, states, inputs, parameters */
void model_update(ModelData *m);
/* sensitivity[i] = sum_j d unknowns[i] / d knowns[j] * seed[j]; 0 on success,
   else the index (1-based) of the first value reference that is not allowed */
size_t model_directional_derivative(ModelData *m, const unsigned *unknowns, size_t n_unknowns,
                                    const unsigned *knowns, size_t n_knowns,
                                    const double *seed, double *sensitivity);

#endif
