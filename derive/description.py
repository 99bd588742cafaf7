"""Robot descriptions: planar serial chains in the vertical plane, as YAML files (robots/*.yaml).

    name: planar3                      # names generated/<name>/ and the function prefix
    title: A 3-link planar arm
    theta: standard                    # standard (default) | paper (eq. 22 products; revolute only)
    gravity: 9.81                      # [m/s^2] along -y
    links:
      - joint: revolute                # revolute | prismatic
        length: 1.0                    # L_i [m]
        mass: 10.0                     # m_i [kg]
        com: 0.5                       # lc_i [m] along the link (default L_i / 2)
        inertia: 0.8333                # I_i about the centre of mass [kg m^2] (default m L^2 / 12)
        friction: 0.0                  # d_i viscous joint friction (default 0)
        angle: 0.0                     # fixed angle [rad] added to the joint (see docs/robots.md)
    joints:                            # optional, one entry per link (derive/joints.py, docs/robots.md)
      - {armature: 1.0e-4, gear_ratio: 100, coulomb: 0.5, offset: 0.1}
    coulomb_eps: 0.01                  # eps of F_c tanh(qd / eps) [rad/s or m/s] (default 0.01)

The numbers are the defaults of the physical parameters (m1.., L1.., lc1.., I1.., g, d1..), which
the runtime can override.  ``load_description(path)`` raises DescriptionError with one line
'FILE: field: reason'.  A planar link has one inertia (about the axis normal to the plane), so
the triangle inequality of a 3x3 inertia tensor does not arise here; it must be non-negative.

``load_description`` reads every kind of description: this planar format, a DH table
(derive/spatial/dh.py), a URDF file and the small YAML beside one that names its tip and locked
joints (derive/spatial/urdf_options.py).  Every YAML file is read by rrfiles.yaml12 (YAML 1.2
numbers, the size and shape limits of the scenario files); every robot has at most
derive.inputs.MAX_JOINTS moving joints, checked before anything is derived.
"""
from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator, model_validator

from .joints import DEFAULT_EPS, JointEntry, JointTerms, checked_terms, joint_list
from .inputs import (DescriptionError, check_joint_count, number, read_yaml, robot_name,  # noqa: F401 -- re-exported
                     validation_error)

Number = Annotated[float, BeforeValidator(number)]
Name = Annotated[str, BeforeValidator(robot_name)]


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LinkSpec(_Spec):
    joint: Literal["revolute", "prismatic"] = "revolute"
    length: Number = Field(gt=0, description="L_i [m]: joint (or slider origin) to the next joint")
    mass: Number = Field(gt=0, description="m_i [kg]")
    com: Number | None = Field(None, gt=0, description="lc_i [m] along the link; default length / 2")
    inertia: Number | None = Field(None, ge=0, description="I_i about the centre of mass [kg m^2]; default m L^2 / 12")
    friction: Number = Field(0.0, ge=0, description="d_i viscous joint friction")
    angle: Number = Field(0.0, description="fixed angle [rad]: revolute, added to q_i; prismatic, the slide "
                                          "direction relative to the previous link")

    @property
    def lc(self) -> float:
        return self.length / 2 if self.com is None else self.com

    @property
    def I(self) -> float:  # noqa: E743 -- the textbook symbol
        return self.mass * self.length**2 / 12 if self.inertia is None else self.inertia


class RobotDescription(_Spec):
    name: Name = Field(description="lower-case words of letters and digits joined by single _ (a C identifier)")
    title: str = ""
    theta: Literal["standard", "paper"] = "standard"
    gravity: Number = Field(9.81, ge=0, description="[m/s^2] along -y")
    links: list[LinkSpec] = Field(min_length=1)
    joints: list[JointEntry] | None = Field(None, description="armature, gear ratio, Coulomb friction, offset "
                                                             "per joint (derive/joints.py)")
    coulomb_eps: Number = Field(DEFAULT_EPS, gt=0, description="eps of F_c tanh(qd / eps) [rad/s or m/s]")

    @field_validator("joints", mode="before")
    @classmethod
    def _joint_list(cls, v):
        return joint_list(v, "link")

    @model_validator(mode="after")
    def _joint_terms(self):
        terms = checked_terms(self.joints, len(self.links), self.coulomb_eps, "coulomb_eps" in self.model_fields_set,
                              "links")
        if terms.declared and self.theta == "paper":
            raise ValueError(f"joints: {terms.declared[0]} needs theta: standard (eq. 22's products have no "
                             f"joint terms)")
        return self

    @property
    def terms(self) -> JointTerms:
        return JointTerms.of(self.joints, len(self.links), self.coulomb_eps)

    @model_validator(mode="after")
    def _paper_theta_needs_revolute(self):
        if self.theta == "paper":
            bad = [i + 1 for i, link in enumerate(self.links) if link.joint != "revolute" or link.angle != 0]
            if bad:
                raise ValueError(f"theta: 'paper' (products of eq. 22) needs revolute joints without a fixed "
                                 f"angle; link {bad[0]} is not: use 'standard'")
        return self

    @field_validator("links", mode="before")
    @classmethod
    def _a_list(cls, v):
        if not isinstance(v, list):
            raise ValueError(f"must be a list of links, got {type(v).__name__}")
        if not v:
            raise ValueError("needs at least one link")
        return v

    @property
    def n(self) -> int:
        return len(self.links)

    @property
    def joint_types(self) -> tuple[str, ...]:
        return tuple(link.joint for link in self.links)

    def defaults(self) -> dict[str, float]:
        """Default physical parameters by name, in the order of the generated functions' input p."""
        out = {}
        for key, attr in (("m", "mass"), ("L", "length"), ("lc", "lc"), ("I", "I")):
            out.update({f"{key}{i + 1}": float(getattr(link, attr)) for i, link in enumerate(self.links)})
        out["g"] = self.gravity
        out.update({f"d{i + 1}": link.friction for i, link in enumerate(self.links)})
        out.update(self.terms.defaults())
        return out


def parse_description(data, source: str = "<description>") -> RobotDescription:
    if not isinstance(data, dict):
        raise DescriptionError(f"{source}: expected a mapping of description fields, got {type(data).__name__}")
    try:
        return RobotDescription.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, source) from None


def load_description(path, tip: str | None = None, lock: dict | None = None):
    """The robot of a description file: a planar RobotDescription, or a spatial robot
    (derive/spatial/model.py::SpatialRobot) for a YAML file with a DH table (`dh:` or `kind:
    spatial`), a URDF file (the chain from its root to ``tip``, the joints off it locked: ``lock``
    maps joint names to values, default 0) or a YAML file naming a URDF (`urdf:`)."""
    path = Path(path)
    if path.suffix.lower() == ".urdf":
        from .spatial.urdf import load_urdf
        return load_urdf(path, tip, lock or {})
    data = read_yaml(path)
    if is_urdf_options(data):
        from .spatial.urdf_options import load_urdf_options
        return load_urdf_options(data, path, tip, lock or {})
    for flag, value in (("--tip", tip), ("--lock", lock)):
        if value:
            raise DescriptionError(f"{path}: {flag}: only for a URDF (a .urdf file, or a YAML file with `urdf:`)")
    if is_spatial(data):
        from .spatial.dh import load_dh       # a planar description never loads the spatial reader
        robot = load_dh(data, str(path))
        check_joint_count(robot.n, path, "dh")
        return robot
    robot = parse_description(data, str(path))
    check_joint_count(robot.n, path, "links")
    return robot


def is_urdf_options(data) -> bool:
    """The dispatch rule: a YAML mapping with a `urdf:` key names a URDF (derive/spatial/urdf_options.py)."""
    return isinstance(data, dict) and "urdf" in data


def is_spatial(data) -> bool:
    """The dispatch rule: a DH table or `kind: spatial` is a spatial description (derive/spatial/dh.py)."""
    return isinstance(data, dict) and ("dh" in data or data.get("kind") == "spatial")


def description_hash(path) -> str:
    """sha256 of the description file's bytes: the key of a user's derived robot in the cache."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
