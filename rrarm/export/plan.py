"""What an exported controller is (docs/sampled.md, "Exporting the controller"): the controller's
step of the sampled-data loop (rrarm.sim.discrete) at the scenario's control period, with or
without its reference generator, and everything the C library documents about it -- the layout of
the parameter array (the structure's w: names and offsets), the states and their names, the
reference signals and measured signals it takes, the initial state as a function of the parameters.

    plan = ExportPlan(plant, controller, reference, Sampling(500.0, saturation=50.0))
    plan.step, plan.init                 # the two CasADi Functions the C library evaluates
    plan.param_names, plan.params        # w: names and the scenario's values
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from rrarm.sim import twin
from rrarm.sim.closed_loop import ClosedLoop
from rrarm.sim.discrete import ControllerStep, InputSignals, measured_sizes
from rrarm.sim.sampling import Sampling


class ExportError(ValueError):
    """A controller that cannot be exported; the message is one line saying why."""


def signal_sizes(reference) -> tuple:
    """((name, size), ...) of the reference's signals, in the order it gives them."""
    t = ca.SX.sym("t")
    return tuple((name, int(v.numel())) for name, v in reference.signals(t).items())


@dataclass(frozen=True)
class ExportPlan:
    plant: object
    controller: object
    reference: object
    sampling: Sampling                # its rate is the step's; its saturation the torque limit
    with_reference: bool = True       # False: the reference's signals are inputs of the step

    def __post_init__(self):
        # The controller of a scenario on a MuJoCo plant is the one it runs on rrarm's model of the robot.
        object.__setattr__(self, "plant", getattr(self.plant, "model_plant", self.plant))
        object.__setattr__(self, "sampling", self.sampling.sized(self.plant.n))

    @cached_property
    def loop(self) -> ClosedLoop:
        """The continuous loop whose twins, w and limits the step is built from (numbers as inputs)."""
        reference = self.reference if self.with_reference else InputSignals(signal_sizes(self.reference))
        loop = ClosedLoop(self.plant, self.controller, reference, tau_max=self.sampling.saturation)
        if not loop.structure.parametric:
            raise ExportError(f"controller {type(self.controller).__name__}: its numbers are not inputs of the "
                              "compiled law (a class without parametric = True), so the library could not be re-tuned")
        return loop

    @cached_property
    def measured(self) -> tuple:
        """((name, size), ...) of the plant's sensor signals the law reads (a step input), or ()."""
        sizes = measured_sizes(self.plant)
        return sizes if ControllerStep(self.loop, self.sampling.period, sizes).reads_measured() else ()

    @property
    def n(self) -> int:
        return self.plant.n

    @property
    def n_states(self) -> int:
        return self.controller.n_states

    @property
    def period(self) -> float:
        return self.sampling.period

    @property
    def signals(self) -> tuple:
        """((name, size), ...) of the reference signals the step takes (none with the reference)."""
        return () if self.with_reference else tuple(self.loop.reference.sizes)

    @property
    def params(self) -> np.ndarray:
        """The scenario's values of the parameter array (w)."""
        return np.asarray(self.loop.structure.w, float)

    @cached_property
    def param_names(self) -> list:
        """One name per entry of w: controller.<field path>, reference.<field path>, tau_max[i]."""
        names = [f"controller.{k}" for k in twin.names(self.controller)]
        if self.with_reference:
            names += [f"reference.{k}" for k in twin.names(self.reference)]
        if self.sampling.saturation is not None:
            names += [f"tau_max[{i}]" for i in range(self.n)]
        if len(names) != len(self.params):
            raise ExportError(f"the parameter names ({len(names)}) do not match the parameters ({len(self.params)})")
        return names

    @property
    def state_names(self) -> list:
        return list(self.controller.state_names())

    @cached_property
    def step(self) -> ca.Function:
        """(t, q, qd, xc, w[, signals...][, measured]) -> (tau, xc_next), rrarm.sim.discrete."""
        return ControllerStep(self.loop, self.period, self.measured).function("step")

    @cached_property
    def init(self) -> ca.Function:
        """w -> xc(0): the controller's initial state from the parameters (theta_hat(0) is among them)."""
        nc = len(twin.describe(self.controller)[1])
        w = ca.SX.sym("w", len(self.params))
        A, b = self._initial_map(nc)
        x0 = ca.mtimes(ca.DM(A), w[:nc]) + ca.DM(b) if nc else ca.DM(b)
        return ca.Function("init", [w], [ca.SX(x0) if self.n_states else ca.SX(0, 1)], ["w"], ["xc0"])

    def _initial_map(self, nc: int) -> tuple:
        """(A, b) with initial_state = A w_c + b over the controller's numbers w_c: found column by
        column on twins with numeric w_c (0 and unit vectors, so a selection is exactly 0 and 1) and
        checked on the scenario's values; ExportError when the initial state is not affine in them."""
        def x0_of(wc):
            return np.asarray(twin.twin(self.controller, np.asarray(wc, float)).initial_state(), float).ravel()
        b = x0_of(np.zeros(nc))
        A = np.zeros((self.n_states, nc))
        for i in range(nc):
            e = np.zeros(nc)
            e[i] = 1.0
            A[:, i] = x0_of(e) - b
        wc = self.params[:nc]
        if not np.allclose(A @ wc + b, self.controller.initial_state(), rtol=1e-13, atol=1e-13):
            raise ExportError(f"controller {type(self.controller).__name__}: its initial state is not an affine "
                              "function of its numbers")
        return A, b
