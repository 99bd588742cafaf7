"""The RR arm over the generated, compiled dynamics (docs/design.md §2, §4).

    H(q) qdd + C(q, qd) qd + D qd + G(q) = tau                                 (paper eq. 5)
    Y(q, qd, qrd, qrdd) theta = H qrdd + C qrd + G,  theta of eq. 22

RRArm is the Robot 'rr' (rrarm/model/robot.py) with the paper's keywords and the operational-space
functions of eq. 13, which exist for this arm (a square tip Jacobian).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from functools import lru_cache

import numpy as np

from rrarm.model.robot import Robot, with_payload

# Paper VI.B: L1 = 1, L2 = 0.5 m, m1 = 10, m2 = 2.5 kg.  The paper gives no centres of mass or
# inertias: the default is uniform rods, lc = L/2 and I = m L^2 / 12.  No friction.
DEFAULT_M1, DEFAULT_M2, DEFAULT_L1, DEFAULT_L2 = 10.0, 2.5, 1.0, 0.5

# Operational space (eq. 13) is singular where det J = L1 L2 sin q2 vanishes (arm stretched,
# q2 = 0, or folded, q2 = pi).  Mx, Vx, Gx and Yx raise ValueError when
# |det J| < SINGULAR_DET_J * L1 L2, i.e. |sin q2| < 1e-6: there J^-1 has entries ~ 1e6 / L and
# M_x ~ 1e12 H / L^2, numbers with no use for control (the controllers damp J^-1 long before, see
# rrarm.control.opspace).  The check runs in Python before the compiled call (one sin).
SINGULAR_DET_J = 1e-6


@dataclass(frozen=True)
class ArmParameters:
    """Physical parameters, in the order of the generated functions' input p."""

    m1: float = DEFAULT_M1
    m2: float = DEFAULT_M2
    L1: float = DEFAULT_L1
    L2: float = DEFAULT_L2
    lc1: float = DEFAULT_L1 / 2
    lc2: float = DEFAULT_L2 / 2
    I1: float = DEFAULT_M1 * DEFAULT_L1**2 / 12
    I2: float = DEFAULT_M2 * DEFAULT_L2**2 / 12
    g: float = 9.81
    d1: float = 0.0
    d2: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ValueError(f"{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{f.name} must be finite, got {value}")
            if f.name[0] in "mL" or f.name.startswith("lc"):
                if value <= 0:
                    raise ValueError(f"{f.name} must be positive, got {value}")
            elif value < 0:
                raise ValueError(f"{f.name} must be non-negative, got {value}")
            object.__setattr__(self, f.name, float(value))

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def vector(self) -> np.ndarray:
        return np.array([getattr(self, n) for n in self.names()])

    def with_payload(self, mass: float) -> "ArmParameters":
        """A point mass grasped at the tip: link 2's mass, centre of mass and inertia change
        (rrarm.model.robot.with_payload)."""
        return ArmParameters(**with_payload({k: getattr(self, k) for k in self.names()}, 2, mass))


class RRArm(Robot):
    """The planar RR arm of the paper, the shipped robot 'rr'.  ``RRArm(**params)`` with keywords
    m1 m2 L1 L2 lc1 lc2 I1 I2 g d1 d2 (defaults: paper VI.B, uniform rods, g = 9.81, no friction)."""

    n = 2

    def __init__(self, params: ArmParameters | None = None, **kwargs):
        unknown = sorted(set(kwargs) - set(ArmParameters.names()))
        if unknown:
            raise ValueError(f"unknown parameter {unknown[0]!r} (known: {' '.join(ArmParameters.names())})")
        self.params = replace(params, **kwargs) if params is not None else ArmParameters(**kwargs)
        super().__init__(None, **{k: getattr(self.params, k) for k in ArmParameters.names()})   # the shipped rr

    def __repr__(self) -> str:
        return "RRArm(" + ", ".join(f"{n}={getattr(self.params, n):g}" for n in ArmParameters.names()) + ")"

    def with_payload(self, mass: float) -> "RRArm":
        return RRArm(self.params.with_payload(mass))

    def with_parameters(self, **params) -> "RRArm":
        return RRArm(self.params, **params)

    # -- operational space (eq. 13), derive/opspace.py --------------------------------------
    def _regular(self, q) -> None:
        """ValueError when q is within SINGULAR_DET_J of a singular configuration (shape and NaN
        errors are left to the compiled call, which names the argument)."""
        a = np.asarray(q, dtype=float)
        if a.shape == (2,):
            s = abs(math.sin(a[1]))
            if s < SINGULAR_DET_J:
                raise ValueError(f"q = ({a[0]:.6g}, {a[1]:.6g}) is a singular configuration: |det J| = "
                                 f"L1 L2 |sin q2| = {self.params.L1 * self.params.L2 * s:.3g} < "
                                 f"{SINGULAR_DET_J:g} L1 L2; the operational-space dynamics are undefined there")
        elif a.ndim == 2 and a.shape[1] == 2:
            s = np.abs(np.sin(a[:, 1]))
            bad = np.flatnonzero(s < SINGULAR_DET_J)
            if bad.size:
                k = int(bad[0])
                raise ValueError(f"q[{k}] = ({a[k, 0]:.6g}, {a[k, 1]:.6g}) is a singular configuration: "
                                 f"|det J| = L1 L2 |sin q2| < {SINGULAR_DET_J:g} L1 L2 "
                                 f"({bad.size} of {len(a)} states); the operational-space dynamics are undefined there")

    def Mx(self, q):
        """M_x : (2, 2) task-space inertia J^-T H J^-1 (eq. 13); ValueError near a singularity."""
        self._regular(q)
        return self._fn.Mx(q, self._p)

    def Vx(self, q, qd):
        """V_x : (2, 2) task-space Coriolis/centripetal matrix J^-T (C - H J^-1 Jdot) J^-1
        (Mdot_x - 2 V_x is skew); ValueError near a singularity."""
        self._regular(q)
        return self._fn.Vx(q, qd, self._p)

    def Gx(self, q):
        """G_x : (2,) task-space gravity force J^-T G; ValueError near a singularity."""
        self._regular(q)
        return self._fn.Gx(q, self._p)

    def Yx(self, q, qd, xrd, xrdd):
        """Y_x : (2, 9) with Y_x theta = M_x xrdd + V_x xrd + G_x, theta of eq. 22 (Y_x depends on
        the lengths L1, L2 too); ValueError near a singularity."""
        self._regular(q)
        return self._fn.Yx(q, qd, xrd, xrdd, self._p)

    def Mx_batch(self, q):
        self._regular(q)
        return self._fn.Mx_batch(q, self._p)

    def Vx_batch(self, q, qd):
        self._regular(q)
        return self._fn.Vx_batch(q, qd, self._p)

    def Gx_batch(self, q):
        self._regular(q)
        return self._fn.Gx_batch(q, self._p)

    def Yx_batch(self, q, qd, xrd, xrdd):
        self._regular(q)
        return self._fn.Yx_batch(q, qd, xrd, xrdd, self._p)


def as_robot(model=None) -> Robot:
    """A plant's truth or a controller's belief as a Robot: a Robot as it is, ArmParameters as the
    paper's arm rr with those values (the API before robots were data), None the rr defaults."""
    if isinstance(model, Robot):
        return model
    if model is None:
        model = ArmParameters()
    if isinstance(model, ArmParameters):
        return _rr_arm(model)
    raise ValueError(f"a robot model is a rrarm.Robot or ArmParameters, got {type(model).__name__}")


@lru_cache(maxsize=256)
def _rr_arm(params: ArmParameters) -> "RRArm":
    return RRArm(params)
