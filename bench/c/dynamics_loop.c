/* Tight loop over the generated C of the RR arm (generated/rr/rrarm_rr_dynamics.c, compiled as its own translation
 * unit with gcc -O3, no LTO: the calls are real calls, as from any user of the library).
 * Build and run: see bench/dynamics.py.  Output format: bench/c/loop_common.h. */
#include "loop_common.h"
#include "rrarm_rr_dynamics.h"

#define OUT_MAX 32

int main(int argc, char** argv) {
  long calls;
  int repeats;
  parse_args(argc, argv, &calls, &repeats);
  make_states();
  casadi_real out[OUT_MAX], w[64];
  casadi_int iw[16];
  casadi_real* res[1] = {out};

  /* H(q, p) -> (2, 2) */
  TIME_LOOP("H", {
    const casadi_real* arg[2] = {st->q, P};
    rrarm_rr_H(arg, res, iw, w, 0);
    sum += out[0] + out[1] + out[2] + out[3];
  });
  /* C(q, qd, p) -> (2, 2) */
  TIME_LOOP("C", {
    const casadi_real* arg[3] = {st->q, st->qd, P};
    rrarm_rr_C(arg, res, iw, w, 0);
    sum += out[0] + out[1] + out[2] + out[3];
  });
  /* G(q, p) -> (2,) */
  TIME_LOOP("G", {
    const casadi_real* arg[2] = {st->q, P};
    rrarm_rr_G(arg, res, iw, w, 0);
    sum += out[0] + out[1];
  });
  /* Y(q, qd, qrd, qrdd, p) -> (2, 9); qrd = u, qrdd = a (eq. 22's Y does not read p) */
  TIME_LOOP("Y", {
    const casadi_real* arg[5] = {st->q, st->qd, st->u, st->a, P};
    rrarm_rr_Y(arg, res, iw, w, 0);
    for (int i = 0; i < 18; ++i) sum += out[i];
  });
  /* forward_dynamics(q, qd, tau, p) -> qdd; tau = u */
  TIME_LOOP("forward_dynamics", {
    const casadi_real* arg[4] = {st->q, st->qd, st->u, P};
    rrarm_rr_forward_dynamics(arg, res, iw, w, 0);
    sum += out[0] + out[1];
  });
  /* inverse_dynamics(q, qd, qdd, p) -> tau; qdd = a */
  TIME_LOOP("inverse_dynamics", {
    const casadi_real* arg[4] = {st->q, st->qd, st->a, P};
    rrarm_rr_inverse_dynamics(arg, res, iw, w, 0);
    sum += out[0] + out[1];
  });
  return 0;
}
