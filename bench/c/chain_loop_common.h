/* The n-joint twin of loop_common.h for bench/robots.py: NDOF (a compile-time constant) joints,
 * NSTATES pseudo-random states from the same LCG, the same TIME_LOOP and output format
 * (name median_ns_per_call checksum), and the physical parameters P (m, L, lc, I, g, d; n each,
 * g one) passed on the command line after CALLS REPEATS, so the C and C++ loops evaluate the same
 * robot at the same states. */
#ifndef RRARM_BENCH_CHAIN_LOOP_COMMON_H
#define RRARM_BENCH_CHAIN_LOOP_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#ifndef NDOF
#error "compile with -DNDOF=n"
#endif
#define NSTATES (1L << 16)
#define MAX_REPEATS 64
#define NPAR (5 * NDOF + 1)

typedef struct { double q[NDOF], qd[NDOF], u[NDOF], a[NDOF]; } state_t;

static state_t* states;
static double P[NPAR];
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

/* ./loop CALLS REPEATS p_1 ... p_NPAR */
static void parse_args(int argc, char** argv, long* calls, int* repeats) {
  if (argc != 3 + NPAR) { fprintf(stderr, "usage: %s CALLS REPEATS and %d parameters\n", argv[0], NPAR); exit(2); }
  *calls = atol(argv[1]);
  *repeats = atoi(argv[2]);
  if (*calls < 1) *calls = 1;
  if (*repeats < 1) *repeats = 1;
  if (*repeats > MAX_REPEATS) *repeats = MAX_REPEATS;
  for (int i = 0; i < NPAR; ++i) P[i] = atof(argv[3 + i]);
}

#include "timing.h"

#endif
