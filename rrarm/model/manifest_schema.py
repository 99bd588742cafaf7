"""The shape of a generated folder's manifest.json (written by derive/emit.py), checked after its
self-hash (rrarm/model/generated.py): the fields the runtime reads, with their types and the
rules that tie them together (a default and a constraint per parameter, n joint types, n bodies
whose parameters exist, function names with the robot's prefix).  Fields the runtime reads
elsewhere (task, spatial, payload) are kept as they are."""
from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, ValidationError, model_validator

Hex64 = Annotated[str, StringConstraints(pattern=r"^[0-9a-f]{64}$")]
Name = Annotated[str, StringConstraints(min_length=1)]


class _Strict(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid", frozen=True)


class Port(_Strict):
    name: Name
    shape: list[Annotated[int, Field(ge=0)]] = Field(min_length=2, max_length=2)


class Signature(_Strict):
    inputs: list[Port]
    outputs: list[Port] = Field(min_length=1)
    sz_w: int = Field(ge=0)
    sz_iw: int = Field(ge=0)


class Body(_Strict):
    """One link's inertial parameters by name: mass, centre of mass (1 entry: lc along a planar
    link; 3: x y z in the link frame) and inertia about the centre of mass (1 entry: the moment
    about the plane's normal; 6: xx xy xz yy yz zz of the tensor in the link axes)."""

    link: int = Field(ge=1)
    mass: Name
    com: list[Name]
    inertia: list[Name]

    @model_validator(mode="after")
    def _sizes(self):
        if (len(self.com), len(self.inertia)) not in ((1, 1), (3, 6)):
            raise ValueError(f"link {self.link}: com and inertia name 1 and 1 (planar) or 3 and 6 (spatial) "
                             f"parameters, got {len(self.com)} and {len(self.inertia)}")
        return self


class Manifest(_Strict):
    model_config = ConfigDict(strict=True, extra="allow", frozen=True)

    robot: Name
    prefix: Name
    module: Name
    n: int = Field(ge=1)
    joint_types: list[Literal["revolute", "prismatic"]]
    parameters: list[Name] = Field(min_length=1)
    parameter_constraints: dict[str, Literal["positive", "nonnegative", "real"]]
    defaults: dict[str, float]
    bodies: list[Body]
    theta_names: list[Name]
    theta_friction_names: list[Name]
    theta_b: list[str]
    functions: dict[str, Signature]
    files: dict[str, Hex64]
    casadi_version: Name
    input_hash: Hex64
    derive_hash: Hex64
    description_hash: Hex64
    derive_sources: dict[str, Hex64] = Field(min_length=1)
    lemmas: dict[str, bool]
    task: dict
    manifest_sha256: Hex64

    @model_validator(mode="after")
    def _consistent(self):
        names = set(self.parameters)
        if len(names) != len(self.parameters):
            raise ValueError("parameters: a name is listed twice")
        for field in ("defaults", "parameter_constraints"):
            if set(getattr(self, field)) != names:
                raise ValueError(f"{field}: its keys are not the parameters")
        if len(self.joint_types) != self.n:
            raise ValueError(f"joint_types: {len(self.joint_types)} entries for n = {self.n}")
        if [b.link for b in self.bodies] != list(range(1, self.n + 1)):
            raise ValueError(f"bodies: one per link 1..{self.n}, in order")
        for b in self.bodies:
            unknown = [k for k in (b.mass, *b.com, *b.inertia) if k not in names]
            if unknown:
                raise ValueError(f"bodies: link {b.link} names {unknown[0]!r}, which is no parameter")
        bad = [f for f in self.functions if not f.startswith(self.prefix)]
        if bad:
            raise ValueError(f"functions: {bad[0]} does not start with the prefix {self.prefix}")
        return self


def manifest_problem(text: str) -> str | None:
    """Why the manifest text does not have the expected shape ('field: reason'), or None."""
    try:
        Manifest.model_validate_json(text)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        return f"{where}: {msg}" if where else msg
    return None
