/* The rejection of measurement jumps (pyco/components/filters.py, JumpLimiter): a sample x
 * that differs from the last accepted value y by more than jump_max is rejected and y moves
 * jump_step towards it (0: y is held); otherwise y = x.  The first sample is accepted.
 * rejected = 1 for a rejected sample, else 0. */

typedef struct {
    int started;
    double y;
} JumpState;
#define PART_STATE JumpState

#define PART_CHECK
static int part_check(const PartParams *p, char *why, size_t len) {
    if (!(P_JUMP_STEP < P_JUMP_MAX)) {
        snprintf(why, len, "jump_step = %.17g >= jump_max = %.17g, expected jump_step < jump_max",
                 P_JUMP_STEP, P_JUMP_MAX);
        return -1;
    }
    return 0;
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    JumpState *s = (JumpState *)work->w;
    const double x = u[U_X];
    (void)t;
    (void)why;
    (void)len;
    if (!s->started || fabs(x - s->y) <= P_JUMP_MAX) {
        s->started = 1;
        s->y = x;
        y[Y_Y] = x;
        y[Y_REJECTED] = 0.0;
        return 0;
    }
    s->y = s->y + copysign(P_JUMP_STEP, x - s->y);
    y[Y_Y] = s->y;
    y[Y_REJECTED] = 1.0;
    return 0;
}
