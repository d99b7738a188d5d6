/* The envelope of the experiment (pyco/components/envelope.py).  pyco's envelope stops a run
 * with stop reason "runaway"; an FMU cannot stop its importer's run, so this part latches
 * the stop into its outputs instead: runaway = 1 from the sample that left the envelope on,
 * cause = its code (1 height, 2 gain_sign, 3 gain; 0 inside), runaway_time = that sample's
 * time (0 before).  An importer reads the run as pyco's up to runaway_time and discards the
 * rest (docs/ssp.md).  The checks, in the order of the Python envelope:
 *   height     z > height_factor max(z0, 0) + height_margin (z0: z at the first sample, or
 *              z_start_value with has_z_start: the plant's z0, set by pyco export)
 *   gain_sign  (negative_gain, watch_gain) gain < 0
 *   gain       (watch_gain) gain <= gain_floor for at least gain_time (less 1e-9 s)
 *              while |vz| >= drift_speed
 * After the stop the part no longer evaluates (the Python envelope returns at once). */

#define ENVELOPE_HEIGHT 1.0
#define ENVELOPE_GAIN_SIGN 2.0
#define ENVELOPE_GAIN 3.0

typedef struct {
    int started, stopped, low;
    double z_start, limit, low_since;
    double cause, time;
} EnvelopeState;
#define PART_STATE EnvelopeState

static void envelope_stop(EnvelopeState *s, double t, double cause) {
    s->stopped = 1;
    s->cause = cause;
    s->time = t;
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    EnvelopeState *s = (EnvelopeState *)work->w;
    const double z = u[U_Z], vz = u[U_VZ], gain = u[U_GAIN];
    (void)why;
    (void)len;
    if (!s->stopped) {
        if (!s->started) {
            s->started = 1;
            s->z_start = B_HAS_Z_START ? P_Z_START_VALUE : z;
            s->limit = P_HEIGHT_FACTOR * (s->z_start > 0.0 ? s->z_start : 0.0) + P_HEIGHT_MARGIN;
        }
        if (z > s->limit) {
            envelope_stop(s, t, ENVELOPE_HEIGHT);
        } else if (B_WATCH_GAIN && B_NEGATIVE_GAIN && gain < 0.0) {
            envelope_stop(s, t, ENVELOPE_GAIN_SIGN);
        } else if (B_WATCH_GAIN) {
            if (gain > P_GAIN_FLOOR) {
                s->low = 0;
            } else {
                if (!s->low) {
                    s->low = 1;
                    s->low_since = t;
                }
                if (t - s->low_since >= P_GAIN_TIME - 1e-9 && fabs(vz) >= P_DRIFT_SPEED)
                    envelope_stop(s, t, ENVELOPE_GAIN);
            }
        }
    }
    y[Y_RUNAWAY] = s->stopped ? 1.0 : 0.0;
    y[Y_CAUSE] = s->cause;
    y[Y_RUNAWAY_TIME] = s->time;
    y[Y_Z_START] = s->z_start;
    y[Y_HEIGHT_LIMIT] = s->limit;
    return 0;
}
