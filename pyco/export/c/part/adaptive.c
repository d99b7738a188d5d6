/* The adaptive gain (pyco/components/adaptive.py), the paper's law relative to the gain:
 *   e = cov_ref - cov (through the error safeguards),
 *   K = K' + P K' e,  K'(t+T) = K' + I K' e  [x exp(theta_ref T) with the feed-forward],
 *   K' through the gain-state safeguards;
 * with the covariance loop off (adapt < 0.5): K = K', K'(t+T) = K' exp(theta_ref T).
 *
 * The safeguards are two small stages, each a list of options applied in order, so that an
 * option is one parameter in pyco/export/parts.py (ADAPTIVE) and one `if` here:
 *   limit_error  error_clip (|e| <= error_clip), error_max (e <= error_max),
 *                error_min (e >= error_min)
 *   limit_state  gain_min <= K' <= gain_max
 * and the gain used K is floored at used_gain_min (with the covariance loop on). */

typedef struct {
    double state; /* the gain state K' */
} AdaptiveState;
#define PART_STATE AdaptiveState

#define PART_CHECK
static int part_check(const PartParams *p, char *why, size_t len) {
    if (B_HAS_GAIN_MAX && !(P_GAIN_MIN < P_GAIN_MAX)) {
        snprintf(why, len, "gain_min = %.17g >= gain_max = %.17g, expected gain_min < gain_max",
                 P_GAIN_MIN, P_GAIN_MAX);
        return -1;
    }
    if (B_HAS_ERROR_MIN && B_HAS_ERROR_MAX && P_ERROR_MIN > P_ERROR_MAX) {
        snprintf(why, len, "error_min = %.17g > error_max = %.17g, expected error_min <= error_max",
                 P_ERROR_MIN, P_ERROR_MAX);
        return -1;
    }
    return 0;
}

#define PART_RESET
static void part_reset(const PartParams *p, PartWork *work) {
    ((AdaptiveState *)work->w)->state = P_GAIN0;
}

#define PART_INITIAL_OUTPUTS
static void part_initial_outputs(const PartParams *p, double *y) {
    y[Y_GAIN] = P_GAIN0;
    y[Y_GAIN_STATE] = P_GAIN0;
    y[Y_COV_ERROR] = 0.0;
}

/* the safeguards of the covariance error, in order */
static double limit_error(const PartParams *p, double e) {
    if (B_HAS_ERROR_CLIP) {
        if (-P_ERROR_CLIP > e) e = -P_ERROR_CLIP;
        if (P_ERROR_CLIP < e) e = P_ERROR_CLIP;
    }
    if (B_HAS_ERROR_MAX && e > P_ERROR_MAX) e = P_ERROR_MAX;
    if (B_HAS_ERROR_MIN && e < P_ERROR_MIN) e = P_ERROR_MIN;
    return e;
}

/* the safeguards of the gain state, in order */
static double limit_state(const PartParams *p, double k) {
    if (P_GAIN_MIN > k) k = P_GAIN_MIN;
    if (B_HAS_GAIN_MAX && P_GAIN_MAX < k) k = P_GAIN_MAX;
    return k;
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    AdaptiveState *s = (AdaptiveState *)work->w;
    const double k = s->state;
    const double e = limit_error(p, u[U_COV_REF] - u[U_COV]);
    double next;
    (void)t;
    (void)why;
    (void)len;
    y[Y_COV_ERROR] = e;
    y[Y_GAIN_STATE] = k;
    if (u[U_ADAPT] < 0.5) { /* covariance loop off: the exponential schedule of the descent */
        s->state = limit_state(p, k * exp(u[U_THETA_REF] * P_PERIOD));
        y[Y_GAIN] = k;
        return 0;
    }
    y[Y_GAIN] = k + P_P * k * e;
    if (B_HAS_USED_GAIN_MIN && y[Y_GAIN] < P_USED_GAIN_MIN) y[Y_GAIN] = P_USED_GAIN_MIN;
    next = k + u[U_I] * k * e;
    if (B_FEEDFORWARD) next *= exp(u[U_THETA_REF] * P_PERIOD);
    s->state = limit_state(p, next);
    return 0;
}
