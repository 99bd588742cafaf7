"""The compiled chunk of a closed loop as a plain C loop over its RK4 step functions
(rrarm.sim.closed_loop, docs/design.md §5, "The chunk in C").

    chunk(z, w) -> (Z, S):  for m = 0 .. M-1:   S[:, m] = signals at z_m  (logged by step0)
                                               z_{m+1} = step^(k-1)(step0(z_m, w), w)
                                               Z[:, m] = z_{m+1}

CasADi generates the two step functions (rrarm_cl_step0, which also logs the signals of the state
it starts from, and rrarm_cl_step; both also return w, which is not asked for:
rrarm.sim.closed_loop.ClosedLoop._rk4 says why); this C around them replaces CasADi's mapaccum tower, which
wrote each sample into work vectors and copied it out at every level (and repeated w into M
columns).  Here the k steps of a sample alternate between two work vectors, the last writes its
state straight into Z and step0 its signals straight into S: the same calls in the same order on
the same numbers as the mapaccum chunk (the same bits), no copies.

The function has CasADi's C API for generated code (the entry point, its _work sizes, _n_in,
_n_out, _name_in, _name_out, _sparsity_in, _sparsity_out), so ca.external loads it, and ctypes
calls it (rrarm.sim.native_loop), as any generated function.  It is reentrant: all its memory is
passed in.  This template lives in the sim layer, so rrarm.sim.twin.code_digest() -- part of
every closed loop's cache key -- changes when it does.
"""
from __future__ import annotations

import casadi as ca

NAME = "rrarm_cl_chunk"

# @NAME@ etc. are filled by chunk_source(); every other character is the C as compiled.
TEMPLATE = r"""
/* @NAME@: M samples of k RK4 steps each (rrarm/sim/chunk_driver.py). */
#define RRARM_NZ @NZ@
#define RRARM_NW @NW@
#define RRARM_NS @NS@
#define RRARM_M @M@
#define RRARM_K @K@
#define RRARM_STEP_ARG @STEP_ARG@
#define RRARM_STEP_RES @STEP_RES@
#define RRARM_STEP_IW @STEP_IW@
#define RRARM_STEP_W @STEP_W@
/* the chunk's own work vectors, before the steps' */
#define RRARM_OWN_W (4 * RRARM_NZ + RRARM_NS + RRARM_NZ + RRARM_NW)

static const casadi_int rrarm_chunk_sp_z[3] = {RRARM_NZ, 1, 1};
static const casadi_int rrarm_chunk_sp_w[3] = {RRARM_NW, 1, 1};
static const casadi_int rrarm_chunk_sp_Z[3] = {RRARM_NZ, RRARM_M, 1};
static const casadi_int rrarm_chunk_sp_S[3] = {RRARM_NS, RRARM_M, 1};

CASADI_SYMBOL_EXPORT int @NAME@(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {
  /* work: a, b (the intermediate steps of a sample, alternately), c, d (the samples, alternately,
   * when Z is not wanted), the signals when S is not wanted, zeros for an input not given */
  casadi_real *a = w, *b = w + RRARM_NZ, *c = w + 2 * RRARM_NZ, *d = w + 3 * RRARM_NZ;
  casadi_real *sig = w + 4 * RRARM_NZ, *zeros = w + 4 * RRARM_NZ + RRARM_NS;
  casadi_real *w1 = w + RRARM_OWN_W;
  const casadi_real **arg1 = arg + 2;
  casadi_real **res1 = res + 2;
  casadi_real *Z = res[0], *S = res[1];
  const casadi_real *from, *wv;
  casadi_int i, m, j;
  if (!arg[0] || !arg[1])
    for (i = 0; i < RRARM_NZ + RRARM_NW; ++i) zeros[i] = 0;
  from = arg[0] ? arg[0] : zeros;
  wv = arg[1] ? arg[1] : zeros + RRARM_NZ;
  for (m = 0; m < RRARM_M; ++m) {
    casadi_real *to = Z ? Z + m * RRARM_NZ : (m % 2 ? d : c);
    const casadi_real *cur = from;
    for (j = 0; j < RRARM_K; ++j) {
      casadi_real *next = j == RRARM_K - 1 ? to : (j % 2 ? b : a);
      arg1[0] = cur;
      arg1[1] = wv;
      res1[0] = 0;                /* the step's copy of w (rrarm.sim.closed_loop, _rk4): not wanted */
      res1[1] = next;
      if (j == 0) {
        res1[2] = S ? S + m * RRARM_NS : sig;
        if (@STEP0@(arg1, res1, iw, w1, 0)) return 1;
      } else {
        if (@STEP@(arg1, res1, iw, w1, 0)) return 1;
      }
      cur = next;
    }
    from = to;
  }
  return 0;
}

CASADI_SYMBOL_EXPORT int @NAME@_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w) {
  if (sz_arg) *sz_arg = 2 + RRARM_STEP_ARG;
  if (sz_res) *sz_res = 2 + RRARM_STEP_RES;
  if (sz_iw) *sz_iw = RRARM_STEP_IW;
  if (sz_w) *sz_w = RRARM_OWN_W + RRARM_STEP_W;
  return 0;
}

CASADI_SYMBOL_EXPORT casadi_int @NAME@_n_in(void) { return 2; }

CASADI_SYMBOL_EXPORT casadi_int @NAME@_n_out(void) { return 2; }

CASADI_SYMBOL_EXPORT const char* @NAME@_name_in(casadi_int i) {
  switch (i) { case 0: return "z"; case 1: return "w"; default: return 0; }
}

CASADI_SYMBOL_EXPORT const char* @NAME@_name_out(casadi_int i) {
  switch (i) { case 0: return "Z"; case 1: return "S"; default: return 0; }
}

CASADI_SYMBOL_EXPORT const casadi_int* @NAME@_sparsity_in(casadi_int i) {
  switch (i) { case 0: return rrarm_chunk_sp_z; case 1: return rrarm_chunk_sp_w; default: return 0; }
}

CASADI_SYMBOL_EXPORT const casadi_int* @NAME@_sparsity_out(casadi_int i) {
  switch (i) { case 0: return rrarm_chunk_sp_Z; case 1: return rrarm_chunk_sp_S; default: return 0; }
}
"""


def chunk_source(step0: ca.Function, step: ca.Function, samples: int, steps_per_sample: int) -> str:
    """The C of the chunk over ``samples`` samples of ``steps_per_sample`` steps, calling the
    generated ``step0`` (z, w) -> (w, z_next, s) and ``step`` (z, w) -> (w, z_next) by their
    names (their copy of w not asked for); to be appended to the C in which CasADi generated them
    (one translation unit)."""
    nz, nw, ns = step0.numel_in(0), step0.numel_in(1), step0.numel_out(2)
    shapes = (step0.n_out(), step.n_out(), step.numel_in(0), step.numel_in(1), step.numel_out(1), step0.numel_out(1))
    if shapes != (3, 2, nz, nw, nz, nz):
        raise ValueError("chunk_source: step0 and step must map (z, w) to (w, z_next[, s]), z of one size")
    fill = {"NAME": NAME, "STEP0": step0.name(), "STEP": step.name(), "NZ": nz, "NW": nw, "NS": ns,
            "M": int(samples), "K": int(steps_per_sample),
            "STEP_ARG": max(step0.sz_arg(), step.sz_arg()), "STEP_RES": max(step0.sz_res(), step.sz_res()),
            "STEP_IW": max(step0.sz_iw(), step.sz_iw()), "STEP_W": max(step0.sz_w(), step.sz_w())}
    text = TEMPLATE
    for key, value in fill.items():
        text = text.replace(f"@{key}@", str(value))
    return text
