"""Plants: the true system a controller acts on.  The plant's parameters are an input of the
compiled closed loop (not baked in), so a payload grasped mid-run changes them without a rebuild.

Every plant declares its layout instead of the simulator guessing it from shapes: ``n`` (the
joints, i.e. the size of q, qd and of the input), ``n_states``, ``state_names()``, ``outputs(x)``
(q, qd measured by the controller), ``parameter_vector()`` (p) and ``kind``, and ``parameter_names()`` (of p,
for the results' meta); an arm plant also its ``robot`` (the truth, a rrarm.Robot)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import casadi as ca
import numpy as np

from pydantic import Field, ValidationInfo, field_validator, model_validator

from rrarm.model.arm import ArmParameters, as_robot
from rrarm.model.robot import with_payload
from rrarm.model.spec_robot import belief, check_params, default_robot, robot_of, rr_params, vector
from rrarm.model.spec_types import Number, Pair, Spec, Vector
from rrarm.model.symbolic import functions
from rrarm.sim.registry import Inputs, PlantEntry, register_plant


def _initial(name: str, value, n: int) -> tuple:
    """q0 / qd0: zeros by default, else n finite numbers."""
    if value is None:
        return (0.0,) * n
    out = tuple(float(v) for v in np.atleast_1d(np.asarray(value, float)))
    if len(out) != n:
        raise ValueError(f"{name} must have {n} entries (one per joint), got {len(out)}")
    return out


class JointStates:
    """Plants whose state is x = (q1..qn, qd1..qdn), measured directly."""

    @property
    def n_states(self) -> int:
        return 2 * self.n

    def state_names(self) -> list[str]:
        return [f"q{i + 1}" for i in range(self.n)] + [f"qd{i + 1}" for i in range(self.n)]

    def initial_state(self) -> np.ndarray:
        return np.array([*self.q0, *self.qd0], float)

    def outputs(self, x):
        """(q, qd) measured by the controller."""
        return x[0:self.n], x[self.n:2 * self.n]


@dataclass(frozen=True)
class ArmPlant(JointStates):
    """A robot arm of n joints, state x = (q, qd):  xdot = (qd, H^-1 (tau - C qd - D qd - G))   (eq. 5).

    params: the truth, a rrarm.Robot (any generated robot) or ArmParameters (the paper's arm rr)."""

    params: object = field(default_factory=ArmParameters)
    q0: tuple | None = None
    qd0: tuple | None = None

    def __post_init__(self):
        n = self.robot.n
        object.__setattr__(self, "q0", _initial("q0", self.q0, n))
        object.__setattr__(self, "qd0", _initial("qd0", self.qd0, n))

    @property
    def robot(self):
        return as_robot(self.params)

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def kind(self) -> str:
        # "rr_arm" for the paper's arm (as before robots were data), "arm" for any other robot.
        return "rr_arm" if self.robot.name == "rr" else "arm"

    def parameter_vector(self) -> np.ndarray:
        return self.robot.p

    def parameter_names(self) -> list[str]:
        """The names of the entries of p (the robot's parameter names)."""
        return list(self.robot.parameter_names)

    def payload_vector(self, p, mass: float) -> np.ndarray:
        """The parameter vector after a point mass is grasped at the last link's tip, from p."""
        names = self.robot.parameter_names
        after = with_payload(dict(zip(names, map(float, p))), self.robot.n, mass)
        return np.array([after[k] for k in names])

    def dynamics(self, x, tau, p):
        n = self.n
        q, qd = x[0:n], x[n:2 * n]
        return ca.vertcat(qd, functions(self.robot.folder).forward_dynamics(q, qd, tau, p))


@dataclass(frozen=True)
class LinearPlant(JointStates):
    """n decoupled copies of G_p = b / (s^2 + a1 s + a0) (eq. 25: a1 = 3, a0 = 25, b = 1), one per
    joint (n = 2 for the paper), in companion form x_i = (y_i, ydot_i).  p = (a1, a0, b) per joint."""

    a1: float = 3.0
    a0: float = 25.0
    b: float = 1.0
    q0: tuple | None = None
    qd0: tuple | None = None
    n: int = 2
    kind = "linear"

    def __post_init__(self):
        object.__setattr__(self, "q0", _initial("q0", self.q0, self.n))
        object.__setattr__(self, "qd0", _initial("qd0", self.qd0, self.n))

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.a1, self.a0, self.b] * self.n, float)

    def parameter_names(self) -> list[str]:
        return [f"{k}_{j + 1}" for j in range(self.n) for k in ("a1", "a0", "b")]

    def dynamics(self, x, u, p):
        n = self.n
        q, qd = x[0:n], x[n:2 * n]
        a1, a0, b = (ca.vertcat(*(p[3 * j + k] for j in range(n))) for k in range(3))
        return ca.vertcat(qd, -a1 * qd - a0 * q + b * u)


@dataclass(frozen=True)
class MassSpringPlant(JointStates):
    """The 1-DOF force-control model of eq. 16, m xdd + k_e x = f (Table I): a mass m on a spring
    of stiffness k_e, x from the spring's rest position; contact force f_e = k_e x.

    Padded to two axes (n = 2, declared): x = (x, 0, xdot, 0), outputs q = (x, 0), qd = (xdot, 0),
    and the second entry of the input (the controller sets it to 0) is ignored.  p = (m, k_e).
    A 1-D plant would need the force law, its desired signals, the torque limit and the task and
    force metrics (which read column 0 of q) to drop the second axis too; the padding stays."""

    m: float = 1.0
    k_e: float = 1000.0
    x0: float = 0.0
    xd0: float = 0.0
    kind = "mass_spring"
    n = 2                            # padded (see above)
    # What each axis measures, for the figures and metrics: x is a position (m, m/s, a force f in
    # N), the second axis is the padding and is left out of them.
    joint_types = ("prismatic", "pad")

    def state_names(self) -> list[str]:
        return ["x", "pad", "xd", "pad_d"]

    def __post_init__(self):
        for key in ("m", "k_e"):
            if not getattr(self, key) > 0:
                raise ValueError(f"{key} must be positive, got {getattr(self, key)}")

    def initial_state(self) -> np.ndarray:
        return np.array([self.x0, 0.0, self.xd0, 0.0], float)

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.m, self.k_e], float)

    @staticmethod
    def parameter_names() -> list[str]:
        return ["m", "k_e"]

    @staticmethod
    def dynamics(x, f, p):
        m, k_e = p[0], p[1]
        return ca.vertcat(x[2], 0, (f[0] - k_e * x[0]) / m, 0)

    def logged(self, x) -> dict:
        """f_e : the contact force k_e x (the plant's true k_e)."""
        return {"f_e": self.k_e * x[0]}

    def measured(self, x) -> dict:
        """What a force sensor gives the controller (beside q, qd): the contact force f_e = k_e x and
        its rate fd_e = k_e xdot.  Used by the force law that knows neither m nor k_e."""
        return {"f_e": self.k_e * x[0], "fd_e": self.k_e * x[2]}


@dataclass(frozen=True)
class ArmOnWallPlant(ArmPlant):
    """An arm (any robot) with a wall at x = wall_x: a spring of stiffness k_e along the x axis that
    pushes the tip back when it is beyond the wall (unilateral, frictionless):

        F_env = (-k_e (x - wall_x)^+, 0),   H qdd + C qd + D qd + G = tau + J^T F_env

    (J the tip position's Jacobian, 2 x n).  State, outputs, p and payload events as ArmPlant;
    wall_x and k_e are fixed.  The contact force on the wall is f_e = k_e (x - wall_x)^+.  Force
    control along the wall is the operational-space law of eq. 12 (rrarm.control.force)."""

    wall_x: float = 1.0
    k_e: float = 5000.0
    kind = "arm_wall"

    def __post_init__(self):
        super().__post_init__()
        if not self.k_e > 0:
            raise ValueError(f"k_e must be positive, got {self.k_e}")

    def contact_force(self, q, p):
        """f_e = k_e (x - wall_x)^+ at the tip position of q (lengths from p)."""
        return self.k_e * ca.fmax(0, functions(self.robot.folder).fk(q, p)[0] - self.wall_x)

    def dynamics(self, x, tau, p):
        n, fn = self.n, functions(self.robot.folder)
        q, qd = x[0:n], x[n:2 * n]
        F_env = ca.vertcat(-self.contact_force(q, p), 0)
        tau_total = tau + ca.mtimes(fn.J(q, p).T, F_env)
        return ca.vertcat(qd, fn.forward_dynamics(q, qd, tau_total, p))

    def logged(self, x) -> dict:
        """f_e : contact force on the wall (the lengths do not change with a payload)."""
        return {"f_e": self.contact_force(x[0:self.n], ca.DM(self.robot.p))}


# -- the scenario side: `plant:` specs, checked against the scenario's robot ------------------------------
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


class ArmWallPlantSpec(ArmPlantSpec):
    """The scenario's robot pushing on a wall (force control of paper V.C).  `arm_wall` is the
    canonical name; `rr_arm_wall` (the shipped scenarios' name) is the same plant, for robot rr only."""

    type: Literal["arm_wall", "rr_arm_wall"]
    wall_x: Number = Field(description="the wall is the line x = wall_x [m]; it pushes the tip back for x > wall_x")
    k_e: Number = Field(gt=0, description="wall stiffness k_e [N/m]")

    @model_validator(mode="after")
    def _rr_only(self, info: ValidationInfo):
        robot = robot_of(info)
        if self.type == "rr_arm_wall" and robot.name != "rr":
            raise ValueError(f"type rr_arm_wall is the wall plant of robot rr; use type arm_wall for robot {robot.name}")
        return self

    @property
    def kind(self) -> str:
        return "arm_wall"

    def build(self, robot=None):
        robot = robot or default_robot()
        return ArmOnWallPlant(belief(robot, self.params), self.q0, self.qd0, self.wall_x, self.k_e)


# Tip 2 cm before the wall x = 1.1 m at height 0.3 m (rr), and with the last link at phi = 0.2 rad (planar3).
WALL_EXAMPLE_Q0 = {2: [-0.1914, 1.5644], 3: [-0.5989, 2.4691, -1.6702]}

ARM_INPUTS = Inputs(z0=("q0", "qd0"), p=("params",))     # the truth's numbers are p (forward_dynamics(q, qd, tau, p))

register_plant(PlantEntry("arm", ArmPlant, ArmPlantSpec, space="joint", robot=True, inputs=ARM_INPUTS,
                          types=("arm", "rr_arm"), payload=True, example=lambda n: {}))
register_plant(PlantEntry("linear", LinearPlant, LinearPlantSpec, space="joint", robot=False,
                          inputs=Inputs(z0=("q0", "qd0"), p=("a1", "a0", "b")), example=lambda n: {}))
# k_e is not an input: the logged and measured contact force read the field (k_e x), not p.
register_plant(PlantEntry("mass_spring", MassSpringPlant, MassSpringPlantSpec, space="task", robot=False,
                          inputs=Inputs(z0=("x0", "xd0"), p=("m",)), example=lambda n: {"m": 2.0, "k_e": 1000.0}))
# The truth is not an input here: the logged contact force reads its lengths (fk with robot.p, in the graph),
# so a truth of other numbers is another structure; wall_x and k_e are constants of the graph too.
register_plant(PlantEntry("arm_wall", ArmOnWallPlant, ArmWallPlantSpec, space="task", robot=True,
                          inputs=Inputs(z0=("q0", "qd0")),
                          types=("arm_wall", "rr_arm_wall"), payload=True,
                          example=lambda n: {"wall_x": 1.1, "k_e": 5000.0, "q0": WALL_EXAMPLE_Q0[n]}))

# MuJoCo as the plant (its own module: the model file's checks and MuJoCo's bindings, imported lazily).
from rrarm.sim import mujoco_plant  # noqa: E402,F401  (registers plant type mujoco)
