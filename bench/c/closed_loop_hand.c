/* The adaptive closed loops of scenarios/adaptive.yaml and scenarios/mrac.yaml written by hand in
 * C: the floor that bench/closed_loop.py compares rrarm's compiled path with.  No CasADi, no
 * generated code: the RR arm's H, C, G in closed form (link i: L_i, lc_i, m_i, I_i; gravity
 * along -y), the regressor Y of paper eqs. 21-22 (theta of eq. 22, with lc and I), the
 * Slotine-Li law (docs/design.md §3, corrected signs), the reference model of eq. 24, classical RK4.
 *
 *   ./closed_loop_hand STEPS STEPS_PER_SAMPLE < config
 *
 * config (whitespace-separated numbers, in this order):
 *   mode                      0 = sinusoid reference (adaptive.yaml), 1 = pulses + W_m (mrac.yaml)
 *   dt
 *   p[11]                     plant m1 m2 L1 L2 lc1 lc2 I1 I2 g d1 d2
 *   K_D[2] lam[2] Gamma[9]    diagonals of the gains
 *   x0[NX]                    initial state: q(2) qd(2) [y_m(2) yd_m(2)] theta_hat(9)
 *   mode 0: A[2] w[2]         q_d,i = A_i sin(w_i t)
 *   mode 1: per joint low high period width delay, then a_m1 a_m0 b_m
 *
 * Output: "ns_per_step <ns per step of the one timed run>" then "x <NX numbers, %.17g>" (the state
 * after STEPS steps).  A sample (the state) is stored every STEPS_PER_SAMPLE steps, as the
 * compiled path stores one, into a buffer allocated and touched before the clock starts.
 *
 * Written the way one would for this loop: the plant's parameter combinations are formed once,
 * one sin/cos per angle per RK4 stage shared by Y and the dynamics, the reference evaluated once
 * per distinct time of the step (t, t + h/2, t + h), the stage function inlined into the step (as
 * the generated step is one straight-line function; ~5% here).  Plain -O3, no -ffast-math.  Built with
 * -DANGLE_SUM, cos(q1 + q2) comes from the angle-sum identity instead of its own libm call. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NTH 9
#define NX_MAX 17

typedef struct {
  int mode, nx;
  double dt;
  /* plant, in closed form:  H11 = a + 2 b c2, H12 = d + b c2, H22 = d,
   * C qd = b s2 (-(2 qd1 qd2 + qd2^2), qd1^2),  G = (g1 c1 + g2 c12, g2 c12) */
  double a, b, d, g1, g2, D1, D2;
  double KD[2], lam[2], Gamma[NTH];
  double A[2], w[2];
  double low[2], high[2], period[2], width[2], delay[2];
  double am1, am0, bm;
} loop_t;

/* The reference at time t: mode 0 the desired (q_d, qd_d, qdd_d), mode 1 the command r. */
typedef struct { double q_d[2], qd_d[2], qdd_d[2], r[2]; } ref_t;

static inline __attribute__((always_inline)) ref_t reference(const loop_t* L, double t) {
  ref_t R;
  for (int i = 0; i < 2; ++i) {
    if (L->mode == 0) {
      double s = sin(L->w[i] * t), c = cos(L->w[i] * t);
      R.q_d[i] = L->A[i] * s;
      R.qd_d[i] = L->A[i] * L->w[i] * c;
      R.qdd_d[i] = -L->A[i] * L->w[i] * L->w[i] * s;
      R.r[i] = 0.0;
    } else {
      int on = t >= L->delay[i] && fmod(t - L->delay[i], L->period[i]) < L->width[i];
      R.r[i] = on ? L->high[i] : L->low[i];
    }
  }
  return R;
}

/* xdot = f(x, t): plant (q, qd), [reference model (y_m, yd_m)], theta_hat. */
static inline __attribute__((always_inline)) void rhs(const loop_t* L, const double* x, const ref_t* R, double* xdot) {
  const double q1 = x[0], q2 = x[1], qd1 = x[2], qd2 = x[3];
  const double* th = x + L->nx - NTH;
  double q_d[2], qd_d[2], qdd_d[2];
  if (L->mode == 0) {
    for (int i = 0; i < 2; ++i) { q_d[i] = R->q_d[i]; qd_d[i] = R->qd_d[i]; qdd_d[i] = R->qdd_d[i]; }
  } else {
    /* W_m = b_m / (s^2 + a_m1 s + a_m0) per joint: q_d = y_m, qd_d = yd_m, qdd_d = ydd_m */
    for (int i = 0; i < 2; ++i) {
      q_d[i] = x[4 + i];
      qd_d[i] = x[6 + i];
      qdd_d[i] = -L->am1 * qd_d[i] - L->am0 * q_d[i] + L->bm * R->r[i];
      xdot[4 + i] = qd_d[i];
      xdot[6 + i] = qdd_d[i];
    }
  }
  /* sliding variable (corrected eq. 8) */
  const double e1 = q1 - q_d[0], e2 = q2 - q_d[1];
  const double ed1 = qd1 - qd_d[0], ed2 = qd2 - qd_d[1];
  const double v1 = qd_d[0] - L->lam[0] * e1, v2 = qd_d[1] - L->lam[1] * e2;        /* qrd */
  const double a1 = qdd_d[0] - L->lam[0] * ed1, a2 = qdd_d[1] - L->lam[1] * ed2;    /* qrdd */
  const double sv1 = qd1 - v1, sv2 = qd2 - v2;              /* s */

#ifdef ANGLE_SUM
  /* one sin/cos pair per joint angle (gcc makes each pair one sincos call), c12 by the
   * angle-sum identity: 2 libm calls per stage instead of 3 */
  const double s1 = sin(q1), c1 = cos(q1), s2 = sin(q2), c2 = cos(q2), c12 = c1 * c2 - s1 * s2;
#else
  const double c1 = cos(q1), s2 = sin(q2), c2 = cos(q2), c12 = cos(q1 + q2);
#endif

  /* Y (eqs. 21-22): Y theta = H qrdd + C qrd + G, theta = [m1 lc1^2, m2 L1^2, m2 lc2^2,
   * m2 L1 lc2, I1, I2, m1 lc1 g, m2 L1 g, m2 lc2 g] */
  const double a12 = a1 + a2;
  double Y1[NTH], Y2[NTH];
  Y1[0] = a1;  Y1[1] = a1;  Y1[2] = a12;
  Y1[3] = (2 * a1 + a2) * c2 - s2 * (qd2 * v1 + (qd1 + qd2) * v2);
  Y1[4] = a1;  Y1[5] = a12; Y1[6] = c1; Y1[7] = c1; Y1[8] = c12;
  Y2[0] = 0;   Y2[1] = 0;   Y2[2] = a12;
  Y2[3] = c2 * a1 + s2 * qd1 * v1;
  Y2[4] = 0;   Y2[5] = a12; Y2[6] = 0;  Y2[7] = 0;  Y2[8] = c12;

  /* Slotine-Li: tau = Y theta_hat - K_D s, theta_hat' = -Gamma Y^T s */
  double tau1 = -L->KD[0] * sv1, tau2 = -L->KD[1] * sv2;
  for (int k = 0; k < NTH; ++k) {
    tau1 += Y1[k] * th[k];
    tau2 += Y2[k] * th[k];
  }
  double* thd = xdot + L->nx - NTH;
  for (int k = 0; k < NTH; ++k) thd[k] = -L->Gamma[k] * (Y1[k] * sv1 + Y2[k] * sv2);

  /* plant: H qdd = tau - C qd - D qd - G, 2x2 solve */
  const double H11 = L->a + 2 * L->b * c2, H12 = L->d + L->b * c2, H22 = L->d;
  const double h = L->b * s2;
  const double r1 = tau1 + h * (2 * qd1 * qd2 + qd2 * qd2) - L->D1 * qd1 - (L->g1 * c1 + L->g2 * c12);
  const double r2 = tau2 - h * qd1 * qd1 - L->D2 * qd2 - L->g2 * c12;
  const double inv_det = 1.0 / (H11 * H22 - H12 * H12);
  xdot[0] = qd1;
  xdot[1] = qd2;
  xdot[2] = (H22 * r1 - H12 * r2) * inv_det;
  xdot[3] = (H11 * r2 - H12 * r1) * inv_det;
}

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static void read_numbers(double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (scanf("%lf", &v[i]) != 1) { fprintf(stderr, "config: expected %d more numbers\n", n - i); exit(2); }
}

int main(int argc, char** argv) {
  long steps = argc > 1 ? atol(argv[1]) : 400000;
  long k = argc > 2 ? atol(argv[2]) : 10;
  if (steps < 1 || k < 1) { fprintf(stderr, "usage: %s STEPS STEPS_PER_SAMPLE < config\n", argv[0]); return 2; }
  loop_t L;
  memset(&L, 0, sizeof L);
  double mode, p[11], x[NX_MAX];
  read_numbers(&mode, 1);
  L.mode = (int)mode;
  L.nx = L.mode == 0 ? 4 + NTH : 8 + NTH;
  read_numbers(&L.dt, 1);
  read_numbers(p, 11);
  read_numbers(L.KD, 2);
  read_numbers(L.lam, 2);
  read_numbers(L.Gamma, NTH);
  read_numbers(x, L.nx);
  if (L.mode == 0) {
    read_numbers(L.A, 2);
    read_numbers(L.w, 2);
  } else {
    for (int i = 0; i < 2; ++i) {
      double v[5];
      read_numbers(v, 5);
      L.low[i] = v[0]; L.high[i] = v[1]; L.period[i] = v[2]; L.width[i] = v[3]; L.delay[i] = v[4];
    }
    double m[3];
    read_numbers(m, 3);
    L.am1 = m[0]; L.am0 = m[1]; L.bm = m[2];
  }
  {
    const double m1 = p[0], m2 = p[1], L1 = p[2], lc1 = p[4], lc2 = p[5], I1 = p[6], I2 = p[7], g = p[8];
    L.a = m1 * lc1 * lc1 + I1 + m2 * (L1 * L1 + lc2 * lc2) + I2;
    L.b = m2 * L1 * lc2;
    L.d = m2 * lc2 * lc2 + I2;
    L.g1 = (m1 * lc1 + m2 * L1) * g;
    L.g2 = m2 * lc2 * g;
    L.D1 = p[9];
    L.D2 = p[10];
  }
  const int nx = L.nx;
  long n_samples = steps / k;
  double* samples = (double*)malloc(sizeof(double) * (size_t)(n_samples + 1) * (size_t)(nx + 1));
  if (!samples) { fprintf(stderr, "out of memory\n"); return 1; }
  memset(samples, 0, sizeof(double) * (size_t)(n_samples + 1) * (size_t)(nx + 1));

  const double h = L.dt, h2 = h / 2, h6 = h / 6;
  double k1[NX_MAX], k2[NX_MAX], k3[NX_MAX], k4[NX_MAX], xs[NX_MAX];
  double t0 = now_ns();
  double n = 0.0;   /* step counter as a double: t = n dt, as the compiled path */
  long j = 0;
  for (long step = 1; step <= steps; ++step) {
    const double t = n * h;
    const ref_t R0 = reference(&L, t), R1 = reference(&L, t + h2), R2 = reference(&L, t + h);
    rhs(&L, x, &R0, k1);
    for (int i = 0; i < nx; ++i) xs[i] = x[i] + h2 * k1[i];
    rhs(&L, xs, &R1, k2);
    for (int i = 0; i < nx; ++i) xs[i] = x[i] + h2 * k2[i];
    rhs(&L, xs, &R1, k3);
    for (int i = 0; i < nx; ++i) xs[i] = x[i] + h * k3[i];
    rhs(&L, xs, &R2, k4);
    for (int i = 0; i < nx; ++i) x[i] = x[i] + h6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    n += 1.0;
    if (step % k == 0) {
      double* out = samples + (size_t)j * (size_t)(nx + 1);
      memcpy(out, x, sizeof(double) * (size_t)nx);
      out[nx] = n;
      ++j;
    }
  }
  double ns = (now_ns() - t0) / (double)steps;
  printf("ns_per_step %.3f\n", ns);
  printf("x");
  for (int i = 0; i < nx; ++i) printf(" %.17g", x[i]);
  printf("\n");
  /* keep the samples alive */
  double check = 0;
  for (long i = 0; i < j; ++i) check += samples[(size_t)i * (size_t)(nx + 1)];
  printf("checksum %.17g\n", check);
  free(samples);
  return 0;
}
