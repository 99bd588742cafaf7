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
#include "states.h"

static double P[NPAR];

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
