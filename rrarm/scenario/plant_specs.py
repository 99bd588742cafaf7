"""Plant specs of a scenario file (`plant:`), checked against the scenario's robot."""
from __future__ import annotations

from typing import Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from rrarm.model.arm import ArmParameters
from rrarm.model.spec_types import Number, Pair, Spec, Vector
from rrarm.scenario.robots import belief, check_params, default_robot, robot_of, vector
from rrarm.sim.plants import ArmOnWallPlant, ArmPlant, LinearPlant, MassSpringPlant


def rr_params(value: dict | None) -> ArmParameters:
    """The paper's arm's parameters (operational-space and force control, rr only)."""
    known = ArmParameters.names()
    for key in value or {}:
        if key not in known:
            raise ValueError(f"unknown parameter '{key}' (known: {' '.join(known)})")
    return ArmParameters(**(value or {}))


class ArmPlantSpec(Spec):
    """The scenario's robot with its true parameters.  `arm` is the canonical name; `rr_arm` (the
    shipped scenarios' name from before robots were data) is the same plant, for robot rr only."""

    type: Literal["arm", "rr_arm"] = "rr_arm"
    params: dict[str, Number] = Field(default_factory=dict, description="true parameters by the robot's "
                                      "parameter names; defaults: the robot's (rr: paper VI.B)")
    q0: Vector | None = Field(None, description="initial joint positions, one per joint; default zeros")
    qd0: Vector | None = Field(None, description="initial joint velocities; default zeros")

    @field_validator("params")
    @classmethod
    def _check_params(cls, v, info: ValidationInfo):
        return check_params(v, robot_of(info))

    @field_validator("q0", "qd0")
    @classmethod
    def _per_joint(cls, v, info: ValidationInfo):
        robot = robot_of(info)
        return vector(info.field_name, v, robot.n, robot)

    @model_validator(mode="after")
    def _rr_only(self, info: ValidationInfo):
        robot = robot_of(info)
        if self.type == "rr_arm" and robot.name != "rr":
            raise ValueError(f"type rr_arm is the arm plant of robot rr; use type arm for robot {robot.name}")
        return self

    @property
    def kind(self) -> str:
        return "arm"

    def build(self, robot=None):
        robot = robot or default_robot()
        return ArmPlant(belief(robot, self.params), self.q0, self.qd0)


class LinearPlantSpec(Spec):
    type: Literal["linear"]
    a1: Number = Field(3.0, description="G_p = b / (s^2 + a1 s + a0), eq. 25, one copy per joint of the robot")
    a0: Number = 25.0
    b: Number = Field(1.0, gt=0)
    q0: Vector | None = None
    qd0: Vector | None = None

    _per_joint = field_validator("q0", "qd0")(classmethod(ArmPlantSpec._per_joint.__func__))

    @property
    def kind(self) -> str:
        return "linear"

    def build(self, robot=None):
        robot = robot or default_robot()
        return LinearPlant(self.a1, self.a0, self.b, self.q0, self.qd0, n=robot.n)


class MassSpringPlantSpec(Spec):
    type: Literal["mass_spring"]
    m: Number = Field(gt=0, description="end-effector mass m [kg] of eq. 16")
    k_e: Number = Field(gt=0, description="environment stiffness k_e [N/m] of eq. 16")
    x0: Number = Field(0.0, description="initial displacement from the spring's rest position [m]")
    xd0: Number = 0.0

    @property
    def kind(self) -> str:
        return "mass_spring"

    def build(self, robot=None):
        return MassSpringPlant(self.m, self.k_e, self.x0, self.xd0)


class ArmWallPlantSpec(Spec):
    """The paper's arm (robot rr) pushing on a wall (force control of paper V.C)."""

    type: Literal["rr_arm_wall"]
    params: dict[str, Number] = Field(default_factory=dict, description="true parameters; defaults: paper VI.B")
    q0: Pair = (0.0, 0.0)
    qd0: Pair = (0.0, 0.0)
    wall_x: Number = Field(description="the wall is the line x = wall_x [m]; it pushes the tip back for x > wall_x")
    k_e: Number = Field(gt=0, description="wall stiffness k_e [N/m]")

    @field_validator("params")
    @classmethod
    def _check_params(cls, v):
        rr_params(v)
        return v

    @property
    def kind(self) -> str:
        return "rr_arm_wall"

    def build(self, robot=None):
        return ArmOnWallPlant(rr_params(self.params), tuple(self.q0), tuple(self.qd0), self.wall_x, self.k_e)
