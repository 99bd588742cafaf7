"""Scenario files: YAML mapped to frozen, validated pydantic models (unknown keys are errors;
defaults live in the models).  ``load_scenario(path)`` raises ScenarioError with one line naming
the file and the field; ``Scenario.build_*()`` turn a scenario into plant, controller(s), reference
and simulation settings.  Around the models: rrfiles.yaml12 reads the file (duplicate
keys, nesting, sizes, aliases), rrarm.model.spec_types has the strict number types and the error
line, rrarm.scenario.robots the `robot:` key (every spec is checked against the scenario's robot),
rrarm.sim.grid the time grid, rrarm.sim.limits what a run may cost (memory, RK4 steps, reference
time scales).  The specs are defined beside what they build and registered there: controllers in
rrarm.control (rrarm.control.registry), plants and references in rrarm.sim (rrarm.sim.registry);
this module's unions, compatibility checks and error-location tags are built from the registries,
so a controller registered later (one module) is a scenario `type:` like the built-in ones."""
from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import (Field, PrivateAttr, ValidationError, ValidationInfo, create_model, field_validator,
                      model_validator)

from rrarm.control.registry import controllers, refuse_on
from rrarm.model.spec_types import Number, Pair, Spec, Vector, one_line
from rrarm.scenario.robots import DEFAULT, load_robot, robot_of
from rrfiles.yaml12 import YAMLRefused, load_mapping
from rrarm.sim import grid, limits
from rrarm.sim.registry import plants, references


_LABEL = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message is one line: 'FILE: field: reason'."""


def _union(entries: dict):
    """The discriminated union (on `type`) of the registered entries' specs, in registration order."""
    specs = tuple(e.spec for e in entries.values())
    return Annotated[Union[specs] if len(specs) > 1 else specs[0], Field(discriminator="type")]


def _versions() -> tuple:
    """What the unions are built from: the registered specs, in order."""
    return tuple(tuple((k, id(e.spec)) for k, e in entries().items()) for entries in (controllers, plants, references))


ControllerSpec = _union(controllers())
PlantSpec = _union(plants())
ReferenceSpec = _union(references())
ArmPlantSpec = plants()["arm"].spec           # the default plant


def _or(words) -> str:
    words = list(words)
    return ", ".join(words[:-1]) + " or " + words[-1] if len(words) > 1 else "".join(words)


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
            entry = controllers()[c.type]
            reason = refuse_on(self.robot_model, c.type) if entry.task else None
            if reason:
                raise ValueError(f"{label}.type: {reason}")
            self._check_kinds(label, c, entry)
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
            if not plants()[self.plant.kind].payload:
                kinds = [t for e in plants().values() if e.payload for t in e.types]
                raise ValueError(f"events: payload events need an arm plant ({_or(kinds)})")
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

    def _check_kinds(self, label: str, c, entry) -> None:
        """The controller's entry against the plant's and the reference's (rrarm.control.registry,
        rrarm.sim.registry): task-space references and plants need a task-space controller, the
        controller names the reference and plant kinds it runs with; then the entry's own checks
        (force: wall_x and y_d; opspace and force: the desired path against the workspace)."""
        ref, plant = self.reference.type, self.plant.kind
        if not entry.task:
            if references()[ref].task:
                users = [k for k, e in controllers().items() if ref in e.references]
                raise ValueError(f"{label}: type {c.type} tracks joint-space references; a {ref} reference needs "
                                 f"controller type {' or '.join(users)}")
            if plants()[plant].task:
                users = [k for k, e in controllers().items() if e.task and plant in e.plants]
                raise ValueError(f"{label}: type {c.type} does not run on plant {plant}; use {' or '.join(users)}")
        if ref not in entry.references:
            raise ValueError(f"{label}: type {c.type} needs a {' or '.join(entry.references)} reference, got {ref}")
        if plant not in entry.plants:
            if not entry.task and tuple(entry.plants) == ("arm",):
                raise ValueError(f"{label}: type {c.type} runs on the rr_arm plant only")
            raise ValueError(f"{label}: type {c.type} runs on plant {' or '.join(entry.plants)}, got {plant}")
        if entry.check is not None:
            entry.check(c, self, label)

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


_BUILT_AT = _versions()          # the registries' state the Scenario class was built with


def tags() -> set:
    """The `type:` tags pydantic puts into an error's location (dropped from the field path):
    every registered controller, plant and reference, the nested ones, and the payload event."""
    out = {"payload"}
    out.update(controllers())
    for e in plants().values():
        out.update(e.types)
    for e in references().values():
        out.add(e.name)
        out.update(e.tags)
    return out


_built = {}


def scenario_class() -> type:
    """Scenario, or (after a controller, plant or reference was registered since this module was
    imported) a subclass of it whose unions include the new entries."""
    key = _versions()
    if key == _BUILT_AT:
        return Scenario
    if key not in _built:
        fields = {}
        for name, union in (("plant", _union(plants())), ("reference", _union(references()))):
            fields[name] = (union, Scenario.model_fields[name])
        c = _union(controllers())
        fields["controller"] = (Optional[c], Scenario.model_fields["controller"])
        fields["compare"] = (Optional[dict[str, c]], Scenario.model_fields["compare"])
        _built.clear()
        _built[key] = create_model("Scenario", __base__=Scenario, __module__=__name__, **fields)
    return _built[key]


def parse_scenario(data, source: str = "<scenario>", max_memory_mb: float | None = None) -> Scenario:
    """A scenario from plain data (a mapping as YAML gives it); ScenarioError naming `source`."""
    try:
        budget = limits.MAX_MEMORY_MB if max_memory_mb is None else limits.positive_megabytes(max_memory_mb)
    except ValueError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    if isinstance(data, dict) and "base" in data and "plant" not in data:
        raise ScenarioError(f"{source}: base: this is a sweep file (a base scenario and what varies); "
                            "run it with rrarm-sweep")
    robot = None
    if isinstance(data, dict) and "robot" in data:
        try:
            robot = load_robot(data["robot"], source)
        except ValueError as exc:
            raise ScenarioError(f"{source}: robot: {exc}") from None
    try:
        scenario = scenario_class().model_validate(data, context={"max_memory_mb": budget, "robot": robot})
    except ValidationError as exc:
        where, msg = one_line(exc, tags())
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
