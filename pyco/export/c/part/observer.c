/* The ideal observer (pyco/components/observer.py): theta_z = vz / z and, planar,
 * theta_x = vx / z, each plus Gaussian noise of standard deviation noise_std drawn from
 * numpy's default_rng(seed) (rng.h: the same numbers as the Python observer).  stamp is the
 * time the observation was taken.  With has_start the first sample observes z_start, vz_start
 * and vx_start (the plant's initial outputs, set by pyco export) instead of its inputs. */
#include "rng.h"

typedef struct {
    Pcg64 rng;
    int fired;
} ObserverState;
#define PART_STATE ObserverState

#define PART_RESET
static void part_reset(const PartParams *p, PartWork *work) {
    ObserverState *s = (ObserverState *)work->w;
    pcg64_seed(&s->rng, (uint64_t)P_SEED);
    s->fired = 0;
}

static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len) {
    ObserverState *s = (ObserverState *)work->w;
    /* the first sample with has_start: the plant's initial outputs, not the inputs */
    const int given = B_HAS_START && !s->fired;
    const double z = given ? P_Z_START : u[U_Z];
    const double vz = given ? P_VZ_START : u[U_VZ], vx = given ? P_VX_START : u[U_VX];
    double tz = 0.0, tx = 0.0;
    (void)why;
    (void)len;
    s->fired = 1;
    /* z = 0 exactly: theta = v / z is not defined; an importer that starts every input at 0
       (FMPy's simulate_ssp does) gets theta = 0 plus the noise, so the noise stays in step */
    if (z != 0.0) tz = vz / z;
    if (P_NOISE_STD != 0.0) tz += pcg64_normal(&s->rng) * P_NOISE_STD;
    if (B_PLANAR) {
        if (z != 0.0) tx = vx / z;
        if (P_NOISE_STD != 0.0) tx += pcg64_normal(&s->rng) * P_NOISE_STD;
    }
    y[Y_THETA_Z] = tz;
    y[Y_THETA_X] = tx;
    y[Y_STAMP] = t;
    return 0;
}
