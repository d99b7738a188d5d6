/* The divergence controller (pyco/components/controller.py):
 *   e = theta_ref - theta,  u_z = K e + I integral(e dt),  thrust = m (g + u_z)
 * (axis x: no gravity), the thrust saturated to [thrust_min, thrust_max] with the integral
 * not updated while saturated; stamp is the time the thrust was computed. */

typedef struct {
    double integral;
} ControllerState;
#define PART_STATE ControllerState

#define PART_CHECK
static int part_check(const PartParams *p, char *why, size_t len) {
    if (B_HAS_THRUST_MIN && B_HAS_THRUST_MAX && !(P_THRUST_MIN < P_THRUST_MAX)) {
        snprintf(why, len, "thrust_min = %.17g >= thrust_max = %.17g, expected thrust_min < "
                 "thrust_max", P_THRUST_MIN, P_THRUST_MAX);
        return -1;
    }
    return 0;
}

static double gravity(const PartParams *p) { return I_AXIS == 0 ? P_G : 0.0; }

#define PART_INITIAL_OUTPUTS
static void part_initial_outputs(const PartParams *p, double *y) {
    y[Y_U] = 0.0;
    y[Y_THRUST] = P_MASS * gravity(p);
    y[Y_ERROR] = 0.0;
    y[Y_STAMP] = 0.0;
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    ControllerState *s = (ControllerState *)work->w;
    const double g = gravity(p);
    const double e = u[U_THETA_REF] - u[U_THETA];
    const double integral = s->integral + e * P_PERIOD; /* backward-Euler integral of e */
    const double ki = I_KIND == 1 ? P_INTEGRAL_GAIN : 0.0;
    double uz = u[U_GAIN] * e + ki * integral;
    double thrust = P_MASS * (g + uz);
    const double lo = B_HAS_THRUST_MIN ? P_THRUST_MIN : -HUGE_VAL;
    const double hi = B_HAS_THRUST_MAX ? P_THRUST_MAX : HUGE_VAL;
    (void)why;
    (void)len;
    if (thrust > hi || thrust < lo) {
        if (lo > thrust) thrust = lo;
        if (hi < thrust) thrust = hi;
        uz = thrust / P_MASS - g; /* saturated: the integral is not updated */
    } else {
        s->integral = integral;
    }
    y[Y_U] = uz;
    y[Y_THRUST] = thrust;
    y[Y_ERROR] = e;
    y[Y_STAMP] = t;
    return 0;
}
