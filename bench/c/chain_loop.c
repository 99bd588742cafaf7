/* Tight loop over one robot's generated C (bench/robots.py): H, forward and inverse dynamics and
 * Y, compiled with -DNDOF=n -DPREFIX=rrarm_<robot>_ -DHEADER='"rrarm_<robot>_dynamics.h"'.
 * Output format: bench/c/chain_loop_common.h. */
#include "chain_loop_common.h"
#include HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define FN(name) CAT(PREFIX, name)
#define OUT_MAX (NDOF * 6 * NDOF + 8)

int main(int argc, char** argv) {
  long calls;
  int repeats;
  parse_args(argc, argv, &calls, &repeats);
  make_states();
  static casadi_real out[OUT_MAX], w[4096];
  static casadi_int iw[256];
  casadi_real* res[1] = {out};
  int n_theta = 3 * NDOF;   /* standard theta: m, mx, Izz per link */

  TIME_LOOP("H", {
    const casadi_real* arg[2] = {st->q, P};
    FN(H)(arg, res, iw, w, 0);
    for (int i = 0; i < NDOF * NDOF; ++i) sum += out[i];
  });
  TIME_LOOP("Y", {
    const casadi_real* arg[5] = {st->q, st->qd, st->u, st->a, P};
    FN(Y)(arg, res, iw, w, 0);
    for (int i = 0; i < NDOF * n_theta; ++i) sum += out[i];
  });
  TIME_LOOP("forward_dynamics", {
    const casadi_real* arg[4] = {st->q, st->qd, st->u, P};
    FN(forward_dynamics)(arg, res, iw, w, 0);
    for (int i = 0; i < NDOF; ++i) sum += out[i];
  });
  TIME_LOOP("inverse_dynamics", {
    const casadi_real* arg[4] = {st->q, st->qd, st->a, P};
    FN(inverse_dynamics)(arg, res, iw, w, 0);
    for (int i = 0; i < NDOF; ++i) sum += out[i];
  });
  return 0;
}
