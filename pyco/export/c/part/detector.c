/* The oscillation detector (pyco/components/detector.py): detected = 1 from the first sample
 * with cov > cov_threshold and theta > theta_threshold on.  The Python detector records the
 * height, gain and time of the detection in an event (and stops the run); the FMU holds them
 * in the outputs detection_height, detection_gain and detection_time (0 before). */

typedef struct {
    int detected;
    double height, gain, time;
} DetectorState;

static int part_check(const PartParams *p, char *why, size_t len) {
    (void)p;
    (void)why;
    (void)len;
    return 0;
}

static size_t part_work_size(const PartParams *p) {
    (void)p;
    return sizeof(DetectorState);
}

static void part_reset(const PartParams *p, PartWork *work) {
    (void)p;
    memset(work->w, 0, sizeof(DetectorState));
}

static void part_initial_outputs(const PartParams *p, double *y) {
    (void)p;
    y[Y_DETECTED] = 0.0;
    y[Y_DETECTION_HEIGHT] = 0.0;
    y[Y_DETECTION_GAIN] = 0.0;
    y[Y_DETECTION_TIME] = 0.0;
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    DetectorState *s = (DetectorState *)work->w;
    (void)why;
    (void)len;
    if (!s->detected && u[U_COV] > P_COV_THRESHOLD && u[U_THETA] > P_THETA_THRESHOLD) {
        s->detected = 1;
        s->height = u[U_Z];
        s->gain = u[U_GAIN];
        s->time = t;
    }
    y[Y_DETECTED] = s->detected ? 1.0 : 0.0;
    y[Y_DETECTION_HEIGHT] = s->height;
    y[Y_DETECTION_GAIN] = s->gain;
    y[Y_DETECTION_TIME] = s->time;
    return 0;
}
