"""Derivation time: derive/ (SymPy -> CasADi) against sympy.physics.mechanics.LagrangesMethod.

For n = 2 ... 8 planar links:
- rrarm dynamics: ``derive_dynamics(planar_chain(n))``, i.e. H, C (Christoffel), G, D, fk, J, Jdot:
  the part that matches what LagrangesMethod produces;
- rrarm derive: ``derive_chain(n, theta)`` (dynamics + regressors with and without friction + base
  parameters) and then ``.functions()`` (CSE and the CasADi Functions): what ``python -m derive``
  does before writing files, with the standard inertial parameters (the default of a new robot)
  and with eq. 22's products (up to PAPER_MAX_LINKS links: their count grows as n^3);
- LagrangesMethod: the same chain built from ReferenceFrames, Points and RigidBodies with its
  potential energy, ``LagrangesMethod(L, q).form_lagranges_equations()`` plus ``.mass_matrix``
  and ``.forcing`` (PyDy's derivation is this same sympy.physics.mechanics code).

Each (tool, n) runs in its own fresh process (spawned), SymPy's cache is cleared before every
repetition, and a repetition longer than the time limit is stopped and reported as '> limit'.
"""
from __future__ import annotations

import multiprocessing as mp
import queue
import statistics
import time

from ._common import ROOT, Section, fmt_ratio, fmt_s, markdown_table

ORDER = 20

LINKS = (2, 3, 4, 5, 6, 7, 8)
SLOW_LINKS = 5          # from this many links on, fewer repetitions
SLOW_REPEATS = 3
SLOWEST_LINKS = 7       # from this many links on, one repetition (about 2 minutes each)
PAPER_MAX_LINKS = 6


def add_arguments(group) -> None:
    group.add_argument("--links", type=int, nargs="+", default=None,
                       help=f"chain lengths to derive (default {' '.join(map(str, LINKS))}; 2 3 with --quick)")
    group.add_argument("--derive-timeout", type=float, default=60.0,
                       help="stop a derivation repetition after this many seconds (default 60)")


# -- what is timed (run in the child process) ---------------------------------------------------
def lagranges_method(n: int):
    """The n-link planar chain of derive/chain.py in sympy.physics.mechanics: link i is frame A_i
    rotated by q_i about z from A_{i-1}; its centre of mass at lc_i along A_i.x from joint i, joint
    i+1 at L_i; inertia I_i about z at the centre of mass; potential m_i g y_ci."""
    import sympy as sp
    from sympy.physics.mechanics import (LagrangesMethod, Lagrangian, Point, ReferenceFrame, RigidBody,
                                         dynamicsymbols, inertia)

    q = dynamicsymbols(f"q1:{n + 1}")
    m = sp.symbols(f"m1:{n + 1}", positive=True)
    L = sp.symbols(f"L1:{n + 1}", positive=True)
    lc = sp.symbols(f"lc1:{n + 1}", positive=True)
    I = sp.symbols(f"I1:{n + 1}", nonnegative=True)
    g = sp.Symbol("g", nonnegative=True)
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    frame, joint, bodies = N, O, []
    for i in range(n):
        A = ReferenceFrame(f"A{i + 1}")
        A.orient_axis(frame, frame.z, q[i])
        com = joint.locatenew(f"Pc{i + 1}", lc[i] * A.x)
        com.v2pt_theory(joint, N, A)
        nxt = joint.locatenew(f"P{i + 2}", L[i] * A.x)
        nxt.v2pt_theory(joint, N, A)
        body = RigidBody(f"B{i + 1}", com, A, m[i], (inertia(A, 0, 0, I[i]), com))
        body.potential_energy = m[i] * g * com.pos_from(O).dot(N.y)
        bodies.append(body)
        frame, joint = A, nxt
    lm = LagrangesMethod(Lagrangian(N, *bodies), q)
    lm.form_lagranges_equations()
    return lm.mass_matrix, lm.forcing


def same_dynamics(n: int, seed: int = 0) -> float:
    """Largest difference between LagrangesMethod's (mass matrix, forcing) and derive/'s
    (H, -(C qd + G)) at a random point: the two derivations compute the same thing."""
    import random
    import sys
    sys.path.insert(0, str(ROOT))
    import sympy as sp
    from sympy.physics.mechanics import dynamicsymbols

    from derive.chain import planar_chain
    from derive.lagrange import derive_dynamics

    M, F = lagranges_method(n)
    c = planar_chain(n)
    d = derive_dynamics(c)
    q = dynamicsymbols(f"q1:{n + 1}")
    t = dynamicsymbols._t
    by_name = {str(s): s for s in [*c.parameters]}
    sub = {**{qi.diff(t): s for qi, s in zip(q, c.qd)}}
    M, F = M.subs(sub), F.subs(sub)
    sub = {**dict(zip(q, c.q)), **{s: by_name[str(s)] for s in M.free_symbols | F.free_symbols if str(s) in by_name}}
    M, F = M.subs(sub), F.subs(sub)
    rng = random.Random(seed)
    point = {s: rng.uniform(0.5, 2.0) for s in c.parameters} | {s: rng.uniform(-2, 2) for s in [*c.q, *c.qd]}
    diff = [*(M - d.H).subs(point), *(F + d.C * c.qd + d.G).subs(point)]
    return max(abs(float(sp.N(e))) for e in diff)


def _child(kind: str, n: int, repeats: int, out) -> None:
    import sys
    sys.path.insert(0, str(ROOT))        # derive/ is not an installed package
    from sympy.core.cache import clear_cache

    from derive.chain import planar_chain
    from derive.lagrange import derive_dynamics
    from derive.pipeline import derive_chain

    out.put(("ready", None))
    for _ in range(repeats):
        if kind == "rrarm":
            clear_cache()
            t0 = time.perf_counter()
            derive_dynamics(planar_chain(n))
            t_dyn = time.perf_counter() - t0
            times = [t_dyn]
            for theta in ("standard", "paper"):
                if theta == "paper" and n > PAPER_MAX_LINKS:
                    times.append(float("nan"))
                    continue
                clear_cache()
                t0 = time.perf_counter()
                derive_chain(n, theta).functions()
                times.append(time.perf_counter() - t0)
            out.put(("rep", tuple(times)))
        else:
            clear_cache()
            t0 = time.perf_counter()
            lagranges_method(n)
            out.put(("rep", (time.perf_counter() - t0,)))
    out.put(("done", None))


def measure(kind: str, n: int, repeats: int, limit: float) -> tuple[list[tuple], bool]:
    """Repetitions of one (tool, n) in a fresh process: (list of timing tuples, timed out?)."""
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    proc = ctx.Process(target=_child, args=(kind, n, repeats, out), daemon=True)
    proc.start()
    reps, timed_out = [], False
    try:
        out.get(timeout=120)                                   # imports
        # rrarm's repetition is three derivations in a row: allow it the limit for each.
        per_rep = limit * (3 if kind == "rrarm" else 1)
        while True:
            tag, value = out.get(timeout=per_rep)
            if tag == "done":
                break
            reps.append(value)
    except queue.Empty:
        timed_out = True
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join(10)
    return reps, timed_out


def run(args):
    links = args.links or ((2, 3) if args.quick else LINKS)
    limit = args.derive_timeout
    rows, notes = [], []
    for n in links:
        repeats = (1 if n >= SLOWEST_LINKS else min(args.repeats, SLOW_REPEATS)) if n >= SLOW_LINKS else args.repeats
        # The two tools alternate repetition by repetition would need two live processes; instead
        # each (tool, n) runs its repetitions back to back, rrarm first, then LagrangesMethod.
        ours, ours_out = measure("rrarm", n, repeats, limit)
        theirs, theirs_out = measure("lagranges", n, repeats, limit)
        med = [statistics.median(x) for x in zip(*ours)] if ours else [None, None, None]
        med = [None if (x is not None and x != x) else x for x in med]          # NaN: not run
        t_dyn, t_std, t_paper = med
        t_lm = statistics.median(r[0] for r in theirs) if theirs else None
        lm_text = f"> {limit:g} s" if (theirs_out and not theirs) else fmt_s(t_lm)
        ours_text = [fmt_s(x) if x is not None else (f"> {limit:g} s" if ours_out else "—") for x in (t_dyn, t_std, t_paper)]
        lm_ref = t_lm if t_lm is not None else (limit if theirs_out else None)
        prefix = "< " if (theirs_out and t_lm is None) else ""
        rows.append([n, f"{len(ours)}/{len(theirs)}", *ours_text, lm_text,
                     (prefix + fmt_ratio(t_dyn, lm_ref)) if t_dyn is not None else "—",
                     (prefix + fmt_ratio(t_std, lm_ref)) if t_std is not None else "—"])
        if ours_out:
            notes.append(f"rrarm, {n} links: a repetition exceeded the limit ({limit:g} s per derivation).")
        if theirs_out and theirs:
            notes.append(f"LagrangesMethod, {n} links: stopped after {len(theirs)} repetition(s) at the {limit:g} s limit.")
    try:
        check = f"{same_dynamics(2):.1e}"
    except Exception as exc:                       # reported, never fatal: this is a benchmark
        check = f"not checked ({type(exc).__name__}: {exc})"
    header = ["links", "reps (rrarm/LM)", "rrarm dynamics s", "rrarm derive + functions, standard theta s",
              "rrarm derive + functions, eq. 22 theta s", "LagrangesMethod s", "dynamics / LM", "derive standard / LM"]
    notes = [
        f"Median over the repetitions ({SLOW_REPEATS} from {SLOW_LINKS} links on, 1 from {SLOWEST_LINKS}); each in a "
        "fresh spawned process, SymPy's "
        "cache cleared before each derivation; imports not included.",
        "'rrarm dynamics' (H, C, G, D, fk, J, Jdot) is the like-for-like comparison with LagrangesMethod (mass matrix "
        "and forcing, no C matrix, no simplification).  'derive + functions' adds the regressors Y (with and "
        "without friction), the base parameters, CSE and the CasADi Functions (the part of `python -m derive` "
        f"before writing files); eq. 22's theta only up to {PAPER_MAX_LINKS} links.",
        f"Same result: for 2 links LagrangesMethod's mass matrix and forcing equal derive/'s H and -(C qd + G) "
        f"(max difference at a random point: {check}).",
        *notes,
    ]
    yield Section("Derivation time, planar n-link chain", markdown_table(header, rows), notes)
