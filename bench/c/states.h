/* The states both tight loops walk (loop_common.h for the RR arm, chain_loop_common.h for n-joint
 * chains): NSTATES pseudo-random states of NDOF joints from a fixed LCG, so that every driver --
 * generated C or Pinocchio C++ -- evaluates exactly the same ones.  The includer defines NDOF. */
#ifndef RRARM_BENCH_STATES_H
#define RRARM_BENCH_STATES_H

#include <stdio.h>
#include <stdlib.h>

#ifndef NDOF
#error "define NDOF before including states.h"
#endif
#ifndef NSTATES
#define NSTATES (1L << 16)   /* a power of two (the loop index is masked) */
#endif
#define MAX_REPEATS 64
#define NPAR (5 * NDOF + 1)

typedef struct { double q[NDOF], qd[NDOF], u[NDOF], a[NDOF]; } state_t;

static state_t* states;
static volatile double warmup_sink;

static double lcg_uniform(unsigned long long* s, double lo, double hi) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return lo + (hi - lo) * (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

static void make_states(void) {
  unsigned long long s = 12345;
  states = (state_t*)malloc(sizeof(state_t) * NSTATES);
  if (!states) { fprintf(stderr, "out of memory\n"); exit(1); }
  for (long k = 0; k < NSTATES; ++k)
    for (int i = 0; i < NDOF; ++i) {
      states[k].q[i] = lcg_uniform(&s, -3.14159, 3.14159);
      states[k].qd[i] = lcg_uniform(&s, -2.0, 2.0);
      states[k].u[i] = lcg_uniform(&s, -20.0, 20.0);
      states[k].a[i] = lcg_uniform(&s, -5.0, 5.0);
    }
}

#endif
