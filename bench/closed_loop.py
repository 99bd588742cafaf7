"""Closed-loop simulation time: rrarm's compiled path against a NumPy per-step loop and hand-written C.

Scenarios scenarios/adaptive.yaml (13 states: q, qd, 9 theta_hat) and scenarios/mrac.yaml (17: +
the reference model's y_m, yd_m), 400 000 RK4 steps of dt = 1 ms.  Candidates, all in the same
run, the repetitions interleaved (repetition r of every candidate before r + 1 of any; the fast
ones ROUNDS times per repetition):

- ``rrarm.simulate(rrarm.load_scenario(path))`` with a warm compile cache, timers wrapped around
  its parts (the time breakdown); its first call with an empty cache (SX graph, codegen, gcc) apart;
- the bare chunk: rrarm.sim.simulate's chunk loop alone, the compiled chunk of
  ``ClosedLoop(...).compiled()`` through ``rrarm.sim.closed_loop.buffered`` into one (N + 1, nz) array;
- CasADi step in C: bench/c/closed_loop_driver.c, a plain C loop around CasADi's generated RK4
  step alone (no fold, no mapaccum, no Python);
- hand C: bench/c/closed_loop_hand.c (closed-form H, C, G, Y of eqs. 21-22, Slotine-Li, RK4),
  gcc -O3, built into a temporary folder on every run (a fraction of a second): the floor;
- NumPy loop: Python RK4 calling ``rrarm.RRArm().forward_dynamics`` and ``.Y`` per stage and the
  Slotine-Li law (and reference model) in NumPy, on a shorter horizon, per step extrapolated.

The whole ``rrarm-sim scenarios/mrac.yaml`` command is bench/command.py's.
"""
from __future__ import annotations

import contextlib
import inspect
import math
import os
import shutil
import statistics
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from unittest import mock

from ._common import BENCH_DIR, ROOT, Section, fmt_ratio, fmt_s, markdown_table, met

ORDER = 30

SCENARIOS = ("adaptive", "mrac")
NUMPY_STEPS = 10_000            # NumPy loop horizon (steps) per repetition; 2 000 with --quick
QUICK_T_FINAL = 40.0            # --quick: every horizon cut to 40 s (40 000 steps)
TARGET_NUMPY = 300.0            # compiled path >= 300x faster than the NumPy loop
TARGET_HAND = 1.05              # compiled path <= 1.05x the hand-written C per step
ROUNDS = 3                      # rounds of the fast candidates (warm simulate, bare chunk, C loops) per repetition
HAND_FLAGS = ("-O3", "-std=c99", "-D_POSIX_C_SOURCE=199309L", "-Wall", "-Werror")
_pc = time.perf_counter


def add_arguments(group) -> None:
    group.add_argument("--cl-numpy-steps", type=int, default=None,
                       help=f"steps of the NumPy loop (default {NUMPY_STEPS:,}, 2,000 with --quick)")


def _median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def _cc() -> str:
    return os.environ.get("CC") or "gcc"


def _maxdiff(a, b) -> float:
    import numpy as np
    return float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))))


# -- the cases ------------------------------------------------------------------------------
@dataclass
class Case:
    """One scenario and the ClosedLoop that rrarm.simulate() builds for it."""

    name: str
    scenario: object
    loop: object         # ClosedLoop: .plant, .controller, .reference
    k: int               # RK4 steps per stored sample
    n_samples: int

    @property
    def steps(self) -> int:
        return self.k * self.n_samples


def make_case(name: str, t_final: float | None) -> Case:
    import numpy as np

    import rrarm
    from rrarm.sim.closed_loop import ClosedLoop

    scenario = rrarm.load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    if t_final is not None:
        scenario = scenario.with_horizon(t_final)
    sim = scenario.simulation
    k, n_samples = round(sim.output_dt / sim.dt), round(sim.t_final / sim.output_dt)
    # As rrarm.sim.simulate.simulate builds it (same generated C, so the warm cache serves it).
    loop = ClosedLoop(scenario.plant.build(), scenario.build_controllers()["controller"], scenario.reference.build(),
                      dt=sim.dt, steps_per_sample=k, samples_per_chunk=min(500, n_samples),
                      tau_max=None if sim.tau_max is None else tuple(np.broadcast_to(sim.tau_max, (2,))))
    return Case(name, scenario, loop, k, n_samples)


def _law(case):
    """(inner Slotine-Li law, is model reference)."""
    from rrarm.control import ModelReference
    c = case.loop.controller
    return (c.inner, True) if isinstance(c, ModelReference) else (c, False)


def hand_config(case) -> tuple[str | None, str]:
    """The numbers closed_loop_hand.c reads on stdin, or (None, why not)."""
    import numpy as np

    from rrarm.control import SlotineLi
    from rrarm.sim.plants import ArmPlant

    law, mrac = _law(case)
    if not isinstance(law, SlotineLi) or not isinstance(case.loop.plant, ArmPlant) or law.friction:
        return None, "the hand-written loop covers Slotine-Li without friction parameters on the RR arm only"
    if case.loop.tau_max is not None:
        return None, "the hand-written loop has no torque saturation"
    gains = [np.asarray(g, float) for g in (law.K_D, law.lam, law.Gamma)]
    if any(np.count_nonzero(g - np.diag(np.diag(g))) for g in gains):
        return None, "the hand-written loop takes diagonal gains only"
    loop = case.loop
    nums = [1.0 if mrac else 0.0, loop.dt, *case.loop.plant.parameter_vector(), *(v for g in gains for v in np.diag(g)),
            *loop.initial()[: loop.nx]]
    if mrac:
        for p in (case.loop.reference.r1, case.loop.reference.r2):
            nums += [p.low, p.high, p.period, p.width, p.delay]
        m = case.loop.controller.model
        nums += [m.a_m1, m.a_m0, m.b_m]
    else:
        nums += [*case.loop.reference.amplitude, *case.loop.reference.omega]
    return " ".join(repr(float(v)) for v in nums), ""


# -- the C loops ----------------------------------------------------------------------------------
def _build(cmd: list[str]) -> str | None:
    """Run a compiler command; None on success, else one line saying why not."""
    if shutil.which(cmd[0]) is None:
        return f"C compiler '{cmd[0]}' not found"
    proc = subprocess.run(cmd, capture_output=True, text=True)
    err = proc.stderr.strip().splitlines()
    return None if proc.returncode == 0 else f"build failed: {err[-1] if err else proc.returncode}"


def build_hand(folder: Path) -> tuple[Path | None, str]:
    """(executable, the command line) or (None, why not)."""
    exe = folder / "closed_loop_hand"
    cmd = [_cc(), *HAND_FLAGS, str(BENCH_DIR / "c" / "closed_loop_hand.c"), "-o", str(exe), "-lm"]
    err = _build(cmd)
    return (None, err) if err else (exe, " ".join(cmd[:1 + len(HAND_FLAGS)]))


def libm_calls(f) -> int:
    """sin, cos and fmod calls in CasADi's C of the Function f (the loop's RK4 step: each is a
    libm call per step; the hand-written loop makes 28 (sinusoid) and 22 (pulses) per step)."""
    import re

    import casadi as ca
    cg = ca.CodeGenerator("libm_count.c")
    cg.add(f)
    return len(re.findall(r"\b(?:sin|cos|fmod)\(", cg.dump()))


def step_flags(source: str) -> tuple[str, ...]:
    """rrarm's flags for a closed loop's C (rrarm.sim.closed_loop.loop_flags), less the linking ones."""
    from rrarm.sim.closed_loop import loop_flags
    return tuple(f for f in loop_flags(source) if f != "-shared" and not f.startswith("-Wl,"))


def build_driver(case, folder: Path) -> tuple[Path | None, str]:
    """closed_loop_driver.c linked with CasADi's generated C of case.loop.step, the latter built as
    its own translation unit with the compiler flags rrarm builds the closed loop with."""
    import casadi as ca

    src = folder / f"{case.name}_step.c"
    cg = ca.CodeGenerator(src.name)
    # The driver calls rrarm_cl_step(z): the loop's step(z, w) with this run's numbers w inlined.
    z = ca.SX.sym("z", case.loop.nz)
    cg.add(ca.Function("rrarm_cl_step", [z], [case.loop.step(z, ca.DM(case.loop.w))[1]], ["z"], ["z_next"]))
    src.write_text(cg.dump())
    exe, obj = folder / f"{case.name}_driver", folder / f"{case.name}_step.o"
    err = (_build([_cc(), *step_flags(src.read_text()), "-c", str(src), "-o", str(obj)])
           or _build([_cc(), "-O3", "-D_POSIX_C_SOURCE=199309L", "-Wall", "-Werror",
                      str(BENCH_DIR / "c" / "closed_loop_driver.c"), str(obj), "-o", str(exe), "-lm"]))
    return (None, err) if err else (exe, "")


def run_binary(exe: Path, args: list[str], stdin: str) -> tuple[float, list[float]]:
    """(ns per step, final state) of one run of a C loop binary."""
    out = subprocess.run([str(exe), *args], input=stdin, capture_output=True, text=True, check=True).stdout
    ns = x = None
    for line in out.splitlines():
        key, *vals = line.split()
        if key == "ns_per_step":
            ns = float(vals[0])
        elif key == "x":
            x = [float(v) for v in vals]
    if ns is None or x is None:
        raise ValueError(f"unexpected output of {exe.name}: {out[:200]!r}")
    return ns, x


# -- the Python candidates ----------------------------------------------------------------------
def chunk_loop(fns, loop, n_samples: int):
    """rrarm.sim.simulate's chunk loop alone: the compiled chunk through buffers into one preallocated
    C-order (N + 1, nz) array (allocation included), no divergence check, no signals.  Whole
    chunks only.  (seconds, steps done, Z)."""
    import numpy as np

    from rrarm.sim.closed_loop import buffered

    M = loop.samples_per_chunk
    t0 = _pc()
    chunk, w = buffered(fns.chunk), np.ascontiguousarray(loop.w)
    Z = np.empty((n_samples + 1, loop.nz))
    Z[0] = loop.initial()
    stop = n_samples - n_samples % M
    for i in range(0, stop, M):
        chunk(Z[i], w, Z[i + 1:i + 1 + M])
    return _pc() - t0, stop * loop.steps_per_sample, Z[:stop + 1]


def numpy_loop(case, steps: int):
    """Classical RK4 in Python on x = (q, qd, [y_m, yd_m], theta_hat), t = n dt, one sample kept
    every k steps; the arm through the plant's rrarm.Robot .forward_dynamics and .Y (per stage), the law as
    rrarm/control/adaptive.py and model_reference.py state it.  (seconds, final x)."""
    import numpy as np

    law, mrac = _law(case)
    arm = case.loop.plant.robot        # the plant's true robot (rrarm.Robot)
    fd, regressor = arm.forward_dynamics, (arm.Y_friction if law.friction else arm.Y)
    K_D, lam, Gamma = (np.asarray(g, float) for g in (law.K_D, law.lam, law.Gamma))
    off, ref = (8 if mrac else 4), case.loop.reference
    if mrac:
        pulses, model = (ref.r1, ref.r2), case.loop.controller.model

        def desired(t, x):
            r = np.array([p.high if t >= p.delay and math.fmod(t - p.delay, p.period) < p.width else p.low for p in pulses])
            y, yd = x[4:6], x[6:8]
            return y, yd, -model.a_m1 * yd - model.a_m0 * y + model.b_m * r
    else:
        A, w = np.array(ref.amplitude), np.array(ref.omega)

        def desired(t, x):
            s = np.sin(w * t)
            return A * s, A * w * np.cos(w * t), -A * w**2 * s

    def f(t, x):
        q, qd, theta_hat = x[0:2], x[2:4], x[off:]
        q_d, qd_d, qdd_d = desired(t, x)
        e, edot = q - q_d, qd - qd_d
        qrd, qrdd = qd_d - lam @ e, qdd_d - lam @ edot
        s = qd - qrd
        Y = regressor(q, qd, qrd, qrdd)
        tau = Y @ theta_hat - K_D @ s
        return np.concatenate([qd, fd(q, qd, tau), *((qd_d, qdd_d) if mrac else ()), -Gamma @ (Y.T @ s)])

    loop = case.loop
    x, h, k = loop.initial()[: loop.nx].copy(), loop.dt, case.k
    samples, n = [], 0.0
    t0 = _pc()
    for step in range(1, steps + 1):
        t = n * h
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        n += 1.0
        if step % k == 0:
            samples.append(x)
    return _pc() - t0, x


# -- timers around rrarm's own functions ------------------------------------------------------------
@contextlib.contextmanager
def timed(T: dict, patches):
    """Wrap each (owner, attribute name, key) of ``patches`` so that its calls add their seconds to
    T[key] (one extra Python call each); restored on exit.  Handles classmethods."""
    saved = []
    for owner, name, key in patches:
        static = inspect.getattr_static(owner, name)
        is_cm = isinstance(static, classmethod)
        fn = static.__func__ if is_cm else static

        def wrapper(*a, _fn=fn, _key=key, **kw):
            t0 = _pc()
            try:
                return _fn(*a, **kw)
            finally:
                T[_key] = T.get(_key, 0.0) + _pc() - t0
        setattr(owner, name, classmethod(wrapper) if is_cm else wrapper)
        saved.append((owner, name, static))
    try:
        yield T
    finally:
        for owner, name, static in reversed(saved):
            setattr(owner, name, static)


SIM_PARTS = ("closed-loop graph (ClosedLoop.functions, uncompiled runs only)",
             "compiled(): the structure's loop (a dict look-up once set up in the process; else disk or build)",
             "chunk loop: chunks (states and their logged signals) through buffers (by difference)",
             "divergence checks (rrarm.sim.simulate._Run.check)",
             "SimResult.from_states")


def simulate_patches():
    import importlib

    from rrarm.sim.closed_loop import ClosedLoop
    from rrarm.sim.result import SimResult
    sim = importlib.import_module("rrarm.sim.simulate")      # the module: rrarm.sim.simulate is the function
    return [(ClosedLoop, "functions", "_graph"), (sim, "_functions", "_functions"), (sim._Run, "check", "_checks"),
            (SimResult, "from_states", "_from_states")]


def simulate_parts(T: dict, total: float) -> dict:
    """The SIM_PARTS of one or more simulate() calls of ``total`` seconds from the raw timers."""
    graph, fns, checks, fs = (T.get(k, 0.0) for k in ("_graph", "_functions", "_checks", "_from_states"))
    return dict(zip(SIM_PARTS, (graph, fns - graph, total - fns - checks - fs, checks, fs)))


def simulate_timed(case):
    """(seconds, final x, {part: seconds}) of rrarm.simulate(scenario), timers around its parts."""
    import numpy as np

    import rrarm

    T: dict = {}
    with timed(T, simulate_patches()):
        t0 = _pc()
        r = rrarm.simulate(case.scenario)
        dt = _pc() - t0
    return dt, np.concatenate([r.q[-1], r.qd[-1], r.xc[-1]]), simulate_parts(T, dt)


@contextlib.contextmanager
def cold_cache():
    """XDG_CACHE_HOME pointed at a fresh temporary folder (rrarm's compile cache is empty), and the
    loops this process holds forgotten (rrarm.sim.loop_cache keeps them in memory by structure)."""
    from rrarm.sim import loop_cache
    loop_cache.clear()
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-cold-") as tmp, mock.patch.dict(os.environ, XDG_CACHE_HOME=tmp):
        yield
    loop_cache.clear()


# -- the run ------------------------------------------------------------------------------------
def _fmt_ns(x: float | None) -> str:
    return "—" if x is None else f"{x:,.0f}" if x >= 100 else f"{x:.1f}"


def _fr(x: float | None) -> str:
    return fmt_ratio(x, None if x is None else 1.0)


def run(args):
    quick, repeats = args.quick, args.repeats
    t_final = QUICK_T_FINAL if quick else None
    numpy_steps = args.cl_numpy_steps or (2_000 if quick else NUMPY_STEPS)
    n_cold = 1 if quick else min(repeats, 3)
    load0 = os.getloadavg()[0]
    cases = {name: make_case(name, t_final) for name in SCENARIOS}

    # Warm the compile cache and load rrarm's native binding before anything is timed (so that
    # the cold-cache runs rebuild the closed loop only).
    import rrarm
    rrarm.RRArm()
    fns = {name: c.loop.compiled() for name, c in cases.items()}
    for c in cases.values():
        rrarm.simulate(c.scenario)

    keys = ("cold", "simulate", "chunk", "driver", "hand", "numpy")
    S = {name: {k: [] for k in keys} for name in cases}         # seconds per step
    P = {name: [] for name in cases}                             # simulate()'s parts, per repetition
    cold_compiled = {name: [] for name in cases}
    final: dict = {name: {} for name in cases}
    notes_build = []
    with tempfile.TemporaryDirectory(prefix="rrarm-bench-cl-") as tmpname:
        tmp = Path(tmpname)
        hand, hand_info = build_hand(tmp)
        if hand is None:
            notes_build.append(f"Hand-written C: not run ({hand_info}).")
        configs = {name: hand_config(c) for name, c in cases.items()}
        drivers = {}
        for name, c in cases.items():
            drivers[name], err = build_driver(c, tmp)
            if drivers[name] is None:
                notes_build.append(f"{name}: CasADi step in C not run ({err}).")

        for r in range(repeats):
            for name, case in cases.items():
                loop, steps = case.loop, case.steps
                if r < n_cold:
                    with cold_cache():
                        t, _, parts = simulate_timed(make_case(name, t_final))
                    S[name]["cold"].append(t / steps)
                    cold_compiled[name].append(parts[SIM_PARTS[0]] + parts[SIM_PARTS[1]])
                z0 = " ".join(repr(float(v)) for v in loop.initial())
                for _ in range(ROUNDS):
                    t, final[name]["simulate"], parts = simulate_timed(case)
                    S[name]["simulate"].append(t / steps)
                    P[name].append(parts)
                    t, done, Z = chunk_loop(fns[name], loop, case.n_samples)
                    S[name]["chunk"].append(t / done)
                    final[name]["chunk"], final[name]["Z"] = Z[-1, : loop.nx], Z
                    if drivers[name] is not None:
                        ns, z = run_binary(drivers[name], [str(steps), str(case.k), str(loop.nz)], z0)
                        S[name]["driver"].append(ns * 1e-9)
                        final[name]["driver"] = z[: loop.nx]
                    if hand is not None and configs[name][0] is not None:
                        ns, final[name]["hand"] = run_binary(hand, [str(steps), str(case.k)], configs[name][0])
                        S[name]["hand"].append(ns * 1e-9)
                t, final[name]["numpy"] = numpy_loop(case, numpy_steps)
                S[name]["numpy"].append(t / numpy_steps)

        load1 = os.getloadavg()[0]

    # ==================================================================================== tables
    ns = {name: {k: (None if (m := _median(v)) is None else m * 1e9) for k, v in S[name].items()} for name in cases}
    # '/ hand C': the median of the per-repetition ratios (each pair measured seconds apart, so a
    # burst of load on this shared machine hits both); the ns/step columns: the medians themselves.
    pr = {name: {k: (_median([a / b for a, b in zip(S[name][k], S[name]["hand"])]) if k in ("simulate", "chunk", "driver")
                     else None if ns[name][k] is None or ns[name]["hand"] is None else ns[name][k] / ns[name]["hand"])
                 for k in keys} for name in cases}

    labels = {"cold": "rrarm.simulate(scenario), first call (cold compile cache)",
              "simulate": "rrarm.simulate(scenario), warm compile cache",
              "chunk": "bare compiled chunk through buffers (simulate's chunk loop alone)",
              "driver": "CasADi's generated RK4 step in a plain C loop",
              "hand": "hand-written C (closed_loop_hand.c)",
              "numpy": "NumPy per-step loop (rrarm.RRArm per stage)"}
    rows = []
    for k in keys:
        cells = []
        for name, case in cases.items():
            x = ns[name][k]
            cells += [fmt_s(None if x is None else x * 1e-9 * case.steps), _fmt_ns(x), _fr(pr[name][k])]
        rows.append([labels[k], *cells])
    header = ["candidate", *(c for name in cases for c in (f"{name} s", f"{name} ns/step", f"{name} / hand C"))]
    agree = []
    for name, case in cases.items():
        f, nx = final[name], case.loop.nx
        j = numpy_steps // case.k
        parts = [f"{what} vs simulate() {_maxdiff(f[key], f['simulate']):.1e}"
                 for key, what in (("chunk", "bare chunk"), ("driver", "CasADi step in C"), ("hand", "hand C")) if key in f]
        if "numpy" in f and numpy_steps % case.k == 0 and j < f["Z"].shape[0]:
            parts.append(f"NumPy loop vs compiled after {numpy_steps:,} steps {_maxdiff(f['numpy'], f['Z'][j, :nx]):.1e}")
        agree.append(f"{name}: " + ", ".join(parts))
    notes = [
        f"Median of {repeats} interleaved repetitions, each with {ROUNDS} rounds of the warm simulate, the bare chunk "
        f"and the C loops, then one NumPy loop over {numpy_steps:,} steps (per step extrapolated to the horizon, so "
        f"its 's' column is an estimate); the first call in the first {n_cold} repetitions.  '/ hand C' is the median "
        "of the per-round ratios, the two measured within a second (first call, NumPy: the ratio of the medians): "
        "this shared 2-core VM slows any of them by up to ~1.8x for a moment.  rrarm.sim.simulate = `rrarm.simulate(rrarm.load_scenario(path))` whole: ClosedLoop graph, cache "
        "key and load, the chunk loop with its divergence checks, the logged signals, SimResult.from_states; timers "
        "wrapped around those parts (table below) add four Python calls per run.  Bare chunk: the same compiled "
        "chunk called as simulate() calls it (`rrarm.sim.closed_loop.buffered`, into one (N + 1, nz) array), nothing "
        "else.  C loops: their own clock around the loop (process start excluded), one sample stored every 10 "
        f"steps as the compiled path does; hand C `{hand_info}`, CasADi's step "
        f"`gcc {' '.join(step_flags(''))}` as rrarm builds a loop of its size."
        + (f"  --quick: every horizon cut to {QUICK_T_FINAL:g} s." if quick else "")
        + f"  1-min load average {load0:.2f} at the start, {load1:.2f} after these candidates ({os.cpu_count()} cores).",
        "First call: a fresh XDG_CACHE_HOME, so rrarm builds the closed loop's library (SX graph, codegen, gcc -O3 "
        "of the step functions with the chunk's C loop around them, sample and the two signal functions, load): "
        "of which graph + compiled() " + ", ".join(
            f"{name} {fmt_s(_median(cold_compiled[name]))} s" for name in cases if cold_compiled[name]) + ".",
        "Final state, max abs difference over (q, qd, xc) after the whole horizon: " + "; ".join(agree) + ".",
        "sin/cos/fmod calls in CasADi's C of the loop's RK4 step (rrarm_cl_step, w an input): " + ", ".join(
            f"{name} {libm_calls(c.loop.step)}" for name, c in cases.items())
        + " (the hand-written loop: 28 and 22 per step).",
        *notes_build,
        *(f"{name}: hand C not run: {why}." for name, (cfg, why) in configs.items() if cfg is None),
    ]
    steps_title = " / ".join(sorted({f"{c.steps:,}" for c in cases.values()}))
    yield Section(f"Closed loop, {steps_title} RK4 steps of dt = 1 ms (adaptive: 13 states, mrac: 17)",
                  markdown_table(header, rows), notes)

    # Targets.
    trows = []
    for name in cases:
        n, p = ns[name], pr[name]
        r_np = None if n["numpy"] is None or n["simulate"] is None else n["numpy"] / n["simulate"]
        trows.append([f"{name}: compiled path >= {TARGET_NUMPY:g}x faster than the NumPy loop", _fr(r_np),
                      met(None if r_np is None else r_np >= TARGET_NUMPY)])
        for key, what in (("simulate", "compiled path (rrarm.sim.simulate, warm cache)"), ("chunk", "bare compiled chunk")):
            trows.append([f"{name}: {what} <= {TARGET_HAND:g}x hand C per step", _fr(p[key]),
                          met(None if p[key] is None else p[key] <= TARGET_HAND)])
    # What the bare loops (no per-run costs) do against the NumPy loop: the ceiling for rrarm.sim.simulate.
    loops = {"hand": "hand C", "driver": "CasADi step in C", "chunk": "bare chunk"}
    ceiling = "; ".join(f"{name} " + ", ".join(f"{what} {fmt_ratio(ns[name]['numpy'], ns[name][k])}" for k, what in loops.items()
                                               if ns[name][k]) for name in cases)
    below = all(ns[n]["numpy"] / ns[n][k] < TARGET_NUMPY for n in cases for k in loops if ns[n]["numpy"] and ns[n][k])
    tnotes = [f"Why >= {TARGET_NUMPY:g}x the NumPy loop "
              + ("cannot be met by any implementation here" if below else "is at the limit of any implementation here")
              + f": NumPy loop / the bare loops = {ceiling}.  The hand-written C is as direct as this loop can be written, rrarm's compiled code runs "
              "at about its speed, and rrarm.sim.simulate is such a loop plus per-run costs (graph, cache key, signals, "
              "SimResult), so it can only approach these ratios from below.  The NumPy loop is not a naive one: it "
              "already calls rrarm's fast per-call binding (~0.3 µs per `Y` / `forward_dynamics`), so its " + ", ".join(
                  f"{ns[name]['numpy'] / 1e3:.0f}" for name in cases if ns[name]["numpy"]) + " µs per "
              "step are mostly NumPy's small-array overhead; the ratio is capped by that, not by the generated code.  "
              f"The target would need restating, e.g. as the per-step bound against the hand C (the '<= {TARGET_HAND:g}x' "
              "rows).",
              f"'/ hand C' = per step, same horizon, same stored samples; '<= {TARGET_HAND:g}x' for the whole rrarm.sim.simulate "
              "includes its per-run fixed costs (graph, cache key, signals, SimResult), which a shorter horizon "
              "weighs more."]
    yield Section("Targets (issue)", markdown_table(["target", "measured", "status"], trows, "lrl"), tnotes)

    # Where simulate()'s time goes.
    prow = []
    for key in (*SIM_PARTS, None):
        cells = []
        for name in cases:
            tot = _median([sum(p.values()) for p in P[name]])
            x = tot if key is None else _median([p[key] for p in P[name]])
            cells += [f"{x * 1e3:.1f}", f"{x / tot:.0%}"]
        prow.append([key or "rrarm.simulate(scenario), whole", *cells])
    chunk_ms = {name: ns[name]["chunk"] * 1e-6 * case.steps for name, case in cases.items()}
    yield Section("Where rrarm.simulate(scenario)'s time goes (ms per run, warm cache)",
                  markdown_table(["part", *(c for name in cases for c in (f"{name} ms", "share"))], prow),
                  [f"Median of the {repeats * ROUNDS} timed runs of the table above, per part (so the parts need not add up to the "
                   "whole exactly).  Timers wrapped around `ClosedLoop.functions`, `rrarm.sim.simulate._functions` (which "
                   "calls `loop.compiled()`), `rrarm.sim.simulate._Run.check` and `SimResult.from_states`; the chunk loop is "
                   "the rest: " + "; ".join(f"{name} {prow[2][1 + 2 * i]} ms against {chunk_ms[name]:.1f} ms for the "
                                            "bare chunk loop alone" for i, name in enumerate(cases))
                   + " (the difference: the Python of each chunk -- event look-up, buffer setup -- and the noise "
                   "between separately measured runs; the signals are logged inside the chunks)."])
