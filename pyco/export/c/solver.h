/* pyco FMI glue: the Co-Simulation integrator.
 *
 * Embedded Runge-Kutta pair of Dormand and Prince, order 5(4), with error
 * control (relative and absolute tolerance), first-same-as-last stages and
 * a step-size controller.  The inputs are held constant over the
 * communication step (zero-order hold) and the last sub-step is shortened
 * so that the integration lands exactly on the end of the step.
 */
#ifndef PYCO_SOLVER_H
#define PYCO_SOLVER_H

#include "model.h"

typedef struct {
    double h;           /* step size proposed for the next sub-step, 0 = unknown */
    unsigned long steps;    /* accepted sub-steps since instantiation */
    unsigned long rejected; /* rejected sub-steps since instantiation */
} Solver;

/* Integrate the states of m from t0 to t1 (inputs held).  On success m's
   states hold x(t1) and 0 is returned; on failure a message is written to
   message (of size len) and -1 is returned, the states are left at x(t0). */
int solver_integrate(ModelData *m, Solver *s, double t0, double t1, double tolerance,
                     char *message, size_t len);

#endif
