/* pyco FMI glue: Dormand-Prince 5(4) integrator with error control and event location. */
#include <float.h>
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

#if NZ > 0
/* dense output of Hairer (dopri5, contd5): order 4 */
static const double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                    d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                    d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;

typedef struct {
    double r1[NX], r2[NX], r3[NX], r4[NX], r5[NX];
} Dense;

static void dense_init(Dense *d, double h, const double *x, const double *xn,
                       const double *k1, const double *k3, const double *k4, const double *k5,
                       const double *k6, const double *k7) {
    unsigned i;
    for (i = 0; i < NX; i++) {
        d->r1[i] = x[i];
        d->r2[i] = xn[i] - x[i];
        d->r3[i] = h * k1[i] - d->r2[i];
        d->r4[i] = d->r2[i] - h * k7[i] - d->r3[i];
        d->r5[i] = h * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i]
                        + d7 * k7[i]);
    }
}

static void dense_eval(const Dense *d, double theta, double *x) {
    const double theta1 = 1.0 - theta;
    unsigned i;
    for (i = 0; i < NX; i++) {
        x[i] = d->r1[i] + theta * (d->r2[i] + theta1 * (d->r3[i] + theta * (d->r4[i]
                                                               + theta1 * d->r5[i])));
    }
}

/* 1 if indicator i is on the other side of its branch */
static int crossed(const ModelData *m, const double *z, unsigned i) {
    return (z[i] > 0.0) != (m->mode[i] > 0.5);
}

/* Fraction theta in (0, 1] of the sub-step [t, t + h] at which indicator i first reaches the
   other side of its branch, located on the dense output (Illinois regula falsi): the
   smallest bracket end on the far side of the root. */
static double locate_root(const ModelData *m, const Dense *d, double t, double h, unsigned i,
                          double z_lo, double z_hi) {
    double lo = 0.0, hi = 1.0, xs[NX], z[NZ];
    int side = 0, iter;
    for (iter = 0; iter < 100 && hi - lo > 4.0 * DBL_EPSILON; iter++) {
        double theta = hi - z_hi * (hi - lo) / (z_hi - z_lo);
        if (!(theta > lo && theta < hi)) theta = 0.5 * (lo + hi);
        dense_eval(d, theta, xs);
        model_indicators(m, t + theta * h, xs, z);
        if (crossed(m, z, i)) {
            hi = theta;
            z_hi = z[i];
            if (side == -1) z_lo *= 0.5;
            side = -1;
        } else {
            lo = theta;
            z_lo = z[i];
            if (side == 1) z_hi *= 0.5;
            side = 1;
        }
    }
    return hi;
}
#endif

static int solver_integrate(ModelData *m, Solver *s, double t0, double t1, double tolerance,
                            char *message, size_t len) {
    double x[PYCO_DIM(NX)], xs[PYCO_DIM(NX)], xn[PYCO_DIM(NX)];
    double k1[PYCO_DIM(NX)], k2[PYCO_DIM(NX)], k3[PYCO_DIM(NX)], k4[PYCO_DIM(NX)];
    double k5[PYCO_DIM(NX)], k6[PYCO_DIM(NX)], k7[PYCO_DIM(NX)];
    const double span = t1 - t0;
    double t = t0, h = 0.0, hp;
    int event = -1;        /* the current trial sub-step ends on the root of this indicator */
    double hp_event = 0.0; /* step size proposed before the sub-step was shortened to a root */
    unsigned long n = 0;
    unsigned i;

    if (!(span > 0.0)) return 0;
    if (NX == 0) return 0;
    memcpy(x, m->r + VR_X0, NX * sizeof(double));
    hp = s->h > 0.0 ? s->h : span;
    model_rhs(m, t, x, k1);
    for (;;) {
        double err = 0.0, factor, tn;
        int last;
        if (event < 0) {
            last = t + hp >= t1 || (t1 - (t + hp)) <= 1e-12 * span;
            h = last ? t1 - t : hp;
        } else {
            last = t + h >= t1 || (t1 - (t + h)) <= 1e-12 * span;
            if (last) h = t1 - t;
        }
        tn = last ? t1 : t + h;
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
        model_rhs(m, tn, xs, k6);
        for (i = 0; i < NX; i++)
            xn[i] = x[i] + h * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
        model_rhs(m, tn, xn, k7);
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
        if (++n > MAX_SUBSTEPS) {
            snprintf(message, len, "more than %lu sub-steps between t = %.17g and %.17g",
                     MAX_SUBSTEPS, t0, t1);
            return -1;
        }
        if (err <= 1.0) {
#if NZ > 0
            if (event < 0) {
                /* a branch left within this sub-step: redo it to end on the earliest root */
                double z0[NZ], z1[NZ], theta = 2.0;
                int first = -1;
                model_indicators(m, tn, xn, z1);
                for (i = 0; i < NZ; i++) {
                    if (crossed(m, z1, i)) break;
                }
                if (i < NZ) {
                    Dense d;
                    model_indicators(m, t, x, z0);
                    dense_init(&d, h, x, xn, k1, k3, k4, k5, k6, k7);
                    for (i = 0; i < NZ; i++) {
                        double th;
                        if (!crossed(m, z1, i)) continue;
                        th = crossed(m, z0, i) ? 0.0 : locate_root(m, &d, t, h, i, z0[i], z1[i]);
                        if (th < theta) {
                            theta = th;
                            first = (int)i;
                        }
                    }
                    if (theta * h <= 1e-14 * fmax(1.0, fabs(t))) {
                        /* the branch is already left at t: switch it here */
                        m->mode[first] = m->mode[first] > 0.5 ? 0.0 : 1.0;
                        s->events++;
                        model_rhs(m, t, x, k1);
                        continue;
                    }
                    if (theta < 1.0) {
                        hp_event = h * factor;
                        h = theta * h;
                        event = first;
                        continue;
                    }
                    event = first;  /* the root is at the end of this sub-step */
                    hp_event = h * factor;
                }
            }
#endif
            memcpy(x, xn, NX * sizeof(double));
            memcpy(k1, k7, NX * sizeof(double));
            s->steps++;
            if (event >= 0) {
                m->mode[event] = m->mode[event] > 0.5 ? 0.0 : 1.0;
                s->events++;
                model_rhs(m, tn, x, k1);
                factor = hp_event / h;  /* continue with the step size before the event */
                event = -1;
            }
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
            event = -1;
            if (hp <= 1e-14 * fmax(1.0, fabs(t))) {
                snprintf(message, len, "step size %.3g too small at t = %.17g", hp, t);
                return -1;
            }
        }
    }
    memcpy(m->r + VR_X0, x, NX * sizeof(double));
    m->dirty = 1;
    return 0;
}
