/* Shared by the C (generated code) and C++ (Pinocchio) tight loops of bench/dynamics.py, so both
 * evaluate exactly the same states with the same timing and the same output format.
 *
 *   ./loop CALLS REPEATS     ->  one line per quantity:  name median_ns_per_call checksum
 *
 * States: NSTATES pseudo-random states (a fixed LCG, identical in both drivers), walked in order
 * and cycled.  There must be many: over a short cycle (1024 states) the branch predictor learns
 * the branches of libm's sin/cos for every state and the loop runs up to twice as fast as on
 * states it has not seen; 65536 states (4 MiB) are past what it can learn and still in cache
 * (2^20 states, 64 MiB, adds memory traffic instead).  The callee lives in another translation
 * unit or reads its input through memory, so nothing can be hoisted out of the loop.
 * The checksum (sum of every output entry) keeps the calls alive and lets the Python side check
 * that both drivers computed the same quantity. */
#ifndef RRARM_BENCH_LOOP_COMMON_H
#define RRARM_BENCH_LOOP_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define NDOF 2                /* the RR arm */
#include "states.h"

/* Paper defaults (docs/design.md §2): m1 m2 L1 L2 lc1 lc2 I1 I2 g d1 d2. */
static const double P[11] = {10.0, 2.5, 1.0, 0.5, 0.5, 0.25, 10.0 / 12, 2.5 * 0.25 / 12, 9.81, 0.0, 0.0};

static void parse_args(int argc, char** argv, long* calls, int* repeats) {
  *calls = argc > 1 ? atol(argv[1]) : 1000000;
  *repeats = argc > 2 ? atoi(argv[2]) : 7;
  if (*calls < 1) *calls = 1;
  if (*repeats < 1) *repeats = 1;
  if (*repeats > MAX_REPEATS) *repeats = MAX_REPEATS;
}

#include "timing.h"

#endif
