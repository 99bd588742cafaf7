"""The compiled controller step of a sampled-data loop, for a plant loop written in Python (a MuJoCo
model stepped through its own bindings, a hardware-in-the-loop bench): one call per control period.

    stepper = ControllerStepper(SampledLoop(plant, controller, reference, Sampling(500.0)))
    for k in range(K):
        tau = stepper.step(k * stepper.period, q, qd)      # tau held over [t_k, t_k + T)
        ... advance the plant by T with tau, read q, qd ...

It is the function rrarm's sampled loop calls and rrarm-export emits as C (rrarm.sim.discrete):
(t, q, qd, xc, w[, measured]) -> (tau, xc_next), its states xc kept here and advanced by each step.
The caller applies the sensor path (delay, noise, quantisation) itself.  Compiled once per
structure (the loop's key) into the compile cache, called through buffers (no conversion of numpy
arrays per call).
"""
from __future__ import annotations

import hashlib

import casadi as ca
import numpy as np

from rrarm.model import ccompile

LIBRARY = "rrarm_ctrl_step.so"
# The robot functions the step calls (a spatial arm's, rrarm.model.symbolic) are linked into its
# library (-Bsymbolic: its calls stay there), as in the closed loops' and with their flags
# (rrarm.sim.closed_loop.loop_flags).


def compiled_step(loop) -> ca.Function:
    """loop.controller_step as compiled code, built once per structure (CompilerError without a compiler)."""
    from rrarm.model import compiled as robot_code
    from rrarm.model import symbolic
    from rrarm.sim.closed_loop import loop_flags
    f = loop.controller_step
    digest = loop.structure.digest
    cg = ca.CodeGenerator("rrarm_ctrl_step.c")
    cg.add(f)
    source = cg.dump()
    calls = symbolic.calls_in([f])
    objects = [o for folder, names in calls.items() for o in robot_code.objects(folder, names)]
    if digest is None:
        digest = "uncached-" + hashlib.sha256(source.encode()).hexdigest()
    linked = tuple(sorted(name for names in calls.values() for name in names))
    flags = loop_flags(source)
    key = hashlib.sha256(("controller step", digest, flags, linked).__repr__().encode()).hexdigest()
    lib = ccompile.find_library("controller_step", key[:24], LIBRARY, key)
    if lib is None:
        lib = ccompile.cached_library("controller_step", key[:24], LIBRARY, key,
                                      written={"rrarm_ctrl_step.c": source}, flags=flags, objects=objects)
    return ca.external(f.name(), str(lib))


class ControllerStepper:
    """The controller of a SampledLoop with its states: step(t, q, qd[, measured]) -> tau."""

    def __init__(self, loop, compiled: bool = True):
        loop = loop.resolved()
        self.loop, self.period = loop, loop.sampling.period
        self.function = compiled_step(loop) if compiled else loop.controller_step
        self.w = np.ascontiguousarray(loop.w[:loop.nw_controller])
        self.xc = np.ascontiguousarray(loop.controller.initial_state(), dtype=float)
        self._next = np.empty_like(self.xc)
        self.tau = np.zeros(loop.n)
        self._buffer, self._evaluate = self.function.buffer()
        self._t = np.zeros(1)
        self.measured = loop.measured

    @property
    def state_names(self) -> list:
        return list(self.loop.controller.state_names())

    def step(self, t: float, q, qd, measured=None) -> np.ndarray:
        """The torque to hold over [t, t + T) from the sensors' q, qd (and the plant's measured
        signals, stacked, when the law reads them); the controller's states advance by one period."""
        self._t[0] = t
        args = [self._t, np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qd, dtype=float), self.xc, self.w]
        if self.measured:
            if measured is None:
                names = ", ".join(name for name, _ in self.measured)
                raise ValueError(f"measured: this controller reads {names}; pass them stacked")
            args.append(np.ascontiguousarray(measured, dtype=float))
        for i, a in enumerate(args):
            self._buffer.set_arg(i, memoryview(a))
        self._buffer.set_res(0, memoryview(self.tau))
        self._buffer.set_res(1, memoryview(self._next))
        self._evaluate()
        self.xc, self._next = self._next, self.xc
        return self.tau.copy()
