"""MuJoCo as the plant (docs/mujoco.md): ``plant: {type: mujoco, model: FILE}``, an MJCF or URDF
file (relative to the scenario's folder) whose physics -- MuJoCo's integrator, joint limits,
armature, damping, frictionloss, contacts, bodies the robot description does not have -- the
scenario's controller acts on, one compiled controller call per control period
(rrarm.sim.mujoco_run).  The controller still believes the scenario's robot.

The model is checked against the robot before anything runs (one line naming the file, and the
joint where one is at fault): as many joints as the robot's chain, in its order (each joint's body
a descendant of the previous joint's), each a hinge for a revolute joint and a slide for a
prismatic one, one degree of freedom each; MJCF's timestep equal to simulation.dt (a URDF states
none: it is set to dt).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator

from rrarm.model.spec_robot import default_robot, robot_of, vector
from rrarm.model.spec_types import Spec, Vector
from rrarm.sim.plants import JointStates, _initial
from rrarm.sim.registry import Inputs, PlantEntry, register_plant

MJCF_SUFFIXES = (".xml", ".mjcf")
# MuJoCo's joint types a robot joint may be (mjtJoint: 2 slide, 3 hinge).
JOINT_TYPES = {"revolute": (3, "hinge"), "prismatic": (2, "slide")}
# Two timesteps are the same within this relative tolerance (written in decimal in the file).
TIMESTEP_RTOL = 1e-9
# The shipped models (scenarios/mujoco/, beside the scenarios that name them): the registry example.
MODELS = Path(__file__).resolve().parents[2] / "scenarios" / "mujoco"


class ModelError(ValueError):
    """A MuJoCo model file that cannot be the plant: the message is one line naming the file."""


def load_model(path, robot, dt: float | None = None):
    """The mujoco.MjModel of path, checked against robot's chain (module docstring); with dt, its
    timestep checked (MJCF) or set (URDF).  ModelError otherwise."""
    import mujoco
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: no such model file")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:           # MuJoCo's parser raises ValueError with the XML's line
        first = next((line.strip() for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
        raise ModelError(f"{path}: not a MuJoCo model (MJCF or URDF): {first}") from None
    check_joints(path, model, robot)
    if dt is not None:
        if path.suffix.lower() == ".urdf":
            model.opt.timestep = float(dt)
        elif abs(model.opt.timestep - dt) > TIMESTEP_RTOL * dt:
            raise ModelError(f"{path}: option timestep = {model.opt.timestep:g} s, but simulation.dt = {dt:g} s "
                             "(MuJoCo steps with the scenario's dt)")
    return model


def joint_names(model) -> list:
    import mujoco
    return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}" for j in range(model.njnt)]


def check_joints(path: Path, model, robot) -> None:
    """The model's joints are the robot's chain, in order (module docstring)."""
    names, types = joint_names(model), tuple(robot.joint_types)
    if model.njnt != robot.n or model.nv != robot.n or model.nq != robot.n:
        raise ModelError(f"{path}: {model.njnt} joints ({', '.join(names) or 'none'}, {model.nv} degrees of "
                         f"freedom), robot {robot.name} has {robot.n} ({', '.join(types)})")
    for j, (name, kind) in enumerate(zip(names, types)):
        code, word = JOINT_TYPES[kind]
        if int(model.jnt_type[j]) != code:
            raise ModelError(f"{path}: joint {name}: must be a {word} joint (joint {j + 1} of robot {robot.name} "
                             f"is {kind})")
        if int(model.jnt_qposadr[j]) != j or int(model.jnt_dofadr[j]) != j:
            raise ModelError(f"{path}: joint {name}: not coordinate {j + 1} of the model (order of the chain)")
        if j and not _descends(model, int(model.jnt_bodyid[j]), int(model.jnt_bodyid[j - 1])):
            raise ModelError(f"{path}: joint {name}: its body is not carried by joint {names[j - 1]}'s "
                             f"(the joints must form robot {robot.name}'s serial chain, in order)")


def _descends(model, body: int, ancestor: int) -> bool:
    while body > 0:
        body = int(model.body_parentid[body])
        if body == ancestor:
            return True
    return False


@dataclass(frozen=True, eq=False)
class MujocoPlant(JointStates):
    """The model file's physics as the plant: state x = (qpos, qvel) of MuJoCo, measured directly.
    robot: the scenario's robot, which the joints are checked against and whose nominal parameters
    lay out the results (p); the truth is the file, not p."""

    model: str = ""
    robot: object = field(default_factory=default_robot)
    q0: tuple | None = None
    qd0: tuple | None = None
    kind = "mujoco"
    engine = "mujoco"            # rrarm.sim.simulate hands it to rrarm.sim.mujoco_run

    def __post_init__(self):
        n = self.robot.n
        object.__setattr__(self, "q0", _initial("q0", self.q0, n))
        object.__setattr__(self, "qd0", _initial("qd0", self.qd0, n))

    @property
    def n(self) -> int:
        return self.robot.n

    def parameter_vector(self) -> np.ndarray:
        return np.asarray(self.robot.p, float)

    def parameter_names(self) -> list:
        return list(self.robot.parameter_names)

    @property
    def model_plant(self):
        """rrarm's plant of the same robot and initial state: the controller's loop (its sampled-data
        twin lays out the results; rrarm-export exports its controller); the truth stays the file."""
        from rrarm.sim.plants import ArmPlant
        return ArmPlant(self.robot, self.q0, self.qd0)

    def load(self, dt: float | None = None):
        return load_model(self.model, self.robot, dt)


class MujocoPlantSpec(Spec):
    """A MuJoCo model of the scenario's robot (MJCF or URDF) as the truth (docs/mujoco.md)."""

    type: Literal["mujoco"]
    model: str = Field(description="the model file (MJCF .xml or URDF .urdf), relative to the scenario's folder; "
                                   "its joints are the robot's chain, its timestep simulation.dt")
    q0: Vector | None = Field(None, description="initial joint positions, one per joint; default zeros")
    qd0: Vector | None = Field(None, description="initial joint velocities; default zeros")

    @field_validator("q0", "qd0")
    @classmethod
    def _per_joint(cls, v, info: ValidationInfo):
        robot = robot_of(info)
        return vector(info.field_name, v, robot.n, robot)

    @field_validator("model")
    @classmethod
    def _model_file(cls, v, info: ValidationInfo):
        """The file, relative to the scenario's folder, loaded and checked against the robot."""
        folder = (info.context or {}).get("folder")
        path = Path(v).expanduser()
        if not path.is_absolute():
            path = Path(folder or ".").absolute() / path
        path = path.resolve()
        try:
            load_model(path, robot_of(info))
        except ModelError as exc:
            raise ValueError(str(exc)) from None
        return str(path)

    def check_simulation(self, simulation, robot) -> None:
        """The model's timestep is simulation.dt (ValueError 'plant.model: FILE: ...')."""
        try:
            load_model(self.model, robot, simulation.dt)
        except ModelError as exc:
            raise ValueError(f"plant.model: {exc}") from None

    @property
    def kind(self) -> str:
        return "mujoco"

    def build(self, robot=None):
        return MujocoPlant(self.model, robot or default_robot(), self.q0, self.qd0)


def _example(n: int) -> dict:
    """The shipped exact models of rr and planar3 (tests/test_conformance.py)."""
    return {"model": str(MODELS / {2: "rr.xml", 3: "planar3.xml"}[n])}


# No field enters a loop through z0 or p: MuJoCo's state is set from q0, qd0 in its own loop, and
# the compiled controller's key is the controller's and the reference's (rrarm.sim.mujoco_run).
register_plant(PlantEntry("mujoco", MujocoPlant, MujocoPlantSpec, space="joint", robot=True, inputs=Inputs(),
                          example=_example))
