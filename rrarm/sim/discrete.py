"""The controller of a sampled-data loop: one call per control period T (docs/sampled.md, "The
controller's step"), the same CasADi Function in rrarm's compiled loop and in an exported C library.

    step: (t_k, q_k, qd_k, xc_k, w [, signals] [, measured]) -> (tau_k, xc_{k+1})

    (tau, f) = law(t_k, q_k, qd_k, xc_k, ref(t_k))            the continuous law, its inputs held over [t_k, t_k + T)
    tau_k    = min(max(tau, -tau_max), tau_max)                 (when saturated)
    xc_{k+1} = xc_k + T (I - T/2 J)^-1 f,   J = df/dxc restricted to the strongly connected blocks of its pattern

The discrete scheme is the linearly implicit trapezoidal rule (a Rosenbrock step with gamma = 1/2)
taken block by block on the dependency graph of the controller's states (J's blocks below the
diagonal are treated explicitly):

- a state that does not feed back on itself (theta_hat of Slotine-Li, opspace and force, the
  linear MRAC's gains, a PID integrator) advances by explicit Euler, xc + T f: the adaptation law's
  own update -Gamma Y^T s, scaled by T, unchanged;
- a linear block with constant coefficients (the reference model W_m of eq. 24 per joint, a PID
  derivative filter N (x - z_f)) advances by the trapezoidal (Tustin) rule with its input held,
  which is A-stable: W_m and a filter of N = 974 / s (Table II) stay stable at any rate, where
  explicit Euler or RK4 would need T < 2/N or 2.8/N;
- the cost is one evaluation of the law and of the small diagonal blocks of J (1 x 1 or 2 x 2 for
  every shipped law) per period.

w is the continuous loop's (rrarm.sim.closed_loop.Structure): the controller's numbers, the
reference's, then the torque limits.  Without the reference generator (signals given), the
reference's signals are inputs of the step instead (InputSignals: no numbers of its own).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


@dataclass(frozen=True)
class InputSignals:
    """A reference whose signals are inputs of the controller's step: ((name, size), ...)."""

    sizes: tuple
    parametric = True

    def signals(self, t):
        return {name: ca.SX.sym(name, size) for name, size in self.sizes}


def advance(f, xc, T: float):
    """xc + T (I - T/2 J)^-1 f block by block (module docstring); f and xc SX columns."""
    n = xc.shape[0]
    if n == 0:
        return xc
    J = ca.jacobian(f, xc)
    rows, cols = J.sparsity().get_triplet()
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    count, label = connected_components(graph, directed=True, connection="strong")
    dx = [None] * n
    for b in range(count):
        idx = [int(i) for i in np.flatnonzero(label == b)]
        Jb, rhs = J[idx, idx], T * f[idx]
        step = rhs if Jb.nnz() == 0 else ca.solve(ca.SX.eye(len(idx)) - (T / 2) * Jb, rhs)
        for k, i in enumerate(idx):
            dx[i] = step[k]
    return xc + ca.vertcat(*dx)


def measured_sizes(plant) -> tuple:
    """((name, size), ...) of the plant's sensor signals beside q, qd (plant.measured: a contact force)."""
    if not hasattr(plant, "measured"):
        return ()
    x = ca.SX.sym("x", plant.n_states)
    return tuple((name, int(v.numel())) for name, v in plant.measured(x).items())


@dataclass(frozen=True)
class ControllerStep:
    """The step of `loop`'s controller (a rrarm.sim.closed_loop.ClosedLoop: its twins, w and torque
    limits) at period T.  measured: the plant's sensor signals the law reads (as inputs, stacked in
    one column); with_reference False: the reference's signals are inputs (``signal_sizes``)."""

    loop: object
    period: float
    measured: tuple = ()

    @property
    def n(self) -> int:
        return self.loop.plant.n

    @property
    def signal_sizes(self) -> tuple:
        """((name, size), ...) of the signal inputs (an InputSignals reference), () otherwise."""
        ref = self.loop.reference
        return tuple(ref.sizes) if isinstance(ref, InputSignals) else ()

    def expressions(self) -> tuple:
        """(inputs, tau, xc_next): the symbols and the step's expressions, every robot function
        inlined (rrarm.model.symbolic.recording): `advance` differentiates the law, which a call of
        compiled code (a spatial arm's regressor in rrarm's loops) cannot be, and rrarm-export's C
        calls no code of rrarm's."""
        from rrarm.model import symbolic
        with symbolic.recording():
            return self._expressions()

    def _expressions(self) -> tuple:
        controller, reference, lim, w = self.loop._symbolic
        n, nc = self.n, self.loop.controller.n_states
        t, q, qd, xc = ca.SX.sym("t"), ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("xc", nc)
        ref = reference.signals(t)
        inputs = [t, q, qd, xc, w] + [ref[name] for name, _ in self.signal_sizes]
        if self.measured:
            m = ca.SX.sym("measured", sum(size for _, size in self.measured))
            ref, k = dict(ref), 0
            for name, size in self.measured:
                ref[name], k = m[k:k + size], k + size
            inputs.append(m)
        tau, xc_dot = controller.law(t, q, qd, xc, ref)
        tau, xc_dot = ca.SX(tau), ca.SX(xc_dot)
        if lim is not None:
            tau = ca.fmin(ca.fmax(tau, -lim), lim)
        return inputs, tau, advance(xc_dot, xc, self.period)

    def function(self, name: str = "rrarm_ctrl_step") -> ca.Function:
        inputs, tau, xc_next = self.expressions()
        names = ["t", "q", "qd", "xc", "w", *(s for s, _ in self.signal_sizes)] + (["measured"] if self.measured else [])
        return ca.Function(name, inputs, [tau, xc_next], names, ["tau", "xc_next"])

    def reads_measured(self) -> bool:
        """Whether the law reads any of the plant's sensor signals (of `measured`)."""
        inputs, tau, xc_next = self.expressions()
        return bool(self.measured) and bool(ca.depends_on(ca.vertcat(tau, xc_next), inputs[-1]))
