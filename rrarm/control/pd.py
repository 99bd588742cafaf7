"""PD regulation, paper eq. 1 (sign of docs/design.md §3; the notation of law blocks there):

```law PD
e = q - q_d
tau = -K_P @ e - K_D @ qd + (G(q) if gravity_compensation else 0)      # G of the belief
```

with V = 1/2 qd^T H qd + 1/2 e^T K_P e and Vdot = -qd^T (K_D + D) qd (eqs. 2-4).

On any robot: `model` is the controller's belief (a rrarm.Robot, or ArmParameters for rr), whose
G(q) the compensation uses; K_P, K_D are n x n for its n joints.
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
from rrarm.model.spec_types import Flag, Gain, Number, Spec
from rrarm.control.base import (ModelBelief, Stateless, as_ca, gain_matrix, no_states, robot_functions,
                                trajectory_desired)
from rrarm.control import certified
from rrarm.control.registry import Certificate, ControllerEntry, register_controller
from rrarm.control.specs import joint_gain, model_params


@dataclass(frozen=True)
class PD(ModelBelief, Stateless):
    K_P: np.ndarray
    K_D: np.ndarray
    gravity_compensation: bool = False
    model: object = field(default_factory=ArmParameters)   # the controller's belief: Robot or ArmParameters (rr)
    name: ClassVar[str] = "pd"
    parametric: ClassVar[bool] = True

    def __post_init__(self):
        self._check_joint_gains("K_P", "K_D")

    def law(self, t, q, qd, xc, ref):
        e = q - ref["q_d"]
        tau = -ca.mtimes(as_ca(self.K_P), e) - ca.mtimes(as_ca(self.K_D), qd)
        if self.gravity_compensation:
            tau = tau + robot_functions(self.robot).G(q, as_ca(self.robot.p))
        return tau, no_states()

    desired = staticmethod(trajectory_desired)


class PDSpec(Spec):
    type: Literal["pd"]
    K_P: Gain
    K_D: Gain
    gravity_compensation: Flag = False
    model: dict[str, Number] = Field(default_factory=dict, description="controller's belief; default nominal")

    _v = field_validator("model")(classmethod(model_params))
    _g = field_validator("K_P", "K_D")(classmethod(joint_gain))

    def build(self, plant, robot=None):
        robot = robot or default_robot()
        return PD(gain_matrix(self.K_P, robot.n, "K_P"), gain_matrix(self.K_D, robot.n, "K_D"),
                  self.gravity_compensation, belief(robot, self.model))


def certified_law(c: PD, t, q, qd, xc, sig):
    # eq. 1 (sign of docs/design.md §3), certificates pd_uncompensated / pd_gravity_compensated:
    #   tau = -K_P e - K_D qd (+ G(q) with gravity compensation)
    e, _ = certified.errors(q, qd, sig)
    tau = -certified.m(c.K_P) @ e - certified.m(c.K_D) @ qd
    return (tau + certified.robot(c).G(q) if c.gravity_compensation else tau), np.zeros(0)


PD.certified_law = staticmethod(certified_law)

register_controller(ControllerEntry(
    "pd", PD, PDSpec, space="joint", consumes=("q_d",), plant_spaces=("joint",), needs_robot=True,
    certificate=lambda c, plant: Certificate("pd_gravity_compensated" if c.gravity_compensation else "pd_uncompensated"),
    certified_law=certified_law, exportable=True,
    examples=lambda n, plant: [{"K_P": 100.0, "K_D": 20.0}, {"K_P": 100.0, "K_D": 20.0, "gravity_compensation": True}]))
