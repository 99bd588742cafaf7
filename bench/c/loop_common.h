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

#ifndef NSTATES
#define NSTATES (1L << 16)   /* a power of two (the loop index is masked) */
#endif
#define MAX_REPEATS 64

/* Per state: q[2], qd[2], u[2] (tau / qdd / qrd), a[2] (qrdd). */
typedef struct { double q[2], qd[2], u[2], a[2]; } state_t;

static state_t* states;
static volatile double warmup_sink;   /* where the untimed warm-up pass puts its sum */

/* Paper defaults (docs/design.md §2): m1 m2 L1 L2 lc1 lc2 I1 I2 g d1 d2. */
static const double P[11] = {10.0, 2.5, 1.0, 0.5, 0.5, 0.25, 10.0 / 12, 2.5 * 0.25 / 12, 9.81, 0.0, 0.0};

static double lcg_uniform(unsigned long long* s, double lo, double hi) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return lo + (hi - lo) * (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

static void make_states(void) {
  unsigned long long s = 12345;
  states = (state_t*)malloc(sizeof(state_t) * NSTATES);
  if (!states) { fprintf(stderr, "out of memory\n"); exit(1); }
  for (long k = 0; k < NSTATES; ++k) {
    for (int i = 0; i < 2; ++i) {
      states[k].q[i] = lcg_uniform(&s, -3.14159, 3.14159);
      states[k].qd[i] = lcg_uniform(&s, -2.0, 2.0);
      states[k].u[i] = lcg_uniform(&s, -20.0, 20.0);
      states[k].a[i] = lcg_uniform(&s, -5.0, 5.0);
    }
  }
}

static void parse_args(int argc, char** argv, long* calls, int* repeats) {
  *calls = argc > 1 ? atol(argv[1]) : 1000000;
  *repeats = argc > 2 ? atoi(argv[2]) : 7;
  if (*calls < 1) *calls = 1;
  if (*repeats < 1) *repeats = 1;
  if (*repeats > MAX_REPEATS) *repeats = MAX_REPEATS;
}

#include "timing.h"

#endif
