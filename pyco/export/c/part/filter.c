/* The first-order low-pass filter (pyco/components/filters.py), the exact ZOH discretization
 * of tau dy/dt = x - y: y[k] = y[k-1] + alpha (x[k] - y[k-1]), alpha = 1 - exp(-T / tau)
 * (tau = 0: y = x); the first sample sets y to the input. */

typedef struct {
    int started;
    double y;
} FilterState;
#define PART_STATE FilterState

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    FilterState *s = (FilterState *)work->w;
    const double alpha = P_TAU > 0.0 ? 1.0 - exp(-P_PERIOD / P_TAU) : 1.0;
    const double x = u[U_X];
    (void)t;
    (void)why;
    (void)len;
    s->y = s->started ? s->y + alpha * (x - s->y) : x;
    s->started = 1;
    y[Y_Y] = s->y;
    return 0;
}
