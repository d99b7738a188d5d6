/* The stability-based height (pyco/components/estimators.py): z_hat = a K + b, with a and b
 * from a calibration of the same loop. */

static int part_check(const PartParams *p, char *why, size_t len) {
    (void)p;
    (void)why;
    (void)len;
    return 0;
}

static size_t part_work_size(const PartParams *p) {
    (void)p;
    return 0;
}

static void part_reset(const PartParams *p, PartWork *work) {
    (void)p;
    (void)work;
}

static void part_initial_outputs(const PartParams *p, double *y) {
    (void)p;
    y[Y_Z_HAT] = 0.0;
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    (void)work;
    (void)t;
    (void)why;
    (void)len;
    y[Y_Z_HAT] = P_A * u[U_GAIN] + P_B;
    return 0;
}
