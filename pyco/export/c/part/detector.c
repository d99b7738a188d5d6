/* The oscillation detector (pyco/components/detector.py): detected = 1 from the first sample
 * with cov > cov_threshold and theta > theta_threshold on.  The Python detector records the
 * height, gain and time of the detection in an event (and stops the run); the FMU holds them
 * in the outputs detection_height, detection_gain and detection_time (0 before). */

typedef struct {
    int detected;
    double height, gain, time;
} DetectorState;
#define PART_STATE DetectorState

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
