"""Joint-space controller specs (`controller:` / `compare.<label>:`), on any robot: gains per joint
(a scalar, a length-n list or an n x n matrix), Gamma of len(theta) (+ n with friction) and
theta_hat0 of that length, all checked against the scenario's robot; `model:` is the controller's
belief, the robot with those parameter overrides of its defaults (a separate object from the
plant's truth)."""
from __future__ import annotations

from typing import Literal, Union

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_validator

from rrarm.control import (PD, PID, TABLE_II, ComputedTorque, LinearMRAC, ModelReference, PIDBlock, ReferenceModel,
                           SlotineLi, Sum, gain_matrix)
from rrarm.control.pid import block_names
from rrarm.model.spec_types import Flag, Gain, Number, Spec
from rrarm.scenario.robots import belief, check_params, default_robot, robot_of


def _sized(value, n: int, info, robot) -> object:
    """Field validator body: the gain must give an n x n matrix for the robot."""
    try:
        gain_matrix(value, n, info.field_name, robot.name if robot is not None else None)
    except ValueError as exc:
        raise ValueError(str(exc).removeprefix(f"{info.field_name} ")) from None
    return value


def joint_gain(cls, v, info: ValidationInfo):
    """n x n for the robot's n joints (K_P, K_D, lambda)."""
    robot = robot_of(info)
    return _sized(v, robot.n, info, robot)


def model_params(cls, v, info: ValidationInfo):
    return check_params(v, robot_of(info))


def n_theta(robot, friction: bool) -> int:
    """len(theta) of the robot's manifest, plus d1..dn with friction (rr: 9 of eq. 22, or 11)."""
    return len(robot.theta_names) + (robot.n if friction else 0)


def theta0(value, n: int) -> np.ndarray:
    theta = np.zeros(n) if value == "zeros" else np.asarray(value, float)
    if theta.shape != (n,):
        raise ValueError(f"theta_hat0 must have {n} entries, got {theta.size}")
    return theta


class ReferenceModelSpec(Spec):
    a_m1: Number = Field(8.0, gt=0, description="W_m = b_m / (s^2 + a_m1 s + a_m0), eq. 24, one per joint")
    a_m0: Number = Field(25.0, gt=0)
    b_m: Number = 1.0

    def build(self):
        return ReferenceModel(self.a_m1, self.a_m0, self.b_m)


class AdaptiveLawSpec(Spec):
    friction: Flag = Field(False, description="estimate d1..dn too (theta of len(theta) + n; rr: 11)")
    K_D: Gain = 100.0
    lam: Gain = 5.0
    Gamma: Gain = Field(10.0, description="adaptation gain, len(theta) square (rr: 9x9, 11x11 with friction); "
                        "scalar = x I")
    theta_hat0: Union[Literal["zeros"], list[Number]] = "zeros"
    model: dict[str, Number] = Field(default_factory=dict, description="the known geometry L_i, g a standard-theta "
                                     "regressor uses; default the robot's nominal")

    _joint_gains = field_validator("K_D", "lam")(classmethod(joint_gain))
    _model = field_validator("model")(classmethod(model_params))

    @field_validator("Gamma")
    @classmethod
    def _gamma(cls, v, info):
        robot = robot_of(info)
        return _sized(v, n_theta(robot, info.data.get("friction", False)), info, robot)

    @field_validator("theta_hat0")
    @classmethod
    def _theta0(cls, v, info):
        robot = robot_of(info)
        n = n_theta(robot, info.data.get("friction", False))
        if v != "zeros" and len(v) != n:
            raise ValueError(f"must have {n} entries for robot {robot.name}, got {len(v)}")
        return v

    def build(self, robot=None) -> SlotineLi:
        robot = robot or default_robot()
        n, p = robot.n, n_theta(robot, self.friction)
        return SlotineLi(K_D=gain_matrix(self.K_D, n, "K_D"), lam=gain_matrix(self.lam, n, "lam"),
                         Gamma=gain_matrix(self.Gamma, p, "Gamma"), theta_hat0=theta0(self.theta_hat0, p),
                         friction=self.friction, model=belief(robot, self.model))


class LinearLawSpec(Spec):
    gamma: Number = Field(10.0, gt=0)
    Q: Gain = 1.0
    # Q of A_m^T P + P A_m = -Q: 2x2, the companion state (y, ydot) of one joint.
    _q = field_validator("Q")(classmethod(lambda cls, v, info: _sized(v, 2, info, None)))
    k0: tuple[Number, Number, Number] = (0.0, 0.0, 0.0)

    def build(self, ref: ReferenceModelSpec, n: int = 2) -> LinearMRAC:
        Q = gain_matrix(self.Q, 2, "Q")
        return LinearMRAC(self.gamma, tuple(map(tuple, Q)), ref.a_m1, ref.a_m0, tuple(self.k0), n=n)


class PIDBlockSpec(Spec):
    Kp: Number
    Ki: Number
    Kd: Number
    N: Number = Field(gt=0)


def pid_blocks(gains: dict, robot) -> dict:
    """The 2n blocks q1..qn, qd1..qdn: Table II fills the missing ones for 2 joints; on another
    robot all must be given (Table II is tuned for the paper's arm)."""
    names = block_names(robot.n)
    for key in gains:
        if key not in names:
            raise ValueError(f"gains.{key}: not a block of robot {robot.name} (blocks: {' '.join(names)})")
    missing = [k for k in names if k not in gains]
    if missing and robot.n != 2:
        raise ValueError(f"gains.{missing[0]}: required for robot {robot.name} (Table II's defaults are for the "
                         f"paper's 2 joints; give {' '.join(names)})")
    return {k: PIDBlock(**gains[k].model_dump()) if k in gains else TABLE_II[k] for k in names}


class PDSpec(Spec):
    type: Literal["pd"]
    K_P: Gain
    K_D: Gain
    gravity_compensation: Flag = False
    model: dict[str, Number] = Field(default_factory=dict, description="controller's belief; default nominal")

    _v = field_validator("model")(classmethod(model_params))
    _g = field_validator("K_P", "K_D")(classmethod(joint_gain))

    def build(self, plant_kind, robot=None):
        robot = robot or default_robot()
        return PD(gain_matrix(self.K_P, robot.n, "K_P"), gain_matrix(self.K_D, robot.n, "K_D"),
                  self.gravity_compensation, belief(robot, self.model))


class ComputedTorqueSpec(Spec):
    type: Literal["computed_torque"]
    K_P: Gain = 2000.0
    K_D: Gain = 1000.0
    model: dict[str, Number] = Field(default_factory=dict, description="controller's belief; default nominal")

    _v = field_validator("model")(classmethod(model_params))
    _g = field_validator("K_P", "K_D")(classmethod(joint_gain))

    def build(self, plant_kind, robot=None):
        robot = robot or default_robot()
        return ComputedTorque(gain_matrix(self.K_P, robot.n, "K_P"), gain_matrix(self.K_D, robot.n, "K_D"),
                              belief(robot, self.model))


class AdaptiveSpec(AdaptiveLawSpec):
    type: Literal["adaptive"]

    def build(self, plant_kind, robot=None):
        return AdaptiveLawSpec.build(self, robot)


class ModelReferenceSpec(Spec):
    """Shared by mrac, pid and hybrid: a reference model W_m per joint driven by the pulse command r."""

    reference_model: ReferenceModelSpec = Field(default_factory=ReferenceModelSpec)

    def wrap(self, inner):
        return ModelReference(inner, self.reference_model.build())


class MRACSpec(ModelReferenceSpec):
    type: Literal["mrac"]
    adaptive: AdaptiveLawSpec = Field(default_factory=AdaptiveLawSpec, description="law on an arm plant")
    linear: LinearLawSpec = Field(default_factory=LinearLawSpec, description="law on plant linear")

    def law(self, plant_kind, robot=None):
        robot = robot or default_robot()
        if plant_kind == "linear":
            return self.linear.build(self.reference_model, robot.n)
        return self.adaptive.build(robot)

    def build(self, plant_kind, robot=None):
        return self.wrap(self.law(plant_kind, robot))


class _PIDGains(Spec):
    gains: dict[str, PIDBlockSpec] = Field(default_factory=dict, description="blocks q1..qn, qd1..qdn; default "
                                           "Table II for 2 joints, required for other robots")

    @model_validator(mode="after")
    def _blocks(self, info: ValidationInfo):
        pid_blocks(self.gains, robot_of(info))
        return self

    def pid(self, robot=None) -> PID:
        return PID(pid_blocks(self.gains, robot or default_robot()))


class PIDSpec(_PIDGains, ModelReferenceSpec):
    type: Literal["pid"]

    def build(self, plant_kind, robot=None):
        return self.wrap(self.pid(robot))


class HybridSpec(_PIDGains, MRACSpec):
    type: Literal["hybrid"]

    def build(self, plant_kind, robot=None):
        return self.wrap(Sum((self.law(plant_kind, robot), self.pid(robot))))
