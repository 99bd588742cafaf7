"""The sweep file (YAML, read by rrfiles.yaml12): pydantic models, unknown keys are
errors, numbers are strict (rrarm.model.spec_types).  ``load_sweep(path)`` -> (SweepSpec, the base
scenario's data); SweepError is one line 'FILE: field: reason', like ScenarioError.

    name: sweep_gains                   # names the output folder runs/<name>/
    base: adaptive.yaml                 # the base scenario, relative to this file
    overrides: {simulation.t_final: 20.0}   # fixed changes to the base, by dotted path
    grid:                               # every combination (or monte_carlo:, not both)
      controller.K_D: [50.0, 100.0, 200.0]
      controller.lam: {linspace: [2.0, 10.0, 5]}
      controller.Gamma: {scale: [0.1, 1.0, 10.0]}   # factors of the base value
    metrics: [max_abs_e_settled, "joints[0].iae"]
    binned: {input: controller.lam, edges: [2.0, 6.0, 10.0]}   # per-bin medians and pairwise counts

    monte_carlo: {seed: 1, draws: 200, vary: {events[0].mass: {uniform: [0.1, 5.0]},
                                              plant.params.m2: {within_pct: 10}}}
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Optional, Union

import numpy as np
from pydantic import Discriminator, Field, StrictInt, Tag, ValidationError, field_validator, model_validator

from rrarm.model.spec_types import Number, Spec, Vector, location, message, most_relevant
from rrfiles.yaml12 import YAMLRefused, load_mapping
from rrarm.scenario import paths
from rrarm.sweep.metric_names import check_metric

DEFAULT_MAX_RUNS = 10_000      # more runs than this need --yes (or the file's max_runs)
# Every run is planned in memory before any starts (its scenario data, ~4 KB): no sweep file
# plans more than this, --yes or not (split a larger study into several sweep files).
MAX_PLANNED_RUNS = 250_000
MAX_DRAW_SIZE = 1_000          # entries of one drawn vector (size:); it must also match a vector the base gives


class SweepError(ValueError):
    """A sweep file that cannot be used; the message is one line: 'FILE: field: reason'."""


def _path_keys(v: dict) -> dict:
    for key in v:
        paths.parse(key)           # ValueError: not a dotted path
    return v


class Draw(Spec):
    """One Monte-Carlo distribution; exactly one of uniform, normal, within_pct, choice."""

    uniform: Optional[tuple[Number, Number]] = Field(None, description="[low, high]: uniform on the interval")
    normal: Optional[tuple[Number, Number]] = Field(None, description="[mean, std]: normal (unbounded support)")
    within_pct: Optional[Number] = Field(None, gt=0, lt=100, description="x: the base value times 1 + U(-x, x) / 100, "
                                         "entry by entry")
    choice: Optional[list[Union[Number, Vector]]] = Field(None, description="values drawn with equal probability")
    size: Optional[StrictInt] = Field(None, ge=1, le=MAX_DRAW_SIZE, description="draw a vector of this many entries "
                                      "(uniform, normal)")

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("uniform", "normal", "within_pct", "choice") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of uniform, normal, within_pct and choice"
                             + (f" (got {', '.join(given)})" if given else ""))
        if self.uniform is not None and not self.uniform[0] <= self.uniform[1]:
            raise ValueError(f"uniform: empty range [{self.uniform[0]}, {self.uniform[1]}] (low > high)")
        if self.normal is not None and self.normal[1] < 0:
            raise ValueError(f"normal: the standard deviation must be >= 0, got {self.normal[1]}")
        if self.choice is not None and not self.choice:
            raise ValueError("choice: empty range (no values)")
        if self.size is not None and (self.within_pct is not None or self.choice is not None):
            raise ValueError("size: only for uniform and normal draws")
        return self

    def support(self, base) -> tuple[float, float]:
        """(smallest, largest) value the draw can take; base: the base scenario's value."""
        if self.uniform is not None:
            return self.uniform
        if self.normal is not None:
            return (-math.inf, math.inf) if self.normal[1] > 0 else (self.normal[0],) * 2
        if self.choice is not None:
            flat = np.concatenate([np.ravel(v) for v in self.choice])
            return float(flat.min()), float(flat.max())
        b = np.ravel(np.asarray(base, float))
        ends = np.concatenate([b * (1 - self.within_pct / 100), b * (1 + self.within_pct / 100)])
        return float(ends.min()), float(ends.max())


class MonteCarlo(Spec):
    seed: StrictInt = Field(ge=0, description="seed of numpy.random.default_rng; every draw is made from it up front")
    draws: StrictInt = Field(ge=1, description="number of draws (runs per controller)")
    vary: dict[str, Draw] = Field(description="dotted path in the base scenario -> distribution")

    @field_validator("vary")
    @classmethod
    def _some(cls, v):
        if not v:
            raise ValueError("empty: name at least one field to vary")
        return _path_keys(v)


class Axis(Spec):
    """A grid axis given by a rule instead of a list; exactly one of linspace, geomspace, scale."""

    linspace: Optional[tuple[Number, Number, StrictInt]] = Field(None, description="[start, stop, num], numpy.linspace")
    geomspace: Optional[tuple[Number, Number, StrictInt]] = Field(None, description="[start, stop, num], numpy.geomspace")
    scale: Optional[list[Number]] = Field(None, description="factors of the base scenario's value (a gain matrix too)")

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("linspace", "geomspace", "scale") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of linspace, geomspace and scale, or a list of values")
        rule = self.linspace or self.geomspace
        if rule is not None and rule[2] < 1:
            raise ValueError(f"{given[0]}: empty range ({rule[2]} points)")
        if self.geomspace is not None and not self.geomspace[0] * self.geomspace[1] > 0:
            raise ValueError("geomspace: start and stop must be non-zero and of the same sign")
        if self.scale is not None and not self.scale:
            raise ValueError("scale: empty range (no factors)")
        return self

    def count(self) -> int:
        """The number of values, from the rule alone (nothing built: a linspace of 10^12 points is
        counted, not made)."""
        rule = self.linspace or self.geomspace
        return int(rule[2]) if rule is not None else len(self.scale)

    def values(self) -> list[float]:
        if self.linspace is not None:
            return [float(x) for x in np.linspace(*self.linspace)]
        if self.geomspace is not None:
            return [float(x) for x in np.geomspace(*self.geomspace)]
        return list(self.scale)


class Binned(Spec):
    """The table summarised by one input: its values cut into bins, per bin the median of each
    metric per controller and, on the same grid point or draw, how often one controller's value
    is below another's (rrarm.sweep.binned; summary.json, figures/binned.png)."""

    input: str = Field(description="an input column of the table (a varied field: events[0].mass, plant.q0[1])")
    edges: list[Number] = Field(min_length=2, description="bin edges, increasing: [e0, e1) ... [e_k-1, e_k]")

    @field_validator("edges")
    @classmethod
    def _increasing(cls, v):
        if any(b <= a for a, b in zip(v, v[1:])):
            raise ValueError(f"must increase strictly, got {v}")
        return v


# A list of values or a rule, told apart by the value's shape (not by trying both: the error
# reported is then the one of what was meant).
_AXIS_TAGS = ("axis-values", "axis-rule")
GridAxis = Annotated[Union[Annotated[list[Union[Number, Vector, list[Vector]]], Tag(_AXIS_TAGS[0])],
                           Annotated[Axis, Tag(_AXIS_TAGS[1])]],
                     Discriminator(lambda v: _AXIS_TAGS[1] if isinstance(v, dict) else _AXIS_TAGS[0])]


class SweepSpec(Spec):
    name: str = Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$", description="names the output folder runs/<name>/")
    description: str = ""
    base: str = Field(min_length=1, description="the base scenario file, relative to the sweep file")
    overrides: dict[str, Any] = Field(default_factory=dict, description="dotted path -> value, applied to the base "
                                      "before anything varies (a shorter t_final, a payload event)")
    grid: Optional[dict[str, GridAxis]] = Field(None, description="dotted path -> values; every combination is a run")
    monte_carlo: Optional[MonteCarlo] = None
    metrics: list[str] = Field(description="names in SimResult.metrics() (metrics.json): max_abs_e_settled, "
                               "joints[0].iae, base_parameters.relative_error, ...")
    controllers: Optional[list[str]] = Field(None, description="labels of the base's compare block, each run per "
                                             "controller; default all of them")
    cluster: Optional[str] = Field(None, min_length=1, description="address of a Dask scheduler; default a local "
                                   "cluster on all cores")
    max_runs: Optional[StrictInt] = Field(None, ge=1, description=f"refuse more runs (default {DEFAULT_MAX_RUNS}, "
                                          "which --yes lifts)")
    chunk_runs: Optional[StrictInt] = Field(None, ge=1, description="runs per chunk; default a few seconds of work")
    binned: Optional[Binned] = Field(None, description="summarise the table by one input cut into bins")

    @field_validator("overrides")
    @classmethod
    def _override_paths(cls, v):
        return _path_keys(v)

    @field_validator("grid")
    @classmethod
    def _grid(cls, v):
        if v is None:
            return v
        if not v:
            raise ValueError("empty: name at least one field to vary")
        _path_keys(v)
        for key, axis in v.items():
            if isinstance(axis, list) and not axis:
                raise ValueError(f"{key}: empty range (no values)")
        return v

    @field_validator("metrics")
    @classmethod
    def _metrics(cls, v):
        if not v:
            raise ValueError("empty: name at least one metric")
        for name in v:
            check_metric(name)
        if len(set(v)) != len(v):
            raise ValueError("a metric is named twice")
        return v

    @field_validator("controllers")
    @classmethod
    def _labels(cls, v):
        if v is not None and (not v or len(set(v)) != len(v)):
            raise ValueError("name each controller once, at least one")
        return v

    @model_validator(mode="after")
    def _one_kind(self):
        if (self.grid is None) == (self.monte_carlo is None):
            raise ValueError("grid: give exactly one of 'grid' and 'monte_carlo'")
        return self

    def varied(self) -> dict:
        """dotted path -> grid axis or Draw."""
        return dict(self.grid) if self.grid is not None else dict(self.monte_carlo.vary)


def parse_sweep(data, source: str) -> SweepSpec:
    """The validated sweep of plain data; SweepError 'source: field: reason' (rrarm.model.spec_types'
    choice of the error to report, and its wording)."""
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as exc:
        err = most_relevant(exc.errors())
        err = {**err, "loc": tuple(p for p in err["loc"] if p not in _AXIS_TAGS)}
        where, msg = location(err, set()), message(err)
        raise SweepError(f"{source}: {where}: {msg}" if where else f"{source}: {msg}") from None


def grid_count(spec: SweepSpec) -> int:
    """Grid points: the product of the axes' sizes, in integers (no axis is built)."""
    return math.prod(a.count() if isinstance(a, Axis) else len(a) for a in spec.grid.values())


def load_sweep(path) -> tuple[SweepSpec, Path, dict, dict]:
    """(spec, base scenario path, base scenario data, the sweep file's own data) of a sweep file;
    SweepError (one line)."""
    path = Path(path)
    try:
        data = load_mapping(path)
    except YAMLRefused as exc:
        raise SweepError(f"{path}: {exc}") from None
    spec = parse_sweep(data, str(path))
    base = path.parent / spec.base
    try:
        base_data = load_mapping(base)
    except YAMLRefused as exc:
        raise SweepError(f"{path}: base: {base}: {exc}") from None
    return spec, base, base_data, data
