"""Computed torque, paper VI.B (the notation of law blocks: docs/design.md §3; H, C, D, G the belief's):

```law ComputedTorque
e = q - q_d
edot = qd - qd_d
v = qdd_d - K_D @ edot - K_P @ e
tau = H(q) @ v + C(q, qd) @ qd + D @ qd + G(q)
```

With an exact model the error obeys edd + K_D edot + K_P e = 0.  `model` is the controller's
belief of the arm's parameters (a rrarm.Robot of any n, or ArmParameters for rr): give it wrong
values to see what model error does.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import casadi as ca
import numpy as np

from typing import Literal

from pydantic import Field, field_validator

from rrarm.model.arm import ArmParameters
from rrarm.model.spec_robot import belief, default_robot
from rrarm.model.spec_types import Gain, Number, Spec
from rrarm.control.base import (ModelBelief, Stateless, as_ca, gain_matrix, no_states, robot_functions,
                                trajectory_desired)
from rrarm.control import certified
from rrarm.control.registry import Certificate, ControllerEntry, register_controller
from rrarm.control.specs import joint_gain, model_params


@dataclass(frozen=True)
class ComputedTorque(ModelBelief, Stateless):
    K_P: np.ndarray
    K_D: np.ndarray
    model: object = field(default_factory=ArmParameters)   # Robot or ArmParameters (rr)
    name: ClassVar[str] = "computed_torque"
    parametric: ClassVar[bool] = True

    def __post_init__(self):
        self._check_joint_gains("K_P", "K_D")

    def law(self, t, q, qd, xc, ref):
        e, edot = q - ref["q_d"], qd - ref["qd_d"]
        v = ref["qdd_d"] - ca.mtimes(as_ca(self.K_D), edot) - ca.mtimes(as_ca(self.K_P), e)
        # inverse_dynamics = H v + (C + D) qd + G, with the believed parameters.
        return robot_functions(self.robot).inverse_dynamics(q, qd, v, as_ca(self.robot.p)), no_states()

    desired = staticmethod(trajectory_desired)


class ComputedTorqueSpec(Spec):
    type: Literal["computed_torque"]
    K_P: Gain = 2000.0
    K_D: Gain = 1000.0
    model: dict[str, Number] = Field(default_factory=dict, description="controller's belief; default nominal")

    _v = field_validator("model")(classmethod(model_params))
    _g = field_validator("K_P", "K_D")(classmethod(joint_gain))

    def build(self, plant, robot=None):
        robot = robot or default_robot()
        return ComputedTorque(gain_matrix(self.K_P, robot.n, "K_P"), gain_matrix(self.K_D, robot.n, "K_D"),
                              belief(robot, self.model))


def certified_law(c: ComputedTorque, t, q, qd, xc, sig):
    # VI.B, certificate computed_torque: tau = H (qdd_d - K_D edot - K_P e) + C qd + D qd + G
    r = certified.robot(c)
    e, edot = certified.errors(q, qd, sig)
    v = sig["qdd_d"] - certified.m(c.K_D) @ edot - certified.m(c.K_P) @ e
    return r.H(q) @ v + r.C(q, qd) @ qd + r.D @ qd + r.G(q), np.zeros(0)


ComputedTorque.certified_law = staticmethod(certified_law)

register_controller(ControllerEntry("computed_torque", ComputedTorque, ComputedTorqueSpec, space="joint",
                                    consumes=("q_d", "qd_d", "qdd_d"), plant_spaces=("joint",), needs_robot=True,
                                    certificate=Certificate("computed_torque"), certified_law=certified_law,
                                    exportable=True, examples=lambda n, plant: [{}]))
