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

import copy
import re
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import (Field, PrivateAttr, ValidationError, ValidationInfo, create_model, field_validator,
                      model_validator)

from rrarm.control.registry import controllers, refuse_on
from rrarm.model.spec_types import Number, Pair, Spec, Vector, one_line
from rrarm.scenario.error_tags import tags
from rrarm.scenario.robots import DEFAULT, load_robot, robot_of
from rrfiles.yaml12 import YAMLRefused, load_mapping
from rrarm.sim import grid, limits
from rrarm.sim.registry import plants, references
from rrarm.sim.sampling import ControlSpec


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
    control: ControlSpec | None = Field(None, description="a sampled-data run: the controller at a fixed rate on "
                                        "delayed, noisy, quantised sensors, its torque held (docs/sampled.md)")

    @model_validator(mode="after")
    def _consistent(self):
        grid.check_grid(self.t_final, self.dt, self.output_dt)     # rrarm.sim.grid: the one check of the grid
        if self.control is not None:
            if self.tau_max is not None:
                raise ValueError("tau_max: a sampled-data run limits the held torque by control.saturation; give it there")
            try:
                grid.check_control(self.dt, self.output_dt, self.control.rate)
            except grid.GridError as exc:
                raise ValueError(f"{'control.rate' if exc.field == 'rate' else exc.field}: {exc}") from None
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
    """A validated scenario: the robot, its plant, the reference, the controller (or several in
    `compare`), the simulation grid, payload events and regression bounds.

    Made by ``rrarm.load_scenario(path)`` (or ``parse_scenario(data, source)``); frozen: a changed
    copy is ``scenario.with_overrides({"controller.K_D": 50, "plant.params.m2": 3.0})`` -- the
    dotted paths of a sweep file (rrarm.scenario.paths), validated as the file is (ScenarioError
    naming the path).  ``rrarm.simulate(scenario)`` runs it; ``build_plant()``,
    ``build_controllers()``, ``build_reference()`` give its parts; ``robot_model`` its Robot.

    The robot (``robot:``, a robot reference: docs/design.md §4) is resolved from the file's
    folder; every parameter set the run uses -- the plant's truth, each controller's belief
    (``model:``), the plant after each payload event -- is checked for physical consistency
    (rrarm.model.physical) when the scenario is loaded."""

    name: str = Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$", description="names the output folder runs/<name>/")
    description: str = ""
    robot: str = Field(DEFAULT, description="a shipped robot by name (rr, planar3, puma560, ...), or a path -- "
                       "anything with a '/', a leading '.' or a suffix -- to a generated folder or to a description "
                       "derived by rrarm-derive, relative to the scenario file; default rr")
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
    _data: object = PrivateAttr(None)          # the plain data it was parsed from (with_overrides)
    _folder: object = PrivateAttr(None)        # the folder relative robot paths were taken from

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
            reason = refuse_on(self.robot_model, c.type) if entry.space == "task" else None
            if reason:
                raise ValueError(f"{label}.type: {reason}")
            self._check_kinds(label, c, entry)
            try:
                c.build(self.plant_entry, self.robot_model)
            except ValueError as exc:
                raise ValueError(f"{label}: {exc}") from None
        limits.check_scenario_memory(self, (info.context or {}).get("max_memory_mb", limits.MAX_MEMORY_MB))
        for key in self.expect.controllers:
            if key not in (self.compare or {}):
                raise ValueError(f"expect.controllers.{key}: no such controller in 'compare'")
        if self.expect.horizon is not None and self.expect.horizon > self.simulation.t_final:
            raise ValueError(f"expect.horizon: {self.expect.horizon} is longer than t_final {self.simulation.t_final}")
        for ev in self.events:
            if not self.plant_entry.payload:
                kinds = [t for e in plants().values() if e.payload for t in e.types]
                raise ValueError(f"events: payload events need an arm plant ({_or(kinds)})")
            try:
                grid.event_sample(ev.time, self.simulation.output_dt, self.simulation.t_final)
            except grid.GridError as exc:
                raise ValueError(f"events: {exc}") from None
        self._check_event_parameters()
        plant = self.build_plant()
        n = plant.n
        getattr(self.plant, "check_simulation", lambda *_: None)(self.simulation, self.robot_model)   # MuJoCo: dt
        if self.simulation.control is not None:
            try:
                self.simulation.control.build(plant)
            except ValueError as exc:
                raise ValueError(f"simulation.control.{exc}") from None
        tau_max = self.simulation.tau_max
        if tau_max is not None and np.size(tau_max) not in (1, n):
            raise ValueError(f"simulation.tau_max: must be a number or {n} numbers (one per joint of the plant), "
                             f"got {np.size(tau_max)}")
        return self

    def _check_kinds(self, label: str, c, entry) -> None:
        """The controller's entry against the plant's and the reference's, by the properties they
        declare (rrarm.control.registry, rrarm.sim.registry): the reference's space and signals, the
        plant's space and whether it is the robot; then the entry's own checks (force: wall_x and
        y_d; opspace and force: the desired path against the workspace)."""
        ref, plant = references()[self.reference.type], self.plant_entry
        joint = entry.space == "joint"         # a joint-space law is told which controllers the others need
        if joint and ref.space != entry.space:
            users = [k for k, e in controllers().items() if e.tracks(ref)]
            raise ValueError(f"{label}: type {c.type} tracks {entry.space}-space references; a {ref.name} reference "
                             f"needs controller type {_or(users) or f'of the {ref.space} space'}")
        if not entry.tracks(ref):
            known = [k for k, e in references().items() if entry.tracks(e)]
            raise ValueError(f"{label}: type {c.type} needs a {_or(known)} reference, got {ref.name}")
        if not entry.runs_on(plant):
            if joint and plant.space not in entry.plant_spaces:
                users = [k for k, e in controllers().items() if e.runs_on(plant)]
                if users:
                    raise ValueError(f"{label}: type {c.type} does not run on plant {plant.name}; use {_or(users)}")
            known = [e.types[0] for e in plants().values() if entry.runs_on(e)]
            raise ValueError(f"{label}: type {c.type} runs on plant {_or(known)}, got {plant.name}")
        if entry.check is not None:
            entry.check(c, self, label)

    def _check_event_parameters(self) -> None:
        """The plant's parameters after each payload event are physical (rrarm.model.physical):
        a grasp cannot make them otherwise, but every parameter set a run uses is checked."""
        if not self.events:
            return
        from rrarm.model.physical import check_vector
        plant = self.build_plant()
        robot = getattr(plant, "robot", None)
        if robot is None:
            return
        order = sorted(range(len(self.events)), key=lambda k: self.events[k].time)
        for k, ev in zip(order, self.events_for(plant)):
            check_vector(robot.manifest, ev.p, f"events[{k}]: the plant after the payload")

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
        return {k: c.build(self.plant_entry, self.robot_model) for k, c in self.controllers_spec().items()}

    @property
    def plant_entry(self):
        """The plant's registry entry (rrarm.sim.registry.PlantEntry: its space, whether it is the robot)."""
        return plants()[self.plant.kind]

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

    def with_overrides(self, overrides: dict) -> "Scenario":
        """A copy with fields changed by dotted path -- ``{"controller.K_D": 50, "events[0].mass": 2.0,
        "plant.params.m2": 3.0}``, the paths of a sweep file's overrides (rrarm.scenario.paths) --
        validated exactly as the file is: a path that does not exist, or a value the schema or
        the robot refuses, is a ScenarioError 'FILE: path: reason'.  Relative robot paths stay
        relative to the scenario file's folder; the memory budget stays the one it was loaded with."""
        from rrarm.scenario.paths import OverrideError, apply_overrides
        if not isinstance(overrides, dict):
            raise ScenarioError(f"{self._source}: overrides: give a mapping of dotted paths to values, "
                                f"got {type(overrides).__name__}")
        data = self._data if self._data is not None else self.model_dump(mode="json", exclude_unset=True)
        try:
            changed = apply_overrides(data, overrides)
        except OverrideError as exc:
            raise ScenarioError(f"{self._source}: {exc.path}: {exc.reason}") from None
        return parse_scenario(changed, self._source, self._max_memory_mb, folder=self._folder)

    def with_horizon(self, t_final: float) -> "Scenario":
        """The same scenario on another horizon (events after it are dropped, an expect.horizon
        beyond it too); a longer one must still be within the limits (ScenarioError)."""
        from rrarm.scenario.paths import horizon_data
        kept = [e.time < t_final for e in self.events]
        update = {"simulation": self.simulation.model_copy(update={"t_final": t_final}),
                  "events": [e for e, k in zip(self.events, kept) if k]}
        if self.expect.horizon is not None and self.expect.horizon > t_final:
            update["expect"] = self.expect.model_copy(update={"horizon": None})
        out = self.model_copy(update=update)
        out._data = None if self._data is None else horizon_data(self._data, t_final, kept)
        if t_final > self.simulation.t_final:
            try:
                limits.check_scenario(out)
                limits.check_scenario_memory(out, self._max_memory_mb)
            except limits.LimitExceeded as exc:
                raise ScenarioError(f"{self._source}: {exc}") from None
        return out


_BUILT_AT = _versions()          # the registries' state the Scenario class was built with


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


def parse_scenario(data, source: str = "<scenario>", max_memory_mb: float | None = None,
                   folder=None) -> Scenario:
    """A scenario from plain data (a mapping as YAML gives it); ScenarioError naming `source`.
    folder: where a relative `robot:` path is taken from and a bare robot name is checked against
    (rrarm.model.locate); default the folder of the file `source` names, or the current folder."""
    try:
        budget = limits.MAX_MEMORY_MB if max_memory_mb is None else limits.positive_megabytes(max_memory_mb)
    except ValueError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    if isinstance(data, dict) and "base" in data and "plant" not in data:
        raise ScenarioError(f"{source}: base: this is a sweep file (a base scenario and what varies); "
                            "run it with rrarm-sweep")
    # Absolute: with_overrides reuses it, whatever the current folder is by then.
    folder = Path(folder if folder is not None else Path(source).parent if Path(source).is_file() else ".").absolute()
    robot = None
    if isinstance(data, dict):
        # The default robot (no `robot:` key) is rrarm's own reference: not checked against the folder.
        given = "robot" in data
        try:
            robot = load_robot(data["robot"] if given else DEFAULT, folder if given else None)
        except ValueError as exc:
            raise ScenarioError(f"{source}: robot: {exc}") from None
    try:
        context = {"max_memory_mb": budget, "robot": robot, "folder": folder}    # folder: relative model files
        scenario = scenario_class().model_validate(data, context=context)
    except ValidationError as exc:
        where, msg = one_line(exc, tags())
        raise ScenarioError(f"{source}: {where}: {msg}" if where else f"{source}: {msg}") from None
    scenario._source, scenario._max_memory_mb = source, budget
    scenario._data, scenario._folder = copy.deepcopy(data), folder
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
