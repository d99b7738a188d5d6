/* The landing supervisor (pyco/components/supervisor.py): hover (phase 0), landing (1),
 * final landing (2).  The hover ends when cov >= start_cov (with has_start_cov) or when the
 * hover criterion holds over the last hold_time (the mean covariance error of the hold and of
 * each of its halves within epsilon, the gain's range within gain_tolerance of its mean, the
 * mean theta within theta_tolerance of 0), not before min_hover_time; without a landing the
 * Python run then stops ("converged"): the FMU raises its output converged and keeps hovering.
 * The landing ramps theta_ref to landing_theta_ref over ramp_time; it ends (final landing)
 * when the gain drops to gain_min or an oscillation is detected. */

#define HOVER 0
#define LANDING 1
#define FINAL 2

typedef struct {
    int phase, converged, has_landing_time;
    double landing_time;
    size_t hold, head, count;
    double *e, *gain, *theta; /* the last `hold` samples of the hover */
} SupervisorState;

static size_t hold_samples(const PartParams *p) {
    const double n = floor(P_HOLD_TIME / P_PERIOD + 1e-9) + 1.0;
    return n > 1.0 ? (size_t)n : 1u;
}

#define PART_CHECK
static int part_check(const PartParams *p, char *why, size_t len) {
    if (P_HOLD_TIME / P_PERIOD > 1e7) {
        snprintf(why, len, "hold_time = %.17g s is more than 1e7 periods", P_HOLD_TIME);
        return -1;
    }
    return 0;
}

#define PART_WORK_SIZE
static size_t part_work_size(const PartParams *p) {
    return sizeof(SupervisorState) + 3 * hold_samples(p) * sizeof(double);
}

#define PART_RELOCATE
static void part_relocate(const PartParams *p, PartWork *work) {
    SupervisorState *s = (SupervisorState *)work->w;
    s->hold = hold_samples(p);
    s->e = (double *)(s + 1);
    s->gain = s->e + s->hold;
    s->theta = s->gain + s->hold;
}

#define PART_RESET
static void part_reset(const PartParams *p, PartWork *work) {
    SupervisorState *s = (SupervisorState *)work->w;
    memset(s, 0, sizeof(*s));
    part_relocate(p, work);
}

static void hover_outputs(const PartParams *p, double *y) {
    y[Y_THETA_REF] = 0.0;
    y[Y_COV_REF] = P_HOVER_COV_REF;
    y[Y_PHASE] = (double)HOVER;
    y[Y_I] = P_HOVER_I;
    y[Y_ADAPT] = 1.0;
}

#define PART_INITIAL_OUTPUTS
static void part_initial_outputs(const PartParams *p, double *y) {
    hover_outputs(p, y);
    y[Y_CONVERGED] = 0.0;
}

/* mean of the samples i0 .. i1-1 (oldest first) of one column */
static double mean_of(const SupervisorState *s, const double *col, size_t i0, size_t i1) {
    double sum = 0.0;
    size_t i;
    for (i = i0; i < i1; i++) sum += col[(s->head + i) % s->hold];
    return sum / (double)(i1 - i0);
}

static int converged(const PartParams *p, const SupervisorState *s) {
    const size_t n = s->count;
    size_t half, i;
    double mean_gain, lo, hi;
    if (n < s->hold) return 0;
    if (s->hold == 1) return fabs(s->e[(s->head + n - 1) % s->hold]) < P_EPSILON;
    half = n / 2;
    if (fabs(mean_of(s, s->e, 0, n)) >= P_EPSILON) return 0;
    if (fabs(mean_of(s, s->e, 0, half)) >= P_EPSILON) return 0;
    if (fabs(mean_of(s, s->e, half, n)) >= P_EPSILON) return 0;
    mean_gain = mean_of(s, s->gain, 0, n);
    lo = hi = s->gain[s->head];
    for (i = 1; i < n; i++) {
        const double g = s->gain[(s->head + i) % s->hold];
        if (g < lo) lo = g;
        if (g > hi) hi = g;
    }
    if (mean_gain <= 0.0 || (hi - lo) > P_GAIN_TOLERANCE * mean_gain) return 0;
    return fabs(mean_of(s, s->theta, 0, n)) <= P_THETA_TOLERANCE;
}

static void push(SupervisorState *s, double e, double gain, double theta) {
    size_t k;
    if (s->count == s->hold) {
        s->head = (s->head + 1) % s->hold;
        s->count--;
    }
    k = (s->head + s->count) % s->hold;
    s->e[k] = e;
    s->gain[k] = gain;
    s->theta[k] = theta;
    s->count++;
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    SupervisorState *s = (SupervisorState *)work->w;
    const double cov = u[U_COV], gain = u[U_GAIN];
    (void)why;
    (void)len;
    if (s->phase == HOVER) {
        int done;
        push(s, P_HOVER_COV_REF - cov, gain, u[U_THETA]);
        done = B_HAS_START_COV ? cov >= P_START_COV : converged(p, s);
        if (done && t >= P_MIN_HOVER_TIME) {
            if (B_LANDING) {
                s->phase = LANDING;
                s->has_landing_time = 1;
                s->landing_time = t;
            } else {
                s->converged = 1;
            }
        }
    } else if (s->phase == LANDING && (gain <= P_GAIN_MIN || u[U_DETECTED] > 0.5)) {
        s->phase = FINAL;
    }
    y[Y_CONVERGED] = s->converged ? 1.0 : 0.0;
    y[Y_FINAL_LANDING] = s->phase == FINAL ? 1.0 : 0.0;  /* latched: phase 2 is never left */
    if (s->phase == HOVER) {
        hover_outputs(p, y);
        return 0;
    }
    {
        double ref = P_LANDING_THETA_REF;
        if (P_RAMP_TIME > 0.0 && s->has_landing_time) {
            double f = (t - s->landing_time) / P_RAMP_TIME;
            if (1.0 < f) f = 1.0;
            ref *= f;
        }
        y[Y_THETA_REF] = ref;
        y[Y_COV_REF] = P_LANDING_COV_REF;
        y[Y_PHASE] = (double)s->phase;
        y[Y_I] = P_LANDING_I;
        y[Y_ADAPT] = I_LANDING_METHOD == 1 ? 0.0 : 1.0;
    }
    return 0;
}
