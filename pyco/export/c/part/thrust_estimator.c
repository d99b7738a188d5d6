/* The thrust-based height (pyco/components/estimators.py, van Breugel):
 *   z_hat = (thrust / m - g) / c^4 with c^2 = -theta_ref; held (valid = 0) while
 *   c^2 <= min_c2 (hover). */

typedef struct {
    double z;
} ThrustEstimatorState;
#define PART_STATE ThrustEstimatorState

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    ThrustEstimatorState *s = (ThrustEstimatorState *)work->w;
    const double c2 = -u[U_THETA_REF];
    (void)t;
    (void)why;
    (void)len;
    if (c2 <= P_MIN_C2) {
        y[Y_Z_HAT] = s->z;
        y[Y_VALID] = 0.0;
        return 0;
    }
    s->z = (u[U_THRUST] / P_MASS - P_G) / (c2 * c2);
    y[Y_Z_HAT] = s->z;
    y[Y_VALID] = 1.0;
    return 0;
}
