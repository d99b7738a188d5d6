/* The stability-based height (pyco/components/estimators.py): z_hat = a K + b, with a and b
 * from a calibration of the same loop. */

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    (void)work;
    (void)t;
    (void)why;
    (void)len;
    y[Y_Z_HAT] = P_A * u[U_GAIN] + P_B;
    return 0;
}
