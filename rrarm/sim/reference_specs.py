"""Reference specs of a scenario file (`reference:`) and their registry entries.  The joint-space ones have one entry per
joint of the scenario's robot; the paper's defaults (eq. 23's sinusoid, Fig. 4's two pulse trains)
are for its 2 joints only: on a robot of another n the per-joint values must be given."""
from __future__ import annotations

import math
from typing import Annotated, Literal, Union

from pydantic import Field, ValidationInfo, create_model, field_validator, model_validator

from rrarm.model.spec_types import Number, Pair, Spec, Vector
from rrarm.model.spec_robot import robot_of, vector
from rrarm.sim.references import (Circle, ForceProfile, ForceRamp, ForceSine, ForceStep, Fourier, Pulse,
                                  PulseTrains, Setpoint, Sinusoid)
from rrarm.sim.registry import Bound, ReferenceEntry, register_reference

EQ23 = {"amplitude": (0.4, -0.5), "omega": (0.4 * math.pi, 0.5 * math.pi)}
MAX_JOINTS = 12          # derive/description.py: at most 12 links


class SinusoidSpec(Spec):
    type: Literal["sinusoid"]
    amplitude: Vector | None = Field(None, description="A_i of q_d,i = A_i sin(w_i t) [rad, or m for a prismatic "
                                     "joint]; default eq. 23 (0.4, -0.5) for 2 joints, required otherwise")
    omega: Vector | None = Field(None, description="w_i [rad/s]; default eq. 23 (0.4 pi, 0.5 pi) for 2 joints")

    @field_validator("amplitude", "omega")
    @classmethod
    def _per_joint(cls, v, info: ValidationInfo):
        robot = robot_of(info)
        return vector(info.field_name, v, robot.n, robot)

    @model_validator(mode="after")
    def _defaults(self, info: ValidationInfo):
        robot = robot_of(info)
        for key in ("amplitude", "omega"):
            if getattr(self, key) is None and robot.n != 2:
                raise ValueError(f"{key}: required for robot {robot.name} ({robot.n} joints; the paper's eq. 23 "
                                 "default is for 2)")
        return self

    def build(self):
        return Sinusoid(tuple(self.amplitude or EQ23["amplitude"]), tuple(self.omega or EQ23["omega"]))


class SetpointSpec(Spec):
    type: Literal["setpoint"]
    q_d: Vector

    @field_validator("q_d")
    @classmethod
    def _per_joint(cls, v, info: ValidationInfo):
        robot = robot_of(info)
        return vector("q_d", v, robot.n, robot)

    def build(self):
        return Setpoint(tuple(self.q_d))


class FourierSpec(Spec):
    """A finite Fourier series per joint (rrarm.sim.references.Fourier); `rrarm-identify --design`
    writes one optimised for identification (docs/identification.md)."""

    type: Literal["fourier"]
    period: Number = Field(gt=0, description="base period 2 pi / w_f [s]")
    q0: Vector = Field(description="offset of each joint [rad, or m for a prismatic joint]")
    a: list[Vector] = Field(description="n rows of L coefficients a_il of qd_d,i: cos(w_f l t) [rad/s]")
    b: list[Vector] = Field(description="n rows of L coefficients b_il of qd_d,i: sin(w_f l t) [rad/s]")

    @field_validator("q0")
    @classmethod
    def _per_joint(cls, v, info: ValidationInfo):
        robot = robot_of(info)
        return vector("q0", v, robot.n, robot)

    @field_validator("a", "b")
    @classmethod
    def _rows(cls, v, info: ValidationInfo):
        robot = robot_of(info)
        if len(v) != robot.n:
            raise ValueError(f"must have one row per joint of robot {robot.name} ({robot.n}), got {len(v)}")
        if not v[0] or any(len(row) != len(v[0]) for row in v):
            raise ValueError("every row must have the same number (>= 1) of harmonics")
        return v

    @model_validator(mode="after")
    def _same_harmonics(self):
        if len(self.a[0]) != len(self.b[0]):
            raise ValueError(f"b: {len(self.b[0])} harmonics per row, a has {len(self.a[0])}")
        return self

    def build(self):
        return Fourier(tuple(self.q0), tuple(tuple(r) for r in self.a), tuple(tuple(r) for r in self.b), self.period)


class PulseSpec(Spec):
    low: Number = 0.0
    high: Number
    period: Number = Field(gt=0)
    width: Number = Field(gt=0)
    delay: Number = Field(0.0, ge=0)

    @model_validator(mode="after")
    def _width(self):
        if self.width >= self.period:
            raise ValueError(f"width {self.width} must be shorter than period {self.period}")
        return self

    def build(self):
        return Pulse(self.low, self.high, self.period, self.width, self.delay)


class _Pulses(Spec):
    """r1..rn: one pulse train per joint (the command r of the reference model)."""

    type: Literal["pulses"]

    @model_validator(mode="after")
    def _one_per_joint(self, info: ValidationInfo):
        robot = robot_of(info)
        for i in range(1, MAX_JOINTS + 1):
            given = getattr(self, f"r{i}") is not None
            if given != (i <= robot.n):
                raise ValueError(f"r{i}: required (one pulse train per joint of robot {robot.name})" if not given
                                 else f"r{i}: robot {robot.name} has {robot.n} joints")
        return self

    def build(self):
        trains = [getattr(self, f"r{i}") for i in range(1, MAX_JOINTS + 1)]
        return PulseTrains(*(p.build() for p in trains if p is not None))


PulsesSpec = create_model("PulsesSpec", __base__=_Pulses,
                          **{f"r{i}": (Union[PulseSpec, None], None) for i in range(1, MAX_JOINTS + 1)})


class CircleSpec(Spec):
    type: Literal["circle"]
    center: Union[Pair, tuple[Number, Number, Number]] = Field(
        description="[m]; 2 entries (planar robots) or 3 (spatial robots: the circle's plane through it is `plane`)")
    radius: Number = Field(gt=0, description="[m]")
    period: Number = Field(description="time per turn [s]; negative runs clockwise")
    phase: Number = Field(0.0, description="angle on the circle at t = 0 [rad], from the plane's first axis")
    plane: Literal["xy", "xz", "yz"] = Field("xy", description="the plane the circle is parallel to "
                                            "(3-entry center only; counter-clockwise about its normal)")

    @model_validator(mode="after")
    def _plane(self):
        if len(self.center) == 2 and self.plane != "xy":
            raise ValueError(f"plane: a circle with a 2-entry center lies in the x-y plane, got {self.plane!r}")
        return self

    @field_validator("period")
    @classmethod
    def _nonzero(cls, v):
        if v == 0:
            raise ValueError("must not be 0")
        return v

    def build(self):
        return Circle(tuple(self.center), self.radius, self.period, self.phase, self.plane)


class ForceStepSpec(Spec):
    type: Literal["step"]
    time: Number = Field(ge=0, description="[s]")
    value: Number = Field(description="desired force from then on [N]")


class ForceRampSpec(Spec):
    type: Literal["ramp"]
    start: Number = Field(ge=0, description="[s]")
    end: Number = Field(description="[s]")
    value: Number = Field(description="desired force reached at `end` [N]")


class ForceSineSpec(Spec):
    type: Literal["sine"]
    start: Number = Field(ge=0, description="[s]")
    end: Number = Field(description="[s]")
    amplitude: Number = Field(description="[N], added to the level at `start`")
    period: Number = Field(gt=0, description="[s]")


class ForceProfileSpec(Spec):
    type: Literal["force_profile"]
    initial: Number = Field(0.0, description="desired force before the first segment [N]")
    segments: list[Annotated[Union[ForceStepSpec, ForceRampSpec, ForceSineSpec], Field(discriminator="type")]] = \
        Field(default_factory=list, description="steps, ramps and sines in time order")
    y_d: Number | None = Field(None, description="desired tip height along the wall [m] (plant arm_wall only)")

    @model_validator(mode="after")
    def _in_order(self):
        self.build()           # ForceProfile checks order and overlap
        return self

    def build(self):
        make = {"step": lambda g: ForceStep(g.time, g.value), "ramp": lambda g: ForceRamp(g.start, g.end, g.value),
                "sine": lambda g: ForceSine(g.start, g.end, g.amplitude, g.period)}
        segs = tuple(make[g.type](g) for g in self.segments)
        return ForceProfile(self.initial, segs, self.y_d)


def _pulses(n: int, plant) -> dict:
    return {f"r{i + 1}": {"high": 12.5, "period": 10.0, "width": 5.0} for i in range(n)}


TRAJECTORY = ("q_d", "qd_d", "qdd_d")
PATH = ("x_d", "xd_d", "xdd_d")
FORCE = ("f_d", "fd_d", "fdd_d")

register_reference(ReferenceEntry(
    "sinusoid", Sinusoid, SinusoidSpec, space="joint", signals=TRAJECTORY,
    bounded=Bound("abs(amplitude) * (1, abs(omega), omega**2)"),
    example=lambda n, plant: {} if n == 2 else {"amplitude": [0.4 / (i + 1) for i in range(n)],
                                                "omega": [1.0 + 0.5 * i for i in range(n)]}))
register_reference(ReferenceEntry(
    "fourier", Fourier, FourierSpec, space="joint", signals=TRAJECTORY, bounded=Bound("peaks"),
    example=lambda n, plant: {"period": 10.0, "q0": [0.0] * n, "a": [[0.2, -0.2]] * n, "b": [[0.1, -0.05]] * n}))
register_reference(ReferenceEntry("setpoint", Setpoint, SetpointSpec, space="joint", signals=TRAJECTORY,
                                  bounded=Bound("(abs(q_d), 0 * q_d, 0 * q_d)"),
                                  example=lambda n, plant: {"q_d": [0.1] * n}))
# The command r of a reference model W_m (mrac, pid, hybrid): the levels of the trains bound it.
register_reference(ReferenceEntry("pulses", PulseTrains, PulsesSpec, space="joint", signals=("r",),
                                  bounded=Bound("max(abs(trains.low), abs(trains.high))"), example=_pulses))
register_reference(ReferenceEntry(
    "circle", Circle, CircleSpec, space="task", signals=PATH,
    bounded=Bound("(abs(center) + radius, 2 * pi * radius / abs(period), radius * (2 * pi / period)**2)"),
    example=lambda n, plant: {"center": [0.8, 0.2], "radius": 0.25, "period": 4.0}))
# y_d (the height along a wall) is a constant when given; the force signals are bounded by peaks.
register_reference(ReferenceEntry(
    "force_profile", ForceProfile, ForceProfileSpec, space="task", signals=FORCE, bounded=Bound("peaks"),
    tags=("step", "ramp", "sine"), example=lambda n, plant: {
        "segments": [{"type": "step", "time": 0.05, "value": 10.0}], **({"y_d": 0.3} if plant.robot else {})}))
