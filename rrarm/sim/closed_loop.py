"""Plant + controller + reference composed into one closed-loop ODE, discretised by RK4 and
compiled (docs/design.md §5), once per *structure*.

The integrated vector is z = (x_plant, x_controller, n, p): n counts steps (t = n dt, exact in
floating point) and p holds the plant's true parameters, carried unchanged so that an event
(a payload grasped at time T) changes them between chunks without recompiling.  Every other
number of the run -- the controller's gains, its belief's parameters, the reference's
amplitudes and periods, the torque limits -- is the second input w of every function: the law is
built from symbolic twins of the controller and the reference (rrarm.sim.twin), so runs that
differ only in numbers share one compiled loop (rrarm.sim.loop_cache, keyed by the structure).

    step:   (z, w) -> z after one RK4 step of  xdot = f(x, t, p, w)
    sample: (z, w) -> k steps later             one output sample, intermediate steps discarded
    chunk:  (z, w) -> (nz, M)                   M samples in one call, kept

The loop's C stays small whatever the robot (docs/design.md §5, "Compiled code"): a large robot
function is a call of its compiled code (rrarm.model.symbolic), the four RK4 stages of a large
ODE are four calls of one ODE function, the compiled chunk a C loop over the step functions that
writes each sample in place (rrarm.sim.chunk_driver; uncompiled, CasADi's mapaccum over the
sample function, the same calls), and the signals one function.
"""
from __future__ import annotations

import hashlib
import sys
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from rrarm.sim import arguments, chunk_driver, loop_cache, twin
from rrarm.sim.loop_cache import build_count, stats  # noqa: F401  (the counters, re-exported)

# No -Wall -Werror: CasADi's generated loops trigger harmless unused-variable warnings.  The
# robot's functions the loop calls are linked into its library (-Bsymbolic: its calls stay there),
# and gcc is told so (-fno-semantic-interposition): it may inline the library's own global
# functions -- CasADi's casadi_sq, five calls per RK4 step of a planar loop otherwise, and the step
# functions into the chunk's loop (rrarm.sim.chunk_driver).
LOOP_FLAGS = ("-fPIC", "-fno-semantic-interposition", "-shared", "-Wl,-Bsymbolic")
# The level by the size of the loop's C (bench/opt_levels.py, bench/RESULTS.md): a loop of this
# size and more (a spatial arm's, 140-170 kB: the law and RK4 around calls of the robot's
# functions) at -O2, which compiles the PUMA 560's Slotine-Li loop in 1.06 s against -O3's 1.77 s
# and steps as fast (13.3 against 13.5 us); a smaller one (a planar arm's, the dynamics inlined,
# 0.06-0.11 MB since the chunk is a C loop: bench/first_run.py prints the sizes) at -O3, which
# steps 1-4 % faster there and compiles in under a second anyway.  The
# states are bit-identical at every level (no -ffast-math).
O2_FROM_BYTES = 128 * 1024


def loop_flags(source: str) -> tuple[str, ...]:
    """gcc's flags for a closed loop's (or a controller step's) C ``source``."""
    return ("-O2" if len(source) >= O2_FROM_BYTES else "-O3", *LOOP_FLAGS)
# An ODE of at most this many SX operations is inlined into each RK4 stage (the planar robots'
# loops: the stages share the reference at t + h/2 and cost no calls); a larger one is called.
STAGES_INLINE_MAX = 1000


@dataclass(frozen=True)
class Structure:
    """What one compiled loop serves.  digest: the cache key (None: not cacheable, built for its
    run only); signal_digest: the same without the time grid (the logged signals' layout);
    w: this run's numbers; sizes: the lengths of w's parts (controller, reference, tau_max)."""

    digest: str | None
    signal_digest: str | None
    w: np.ndarray
    sizes: tuple
    parametric: bool
    constants: bool = True            # some numbers are constants of the code (a part not parametric)


@dataclass(frozen=True)
class ClosedLoop:
    plant: object
    controller: object
    reference: object
    dt: float = 1e-3
    steps_per_sample: int = 10
    samples_per_chunk: int = 500
    tau_max: tuple | None = None      # symmetric torque saturation per joint
    parametric: bool = True           # False: every number baked into the code (and into the key)

    def __post_init__(self):
        # The user's arguments, checked before any graph is built (rrarm.sim.arguments): a
        # ValueError naming the argument, not a CasADi assertion from inside the loop's graph.
        arguments.check_parts(self.plant, self.controller, self.reference)
        arguments.positive("dt", self.dt)
        arguments.count("steps_per_sample", self.steps_per_sample)
        arguments.count("samples_per_chunk", self.samples_per_chunk)
        arguments.flag("parametric", self.parametric)
        if self.tau_max is not None:
            object.__setattr__(self, "tau_max", arguments.torque_limits(self.tau_max, self.plant.n))

    @cached_property
    def nx(self) -> int:
        return self.plant.n_states + self.controller.n_states

    @cached_property
    def n_p(self) -> int:
        return len(self.plant.parameter_vector())

    @cached_property
    def nz(self) -> int:
        return self.nx + 1 + self.n_p

    def initial(self) -> np.ndarray:
        return np.concatenate([self.plant.initial_state(), self.controller.initial_state(), [0.0],
                               self.plant.parameter_vector()])

    # -- the structure and its numbers -------------------------------------------------------------
    @cached_property
    def structure(self) -> Structure:
        try:
            return self._structure(self.parametric)
        except twin.Unkeyable:
            return Structure(None, None, np.zeros(0), (0, 0, 0), False, True)

    def _structure(self, parametric: bool) -> Structure:
        version = sys.modules["rrarm"].__version__      # the package (a parent: always imported)
        parts, values, modules, constants = [], [], set(), False
        for obj in (self.controller, self.reference):
            key, w, mods, const = twin.describe(obj) if parametric else twin.describe_exact(obj)
            parts.append(key)
            values.append(w)
            modules |= mods
            constants |= const
        if self.tau_max is None:
            parts.append(("saturation", False))
            values.append(np.zeros(0))
        else:
            lim = np.asarray(self.tau_max, float)
            parts.append(("saturation", True, lim.shape) if parametric else ("saturation", twin.exact(lim)))
            values.append(lim if parametric else np.zeros(0))
        plant, mods = twin.plant_key(self.plant)
        modules |= mods
        code = (twin.code_digest(), *((m, twin.module_digest(m)) for m in twin.outside_layers(modules)))
        what = ("rrarm closed loop", version, ca.__version__, LOOP_FLAGS, O2_FROM_BYTES, code, plant, *parts,
                self.nx, self.n_p)
        grid = (float(self.dt).hex(), int(self.steps_per_sample), int(self.samples_per_chunk))
        return Structure(hashlib.sha256(repr((what, grid)).encode()).hexdigest(),
                         hashlib.sha256(repr(what).encode()).hexdigest(),
                         np.concatenate(values), tuple(len(v) for v in values), parametric, constants)

    @property
    def w(self) -> np.ndarray:
        """This run's numbers, the second input of every loop function."""
        return self.structure.w

    @property
    def nw(self) -> int:
        return len(self.structure.w)

    # -- the expression graph (built on a cache miss only) -----------------------------------------
    @cached_property
    def _symbolic(self) -> tuple:
        """(controller, reference, torque limit, w): twins over the symbol w, or the numeric
        objects themselves when the loop is not parametric."""
        w = ca.SX.sym("w", self.nw)
        lim = None
        if self.structure.parametric:
            nc, nr, nt = self.structure.sizes
            controller, reference = twin.twin(self.controller, w[0:nc]), twin.twin(self.reference, w[nc:nc + nr])
            if self.tau_max is not None:
                lim = w[nc + nr:nc + nr + nt]
        else:
            controller, reference = self.controller, self.reference
            if self.tau_max is not None:
                lim = ca.DM(np.asarray(self.tau_max, float))
        return controller, reference, lim, w

    def _law(self, x, t):
        controller, reference, lim, _ = self._symbolic
        xp, xc = x[: self.plant.n_states], x[self.plant.n_states:]
        q, qd = self.plant.outputs(xp)
        ref = reference.signals(t)
        if hasattr(self.plant, "measured"):   # sensor signals beside q, qd (e.g. a contact force)
            ref = {**ref, **self.plant.measured(xp)}
        tau, xc_dot = controller.law(t, q, qd, xc, ref)
        if lim is not None:
            tau = ca.fmin(ca.fmax(tau, -lim), lim)
        return q, qd, ref, tau, xc_dot

    @cached_property
    def _graph(self) -> tuple:
        """(x, t, p, xdot, tau, desired, extra) from one build of the law: the symbols, the
        closed-loop derivative and the logged expressions.  extra holds the optional
        plant.logged(x_plant) and controller.logged(t, q, qd, xc, ref) signals (task-space
        position, contact force, det J, ...)."""
        loop_cache.count("graphs")
        controller = self._symbolic[0]
        x, t, p = ca.SX.sym("x", self.nx), ca.SX.sym("t"), ca.SX.sym("p", self.n_p)
        q, qd, ref, tau, xc_dot = self._law(x, t)
        xp, xc = x[: self.plant.n_states], x[self.plant.n_states:]
        xdot = ca.vertcat(self.plant.dynamics(xp, tau, p), xc_dot)
        des = controller.desired(t, xc, ref)
        extra = {}
        if hasattr(self.plant, "logged"):
            extra.update(self.plant.logged(xp))
        if hasattr(controller, "logged"):
            extra.update(controller.logged(t, q, qd, xc, ref))
        clash = sorted(set(extra) & {"tau", *des})
        if clash:
            raise ValueError(f"logged signals {clash} clash with the desired signals")
        return x, t, p, xdot, tau, des, extra

    @property
    def _logged(self) -> tuple:
        """(x, t, tau, desired, extra) of _graph."""
        x, t, _, _, tau, des, extra = self._graph
        return x, t, tau, des, extra

    @cached_property
    def ode(self) -> ca.Function:
        """f(x, t, p, w) -> xdot."""
        x, t, p, xdot = self._graph[:4]
        return ca.Function("rrarm_cl_ode", [x, t, p, self._symbolic[3]], [xdot], ["x", "t", "p", "w"], ["xdot"])

    @cached_property
    def ode_signals(self) -> ca.Function:
        """f(x, t, p, w) -> (xdot, s): the derivative and the logged signals stacked in one column,
        from one evaluation of the law (the first RK4 stage of a sample logs what it computes)."""
        x, t, p, xdot, tau, des, extra = self._graph
        s = ca.vertcat(*(ca.vec(v) for v in (tau, *des.values(), *extra.values())))
        return ca.Function("rrarm_cl_ode_signals", [x, t, p, self._symbolic[3]], [xdot, s], ["x", "t", "p", "w"],
                           ["xdot", "s"])

    @cached_property
    def signals(self) -> ca.Function:
        """(state, time, w) -> named logged signals: tau (applied), q_d, qd_d, qdd_d (and any other
        entries of controller.desired), then the extra signals."""
        x, t, tau, des, extra = self._logged
        names = ["tau", *des, *extra]
        # Inputs named state/time, so that a logged signal may be called x (the tip position).
        return ca.Function("rrarm_cl_signals", [x, t, self._symbolic[3]], [tau, *des.values(), *extra.values()],
                           ["state", "time", "w"], names)

    @cached_property
    def layout_function(self) -> ca.Function:
        """w -> zeros shaped and named as the outputs of `signals`: their layout, kept inside the
        compiled library without a second copy of the law."""
        f = self.signals
        return ca.Function("rrarm_cl_layout", [self._symbolic[3]], [ca.SX.zeros(f.sparsity_out(i).shape)
                                                                     for i in range(f.n_out())],
                           ["w"], [f.name_out(i) for i in range(f.n_out())])

    @cached_property
    def extra(self) -> ca.Function:
        """w -> one empty output per extra logged signal, named by it: the split of the signals
        into desired and extra, kept inside the compiled library."""
        names = list(self._logged[4])
        w = self._symbolic[3]
        return ca.Function("rrarm_cl_extra", [w], [ca.SX(0, 1) for _ in names], ["w"], names)

    @cached_property
    def _inline_stages(self) -> bool:
        return self.ode.n_instructions() <= STAGES_INLINE_MAX

    def _rk4(self, first: bool) -> ca.Function:
        """One classical RK4 step on z (first: also the signals at z, from its first stage): an SX
        graph with the ODE inlined into each stage, or, for an ODE of more than STAGES_INLINE_MAX
        operations, an MX graph of four calls of it (the same operations in the same order: the
        same numbers, in a quarter of the C).  Its first output, w itself, is never asked for:
        it makes CasADi's C read w at the top of the step (docs/design.md §5, "The chunk in C")."""
        sym = ca.SX if self._inline_stages else ca.MX
        z, w = sym.sym("z", self.nz), sym.sym("w", self.nw)
        x, n, p = z[: self.nx], z[self.nx], z[self.nx + 1:]
        h, t = self.dt, z[self.nx] * self.dt
        f = self.ode
        k1, *logged = self.ode_signals(x, t, p, w) if first else (f(x, t, p, w),)
        k2 = f(x + h / 2 * k1, t + h / 2, p, w)
        k3 = f(x + h / 2 * k2, t + h / 2, p, w)
        k4 = f(x + h * k3, t + h, p, w)
        x_next = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        name, outs = ("rrarm_cl_step0", ["w_read", "z_next", "s"]) if first else ("rrarm_cl_step", ["w_read", "z_next"])
        results = [w, ca.vertcat(x_next, n + 1, p), *logged]
        if sym is ca.SX:
            # Equal subexpressions of the four inlined stages computed once (the reference at
            # t + h/2 of stages 2 and 3, sin(w t) of q_d and qdd_d, ...): half the libm calls of
            # the step, each merged node the same operation on the same operands (the same bits).
            results = ca.cse(results)
        return ca.Function(name, [z, w], results, ["z", "w"], outs)

    @cached_property
    def step(self) -> ca.Function:
        """(z, w) -> (w, z after one RK4 step)."""
        return self._rk4(first=False)

    @cached_property
    def step0(self) -> ca.Function:
        """(z, w) -> (w, z after one RK4 step, the signals at z): the first step of a sample."""
        return self._rk4(first=True)

    @cached_property
    def sample(self) -> ca.Function:
        """(z, w) -> (z one output sample later, the signals at z): a chain of k step calls that all
        read the same w, the first of which logs."""
        z, w = ca.MX.sym("z", self.nz), ca.MX.sym("w", self.nw)
        _, out, s = self.step0(z, w)
        for _ in range(self.steps_per_sample - 1):
            out = self.step(out, w)[1]
        return ca.Function("rrarm_cl_sample", [z, w], [out, s], ["z", "w"], ["z_next", "s"])

    @cached_property
    def chunk(self) -> ca.Function:
        """(z, w) -> (Z, S): M samples and the signals of the M states they start from (z and the
        first M - 1 of Z), kept, as CasADi evaluates it (compiled, the chunk is
        rrarm.sim.chunk_driver's C loop over step0 and step: c_parts).  CasADi's mapaccum over the
        sample function, a tower of loops of at most ten calls each (an explicit chain of M calls
        took gcc 1-1.7 s of a loop's compile time when it was compiled); mapaccum maps its other
        inputs column by column, so w is repeated into M columns."""
        z, w = ca.MX.sym("z", self.nz), ca.MX.sym("w", self.nw)
        M = self.samples_per_chunk
        Z, S = self.sample.mapaccum("rrarm_cl_samples", M, 1, {})(z, ca.repmat(w, 1, M))
        return ca.Function("rrarm_cl_chunk", [z, w], [Z, S], ["z", "w"], ["Z", "S"])

    def c_parts(self) -> tuple:
        """(the functions CasADi generates C for, C appended to theirs): the compiled chunk is
        rrarm.sim.chunk_driver's loop over step0 and step (the same calls as `chunk`, without its
        copies); sample, signal_vector, the layout and extra are CasADi's."""
        return ((self.step0, self.step, self.sample, self.signal_vector, self.layout_function, self.extra),
                chunk_driver.chunk_source(self.step0, self.step, self.samples_per_chunk, self.steps_per_sample))

    @property
    def signal_layout(self) -> tuple:
        """((name, size), ...) of the rows of signal_vector, in the order of `signals`."""
        return loop_cache.layout(self)[0]

    @property
    def extra_signal_names(self) -> tuple:
        """Names of the plant's and controller's extra logged signals (SimResult.signals)."""
        return loop_cache.layout(self)[1]

    @property
    def stored_columns(self) -> int:
        """float64 values simulate() stores per sample: z (states, step counter, plant parameters)
        and the logged signals (their expressions built once per structure, compiling nothing)."""
        return self.nz + sum(size for _, size in self.signal_layout)

    @cached_property
    def signal_vector(self) -> ca.Function:
        """(z, w) -> all logged signals stacked in one column (t = n dt from z, like the step), by
        the same code as the chunk's (a call of ode_signals: the last sample of a run)."""
        z, w = ca.MX.sym("z", self.nz), ca.MX.sym("w", self.nw)
        _, s = self.ode_signals(z[: self.nx], z[self.nx] * self.dt, z[self.nx + 1:], w)
        return ca.Function("rrarm_cl_sig", [z, w], [s], ["z", "w"], ["s"])

    def functions(self) -> "LoopFunctions":
        """The loop's functions as CasADi evaluates them (no compilation), once per structure."""
        return loop_cache.functions(self, compiled=False)

    def compiled(self) -> "LoopFunctions":
        """The same functions as compiled code, built once per structure and cached by its key
        (in this process, and as a verified library on disk).  Raises
        rrarm.model.ccompile.CompilerError without a compiler."""
        return loop_cache.functions(self, compiled=True)

    def resolved(self) -> "ClosedLoop":
        """The loop whose functions (and w) a run uses: this one, or the same with every number
        baked in when the controller's law did not build on symbols (loop_cache)."""
        return loop_cache.resolved(self)


@dataclass(frozen=True)
class LoopFunctions:
    """chunk: (z, w) -> ((nz, M) states, (n_sig, M) their signals); sample: (z, w) -> (z one output
    sample later, the signals at z); signal_vector: (z, w) -> (n_sig,); signals: the named signals
    (compiled: their layout only, rrarm_cl_layout); extra: the names of the extra signals."""

    chunk: ca.Function
    sample: ca.Function
    signal_vector: ca.Function
    signals: ca.Function
    extra: ca.Function

    def __iter__(self):
        return iter((self.chunk, self.sample, self.signal_vector, self.signals, self.extra))

    @property
    def layout(self) -> tuple:
        f = self.signals
        return (tuple((f.name_out(i), f.numel_out(i)) for i in range(f.n_out())),
                tuple(self.extra.name_out()))


def buffered(f: ca.Function):
    """call(*inputs, *outputs): evaluate a Function from and into numpy buffers (C-contiguous
    float64; a (M, n) row block is CasADi's column-major (n, M)), without CasADi's per-call
    conversion of numpy arrays.  Outputs not given are not written."""
    buf, evaluate = f.buffer()
    n_in = f.n_in()

    def call(*arrays) -> None:
        for i in range(n_in):
            buf.set_arg(i, memoryview(arrays[i]))
        for i, a in enumerate(arrays[n_in:]):
            buf.set_res(i, memoryview(a))
        evaluate()
    return call
