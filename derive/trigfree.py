"""Trig-free twins of the generated functions, for the batched fast path.

Every angle term of a planar chain is a sin or cos of a sum of joint angles (plus fixed angles).
Expanded by the angle-sum formulas, each becomes a polynomial in s_i = sin(q_i), c_i = cos(q_i):
a function F(q, ...) has a twin F_sc(q, s, c, ...) with no trigonometric call at all.  The
binding's batch path evaluates sin and cos of a whole block of states at once -- a loop the
compiler vectorises (glibc's libmvec; rrarm/model/native.py) -- and then the twin per state, so the
sin/cos calls that dominate the per-state cost (docs/design.md §5, bench/) run several at a time.

The expansion grows as 2^(k-1) terms for a sum of k angles, and measured it pays only for short
all-revolute chains: rr's batched Y, forward and inverse dynamics went from 54, 49, 51 to 23, 21,
25 ns per state, while planar3's (three angles) got slower (forward dynamics 101 -> 155 ns) and
so did rp's (one angle; sin/cos of the prismatic coordinate is wasted work).  So twins are
generated for chains of at most MAX_REVOLUTE joints, all revolute; the others keep the per-state
path (the same numbers either way, to rounding).
"""
from __future__ import annotations

import sympy as sp

MAX_REVOLUTE = 2


def sin_cos_symbols(n: int) -> tuple[list, list]:
    return list(sp.symbols(f"s1:{n + 1}", real=True)), list(sp.symbols(f"c1:{n + 1}", real=True))


def trig_free(expr, q, s, c):
    """expr with every sin/cos expanded into s_i, c_i; None if a trigonometric term is left."""
    expr = sp.sympify(expr)
    expanded = expr.xreplace({a: sp.expand_trig(a) for a in expr.atoms(sp.sin, sp.cos)})
    table = {**{sp.sin(qi): si for qi, si in zip(q, s)}, **{sp.cos(qi): ci for qi, ci in zip(q, c)}}
    out = sp.expand(expanded.xreplace(table))
    if any(a.free_symbols & set(q) for a in out.atoms(sp.sin, sp.cos)):
        return None
    return out


def wants_twins(chain) -> bool:
    return chain.n <= MAX_REVOLUTE and all(chain.revolute(i) for i in range(chain.n))
