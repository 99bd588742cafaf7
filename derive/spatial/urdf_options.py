"""The small YAML file beside a URDF: what the URDF cannot say about the robot rrarm derives from
it (docs/spatial.md, "A URDF with its options"):

    urdf: pr2.urdf                     # the URDF file, relative to this file
    tip: r_gripper_tool_frame          # the chain's tip link
    name: pr2_right_arm                # optional: the robot's name (default: the URDF's, made a C identifier)
    title: PR2, right arm              # optional
    lock:                              # optional: joints held at a value [rad or m]; every other joint
      torso_lift_joint: 0.1            #   off the chain is held at 0, and joints on it may be locked too
    joints:                            # optional: per joint of the chain, by name (derive/joints.py)
      r_shoulder_pan_joint: {armature: 1.0e-4, gear_ratio: 100, coulomb: 0.5, offset: 0.1}
    coulomb_eps: 0.01                  # optional: eps of F_c tanh(qd / eps) (default 0.01)

`rrarm-derive pr2_right_arm.yaml` derives it; the cache key is this file's bytes, so one file is
one robot (`Robot.load("pr2_right_arm.yaml")`), whatever the tip and locks.  `joints:` gives what
a URDF does not carry (armature and gear ratio, offsets) and may replace its <dynamics friction>;
a name that is no joint of the chain is refused.  Numbers are read as the other descriptions'
(rrfiles.yaml12: YAML 1.2).
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator

from ..inputs import fail, number, robot_name, validation_error
from ..joints import JointEntry
from .model import SpatialRobot
from .urdf import load_urdf


class UrdfOptions(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    urdf: str = Field(min_length=1, description="the URDF file, relative to this file")
    tip: str = Field(min_length=1, description="the chain's tip link")
    name: Annotated[str, BeforeValidator(robot_name)] | None = None
    title: str | None = None
    lock: dict[str, Annotated[float, BeforeValidator(number)]] = Field(default_factory=dict)
    joints: dict[str, JointEntry] = Field(default_factory=dict)
    coulomb_eps: Annotated[float, BeforeValidator(number)] | None = Field(None, gt=0)

    @field_validator("urdf", "tip", mode="before")
    @classmethod
    def _text(cls, v):
        if not isinstance(v, str):
            raise ValueError(f"must be a text, got {type(v).__name__}")
        return v


def load_urdf_options(data: dict, path: Path, tip, lock) -> SpatialRobot:
    for flag, value in (("--tip", tip), ("--lock", lock)):
        if value:
            fail(path, flag, "give the tip and the locked joints in the file (tip:, lock:): its bytes are the "
                             "robot's cache key")
    try:
        options = UrdfOptions.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, path) from None
    return load_urdf(path.parent / options.urdf, options.tip, dict(options.lock), options=path, name=options.name,
                     title=options.title, joints=dict(options.joints), eps=options.coulomb_eps)
