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

The numbers are the defaults of the physical parameters (m1.., L1.., lc1.., I1.., g, d1..), which
the runtime can override.  ``load_description(path)`` raises DescriptionError with one line
'FILE: field: reason'.  A planar link has one inertia (about the axis normal to the plane), so
the triangle inequality of a 3x3 inertia tensor does not arise here; it must be non-negative.
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator,
                      model_validator)

MAX_LINKS = 12          # beyond this the symbolic derivation takes far too long to be useful


class DescriptionError(ValueError):
    """A robot description that cannot be used; the message is one line 'FILE: field: reason'."""


def _number(value):
    # Strict numbers: YAML strings and booleans are not silently coerced into masses.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"must be a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"must be finite, got {value}")
    return float(value)


Number = Annotated[float, BeforeValidator(_number)]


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
    name: str = Field(pattern=r"^[a-z][a-z0-9_]{0,31}$", description="lower case, digits, _ (a C identifier)")
    title: str = ""
    theta: Literal["standard", "paper"] = "standard"
    gravity: Number = Field(9.81, ge=0, description="[m/s^2] along -y")
    links: list[LinkSpec] = Field(min_length=1, max_length=MAX_LINKS)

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
        return out


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice in one mapping (the last would silently win)."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key '{key}' (lines {seen[key] + 1} and {key_node.start_mark.line + 1})",
                    key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep)


def _location(loc) -> str:
    return ".".join(str(p) for p in loc if not (isinstance(p, str) and p.startswith("function-")))


def parse_description(data, source: str = "<description>") -> RobotDescription:
    if not isinstance(data, dict):
        raise DescriptionError(f"{source}: expected a mapping of description fields, got {type(data).__name__}")
    try:
        return RobotDescription.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        msg = err["msg"].removeprefix("Value error, ")
        where = _location(err["loc"])
        raise DescriptionError(f"{source}: {where}: {msg}" if where else f"{source}: {msg}") from None


def load_description(path, tip: str | None = None):
    """A planar RobotDescription, or a spatial robot (derive/spatial/model.py::SpatialRobot) for a
    YAML file with a DH table (`dh:` or `kind: spatial`) or a URDF file (chain root -> ``tip``)."""
    path = Path(path)
    if path.suffix.lower() == ".urdf":
        from .spatial.urdf import load_urdf
        return load_urdf(path, tip)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise DescriptionError(f"{path}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise DescriptionError(f"{path}: not a UTF-8 text file") from None
    if len(text) > 1_000_000:
        raise DescriptionError(f"{path}: larger than 1 MB, not a robot description")
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)   # noqa: S506 -- a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise DescriptionError(f"{path}: not valid YAML{where}: {getattr(exc, 'problem', exc)}") from None
    except RecursionError:
        raise DescriptionError(f"{path}: nested too deeply") from None
    if is_spatial(data):
        from .spatial.dh import load_dh       # a planar description never loads the spatial reader
        return load_dh(data, str(path))
    return parse_description(data, str(path))


def is_spatial(data) -> bool:
    """The dispatch rule: a DH table or `kind: spatial` is a spatial description (derive/spatial/dh.py)."""
    return isinstance(data, dict) and ("dh" in data or data.get("kind") == "spatial")


def description_hash(path) -> str:
    """sha256 of the description file's bytes: the key of a user's derived robot in the cache."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
