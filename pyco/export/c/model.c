/* pyco FMI glue: evaluation of the CasADi-generated equations. */
#include <string.h>
#include "model.h"

static const double parameter_defaults[PYCO_DIM(NP)] = PARAMETER_DEFAULTS;
static const double input_defaults[PYCO_DIM(NU)] = INPUT_DEFAULTS;
static const char *const variable_names[NVR] = VARIABLE_NAMES;

VariableKind model_kind(unsigned vr) {
    if (vr == VR_TIME) return KIND_TIME;
    if (vr < VR_U0) return KIND_PARAMETER;
    if (vr < VR_X0) return KIND_INPUT;
    if (vr < VR_DX0) return KIND_STATE;
    if (vr < VR_Y0) return KIND_DERIVATIVE;
    if (vr < NVR) return KIND_OUTPUT;
    return KIND_NONE;
}

const char *model_variable_name(unsigned vr) {
    return vr < NVR ? variable_names[vr] : "?";
}

void model_defaults(ModelData *m) {
    memset(m, 0, sizeof(*m));
    memcpy(m->r + VR_P0, parameter_defaults, NP * sizeof(double));
    memcpy(m->r + VR_U0, input_defaults, NU * sizeof(double));
    model_start_states(m);
}

void model_start_states(ModelData *m) {
    const double *arg[PYCO_DIM(START_SZ_ARG)];
    double *res[PYCO_DIM(START_SZ_RES)];
    casadi_int iw[PYCO_DIM(START_SZ_IW)];
    double w[PYCO_DIM(START_SZ_W)];
    arg[0] = m->r + VR_P0;
    res[0] = m->r + VR_X0;
    MODEL_START(arg, res, iw, w, 0);
    m->dirty = 1;
}

static void eval_ode(const ModelData *m, double t, const double *x, double *dx, double *y) {
    const double *arg[PYCO_DIM(ODE_SZ_ARG)];
    double *res[PYCO_DIM(ODE_SZ_RES)];
    casadi_int iw[PYCO_DIM(ODE_SZ_IW)];
    double w[PYCO_DIM(ODE_SZ_W)];
    arg[0] = &t;
    arg[1] = x;
    arg[2] = m->r + VR_U0;
    arg[3] = m->r + VR_P0;
    res[0] = dx;
    res[1] = y;
    MODEL_ODE(arg, res, iw, w, 0);
}

void model_rhs(const ModelData *m, double t, const double *x, double *dx) {
    eval_ode(m, t, x, dx, NULL);
}

void model_update(ModelData *m) {
    if (!m->dirty) return;
    eval_ode(m, m->r[VR_TIME], m->r + VR_X0, m->r + VR_DX0, m->r + VR_Y0);
    m->dirty = 0;
}

size_t model_directional_derivative(ModelData *m, const unsigned *unknowns, size_t n_unknowns,
                                    const unsigned *knowns, size_t n_knowns,
                                    const double *seed, double *sensitivity) {
    double seeds[NVR];
    double sens_dx[PYCO_DIM(NX)], sens_y[PYCO_DIM(NY)];
    const double *arg[PYCO_DIM(FWD_SZ_ARG)];
    double *res[PYCO_DIM(FWD_SZ_RES)];
    casadi_int iw[PYCO_DIM(FWD_SZ_IW)];
    double w[PYCO_DIM(FWD_SZ_W)];
    size_t i;

    memset(seeds, 0, sizeof(seeds));
    for (i = 0; i < n_knowns; i++) {
        VariableKind k = model_kind(knowns[i]);
        if (k != KIND_TIME && k != KIND_PARAMETER && k != KIND_INPUT && k != KIND_STATE) {
            return i + 1;
        }
        seeds[knowns[i]] += seed[i];
    }
    for (i = 0; i < n_unknowns; i++) {
        VariableKind k = model_kind(unknowns[i]);
        if (k != KIND_STATE && k != KIND_DERIVATIVE && k != KIND_OUTPUT) {
            return n_knowns + i + 1;
        }
    }
    arg[0] = &m->r[VR_TIME];
    arg[1] = m->r + VR_X0;
    arg[2] = m->r + VR_U0;
    arg[3] = m->r + VR_P0;
    arg[4] = NULL;  /* nominal outputs: not needed (zero nonzeros) */
    arg[5] = NULL;
    arg[6] = &seeds[VR_TIME];
    arg[7] = seeds + VR_X0;
    arg[8] = seeds + VR_U0;
    arg[9] = seeds + VR_P0;
    res[0] = sens_dx;
    res[1] = sens_y;
    FWD_ODE(arg, res, iw, w, 0);
    for (i = 0; i < n_unknowns; i++) {
        unsigned vr = unknowns[i];
        switch (model_kind(vr)) {
        case KIND_STATE: sensitivity[i] = seeds[vr]; break;
        case KIND_DERIVATIVE: sensitivity[i] = sens_dx[vr - VR_DX0]; break;
        default: sensitivity[i] = sens_y[vr - VR_Y0]; break;
        }
    }
    return 0;
}
