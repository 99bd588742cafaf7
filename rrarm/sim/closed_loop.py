"""Plant + controller + reference composed into one closed-loop ODE, discretised by RK4 and
compiled (docs/design.md §5).

The integrated vector is z = (x_plant, x_controller, n, p): n counts steps (t = n dt, exact in
floating point) and p holds the plant's true parameters, carried unchanged so that an event
(a payload grasped at time T) changes them between chunks without recompiling.

    step:   z -> z after one RK4 step of  xdot = f(x, t, p)
    sample: step.fold(k)               one output sample = k steps, intermediate steps discarded
    chunk:  sample.mapaccum(M)         M samples in one call, kept
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from rrarm.model.ccompile import cached_library

# No -Wall -Werror: CasADi's generated loops trigger harmless unused-variable warnings.
LOOP_FLAGS = ("-O3", "-fPIC", "-shared")


@dataclass(frozen=True)
class ClosedLoop:
    plant: object
    controller: object
    reference: object
    dt: float = 1e-3
    steps_per_sample: int = 10
    samples_per_chunk: int = 500
    tau_max: tuple | None = None      # symmetric torque saturation per joint

    @property
    def nx(self) -> int:
        return self.plant.n_states + self.controller.n_states

    @property
    def n_p(self) -> int:
        return len(self.plant.parameter_vector())

    @property
    def nz(self) -> int:
        return self.nx + 1 + self.n_p

    def initial(self) -> np.ndarray:
        return np.concatenate([self.plant.initial_state(), self.controller.initial_state(), [0.0],
                               self.plant.parameter_vector()])

    def _law(self, x, t):
        xp, xc = x[: self.plant.n_states], x[self.plant.n_states:]
        q, qd = self.plant.outputs(xp)
        ref = self.reference.signals(t)
        if hasattr(self.plant, "measured"):   # sensor signals beside q, qd (e.g. a contact force)
            ref = {**ref, **self.plant.measured(xp)}
        tau, xc_dot = self.controller.law(t, q, qd, xc, ref)
        if self.tau_max is not None:
            lim = ca.DM(self.tau_max)
            tau = ca.fmin(ca.fmax(tau, -lim), lim)
        return q, qd, ref, tau, xc_dot

    @cached_property
    def ode(self) -> ca.Function:
        """f(x, t, p) -> xdot."""
        x, t, p = ca.SX.sym("x", self.nx), ca.SX.sym("t"), ca.SX.sym("p", self.n_p)
        _, _, _, tau, xc_dot = self._law(x, t)
        xp_dot = self.plant.dynamics(x[: self.plant.n_states], tau, p)
        return ca.Function("rrarm_cl_ode", [x, t, p], [ca.vertcat(xp_dot, xc_dot)], ["x", "t", "p"], ["xdot"])

    @cached_property
    def _logged(self) -> tuple:
        """(x, t, tau, desired, extra): the symbols and the logged expressions.  extra holds the
        optional plant.logged(x_plant) and controller.logged(t, q, qd, xc, ref) signals (task-space
        position, contact force, det J, ...)."""
        x, t = ca.SX.sym("x", self.nx), ca.SX.sym("t")
        q, qd, ref, tau, _ = self._law(x, t)
        xc = x[self.plant.n_states:]
        des = self.controller.desired(t, xc, ref)
        extra = {}
        if hasattr(self.plant, "logged"):
            extra.update(self.plant.logged(x[: self.plant.n_states]))
        if hasattr(self.controller, "logged"):
            extra.update(self.controller.logged(t, q, qd, xc, ref))
        clash = sorted(set(extra) & {"tau", *des})
        if clash:
            raise ValueError(f"logged signals {clash} clash with the desired signals")
        return x, t, tau, des, extra

    @property
    def extra_signal_names(self) -> tuple:
        """Names of the plant's and controller's extra logged signals (SimResult.signals)."""
        return tuple(self._logged[4])

    @cached_property
    def signals(self) -> ca.Function:
        """(x, t) -> named logged signals: tau (applied), q_d, qd_d, qdd_d (and any other entries
        of controller.desired), then the extra_signal_names."""
        x, t, tau, des, extra = self._logged
        names = ["tau", *des, *extra]
        # Inputs named state/time, so that a logged signal may be called x (the tip position).
        return ca.Function("rrarm_cl_signals", [x, t], [tau, *des.values(), *extra.values()], ["state", "time"], names)

    @cached_property
    def step(self) -> ca.Function:
        """One classical RK4 step on z."""
        z = ca.SX.sym("z", self.nz)
        x, n, p = z[: self.nx], z[self.nx], z[self.nx + 1:]
        h, t = self.dt, z[self.nx] * self.dt
        f = self.ode
        k1 = f(x, t, p)
        k2 = f(x + h / 2 * k1, t + h / 2, p)
        k3 = f(x + h / 2 * k2, t + h / 2, p)
        k4 = f(x + h * k3, t + h, p)
        x_next = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return ca.Function("rrarm_cl_step", [z], [ca.vertcat(x_next, n + 1, p)], ["z"], ["z_next"])

    @cached_property
    def sample(self) -> ca.Function:
        return ca.Function("rrarm_cl_sample", [z := ca.MX.sym("z", self.nz)],
                           [self.step.fold(self.steps_per_sample)(z)], ["z"], ["z_next"])

    @cached_property
    def chunk(self) -> ca.Function:
        # Wrapped under a fixed name: mapaccum renames (or returns `sample` itself) for some M.
        z = ca.MX.sym("z", self.nz)
        return ca.Function("rrarm_cl_chunk", [z], [self.sample.mapaccum(self.samples_per_chunk)(z)], ["z"], ["Z"])

    @cached_property
    def signal_layout(self) -> tuple:
        """((name, size), ...) of the rows of signal_vector, in the order of `signals`."""
        f = self.signals
        return tuple((f.name_out(i), f.numel_out(i)) for i in range(f.n_out()))

    @property
    def stored_columns(self) -> int:
        """float64 values simulate() stores per sample: z (states, step counter, plant parameters)
        and the logged signals (building their expressions, compiling nothing)."""
        return self.nz + sum(size for _, size in self.signal_layout)

    @cached_property
    def signal_vector(self) -> ca.Function:
        """z -> all logged signals stacked in one column (t = n dt from z, like the step)."""
        z = ca.SX.sym("z", self.nz)
        outs = self.signals(z[: self.nx], z[self.nx] * self.dt)
        outs = outs if isinstance(outs, (list, tuple)) else [outs]
        return ca.Function("rrarm_cl_sig", [z], [ca.vertcat(*(ca.vec(o) for o in outs))], ["z"], ["s"])

    @cached_property
    def signal_chunk(self) -> ca.Function:
        """The signals of a whole chunk's samples: (nz, M) -> (n_sig, M)."""
        Z = ca.MX.sym("Z", self.nz, self.samples_per_chunk)
        return ca.Function("rrarm_cl_sig_chunk", [Z], [self.signal_vector.map(self.samples_per_chunk)(Z)],
                           ["Z"], ["S"])

    def functions(self) -> "LoopFunctions":
        """The loop's functions as CasADi evaluates them (no compilation)."""
        return LoopFunctions(self.chunk, self.sample, self.signal_chunk, self.signal_vector)

    def compiled(self) -> "LoopFunctions":
        """The same functions as compiled code, built once per distinct closed loop and cached by
        the hash of the generated C.  Raises rrarm.model.ccompile.CompilerError without a compiler."""
        cg = ca.CodeGenerator("rrarm_closed_loop.c")
        for f in self.functions():
            cg.add(f)
        source = cg.dump()
        digest = hashlib.sha256(source.encode()).hexdigest()
        # The full source hash goes into the record: a library copied in from another loop's
        # folder (with or without its record) fails the check and is rebuilt before ca.external
        # loads it.  The C file is kept beside the library for inspection.
        lib = cached_library("closed_loop", digest[:20], "rrarm_closed_loop.so", digest,
                             written={"rrarm_closed_loop.c": source}, flags=LOOP_FLAGS)
        return LoopFunctions(*(ca.external(f.name(), str(lib)) for f in self.functions()))


@dataclass(frozen=True)
class LoopFunctions:
    """chunk: z -> (nz, M) states; sample: z -> z one output sample later; signal_chunk:
    (nz, M) -> (n_sig, M); signal_vector: z -> (n_sig,)."""

    chunk: ca.Function
    sample: ca.Function
    signal_chunk: ca.Function
    signal_vector: ca.Function

    def __iter__(self):
        return iter((self.chunk, self.sample, self.signal_chunk, self.signal_vector))


def buffered(f: ca.Function):
    """call(a, out): evaluate a one-input, one-output Function from and into numpy buffers
    (C-contiguous float64; a (M, n) row block is CasADi's column-major (n, M)), without CasADi's
    per-call conversion of numpy arrays."""
    buf, evaluate = f.buffer()

    def call(a: np.ndarray, out: np.ndarray) -> None:
        buf.set_arg(0, memoryview(a))
        buf.set_res(0, memoryview(out))
        evaluate()
    return call
