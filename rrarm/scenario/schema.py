"""Scenario files: YAML mapped to frozen, validated pydantic models (unknown keys are errors;
defaults live in the models).  ``load_scenario(path)`` raises ScenarioError with one line naming
the file and the field; ``Scenario.build()`` turns a scenario into plant, controller(s),
reference and simulation settings.  Around the models: rrarm.scenario.yaml_loader reads the file
(duplicate keys, nesting, sizes, aliases), rrarm.scenario.spec_types has the strict number types and the
error line, rrarm.sim.limits what a run may cost (memory, RK4 steps, reference time scales)."""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import (BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, ValidationInfo, field_validator,
                      model_validator)

from rrarm.model.arm import ArmParameters
from rrarm.control import (PD, PID, TABLE_II, ComputedTorque, LinearMRAC, ModelReference, PIDBlock,
                          ReferenceModel, SlotineLi, Sum, gain_matrix)
from rrarm.sim.plants import ArmPlant, LinearPlant
from rrarm.sim.references import Pulse, PulseTrains, Setpoint, Sinusoid
from rrarm.control import ForceControl, OperationalSpace, SingularityDamping
from rrarm.sim.plants import ArmOnWallPlant, MassSpringPlant
from rrarm.sim.references import Circle, ForceProfile, ForceRamp, ForceSine, ForceStep
from rrarm.model.workspace import check_path, sample_path
from rrarm.sim import limits
from rrarm.scenario.spec_types import Elbow, Flag, Gain, Number, Pair, one_line
from rrarm.scenario.yaml_loader import YAMLRefused, load_mapping


_LABEL = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message is one line: 'FILE: field: reason'."""


class Spec(BaseModel):
    # NaN and +-inf are bad input everywhere in a scenario.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _params(value: dict | None) -> ArmParameters:
    known = ArmParameters.names()
    for key in value or {}:
        if key not in known:
            raise ValueError(f"unknown parameter '{key}' (known: {' '.join(known)})")
    return ArmParameters(**(value or {}))


def _gain(value, n: int, info):
    """Field validator body: the gain must give an n x n matrix (scalar, length-n list, n x n)."""
    try:
        gain_matrix(value, n, info.field_name)
    except ValueError as exc:
        raise ValueError(str(exc).removeprefix(f"{info.field_name} ")) from None
    return value


# -- plant --------------------------------------------------------------------------------
class ArmPlantSpec(Spec):
    type: Literal["rr_arm"] = "rr_arm"
    params: dict[str, Number] = Field(default_factory=dict, description="true parameters; defaults: paper VI.B")
    q0: Pair = (0.0, 0.0)
    qd0: Pair = (0.0, 0.0)

    @field_validator("params")
    @classmethod
    def _check_params(cls, v):
        _params(v)
        return v

    def build(self):
        return ArmPlant(_params(self.params), tuple(self.q0), tuple(self.qd0))


class LinearPlantSpec(Spec):
    type: Literal["linear"]
    a1: Number = Field(3.0, description="G_p = b / (s^2 + a1 s + a0), eq. 25")
    a0: Number = 25.0
    b: Number = Field(1.0, gt=0)
    q0: Pair = (0.0, 0.0)
    qd0: Pair = (0.0, 0.0)

    def build(self):
        return LinearPlant(self.a1, self.a0, self.b, tuple(self.q0), tuple(self.qd0))


# -- references ---------------------------------------------------------------------------
class SinusoidSpec(Spec):
    type: Literal["sinusoid"]
    amplitude: Pair = (0.4, -0.5)
    omega: Pair = (0.4 * math.pi, 0.5 * math.pi)

    def build(self):
        return Sinusoid(tuple(self.amplitude), tuple(self.omega))


class SetpointSpec(Spec):
    type: Literal["setpoint"]
    q_d: Pair

    def build(self):
        return Setpoint(tuple(self.q_d))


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


class PulsesSpec(Spec):
    type: Literal["pulses"]
    r1: PulseSpec
    r2: PulseSpec

    def build(self):
        return PulseTrains(self.r1.build(), self.r2.build())


# -- controllers --------------------------------------------------------------------------
class ReferenceModelSpec(Spec):
    a_m1: Number = Field(8.0, gt=0, description="W_m = b_m / (s^2 + a_m1 s + a_m0), eq. 24")
    a_m0: Number = Field(25.0, gt=0)
    b_m: Number = 1.0

    def build(self):
        return ReferenceModel(self.a_m1, self.a_m0, self.b_m)


class AdaptiveLawSpec(Spec):
    friction: Flag = Field(False, description="estimate d1, d2 too (theta of 11)")
    K_D: Gain = 100.0
    lam: Gain = 5.0
    Gamma: Gain = Field(10.0, description="adaptation gain, 9x9 (11x11 with friction); scalar = x I")
    theta_hat0: Union[Literal["zeros"], list[Number]] = "zeros"

    _joint_gains = field_validator("K_D", "lam")(classmethod(lambda cls, v, info: _gain(v, 2, info)))

    @field_validator("Gamma")
    @classmethod
    def _gamma(cls, v, info):
        return _gain(v, 11 if info.data.get("friction") else 9, info)

    @field_validator("theta_hat0")
    @classmethod
    def _theta0(cls, v, info):
        n = 11 if info.data.get("friction") else 9
        if v != "zeros" and len(v) != n:
            raise ValueError(f"must have {n} entries, got {len(v)}")
        return v

    def build(self) -> SlotineLi:
        n = 11 if self.friction else 9
        theta0 = _theta0(self.theta_hat0, n)
        return SlotineLi(K_D=gain_matrix(self.K_D, 2, "K_D"), lam=gain_matrix(self.lam, 2, "lam"),
                         Gamma=gain_matrix(self.Gamma, n, "Gamma"), theta_hat0=theta0, friction=self.friction)


class LinearLawSpec(Spec):
    gamma: Number = Field(10.0, gt=0)
    Q: Gain = 1.0
    _q = field_validator("Q")(classmethod(lambda cls, v, info: _gain(v, 2, info)))
    k0: tuple[Number, Number, Number] = (0.0, 0.0, 0.0)

    def build(self, ref: ReferenceModelSpec) -> LinearMRAC:
        Q = gain_matrix(self.Q, 2, "Q")
        return LinearMRAC(self.gamma, tuple(map(tuple, Q)), ref.a_m1, ref.a_m0, tuple(self.k0))


class PIDBlockSpec(Spec):
    Kp: Number
    Ki: Number
    Kd: Number
    N: Number = Field(gt=0)


def _table_ii():
    return {k: PIDBlockSpec(**vars(b)) for k, b in TABLE_II.items()}


class PIDGainsSpec(Spec):
    q1: PIDBlockSpec = Field(default_factory=lambda: _table_ii()["q1"])
    q2: PIDBlockSpec = Field(default_factory=lambda: _table_ii()["q2"])
    qd1: PIDBlockSpec = Field(default_factory=lambda: _table_ii()["qd1"])
    qd2: PIDBlockSpec = Field(default_factory=lambda: _table_ii()["qd2"])

    def build(self) -> PID:
        return PID({k: PIDBlock(**getattr(self, k).model_dump()) for k in ("q1", "q2", "qd1", "qd2")})


class PDSpec(Spec):
    type: Literal["pd"]
    K_P: Gain
    K_D: Gain
    gravity_compensation: Flag = False
    model: dict[str, Number] = Field(default_factory=dict, description="controller's belief; default nominal")

    _v = field_validator("model")(classmethod(lambda cls, v: (_params(v), v)[1]))
    _g = field_validator("K_P", "K_D")(classmethod(lambda cls, v, info: _gain(v, 2, info)))

    def build(self, plant_kind):
        return PD(gain_matrix(self.K_P, 2, "K_P"), gain_matrix(self.K_D, 2, "K_D"),
                  self.gravity_compensation, _params(self.model))


class ComputedTorqueSpec(Spec):
    type: Literal["computed_torque"]
    K_P: Gain = 2000.0
    K_D: Gain = 1000.0
    model: dict[str, Number] = Field(default_factory=dict, description="controller's belief; default nominal")

    _v = field_validator("model")(classmethod(lambda cls, v: (_params(v), v)[1]))
    _g = field_validator("K_P", "K_D")(classmethod(lambda cls, v, info: _gain(v, 2, info)))

    def build(self, plant_kind):
        return ComputedTorque(gain_matrix(self.K_P, 2, "K_P"), gain_matrix(self.K_D, 2, "K_D"), _params(self.model))


class AdaptiveSpec(AdaptiveLawSpec):
    type: Literal["adaptive"]

    def build(self, plant_kind):
        return AdaptiveLawSpec.build(self)


class ModelReferenceSpec(Spec):
    """Shared by mrac, pid and hybrid: a reference model W_m driven by the pulse command r."""

    reference_model: ReferenceModelSpec = Field(default_factory=ReferenceModelSpec)

    def wrap(self, inner):
        return ModelReference(inner, self.reference_model.build())


class MRACSpec(ModelReferenceSpec):
    type: Literal["mrac"]
    adaptive: AdaptiveLawSpec = Field(default_factory=AdaptiveLawSpec, description="law on plant rr_arm")
    linear: LinearLawSpec = Field(default_factory=LinearLawSpec, description="law on plant linear")

    def law(self, plant_kind):
        return self.adaptive.build() if plant_kind == "rr_arm" else self.linear.build(self.reference_model)

    def build(self, plant_kind):
        return self.wrap(self.law(plant_kind))


class PIDSpec(ModelReferenceSpec):
    type: Literal["pid"]
    gains: PIDGainsSpec = Field(default_factory=PIDGainsSpec, description="default: Table II")

    def build(self, plant_kind):
        return self.wrap(self.gains.build())


class HybridSpec(MRACSpec):
    type: Literal["hybrid"]
    gains: PIDGainsSpec = Field(default_factory=PIDGainsSpec, description="default: Table II")

    def build(self, plant_kind):
        return self.wrap(Sum((self.law(plant_kind), self.gains.build())))



# -- operational-space and force control (paper V.B, V.C) ----------------------------------
class MassSpringPlantSpec(Spec):
    type: Literal["mass_spring"]
    m: Number = Field(gt=0, description="end-effector mass m [kg] of eq. 16")
    k_e: Number = Field(gt=0, description="environment stiffness k_e [N/m] of eq. 16")
    x0: Number = Field(0.0, description="initial displacement from the spring's rest position [m]")
    xd0: Number = 0.0

    def build(self):
        return MassSpringPlant(self.m, self.k_e, self.x0, self.xd0)


class ArmWallPlantSpec(ArmPlantSpec):
    type: Literal["rr_arm_wall"]
    wall_x: Number = Field(description="the wall is the line x = wall_x [m]; it pushes the tip back for x > wall_x")
    k_e: Number = Field(gt=0, description="wall stiffness k_e [N/m]")

    def build(self):
        return ArmOnWallPlant(_params(self.params), tuple(self.q0), tuple(self.qd0), self.wall_x, self.k_e)


class CircleSpec(Spec):
    type: Literal["circle"]
    center: Pair = Field(description="[m]")
    radius: Number = Field(gt=0, description="[m]")
    period: Number = Field(description="time per turn [s]; negative runs clockwise")
    phase: Number = Field(0.0, description="angle on the circle at t = 0 [rad], from +x")

    @field_validator("period")
    @classmethod
    def _nonzero(cls, v):
        if v == 0:
            raise ValueError("must not be 0")
        return v

    def build(self):
        return Circle(tuple(self.center), self.radius, self.period, self.phase)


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
    y_d: Number | None = Field(None, description="desired tip height along the wall [m] (plant rr_arm_wall only)")

    @model_validator(mode="after")
    def _in_order(self):
        self.build()           # ForceProfile checks order and overlap
        return self

    def build(self):
        make = {"step": lambda g: ForceStep(g.time, g.value), "ramp": lambda g: ForceRamp(g.start, g.end, g.value),
                "sine": lambda g: ForceSine(g.start, g.end, g.amplitude, g.period)}
        segs = tuple(make[g.type](g) for g in self.segments)
        return ForceProfile(self.initial, segs, self.y_d)


class SingularitySpec(Spec):
    w0: Number = Field(0.2, gt=0, le=1, description="damped least squares (and adaptation held) inside "
                                                   "|det J| < w0 L1 L2")
    mu_max: Number = Field(0.03, gt=0, description="damping mu at the singularity [m]")
    min_distance: Number = Field(0.05, ge=0, description="a desired path closer than this [m] to a singular "
                                                        "configuration is rejected (rrarm.model.workspace)")

    def build(self):
        return SingularityDamping(self.w0, self.mu_max)


def _theta0(value, n: int) -> np.ndarray:
    theta0 = np.zeros(n) if value == "zeros" else np.asarray(value, float)
    if theta0.shape != (n,):
        raise ValueError(f"theta_hat0 must have {n} entries, got {theta0.size}")
    return theta0


class TaskLawSpec(Spec):
    """What the operational-space law on the arm shares (opspace, and force on rr_arm_wall)."""

    model: dict[str, Number] = Field(default_factory=dict, description="controller's kinematics L1, L2; default nominal")
    elbow: Elbow = Field(1, description="elbow branch (sign of sin q2) of the logged joint-space q_d")
    singularity: SingularitySpec = Field(default_factory=SingularitySpec)
    theta_hat0: Union[Literal["zeros"], list[Number]] = "zeros"

    _v = field_validator("model")(classmethod(lambda cls, v: (_params(v), v)[1]))


class OpSpaceSpec(TaskLawSpec):
    type: Literal["opspace"]
    K_D: Gain = Field(200.0, description="task-space damping [N s/m], 2x2")
    lam: Gain = Field(10.0, description="lambda [1/s], 2x2")
    Gamma: Gain = Field(300.0, description="adaptation gain, 9x9; scalar = x I")

    _joint_gains = field_validator("K_D", "lam")(classmethod(lambda cls, v, info: _gain(v, 2, info)))
    _gamma = field_validator("Gamma")(classmethod(lambda cls, v, info: _gain(v, 9, info)))

    def build(self, plant_kind):
        return OperationalSpace(gain_matrix(self.K_D, 2, "K_D"), gain_matrix(self.lam, 2, "lam"),
                                gain_matrix(self.Gamma, 9, "Gamma"), _theta0(self.theta_hat0, 9),
                                _params(self.model), self.singularity.build(), self.elbow)


class ForceSpec(TaskLawSpec):
    """On mass_spring: K_D, lam, Gamma scalars, theta_hat0 = [m_hat(0)]; on rr_arm_wall: 2x2, 2x2, 9x9, 9."""

    type: Literal["force"]
    k_e: Number | None = Field(None, gt=0, description="environment stiffness the controller uses [N/m] "
                              "(known, Table I); leave out on mass_spring for m and k_e both unknown")
    wall_x: Number | None = Field(None, description="wall position the controller uses [m] (plant rr_arm_wall)")
    K_D: Gain = Field(100.0, description="damping on s [N s/m]")
    lam: Gain = Field(10.0, description="lambda [1/s]")
    Gamma: Gain = Field(300.0, description="adaptation gain (1x1 for m_hat, 9x9 on the arm)")

    def build(self, plant_kind):
        n, p = (1, 1) if plant_kind == "mass_spring" else (2, 9)
        return ForceControl(self.k_e, gain_matrix(self.K_D, n, "K_D"), gain_matrix(self.lam, n, "lam"),
                            gain_matrix(self.Gamma, p, "Gamma"), _theta0(self.theta_hat0, p),
                            None if plant_kind == "mass_spring" else self.wall_x, _params(self.model),
                            self.singularity.build(), self.elbow)


# controller type -> (reference types, plant types) of operational-space and force control
TASK_CONTROLLERS = {"opspace": (("circle",), ("rr_arm", "rr_arm_wall")),
                    "force": (("force_profile",), ("mass_spring", "rr_arm_wall"))}
TASK_REFERENCES, TASK_PLANTS = ("circle", "force_profile"), ("mass_spring", "rr_arm_wall")


ControllerSpec = Annotated[Union[PDSpec, ComputedTorqueSpec, AdaptiveSpec, MRACSpec, PIDSpec, HybridSpec,
                                 OpSpaceSpec, ForceSpec],
                           Field(discriminator="type")]
PlantSpec = Annotated[Union[ArmPlantSpec, LinearPlantSpec, MassSpringPlantSpec, ArmWallPlantSpec],
                      Field(discriminator="type")]
ReferenceSpec = Annotated[Union[SinusoidSpec, SetpointSpec, PulsesSpec, CircleSpec, ForceProfileSpec],
                          Field(discriminator="type")]
MODEL_REFERENCE_TYPES = ("mrac", "pid", "hybrid")


# -- simulation, events, expectations -------------------------------------------------------
class SimulationSpec(Spec):
    t_final: Number = Field(gt=0, description="horizon [s]")
    dt: Number = Field(1e-3, gt=0, description="RK4 step [s]")
    output_dt: Number = Field(1e-2, gt=0, description="stored sample spacing [s] (100 Hz)")
    tau_max: Union[Number, Pair, None] = Field(None, description="torque saturation per joint, none by default")

    @field_validator("tau_max")
    @classmethod
    def _positive_limit(cls, v):
        if v is not None and min(np.atleast_1d(v)) <= 0:
            raise ValueError(f"must be positive, got {v}")
        return v
    state_bound: Number = Field(1e6, gt=0, description="|state| beyond this is divergence")

    @model_validator(mode="after")
    def _consistent(self):
        if not all(math.isfinite(r) for r in (self.t_final / self.dt, self.output_dt / self.dt,
                                              self.t_final / self.output_dt)):
            # e.g. t_final 1e308, dt 1e-300: the step counts below would overflow (rrarm.sim.limits
            # refuses far smaller counts, but after this validator).
            raise ValueError(f"t_final / dt = {self.t_final:g} / {self.dt:g} is not a finite number of RK4 steps")
        if self.output_dt < self.dt:
            raise ValueError(f"output_dt ({self.output_dt}) must be >= dt ({self.dt})")
        k = round(self.output_dt / self.dt)
        if not math.isclose(k * self.dt, self.output_dt, rel_tol=1e-9):
            raise ValueError(f"output_dt ({self.output_dt}) must be a multiple of dt ({self.dt})")
        if self.t_final < self.output_dt:
            raise ValueError(f"t_final ({self.t_final}) is shorter than output_dt ({self.output_dt})")
        n = round(self.t_final / self.output_dt)
        if not math.isclose(n * self.output_dt, self.t_final, rel_tol=1e-9):
            raise ValueError(f"t_final ({self.t_final}) must be a multiple of output_dt ({self.output_dt})")
        return self


class PayloadSpec(Spec):
    type: Literal["payload"]
    time: Number = Field(ge=0)
    mass: Number = Field(gt=0, description="point mass grasped at the tip [kg]")


class ExpectBounds(Spec):
    max_abs_e_after: Pair | None = Field(None, description="(time, bound): max |e| after time")
    base_rel_error_below: Number | None = Field(None, gt=0, description="final base-parameter relative error")
    max_abs_tau_below: Number | None = Field(None, gt=0)
    max_abs_task_e_after: Pair | None = Field(
        None, description="(time, bound): max |x - x_d| [m] of either task axis after time (opspace, force on the arm)")
    max_abs_force_e_after: Pair | None = Field(
        None, description="(time, bound): max |f_e - f_d| [N] after time (force)")


class ExpectSpec(ExpectBounds):
    """Bounds that make a scenario a regression test, checked on `horizon` seconds of the run;
    `controllers` gives other bounds for named controllers of a `compare` scenario."""

    horizon: Number | None = Field(None, gt=0, description="horizon of the regression run; default t_final")
    controllers: dict[str, ExpectBounds] = Field(default_factory=dict)

    def bounds_for(self, label: str) -> ExpectBounds:
        return self.controllers.get(label, self)


class Scenario(Spec):
    name: str = Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$", description="names the output folder runs/<name>/")
    description: str = ""
    plant: PlantSpec = Field(default_factory=ArmPlantSpec)
    reference: ReferenceSpec
    controller: ControllerSpec | None = None
    compare: dict[str, ControllerSpec] | None = Field(None, description="several controllers, same plant")
    simulation: SimulationSpec
    events: list[PayloadSpec] = Field(default_factory=list)
    expect: ExpectSpec = Field(default_factory=ExpectSpec)
    # Set by parse_scenario: the file (for messages) and the memory budget it was checked against,
    # which with_horizon and the runner (simulate's own check) keep using.
    _source: str = PrivateAttr("<scenario>")
    _max_memory_mb: float = PrivateAttr(limits.MAX_MEMORY_MB)

    @field_validator("compare")
    @classmethod
    def _labels(cls, v):
        if v is not None and not v:
            raise ValueError("must name at least one controller")
        for label in v or {}:
            if not _LABEL.match(label):
                # The labels name output files (<label>_q.png) and timeseries columns (<label>.q1).
                raise ValueError(f"controller label {label!r}: use letters, digits, '_' and '-' only")
        return v

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo):
        if (self.controller is None) == (self.compare is None):
            raise ValueError("controller: give exactly one of 'controller' and 'compare'")
        # Before anything that costs time with the horizon or the reference (the workspace check
        # of _check_task samples the path): the step count and the reference's time scales.
        limits.check_scenario(self)
        for key, c in self.controllers_spec().items():
            label = "controller" if key == "controller" else f"compare.{key}"
            self._check_task(label, c)
            needs_r = c.type in MODEL_REFERENCE_TYPES
            if needs_r != (self.reference.type == "pulses"):
                raise ValueError(f"{label}: type {c.type} needs a "
                                 f"{'pulses' if needs_r else 'sinusoid or setpoint'} reference, got {self.reference.type}")
            if self.plant.type == "linear" and c.type not in MODEL_REFERENCE_TYPES:
                raise ValueError(f"{label}: type {c.type} runs on the rr_arm plant only")
            if self.plant.type == "linear" and "adaptive" in c.model_fields_set:
                raise ValueError(f"{label}.adaptive: is the law for plant rr_arm; use 'linear'")
            if self.plant.type == "rr_arm" and "linear" in c.model_fields_set:
                raise ValueError(f"{label}.linear: is the law for plant linear; use 'adaptive'")
            try:
                c.build(self.plant.type)
            except ValueError as exc:
                raise ValueError(f"{label}: {exc}") from None
        limits.check_scenario_memory(self, (info.context or {}).get("max_memory_mb", limits.MAX_MEMORY_MB))
        for key in self.expect.controllers:
            if key not in (self.compare or {}):
                raise ValueError(f"expect.controllers.{key}: no such controller in 'compare'")
        if self.expect.horizon is not None and self.expect.horizon > self.simulation.t_final:
            raise ValueError(f"expect.horizon: {self.expect.horizon} is longer than t_final {self.simulation.t_final}")
        for ev in self.events:
            if self.plant.type not in ("rr_arm", "rr_arm_wall"):
                raise ValueError("events: payload events need the rr_arm (or rr_arm_wall) plant")
            if ev.time >= self.simulation.t_final:
                raise ValueError(f"events: event at {ev.time} s is not before t_final {self.simulation.t_final}")
            k = round(ev.time / self.simulation.output_dt)
            if not math.isclose(k * self.simulation.output_dt, ev.time, abs_tol=1e-9):
                raise ValueError(f"events: event time {ev.time} must be a multiple of output_dt {self.simulation.output_dt}")
        return self

    def _check_task(self, label: str, c) -> None:
        """Operational-space and force control: reference and plant types, and the desired
        end-effector path against the workspace and its singular configurations, sampled densely
        over [0, t_final] (rrarm.model.workspace.check_path)."""
        ref, plant = self.reference.type, self.plant.type
        if c.type not in TASK_CONTROLLERS:
            if ref in TASK_REFERENCES:
                raise ValueError(f"{label}: type {c.type} tracks joint-space references; a {ref} reference needs "
                                 f"controller type {'opspace' if ref == 'circle' else 'force'}")
            if plant in TASK_PLANTS:
                raise ValueError(f"{label}: type {c.type} does not run on plant {plant}; use "
                                 f"{' or '.join(k for k, v in TASK_CONTROLLERS.items() if plant in v[1])}")
            return
        refs, plants = TASK_CONTROLLERS[c.type]
        if ref not in refs:
            raise ValueError(f"{label}: type {c.type} needs a {' or '.join(refs)} reference, got {ref}")
        if plant not in plants:
            raise ValueError(f"{label}: type {c.type} runs on plant {' or '.join(plants)}, got {plant}")
        if c.type == "force":
            on_wall = plant == "rr_arm_wall"
            if on_wall and c.wall_x is None:
                raise ValueError(f"{label}.wall_x: required on plant rr_arm_wall (the controller's wall position)")
            if not on_wall and c.wall_x is not None:
                raise ValueError(f"{label}.wall_x: is for plant rr_arm_wall only")
            if on_wall != (self.reference.y_d is not None):
                raise ValueError("reference.y_d: " + ("required on plant rr_arm_wall (the tip height along the wall)"
                                                      if on_wall else f"is for plant rr_arm_wall only, not {plant}"))
        if plant == "mass_spring":
            return
        try:
            controller = c.build(plant)
        except ValueError as exc:
            raise ValueError(f"{label}: {exc}") from None
        s2 = math.sin(self.plant.q0[1])
        if s2 * controller.elbow < 0:
            raise ValueError(f"{label}.elbow: {controller.elbow}, but plant.q0 has sin q2 = {s2:.3g} "
                             "(the other elbow branch)")
        params, reference, sim = _params(self.plant.params), self.reference.build(), self.simulation
        spacing = min(sim.output_dt, sim.t_final / 20000)
        if ref == "circle":
            spacing = min(spacing, abs(reference.period) / 2000)
        t, x = sample_path(lambda ts: controller.task_reference(reference.signals(ts))[0], sim.t_final, spacing)
        problem = check_path(t, x, params.L1, params.L2, c.singularity.min_distance)
        if problem:
            raise ValueError(f"reference: {problem}")

    def controllers_spec(self) -> dict:
        return {"controller": self.controller} if self.controller is not None else dict(self.compare)

    def build_controllers(self) -> dict:
        return {k: c.build(self.plant.type) for k, c in self.controllers_spec().items()}

    def events_for(self, plant) -> tuple:
        """Payload events as parameter changes of the plant (cumulative: two grasps add up)."""
        from rrarm.sim.simulate import ParameterEvent
        out, params = [], plant.params
        for ev in sorted(self.events, key=lambda e: e.time):
            params = params.with_payload(ev.mass)
            out.append(ParameterEvent(ev.time, tuple(params.vector()), f"payload {ev.mass:g} kg"))
        return tuple(out)

    @property
    def max_memory_mb(self) -> float:
        """The memory budget the scenario was loaded with (rrarm.sim.limits.MAX_MEMORY_MB by default)."""
        return self._max_memory_mb

    def with_horizon(self, t_final: float) -> "Scenario":
        """The same scenario on another horizon (events after it are dropped); a longer one must
        still be within the limits (ScenarioError)."""
        sim = self.simulation.model_copy(update={"t_final": t_final})
        out = self.model_copy(update={"simulation": sim, "events": [e for e in self.events if e.time < t_final]})
        if t_final > self.simulation.t_final:
            try:
                limits.check_scenario(out)
                limits.check_scenario_memory(out, self._max_memory_mb)
            except limits.LimitExceeded as exc:
                raise ScenarioError(f"{self._source}: {exc}") from None
        return out


_TAGS = {"rr_arm", "linear", "sinusoid", "setpoint", "pulses", "pd", "computed_torque", "adaptive",
         "mrac", "pid", "hybrid", "payload", "mass_spring", "rr_arm_wall", "circle", "force_profile", "opspace",
         "force", "step", "ramp", "sine"}


def parse_scenario(data, source: str = "<scenario>", max_memory_mb: float | None = None) -> Scenario:
    """A scenario from plain data (a mapping as YAML gives it); ScenarioError naming `source`."""
    try:
        budget = limits.MAX_MEMORY_MB if max_memory_mb is None else limits.positive_megabytes(max_memory_mb)
    except ValueError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    try:
        scenario = Scenario.model_validate(data, context={"max_memory_mb": budget})
    except ValidationError as exc:
        where, msg = one_line(exc, _TAGS)
        raise ScenarioError(f"{source}: {where}: {msg}" if where else f"{source}: {msg}") from None
    scenario._source, scenario._max_memory_mb = source, budget
    return scenario


def load_scenario(path, max_memory_mb: float | None = None) -> Scenario:
    """The scenario of a YAML file, validated (ScenarioError: one line 'FILE: field: reason').

    max_memory_mb: the budget for the run's stored samples, default rrarm.sim.limits.MAX_MEMORY_MB
    (2048 MB); a scenario that would need more is refused (rrarm-sim --max-memory MB)."""
    path = Path(path)
    try:
        data = load_mapping(path)
    except YAMLRefused as exc:
        raise ScenarioError(f"{path}: {exc}") from None
    return parse_scenario(data, str(path), max_memory_mb)
