"""Spatial robots as a DH table (robots/*.yaml with `dh:`; docs/spatial.md):

    name: elbow3
    title: A 3-DOF spatial elbow arm
    kind: spatial                      # optional: `dh:` alone selects this format
    convention: standard               # standard (Denavit-Hartenberg) | modified (Craig)
    gravity: [0, 0, -9.81]             # [m/s^2] in the base frame (default)
    theta: standard                    # the only parametrisation of spatial robots
    dh:
      - joint: revolute                # revolute | prismatic
        a: 0.0                         # [m]    standard: a_i; modified: a_{i-1}
        alpha: pi/2                    # [rad]  a number or k*pi/m; standard alpha_i, modified alpha_{i-1}
        d: 0.3                         # [m]    prismatic: offset of the joint variable
        theta: 0.0                     # [rad]  revolute: offset of the joint variable
        mass: 2.0                      # m_i [kg]
        com: [0, 0, 0.1]               # centre of mass in link frame i [m]
        inertia: [[..], [..], [..]]    # about the centre of mass, axes of frame i [kg m^2]
        friction: 0.0                  # viscous d_i [N m s/rad] (default 0)
    joints:                            # optional, one entry per row: armature, gear_ratio, coulomb,
      - {armature: 2.0e-4, gear_ratio: 62.6}   #  offset (derive/joints.py, docs/robots.md)
    coulomb_eps: 0.01                  # eps of F_c tanh(qd / eps) (default 0.01)

`load_dh(data, source)` gives a derive.spatial.model.SpatialRobot or raises DescriptionError
('FILE: field: reason', one line).
"""
from __future__ import annotations

import math
import re
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..inputs import number, robot_name, shown, validation_error
from ..joints import DEFAULT_EPS, JointEntry, JointTerms, checked_terms, joint_list
from .model import Body, Joint, SpatialRobot, inertia_problem, rot, snap, trans

_PI = re.compile(r"^\s*(-)?\s*(?:(\d{1,6}(?:\.\d{1,15})?)\s*\*\s*)?pi\s*(?:/\s*(\d{1,6}))?\s*$")


def _angle(value):
    """A number [rad], or an exact multiple of pi written 'pi/2', '-pi/2', '2*pi/3', 'pi'."""
    if isinstance(value, str):
        m = _PI.match(value)
        if not m:
            raise ValueError(f"must be a number or a multiple of pi such as 'pi/2' (k*pi/m, k and m of at most "
                             f"6 digits), got {shown(value)}")
        if m.group(3) is not None and int(m.group(3)) == 0:
            raise ValueError(f"divides by zero: {shown(value)}")
        k = float(m.group(2) or 1) / float(m.group(3) or 1)
        return -k * math.pi if m.group(1) else k * math.pi
    return number(value)


Number = Annotated[float, BeforeValidator(number)]
Angle = Annotated[float, BeforeValidator(_angle)]


def _vector3(value):
    if not isinstance(value, list) or len(value) != 3:
        raise ValueError(f"must be a list of 3 numbers, got {shown(value)}")
    return [number(v) for v in value]


def _matrix3(value):
    if not isinstance(value, list) or len(value) != 3 or not all(isinstance(r, list) and len(r) == 3 for r in value):
        raise ValueError("must be a 3x3 matrix (a list of 3 rows of 3 numbers)")
    return [[number(v) for v in row] for row in value]


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class DHRow(_Spec):
    joint: Literal["revolute", "prismatic"] = "revolute"
    a: Number = 0.0
    alpha: Angle = 0.0
    d: Number = 0.0
    theta: Angle = 0.0
    mass: Number = Field(gt=0, description="m_i [kg]")
    com: Annotated[list, BeforeValidator(_vector3)] = Field(description="centre of mass in link frame i [m]")
    inertia: Annotated[list, BeforeValidator(_matrix3)] = Field(description="about the centre of mass [kg m^2]")
    friction: Number = Field(0.0, ge=0, description="d_i viscous joint friction")

    @field_validator("inertia")
    @classmethod
    def _physical(cls, v):
        problem = inertia_problem(np.array(v))
        if problem:
            raise ValueError(problem)
        return v


class SpatialDescription(_Spec):
    name: Annotated[str, BeforeValidator(robot_name)] = Field(description="lower-case words joined by single _")
    title: str = ""
    kind: Literal["spatial"] = "spatial"
    convention: Literal["standard", "modified"]
    theta: Literal["standard"] = "standard"
    gravity: Annotated[list, BeforeValidator(_vector3)] = [0.0, 0.0, -9.81]
    source: str = ""
    dh: list[DHRow] = Field(min_length=1)
    joints: list[JointEntry] | None = None
    coulomb_eps: Number = Field(DEFAULT_EPS, gt=0)

    @field_validator("joints", mode="before")
    @classmethod
    def _joint_list(cls, v):
        return joint_list(v, "DH row")

    @model_validator(mode="after")
    def _joint_terms(self):
        checked_terms(self.joints, len(self.dh), self.coulomb_eps, "coulomb_eps" in self.model_fields_set, "DH rows")
        return self

    @property
    def terms(self) -> JointTerms:
        return JointTerms.of(self.joints, len(self.dh), self.coulomb_eps)

    @field_validator("dh", mode="before")
    @classmethod
    def _a_list(cls, v):
        if not isinstance(v, list):
            raise ValueError(f"must be a list of DH rows, got {type(v).__name__}")
        if not v:
            raise ValueError("needs at least one joint")
        return v


def chain_of(desc: SpatialDescription) -> SpatialRobot:
    """T(L_{i-1} -> L_i) = A M(q) B (derive/spatial/model.py) for the table's convention."""
    joints = []
    z = np.array([0.0, 0.0, 1.0])
    for row in desc.dh:
        if desc.convention == "standard":
            # T = Rz(theta) Tz(d) Tx(a) Rx(alpha); Rz and Tz commute, so the motion comes first.
            A, B = np.eye(4), snap(rot("z", row.theta) @ trans(z=row.d) @ trans(x=row.a) @ rot("x", row.alpha))
        else:
            # T = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)
            A, B = snap(rot("x", row.alpha) @ trans(x=row.a)), snap(rot("z", row.theta) @ trans(z=row.d))
        joints.append(Joint(row.joint, A, z, B))
    bodies = tuple(Body(row.mass, np.array(row.com), np.array(row.inertia)) for row in desc.dh)
    return SpatialRobot(desc.name, desc.title, tuple(joints), bodies, tuple(r.friction for r in desc.dh),
                        np.array(desc.gravity), f"dh {desc.convention}", terms=desc.terms)


def load_dh(data, source: str) -> SpatialRobot:
    try:
        desc = SpatialDescription.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, source) from None
    return chain_of(desc)
