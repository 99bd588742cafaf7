"""Joint terms beyond the rigid bodies and viscous friction, as a description declares them in its
`joints:` section (docs/robots.md, "Joint terms"; the equations: docs/design.md §2):

    H(q) qdd + C(q, qd) qd + D qd + G(q) + F_c tanh(qd / eps) + tau_0 = tau,
    H = H_rigid + diag(I_a),   I_a,i = I_m,i r_i^2      (the rotor's inertia reflected through the gear)

per joint i: armature I_m,i [kg m^2] (the rotor's inertia about its axis, motor side), gear ratio
r_i > 0 (motor turns per joint turn, default 1), Coulomb friction F_c,i >= 0 [N m or N] in its
smooth form F_c,i tanh(qd_i / eps) (eps > 0, the robot's `coulomb_eps`, default DEFAULT_EPS) and a
constant offset torque tau_0,i [N m or N].

A kind of term exists in a robot's model only when its description declares it (one joint giving
the key declares it for every joint, the others at its default: 0, gear ratio 1), so the paper's
arm and every robot that declares none keep their parameters, theta and generated functions.
Each declared kind adds one parameter per joint (Im_i and gear_i, Fc_i, offset_i) and, for the
Coulomb term, eps, after the parameters a robot had before (the order of the generated input p).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from .inputs import number

Number = Annotated[float, BeforeValidator(number)]

# [rad/s or m/s]: tanh(qd / eps) is within 2 % of sign(qd) for |qd| > 2.3 eps.  Its slope F_c / eps
# bounds the integration step (RK4 needs about dt < 2.8 eps min_i(H_ii) / F_c,i; docs/robots.md).
DEFAULT_EPS = 0.01
KINDS = ("armature", "coulomb", "offset")


class JointEntry(BaseModel):
    """One joint of a `joints:` section; a key left out is not declared by this joint."""
    model_config = ConfigDict(extra="forbid", frozen=True)
    armature: Number | None = Field(None, ge=0, description="I_m rotor inertia [kg m^2], motor side")
    gear_ratio: Number | None = Field(None, gt=0, description="r, motor turns per joint turn (default 1)")
    coulomb: Number | None = Field(None, ge=0, description="F_c Coulomb friction [N m or N]")
    offset: Number | None = Field(None, description="tau_0 constant offset torque [N m or N]")


def joint_list(v, per: str):
    """The `joints:` value before validation: a list (one entry per `per`) or None."""
    if v is not None and not isinstance(v, list):
        raise ValueError(f"must be a list with one entry per {per}, got {type(v).__name__}")
    return v


def checked_terms(joints, n: int, eps: float, eps_given: bool, what: str) -> "JointTerms":
    """The JointTerms of a description's `joints:` for its n `what` (links, DH rows); ValueError for
    a count other than n, or a `coulomb_eps` given with no Coulomb term to use it."""
    if joints is not None and len(joints) != n:
        raise ValueError(f"joints: {len(joints)} entries for {n} {what} (one per {what.rstrip('s')})")
    terms = JointTerms.of(joints, n, eps)
    if eps_given and terms.coulomb is None:
        raise ValueError("coulomb_eps: no joint declares coulomb friction")
    return terms


@dataclass(frozen=True)
class JointTerms:
    """Per joint values of the declared kinds (None: the kind is not declared) and eps."""
    n: int
    armature: tuple | None = None        # I_m,i
    gear_ratio: tuple | None = None      # r_i (declared with the armature)
    coulomb: tuple | None = None         # F_c,i
    offset: tuple | None = None          # tau_0,i
    eps: float = DEFAULT_EPS

    @classmethod
    def of(cls, entries, n: int, eps: float = DEFAULT_EPS) -> "JointTerms":
        """The terms of n joints from their entries (a list of n JointEntry or None)."""
        entries = list(entries) if entries is not None else []
        entries += [None] * (n - len(entries))

        def values(key, default):
            given = [getattr(e, key) if e is not None else None for e in entries]
            if all(v is None for v in given):
                return None
            return tuple(default if v is None else float(v) for v in given)

        armature, gear = values("armature", 0.0), values("gear_ratio", 1.0)
        if armature is not None or gear is not None:
            armature = armature or (0.0,) * n
            gear = gear or (1.0,) * n
        return cls(n, armature, gear, values("coulomb", 0.0), values("offset", 0.0), float(eps))

    @property
    def declared(self) -> tuple[str, ...]:
        return tuple(k for k in KINDS if getattr(self, k) is not None)

    @property
    def friction_kinds(self) -> tuple[str, ...]:
        """The blocks of theta_friction after theta: viscous always, then Coulomb and offset if declared."""
        return ("viscous", *(k for k in ("coulomb", "offset") if getattr(self, k) is not None))

    def _names(self, symbol: str) -> list[str]:
        return [f"{symbol}{i + 1}" for i in range(self.n)]

    def parameter_names(self) -> list[str]:
        """Im1..n gear1..n (armature), Fc1..n (Coulomb), offset1..n, eps (Coulomb): after the others."""
        out = []
        if self.armature is not None:
            out += self._names("Im") + self._names("gear")
        if self.coulomb is not None:
            out += self._names("Fc")
        if self.offset is not None:
            out += self._names("offset")
        if self.coulomb is not None:
            out.append("eps")
        return out

    def defaults(self) -> dict[str, float]:
        out = {}
        for key, symbol in (("armature", "Im"), ("gear_ratio", "gear"), ("coulomb", "Fc"), ("offset", "offset")):
            values = getattr(self, key)
            if values is not None:
                out.update(zip(self._names(symbol), values))
        if self.coulomb is not None:
            out["eps"] = self.eps
        return {k: out[k] for k in self.parameter_names()}

    def constraints(self) -> dict[str, str]:
        """The manifest's parameter_constraints of the terms: I_m, F_c >= 0; r, eps > 0; tau_0 any."""
        rule = {"Im": "nonnegative", "gear": "positive", "Fc": "nonnegative", "offset": "real", "eps": "positive"}
        return {k: rule[k.rstrip("0123456789")] for k in self.parameter_names()}

    def theta_names(self) -> list[str]:
        """What the terms add to theta: the reflected armature Ia_i = Im_i gear_i^2."""
        return self._names("Ia") if self.armature is not None else []

    def friction_names(self) -> list[str]:
        """theta_friction after theta: d1..dn, then Fc1..n and offset1..n when declared."""
        out = self._names("d")
        if self.coulomb is not None:
            out += self._names("Fc")
        if self.offset is not None:
            out += self._names("offset")
        return out

    def manifest(self) -> dict:
        """What the runtime reads: the declared kinds, the parameters of each, the friction blocks."""
        out = {"declared": list(self.declared), "friction_blocks": list(self.friction_kinds)}
        if self.armature is not None:
            out["armature"] = {"rotor_inertia": self._names("Im"), "gear_ratio": self._names("gear"),
                               "reflected": "Im_i*gear_i**2", "theta": self.theta_names()}
        if self.coulomb is not None:
            out["coulomb"] = {"parameters": self._names("Fc"), "eps": "eps", "form": "Fc_i*tanh(qd_i/eps)"}
        if self.offset is not None:
            out["offset"] = {"parameters": self._names("offset")}
        return out
