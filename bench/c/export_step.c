/* Time the step of an exported controller (rrarm-export; bench/export.py): `calls` steps on a
 * trajectory of varying states, each call timed with clock_gettime; prints the median, percentiles
 * and maximum ns per call (the timer's own cost, timed alike on an empty body, subtracted), the mean
 * of an untimed pass, and a checksum of the torques.
 *   export_step CALLS */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "rrarm_ctrl.h"

#define NSTATES 4096

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double at(double *sorted, long n, double p) { return sorted[(long)(p * (double)(n - 1))]; }

int main(int argc, char **argv) {
  long calls = argc > 1 ? atol(argv[1]) : 1000000, k;
  int i;
  double *q = malloc(sizeof(double) * NSTATES * RRARM_CTRL_N), *qd = malloc(sizeof(double) * NSTATES * RRARM_CTRL_N);
  double *dt = malloc(sizeof(double) * (size_t)calls), *empty = malloc(sizeof(double) * (size_t)calls);
  double tau[RRARM_CTRL_N], checksum = 0.0, t0, overhead, mean;
  void *mem = malloc(rrarm_ctrl_size());
  if (!q || !qd || !dt || !empty || !mem || rrarm_ctrl_init(mem, NULL) != RRARM_CTRL_OK) return 1;
  for (k = 0; k < NSTATES; ++k)          /* a smooth path with one frequency per joint, and noise */
    for (i = 0; i < RRARM_CTRL_N; ++i) {
      double w = 0.7 + 0.37 * i, s = (double)k * 1e-3;
      q[k * RRARM_CTRL_N + i] = 0.5 * sin(w * s) + 1e-3 * ((double)rand() / RAND_MAX - 0.5);
      qd[k * RRARM_CTRL_N + i] = 0.5 * w * cos(w * s) + 1e-2 * ((double)rand() / RAND_MAX - 0.5);
    }
  for (k = 0; k < calls; ++k) {           /* the timer alone */
    t0 = now_ns();
    empty[k] = now_ns() - t0;
  }
  for (k = 0; k < calls; ++k) {
    long s = k & (NSTATES - 1);
    t0 = now_ns();
    if (rrarm_ctrl_step(mem, (double)k * RRARM_CTRL_PERIOD, q + s * RRARM_CTRL_N, qd + s * RRARM_CTRL_N, tau)) return 2;
    dt[k] = now_ns() - t0;
    checksum += tau[0];
  }
  rrarm_ctrl_init(mem, NULL);
  t0 = now_ns();
  for (k = 0; k < calls; ++k) {
    long s = k & (NSTATES - 1);
    if (rrarm_ctrl_step(mem, (double)k * RRARM_CTRL_PERIOD, q + s * RRARM_CTRL_N, qd + s * RRARM_CTRL_N, tau)) return 2;
    checksum += tau[0];
  }
  mean = (now_ns() - t0) / (double)calls;
  qsort(empty, (size_t)calls, sizeof(double), cmp);
  qsort(dt, (size_t)calls, sizeof(double), cmp);
  overhead = at(empty, calls, 0.5);
  printf("median %.1f\np99 %.1f\np999 %.1f\np9999 %.1f\nmax %.1f\nmean %.1f\noverhead %.1f\nchecksum %.17g\n",
         at(dt, calls, 0.5) - overhead, at(dt, calls, 0.99) - overhead, at(dt, calls, 0.999) - overhead,
         at(dt, calls, 0.9999) - overhead, dt[calls - 1] - overhead, mean, overhead, checksum);
  free(q); free(qd); free(dt); free(empty); free(mem);
  return 0;
}
