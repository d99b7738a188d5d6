/* The velocity-command controller of the robot (pyco/components/velocity.py):
 *   e = theta_ref - theta,  vz_cmd = K e, bounded by |vz_cmd| <= vz_cmd_max (the plant's). */

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    const double e = u[U_THETA_REF] - u[U_THETA];
    double v = u[U_GAIN] * e;
    (void)work;
    (void)why;
    (void)len;
    if (B_HAS_VZ_CMD_MAX) {
        if (v > P_VZ_CMD_MAX) v = P_VZ_CMD_MAX;
        else if (v < -P_VZ_CMD_MAX) v = -P_VZ_CMD_MAX;
    }
    y[Y_VZ_CMD] = v;
    y[Y_ERROR] = e;
    y[Y_STAMP] = t;
    return 0;
}
