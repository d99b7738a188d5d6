/* pyco FMI glue: the Co-Simulation integrator.
 *
 * Embedded Runge-Kutta pair of Dormand and Prince, order 5(4), with error
 * control (relative and absolute tolerance), first-same-as-last stages, a
 * step-size controller and Hairer's dense output of order 4.  The inputs are
 * held constant over the communication step (zero-order hold) and the last
 * sub-step is shortened so that the integration lands exactly on the end of
 * the step.
 *
 * Events: the equations are integrated on the branches held in the model's
 * mode[] (smooth between events).  When an accepted sub-step ends with an
 * event indicator on the other side of its branch, the root is located on
 * the dense output of that sub-step, the sub-step is redone to end on the
 * root, the branch is switched there and the integration restarts (the
 * kink is never stepped across).
 */
#ifndef PYCO_SOLVER_H
#define PYCO_SOLVER_H

#include "model.h"

typedef struct {
    double h;               /* step size proposed for the next sub-step, 0 = unknown */
    unsigned long steps;    /* accepted sub-steps since instantiation */
    unsigned long rejected; /* rejected sub-steps since instantiation */
    unsigned long events;   /* branch switches located since instantiation */
} Solver;

/* Integrate the states of m from t0 to t1 (inputs held).  On success m's
   states hold x(t1) and 0 is returned; on failure a message is written to
   message (of size len) and -1 is returned, the states are left at x(t0). */
static int solver_integrate(ModelData *m, Solver *s, double t0, double t1, double tolerance,
                            char *message, size_t len);

#endif
