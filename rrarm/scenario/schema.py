"""Scenario files: YAML mapped to frozen, validated pydantic models (unknown keys are errors;
defaults live in the models).  ``load_scenario(path)`` raises ScenarioError with one line naming
the file and the field; ``Scenario.build_*()`` turn a scenario into plant, controller(s), reference
and simulation settings.  Around the models: rrarm.scenario.yaml_loader reads the file (duplicate
keys, nesting, sizes, aliases), rrarm.model.spec_types has the strict number types and the error
line, rrarm.scenario.robots the `robot:` key (every spec is checked against the scenario's robot),
rrarm.sim.grid the time grid, rrarm.sim.limits what a run may cost (memory, RK4 steps, reference
time scales).  The specs: plant_specs, reference_specs, controller_specs, task_specs."""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import Field, PrivateAttr, ValidationError, ValidationInfo, field_validator, model_validator

from rrarm.model.spec_types import Number, Pair, Spec, Vector, one_line
from rrarm.model.workspace import check_path, sample_path
from rrarm.scenario.controller_specs import (AdaptiveSpec, ComputedTorqueSpec, HybridSpec, MRACSpec, PDSpec,
                                             PIDSpec)
from rrarm.scenario.plant_specs import (ArmPlantSpec, ArmWallPlantSpec, LinearPlantSpec, MassSpringPlantSpec,
                                        rr_params as _params)
from rrarm.scenario.reference_specs import CircleSpec, ForceProfileSpec, PulsesSpec, SetpointSpec, SinusoidSpec
from rrarm.scenario.robots import DEFAULT, load_robot, robot_of
from rrarm.scenario.task_specs import ForceSpec, OpSpaceSpec, TASK_CONTROLLERS, TASK_PLANTS, TASK_REFERENCES, refuse_on
from rrarm.scenario.yaml_loader import YAMLRefused, load_mapping
from rrarm.sim import grid, limits


_LABEL = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message is one line: 'FILE: field: reason'."""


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
    tau_max: Union[Number, Vector, None] = Field(None, description="torque saturation, a number or one per "
                                                  "joint; none by default")

    @field_validator("tau_max")
    @classmethod
    def _positive_limit(cls, v):
        if v is not None and (np.size(v) == 0 or min(np.atleast_1d(v)) <= 0):
            raise ValueError(f"must be positive, got {v}")
        return v
    state_bound: Number = Field(1e6, gt=0, description="|state| beyond this is divergence")

    @model_validator(mode="after")
    def _consistent(self):
        grid.check_grid(self.t_final, self.dt, self.output_dt)     # rrarm.sim.grid: the one check of the grid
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
    robot: str = Field(DEFAULT, description="a shipped robot (rr, rr_standard, planar3, rp), a generated folder or a "
                       "description derived by rrarm-derive (relative to the scenario file); default rr")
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
    _robot: object = PrivateAttr(None)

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
        self._robot = robot_of(info) if (info.context or {}).get("robot") is not None else load_robot(self.robot)
        if (self.controller is None) == (self.compare is None):
            raise ValueError("controller: give exactly one of 'controller' and 'compare'")
        # Before anything that costs time with the horizon or the reference (the workspace check
        # of _check_task samples the path): the step count and the reference's time scales.
        limits.check_scenario(self)
        for key, c in self.controllers_spec().items():
            label = "controller" if key == "controller" else f"compare.{key}"
            reason = refuse_on(self.robot_model, c.type) if c.type in TASK_CONTROLLERS else None
            if reason:
                raise ValueError(f"{label}.type: {reason}")
            self._check_task(label, c)
            needs_r = c.type in MODEL_REFERENCE_TYPES
            if needs_r != (self.reference.type == "pulses"):
                raise ValueError(f"{label}: type {c.type} needs a "
                                 f"{'pulses' if needs_r else 'sinusoid or setpoint'} reference, got {self.reference.type}")
            if self.plant.type == "linear" and c.type not in MODEL_REFERENCE_TYPES:
                raise ValueError(f"{label}: type {c.type} runs on the rr_arm plant only")
            if self.plant.type == "linear" and "adaptive" in c.model_fields_set:
                raise ValueError(f"{label}.adaptive: is the law for plant rr_arm; use 'linear'")
            if self.plant.kind == "arm" and "linear" in c.model_fields_set:
                raise ValueError(f"{label}.linear: is the law for plant linear; use 'adaptive'")
            try:
                c.build(self.plant.kind, self.robot_model)
            except ValueError as exc:
                raise ValueError(f"{label}: {exc}") from None
        limits.check_scenario_memory(self, (info.context or {}).get("max_memory_mb", limits.MAX_MEMORY_MB))
        for key in self.expect.controllers:
            if key not in (self.compare or {}):
                raise ValueError(f"expect.controllers.{key}: no such controller in 'compare'")
        if self.expect.horizon is not None and self.expect.horizon > self.simulation.t_final:
            raise ValueError(f"expect.horizon: {self.expect.horizon} is longer than t_final {self.simulation.t_final}")
        for ev in self.events:
            if self.plant.kind not in ("arm", "rr_arm_wall"):
                raise ValueError("events: payload events need an arm plant (arm, rr_arm or rr_arm_wall)")
            try:
                grid.event_sample(ev.time, self.simulation.output_dt, self.simulation.t_final)
            except grid.GridError as exc:
                raise ValueError(f"events: {exc}") from None
        n = self.build_plant().n
        tau_max = self.simulation.tau_max
        if tau_max is not None and np.size(tau_max) not in (1, n):
            raise ValueError(f"simulation.tau_max: must be a number or {n} numbers (one per joint of the plant), "
                             f"got {np.size(tau_max)}")
        return self

    def _check_task(self, label: str, c) -> None:
        """Operational-space and force control: reference and plant types, and the desired
        end-effector path against the workspace and its singular configurations, sampled densely
        over [0, t_final] (rrarm.model.workspace.check_path)."""
        ref, plant = self.reference.type, self.plant.kind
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
            controller = c.build(plant, self.robot_model)
        except ValueError as exc:
            raise ValueError(f"{label}: {exc}") from None
        s2 = math.sin(self.build_plant().q0[1])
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

    @property
    def robot_model(self):
        """The scenario's robot (a rrarm.Robot with its nominal parameters)."""
        if self._robot is None:
            self._robot = load_robot(self.robot)
        return self._robot

    def build_plant(self):
        return self.plant.build(self.robot_model)

    def build_reference(self):
        return self.reference.build()

    def build_controllers(self) -> dict:
        return {k: c.build(self.plant.kind, self.robot_model) for k, c in self.controllers_spec().items()}

    def events_for(self, plant) -> tuple:
        """Payload events as parameter changes of the plant (cumulative: two grasps add up)."""
        from rrarm.sim.simulate import ParameterEvent
        out, p = [], plant.parameter_vector()
        for ev in sorted(self.events, key=lambda e: e.time):
            p = plant.payload_vector(p, ev.mass)      # Robot.payload_parameters: a point mass at the tip
            out.append(ParameterEvent(ev.time, tuple(p), f"payload {ev.mass:g} kg"))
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


_TAGS = {"rr_arm", "arm", "linear", "sinusoid", "setpoint", "pulses", "pd", "computed_torque", "adaptive",
         "mrac", "pid", "hybrid", "payload", "mass_spring", "rr_arm_wall", "circle", "force_profile", "opspace",
         "force", "step", "ramp", "sine"}


def parse_scenario(data, source: str = "<scenario>", max_memory_mb: float | None = None) -> Scenario:
    """A scenario from plain data (a mapping as YAML gives it); ScenarioError naming `source`."""
    try:
        budget = limits.MAX_MEMORY_MB if max_memory_mb is None else limits.positive_megabytes(max_memory_mb)
    except ValueError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    robot = None
    if isinstance(data, dict) and "robot" in data:
        try:
            robot = load_robot(data["robot"], source)
        except ValueError as exc:
            raise ScenarioError(f"{source}: robot: {exc}") from None
    try:
        scenario = Scenario.model_validate(data, context={"max_memory_mb": budget, "robot": robot})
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
