/* pyco part glue: the interface between the FMI 2 Co-Simulation layer (part_fmi2.c) and the
 * algorithm of one discrete part (observer.c, controller.c, ...).
 *
 * The model-specific facts come from the generated "config.h": the part's name, the
 * instantiation token, the numbers of Real, Integer and Boolean parameters, of inputs and of
 * outputs, their names, defaults and ranges, and accessor macros (P_<NAME>, I_<NAME>,
 * B_<NAME>, U_<NAME>, Y_<NAME>).  Value references, one space per type:
 *   Real     0 .. NR-1 parameters | NR .. NR+NU-1 inputs | NR+NU .. NR+NU+NY-1 outputs
 *   Integer  0 .. NI-1 parameters
 *   Boolean  0 .. NB-1 parameters
 * The first two Real parameters of every part are its period and offset; the last NU are the
 * transport delays of its inputs (R_DELAY0 + input index).
 *
 * The algorithm file holds no FMI call: it sees its parameters, its inputs at a sample
 * instant and returns its outputs, exactly as the Python component of the same name
 * (pyco/components/) does; the glue fires it at t = offset + k period and holds its outputs.
 *
 * Everything is static: the glue is one translation unit (part_fmi2.c includes the
 * algorithm), so that only the FMI functions are exported.
 */
#ifndef PYCO_PART_H
#define PYCO_PART_H

#include <stddef.h>
#include "config.h"

#define PART_DIM(n) ((n) > 0 ? (n) : 1)

typedef struct {
    double r[PART_DIM(NR)];
    int i[PART_DIM(NI)];
    int b[PART_DIM(NB)];
} PartParams;

/* the memory of a part's internal state: `bytes` bytes (calloc-aligned), sized from the
   parameters */
typedef struct {
    void *w;
    size_t bytes;
} PartWork;

/* The algorithm defines part_step and whichever of the other four it needs, announcing each
 * with a macro before it: PART_CHECK, PART_WORK_SIZE, PART_RESET, PART_RELOCATE, PART_INITIAL_OUTPUTS.  The
 * glue supplies the rest: no check, the state `PART_STATE` (a struct type the algorithm may
 * #define: its size, zeroed by the reset) or none, and every output 0 before the first firing. */

/* 0 if the parameters are consistent, else writes why into why (of size len) */
static int part_check(const PartParams *p, char *why, size_t len);
/* number of bytes of state memory the part needs with these parameters */
static size_t part_work_size(const PartParams *p);
/* the initial internal state (called once when initialization ends) */
static void part_reset(const PartParams *p, PartWork *work);
/* point the state memory's own pointers into the block `work` holds now (after an FMU state was set:
 * the block is a copy; announced with PART_RELOCATE; none by default) */
static void part_relocate(const PartParams *p, PartWork *work);
/* outputs seen by other parts before this one first fires */
static void part_initial_outputs(const PartParams *p, double *y);
/* fire at time t with inputs u; write the outputs y; 0 on success, else writes why */
static int part_step(const PartParams *p, PartWork *work, double t, const double *u, double *y,
                     char *why, size_t len);

#endif
