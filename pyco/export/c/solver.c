/* pyco FMI glue: Dormand-Prince 5(4) integrator with error control. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "solver.h"

#define MAX_SUBSTEPS 1000000ul

/* Butcher tableau of Dormand & Prince (1980), RK5(4)7M */
static const double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
static const double a21 = 1.0 / 5;
static const double a31 = 3.0 / 40, a32 = 9.0 / 40;
static const double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
static const double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                    a54 = -212.0 / 729;
static const double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                    a64 = 49.0 / 176, a65 = -5103.0 / 18656;
static const double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192,
                    b5 = -2187.0 / 6784, b6 = 11.0 / 84;
/* b - b_hat: coefficients of the error estimate */
static const double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                    e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;

int solver_integrate(ModelData *m, Solver *s, double t0, double t1, double tolerance,
                     char *message, size_t len) {
    double x[PYCO_DIM(NX)], xs[PYCO_DIM(NX)], xn[PYCO_DIM(NX)];
    double k1[PYCO_DIM(NX)], k2[PYCO_DIM(NX)], k3[PYCO_DIM(NX)], k4[PYCO_DIM(NX)];
    double k5[PYCO_DIM(NX)], k6[PYCO_DIM(NX)], k7[PYCO_DIM(NX)];
    const double span = t1 - t0;
    double t = t0, h, hp;
    unsigned long n = 0;
    unsigned i;

    if (!(span > 0.0)) return 0;
    if (NX == 0) return 0;
    memcpy(x, m->r + VR_X0, NX * sizeof(double));
    hp = s->h > 0.0 ? s->h : span;
    model_rhs(m, t, x, k1);
    for (;;) {
        double err = 0.0, factor;
        const int last = t + hp >= t1 || (t1 - (t + hp)) <= 1e-12 * span;
        h = last ? t1 - t : hp;
        for (i = 0; i < NX; i++) xs[i] = x[i] + h * a21 * k1[i];
        model_rhs(m, t + c2 * h, xs, k2);
        for (i = 0; i < NX; i++) xs[i] = x[i] + h * (a31 * k1[i] + a32 * k2[i]);
        model_rhs(m, t + c3 * h, xs, k3);
        for (i = 0; i < NX; i++) xs[i] = x[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
        model_rhs(m, t + c4 * h, xs, k4);
        for (i = 0; i < NX; i++)
            xs[i] = x[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
        model_rhs(m, t + c5 * h, xs, k5);
        for (i = 0; i < NX; i++)
            xs[i] = x[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i]
                                + a65 * k5[i]);
        model_rhs(m, last ? t1 : t + h, xs, k6);
        for (i = 0; i < NX; i++)
            xn[i] = x[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
        model_rhs(m, last ? t1 : t + h, xn, k7);
        for (i = 0; i < NX; i++) {
            double sc = tolerance + tolerance * fmax(fabs(x[i]), fabs(xn[i]));
            double e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i]
                            + e7 * k7[i]) / sc;
            err += e * e;
        }
        err = sqrt(err / NX);
        if (!isfinite(err)) {
            snprintf(message, len, "non-finite derivatives at t = %.17g", t);
            return -1;
        }
        factor = err > 0.0 ? 0.9 * pow(err, -0.2) : 5.0;
        if (factor > 5.0) factor = 5.0;
        if (factor < 0.2) factor = 0.2;
        if (err <= 1.0) {
            memcpy(x, xn, NX * sizeof(double));
            memcpy(k1, k7, NX * sizeof(double));
            s->steps++;
            if (last) {
                /* a shortened last step keeps the longer proposal for the next call */
                s->h = (factor >= 1.0 && hp > h) ? hp : h * factor;
                break;
            }
            t += h;
            hp = h * factor;
        } else {
            s->rejected++;
            hp = h * factor;
            if (hp <= 1e-14 * fmax(1.0, fabs(t))) {
                snprintf(message, len, "step size %.3g too small at t = %.17g", hp, t);
                return -1;
            }
        }
        if (++n > MAX_SUBSTEPS) {
            snprintf(message, len, "more than %lu sub-steps between t = %.17g and %.17g",
                     MAX_SUBSTEPS, t0, t1);
            return -1;
        }
    }
    memcpy(m->r + VR_X0, x, NX * sizeof(double));
    m->dirty = 1;
    return 0;
}
