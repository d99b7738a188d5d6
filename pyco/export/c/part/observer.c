/* The ideal observer (pyco/components/observer.py): theta_z = vz / z and, planar,
 * theta_x = vx / z, each plus Gaussian noise of standard deviation noise_std drawn from
 * numpy's default_rng(seed) (rng.h: the same numbers as the Python observer).  stamp is the
 * time the observation was taken. */
#include "rng.h"

typedef struct {
    Pcg64 rng;
} ObserverState;
#define PART_STATE ObserverState

#define PART_RESET
static void part_reset(const PartParams *p, PartWork *work) {
    ObserverState *s = (ObserverState *)work->w;
    pcg64_seed(&s->rng, (uint64_t)P_SEED);
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    ObserverState *s = (ObserverState *)work->w;
    const double z = u[U_Z];
    double tz = 0.0, tx = 0.0;
    (void)why;
    (void)len;
    /* z = 0 exactly: theta = v / z is not defined; an importer that starts every input at 0
       (FMPy's simulate_ssp does) gets theta = 0 plus the noise, so the noise stays in step */
    if (z != 0.0) tz = u[U_VZ] / z;
    if (P_NOISE_STD != 0.0) tz += pcg64_normal(&s->rng) * P_NOISE_STD;
    if (B_PLANAR) {
        if (z != 0.0) tx = u[U_VX] / z;
        if (P_NOISE_STD != 0.0) tx += pcg64_normal(&s->rng) * P_NOISE_STD;
    }
    y[Y_THETA_Z] = tz;
    y[Y_THETA_X] = tx;
    y[Y_STAMP] = t;
    return 0;
}
