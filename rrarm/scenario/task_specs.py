"""Operational-space and force control specs (paper V.B, V.C): the RR arm's 2-D tip position as
the task coordinates, so robot rr only (a scenario on another robot is refused in one line)."""
from __future__ import annotations

from typing import Literal, Union

import numpy as np
from pydantic import Field, field_validator

from rrarm.control import ForceControl, OperationalSpace, SingularityDamping, gain_matrix
from rrarm.model.spec_types import Elbow, Gain, Number, Spec
from rrarm.scenario.plant_specs import rr_params as _params


def _gain(value, n: int, info):
    """Field validator body: the gain must give an n x n matrix (scalar, length-n list, n x n)."""
    try:
        gain_matrix(value, n, info.field_name)
    except ValueError as exc:
        raise ValueError(str(exc).removeprefix(f"{info.field_name} ")) from None
    return value


class SingularitySpec(Spec):
    w0: Number = Field(0.2, gt=0, le=1, description="damped least squares (and adaptation held) inside "
                                                   "|det J| < w0 L1 L2")
    mu_max: Number = Field(0.03, gt=0, description="damping mu at the singularity [m]")
    min_distance: Number = Field(0.05, ge=0, description="a desired path closer than this [m] to a singular "
                                                        "configuration is rejected (rrarm.model.workspace)")

    def build(self):
        return SingularityDamping(self.w0, self.mu_max)


def _theta0(value, n: int) -> np.ndarray:
    theta0 = np.zeros(n) if value == "zeros" else np.asarray(value, float)
    if theta0.shape != (n,):
        raise ValueError(f"theta_hat0 must have {n} entries, got {theta0.size}")
    return theta0


class TaskLawSpec(Spec):
    """What the operational-space law on the arm shares (opspace, and force on rr_arm_wall)."""

    model: dict[str, Number] = Field(default_factory=dict, description="controller's kinematics L1, L2; default nominal")
    elbow: Elbow = Field(1, description="elbow branch (sign of sin q2) of the logged joint-space q_d")
    singularity: SingularitySpec = Field(default_factory=SingularitySpec)
    theta_hat0: Union[Literal["zeros"], list[Number]] = "zeros"

    _v = field_validator("model")(classmethod(lambda cls, v: (_params(v), v)[1]))


class OpSpaceSpec(TaskLawSpec):
    type: Literal["opspace"]
    K_D: Gain = Field(200.0, description="task-space damping [N s/m], 2x2")
    lam: Gain = Field(10.0, description="lambda [1/s], 2x2")
    Gamma: Gain = Field(300.0, description="adaptation gain, 9x9; scalar = x I")

    _joint_gains = field_validator("K_D", "lam")(classmethod(lambda cls, v, info: _gain(v, 2, info)))
    _gamma = field_validator("Gamma")(classmethod(lambda cls, v, info: _gain(v, 9, info)))

    def build(self, plant_kind, robot=None):
        return OperationalSpace(gain_matrix(self.K_D, 2, "K_D"), gain_matrix(self.lam, 2, "lam"),
                                gain_matrix(self.Gamma, 9, "Gamma"), _theta0(self.theta_hat0, 9),
                                _params(self.model), self.singularity.build(), self.elbow)


class ForceSpec(TaskLawSpec):
    """On mass_spring: K_D, lam, Gamma scalars, theta_hat0 = [m_hat(0)]; on rr_arm_wall: 2x2, 2x2, 9x9, 9."""

    type: Literal["force"]
    k_e: Number | None = Field(None, gt=0, description="environment stiffness the controller uses [N/m] "
                              "(known, Table I); leave out on mass_spring for m and k_e both unknown")
    wall_x: Number | None = Field(None, description="wall position the controller uses [m] (plant rr_arm_wall)")
    K_D: Gain = Field(100.0, description="damping on s [N s/m]")
    lam: Gain = Field(10.0, description="lambda [1/s]")
    Gamma: Gain = Field(300.0, description="adaptation gain (1x1 for m_hat, 9x9 on the arm)")

    def build(self, plant_kind, robot=None):
        n, p = (1, 1) if plant_kind == "mass_spring" else (2, 9)
        return ForceControl(self.k_e, gain_matrix(self.K_D, n, "K_D"), gain_matrix(self.lam, n, "lam"),
                            gain_matrix(self.Gamma, p, "Gamma"), _theta0(self.theta_hat0, p),
                            None if plant_kind == "mass_spring" else self.wall_x, _params(self.model),
                            self.singularity.build(), self.elbow)


# controller type -> (reference types, plant kinds) of operational-space and force control
TASK_CONTROLLERS = {"opspace": (("circle",), ("arm", "rr_arm_wall")),
                    "force": (("force_profile",), ("mass_spring", "rr_arm_wall"))}
TASK_REFERENCES, TASK_PLANTS = ("circle", "force_profile"), ("mass_spring", "rr_arm_wall")


def refuse_on(robot, controller_type: str) -> str | None:
    """Why a task-space controller cannot run on `robot` (None on rr)."""
    if robot.name == "rr":
        return None
    if robot.n != 2:
        return (f"{controller_type} needs as many task coordinates as joints: robot {robot.name} has {robot.n} "
                "joints, the tip position 2")
    return (f"{controller_type} is built on robot rr's operational-space functions (eq. 13 over eq. 22's theta); "
            f"robot {robot.name} is not rr")
