/* The timing shared by the tight loops of bench/ (loop_common.h for the RR arm, chain_loop_common.h
 * for n-joint chains): median of repeated timed passes, and TIME_LOOP.  The including header
 * defines state_t, states, NSTATES, MAX_REPEATS and warmup_sink first. */
#ifndef RRARM_BENCH_TIMING_H
#define RRARM_BENCH_TIMING_H

#include <stdlib.h>
#include <stdio.h>
#include <time.h>

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp_double(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static double median(double* x, int n) {
  qsort(x, (size_t)n, sizeof(double), cmp_double);
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

/* Time the body (the variadic arguments: they use the state `st` and add to `sum`) over `calls`
 * calls, `repeats` times; print the median ns per call and the checksum of the first repeat.
 * An untimed warm-up pass over all the states comes first. */
#define TIME_LOOP(NAME, ...)                                                      \
  do {                                                                            \
    double t_rep[MAX_REPEATS], checksum = 0.0;                                    \
    {                                                                             \
      double sum = 0.0;                                                           \
      for (long k = 0; k < NSTATES; ++k) {                                    \
        const state_t* st = &states[k & (NSTATES - 1)];                           \
        __VA_ARGS__;                                                              \
      }                                                                           \
      warmup_sink = sum;                                                          \
    }                                                                             \
    for (int rep = 0; rep < repeats; ++rep) {                                     \
      double sum = 0.0;                                                           \
      double t0 = now_ns();                                                       \
      for (long k = 0; k < calls; ++k) {                                          \
        const state_t* st = &states[k & (NSTATES - 1)];                           \
        __VA_ARGS__;                                                              \
      }                                                                           \
      t_rep[rep] = (now_ns() - t0) / (double)calls;                               \
      if (rep == 0) checksum = sum;                                               \
    }                                                                             \
    printf("%s %.3f %.17g\n", NAME, median(t_rep, repeats), checksum);            \
    fflush(stdout);                                                               \
  } while (0)

#endif
