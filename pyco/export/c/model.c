/* pyco FMI glue: evaluation of the CasADi-generated equations. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "model.h"

static const double parameter_defaults[PYCO_DIM(NP)] = PARAMETER_DEFAULTS;
static const double input_defaults[PYCO_DIM(NU)] = INPUT_DEFAULTS;
/* range of each parameter and input (VR_P0 ...), and whether the minimum is excluded */
static const double value_min[PYCO_DIM(NP + NU)] = VALUE_MIN;
static const double value_max[PYCO_DIM(NP + NU)] = VALUE_MAX;
static const int value_min_excluded[PYCO_DIM(NP + NU)] = VALUE_MIN_EXCLUDED;
static const char *const variable_names[NVR] = VARIABLE_NAMES;

static VariableKind model_kind(unsigned vr) {
    if (vr == VR_TIME) return KIND_TIME;
    if (vr < VR_U0) return KIND_PARAMETER;
    if (vr < VR_X0) return KIND_INPUT;
    if (vr < VR_DX0) return KIND_STATE;
    if (vr < VR_Y0) return KIND_DERIVATIVE;
    if (vr < VR_Z0) return KIND_OUTPUT;
    if (vr < NVR) return KIND_INDICATOR;
    return KIND_NONE;
}

static const char *model_variable_name(unsigned vr) {
    return vr < NVR ? variable_names[vr] : "?";
}

static int model_check_value(unsigned vr, double value, char *why, size_t len) {
    size_t i;
    if (vr < VR_P0 || vr >= VR_X0) return 0;
    i = vr - VR_P0;
    if (value < value_min[i] || (value_min_excluded[i] && value == value_min[i])) {
        snprintf(why, len, "%s = %.17g is out of its domain: it must be %s %.17g",
                 variable_names[vr], value, value_min_excluded[i] ? ">" : ">=", value_min[i]);
        return -1;
    }
    if (value > value_max[i]) {
        snprintf(why, len, "%s = %.17g is out of its domain: it must be <= %.17g",
                 variable_names[vr], value, value_max[i]);
        return -1;
    }
    return 0;
}

static void model_defaults(ModelData *m) {
    memset(m, 0, sizeof(*m));
    memcpy(m->r + VR_P0, parameter_defaults, NP * sizeof(double));
    memcpy(m->r + VR_U0, input_defaults, NU * sizeof(double));
    model_start_states(m);
    model_update_modes(m);
}

static void model_start_states(ModelData *m) {
    const double *arg[PYCO_DIM(START_SZ_ARG)];
    double *res[PYCO_DIM(START_SZ_RES)];
    casadi_int iw[PYCO_DIM(START_SZ_IW)];
    double w[PYCO_DIM(START_SZ_W)];
    arg[0] = m->r + VR_P0;
    res[0] = m->r + VR_X0;
    MODEL_START(arg, res, iw, w, 0);
    m->dirty = 1;
}

static void eval_ode(const ModelData *m, double t, const double *x, double *dx, double *y,
                     double *z) {
    const double *arg[PYCO_DIM(ODE_SZ_ARG)];
    double *res[PYCO_DIM(ODE_SZ_RES)];
    casadi_int iw[PYCO_DIM(ODE_SZ_IW)];
    double w[PYCO_DIM(ODE_SZ_W)];
    arg[0] = &t;
    arg[1] = x;
    arg[2] = m->r + VR_U0;
    arg[3] = m->r + VR_P0;
    arg[4] = m->mode;
    res[0] = dx;
    res[1] = y;
    res[2] = z;
    MODEL_ODE(arg, res, iw, w, 0);
}

static void model_rhs(const ModelData *m, double t, const double *x, double *dx) {
    eval_ode(m, t, x, dx, NULL, NULL);
}

#if NZ > 0
static void model_indicators(const ModelData *m, double t, const double *x, double *z) {
    eval_ode(m, t, x, NULL, NULL, z);
}
#endif

static void model_update_modes(ModelData *m) {
#if NZ > 0
    double z[NZ];
    unsigned i, pass;
    /* an indicator may depend on the branch of another kink: iterate to a fixed point */
    for (pass = 0; pass <= NZ; pass++) {
        int changed = 0;
        model_indicators(m, m->r[VR_TIME], m->r + VR_X0, z);
        for (i = 0; i < NZ; i++) {
            double mode = z[i] > 0.0 ? 1.0 : 0.0;
            if (mode != m->mode[i]) {
                m->mode[i] = mode;
                changed = 1;
            }
        }
        if (!changed) break;
    }
    m->dirty = 1;
#else
    (void)m;
#endif
}

static void model_update(ModelData *m) {
    if (!m->dirty) return;
    eval_ode(m, m->r[VR_TIME], m->r + VR_X0, m->r + VR_DX0, m->r + VR_Y0, m->r + VR_Z0);
    m->dirty = 0;
}

static size_t model_directional_derivative(ModelData *m, const unsigned *unknowns,
                                           size_t n_unknowns, const unsigned *knowns,
                                           size_t n_knowns, const double *seed,
                                           double *sensitivity) {
    double seeds[NVR];
    double sens_dx[PYCO_DIM(NX)], sens_y[PYCO_DIM(NY)], sens_z[PYCO_DIM(NZ)];
    double zero_modes[PYCO_DIM(NZ)];
    const double *arg[PYCO_DIM(FWD_SZ_ARG)];
    double *res[PYCO_DIM(FWD_SZ_RES)];
    casadi_int iw[PYCO_DIM(FWD_SZ_IW)];
    double w[PYCO_DIM(FWD_SZ_W)];
    size_t i;

    memset(seeds, 0, sizeof(seeds));
    memset(zero_modes, 0, sizeof(zero_modes));
    for (i = 0; i < n_knowns; i++) {
        VariableKind k = model_kind(knowns[i]);
        if (k != KIND_TIME && k != KIND_PARAMETER && k != KIND_INPUT && k != KIND_STATE) {
            return i + 1;
        }
        seeds[knowns[i]] += seed[i];
    }
    for (i = 0; i < n_unknowns; i++) {
        VariableKind k = model_kind(unknowns[i]);
        if (k != KIND_STATE && k != KIND_DERIVATIVE && k != KIND_OUTPUT && k != KIND_INDICATOR) {
            return n_knowns + i + 1;
        }
    }
    /* inputs (t, x, u, p, mode), nominal outputs (not needed: NULL), seeds of the inputs */
    arg[0] = &m->r[VR_TIME];
    arg[1] = m->r + VR_X0;
    arg[2] = m->r + VR_U0;
    arg[3] = m->r + VR_P0;
    arg[4] = m->mode;
    arg[5] = NULL;
    arg[6] = NULL;
    arg[7] = NULL;
    arg[8] = &seeds[VR_TIME];
    arg[9] = seeds + VR_X0;
    arg[10] = seeds + VR_U0;
    arg[11] = seeds + VR_P0;
    arg[12] = zero_modes;
    res[0] = sens_dx;
    res[1] = sens_y;
    res[2] = sens_z;
    FWD_ODE(arg, res, iw, w, 0);
    for (i = 0; i < n_unknowns; i++) {
        unsigned vr = unknowns[i];
        switch (model_kind(vr)) {
        case KIND_STATE: sensitivity[i] = seeds[vr]; break;
        case KIND_DERIVATIVE: sensitivity[i] = sens_dx[vr - VR_DX0]; break;
        case KIND_OUTPUT: sensitivity[i] = sens_y[vr - VR_Y0]; break;
        default: sensitivity[i] = sens_z[vr - VR_Z0]; break;
        }
    }
    return 0;
}
