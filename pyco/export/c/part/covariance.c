/* The covariance monitor (pyco/components/covariance.py): the sample covariance (1/(N-1)) of
 * the last `window` pairs (thrust, theta), paired by `method`:
 *   0 aligned     each thrust with the theta captured pairing_offset periods after it
 *                 (the receiver knows the capture time from theta_stamp);
 *   1 current     each thrust with the latest measurement the monitor saw;
 *   2 theta_past  cov(theta[k - lag], theta[k]).
 * The same pairing, in the same order of operations, as the Python monitor. */

#define THRUST_HISTORY 4096 /* thrusts kept for the pairing (the Python deque's maxlen) */
#define PENDING_MAX 4096    /* measurements waiting for the thrust of their instant */

typedef struct {
    size_t cap, head, count;
    double *a, *b; /* two values per entry (b may be NULL) */
} Ring;

typedef struct {
    Ring xy;      /* the pairs of the window: a = thrust (or past theta), b = theta */
    Ring thrusts; /* a = stamp, b = thrust */
    Ring pending; /* a = stamp, b = theta */
    Ring hist;    /* theta_past: the last lag + 1 measurements */
    int has_last;
    double last_stamp;
} CovState;

static void ring_push(Ring *r, double a, double b) {
    size_t k;
    if (r->count == r->cap) { /* full: drop the oldest (a deque with maxlen) */
        r->head = (r->head + 1) % r->cap;
        r->count--;
    }
    k = (r->head + r->count) % r->cap;
    r->a[k] = a;
    if (r->b) r->b[k] = b;
    r->count++;
}

static size_t ring_at(const Ring *r, size_t i) { return (r->head + i) % r->cap; }

static void ring_pop_front(Ring *r) {
    r->head = (r->head + 1) % r->cap;
    r->count--;
}

static size_t layout(const PartParams *p, CovState *s) {
    const size_t window = (size_t)I_WINDOW, hist = (size_t)I_LAG + 1;
    size_t doubles = 2 * window + 2 * THRUST_HISTORY + 2 * PENDING_MAX + hist;
    if (s) {
        double *w = (double *)(s + 1);
        s->xy.cap = window;
        s->xy.a = w;
        s->xy.b = w + window;
        w += 2 * window;
        s->thrusts.cap = THRUST_HISTORY;
        s->thrusts.a = w;
        s->thrusts.b = w + THRUST_HISTORY;
        w += 2 * THRUST_HISTORY;
        s->pending.cap = PENDING_MAX;
        s->pending.a = w;
        s->pending.b = w + PENDING_MAX;
        w += 2 * PENDING_MAX;
        s->hist.cap = hist;
        s->hist.a = w;
        s->hist.b = NULL;
    }
    return sizeof(CovState) + doubles * sizeof(double);
}

#define PART_WORK_SIZE
static size_t part_work_size(const PartParams *p) { return layout(p, NULL); }

#define PART_RELOCATE
static void part_relocate(const PartParams *p, PartWork *work) { layout(p, (CovState *)work->w); }

#define PART_RESET
static void part_reset(const PartParams *p, PartWork *work) {
    CovState *s = (CovState *)work->w;
    memset(s, 0, sizeof(*s));
    layout(p, s);
}

static double sample_cov(const Ring *r) {
    size_t i;
    const size_t n = r->count;
    double mx = 0.0, my = 0.0, sum = 0.0;
    for (i = 0; i < n; i++) mx += r->a[ring_at(r, i)];
    mx /= (double)n;
    for (i = 0; i < n; i++) my += r->b[ring_at(r, i)];
    my /= (double)n;
    for (i = 0; i < n; i++) {
        const size_t k = ring_at(r, i);
        sum += (r->a[k] - mx) * (r->b[k] - my);
    }
    return sum / (double)(n - 1);
}

static void pair(CovState *s, double shift) {
    Ring *th = &s->thrusts, *pend = &s->pending;
    while (pend->count && th->count
           && th->a[ring_at(th, th->count - 1)] >= pend->a[pend->head] - shift - 1e-9) {
        const double stamp = pend->a[pend->head], theta = pend->b[pend->head];
        /* the thrust applied at stamp - shift: the latest one computed at or before it */
        const double s_thrust = stamp - shift + 1e-9;
        size_t i = th->count;
        ring_pop_front(pend);
        while (i-- > 0) {
            const size_t k = ring_at(th, i);
            if (th->a[k] <= s_thrust) {
                ring_push(&s->xy, th->b[k], theta);
                break;
            }
        }
    }
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    CovState *s = (CovState *)work->w;
    const double thrust = u[U_THRUST], tstamp = u[U_THRUST_STAMP];
    const double theta = u[U_THETA], theta_stamp = u[U_THETA_STAMP];
    if (I_METHOD == 2) {
        ring_push(&s->hist, theta, 0.0);
        if (s->hist.count > (size_t)I_LAG) ring_push(&s->xy, s->hist.a[s->hist.head], theta);
    } else {
        const double shift = I_METHOD == 0 ? (double)I_PAIRING_OFFSET * P_PERIOD : 0.0;
        const double stamp = I_METHOD == 0 ? theta_stamp : t;
        if (!s->thrusts.count || tstamp > s->thrusts.a[ring_at(&s->thrusts, s->thrusts.count - 1)]) {
            ring_push(&s->thrusts, tstamp, thrust);
        }
        if (!s->has_last || stamp > s->last_stamp) {
            if (s->pending.count == s->pending.cap) {
                snprintf(why, len, "more than %d measurements wait for the thrust of their "
                         "instant: is thrust_stamp connected?", PENDING_MAX);
                return -1;
            }
            ring_push(&s->pending, stamp, theta);
            s->has_last = 1;
            s->last_stamp = stamp;
        }
        pair(s, shift);
    }
    y[Y_PAIRS] = (double)s->xy.count;
    y[Y_COV] = s->xy.count < (size_t)I_WINDOW ? 0.0 : sample_cov(&s->xy);
    return 0;
}
