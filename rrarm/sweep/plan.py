"""The plan of a sweep: every run spelled out before any starts.

A run is the base scenario (with the file's overrides) with each varied field replaced at its
dotted path, one controller of a `compare` block in place of the block.  Grid runs are the
Cartesian product of the axes in file order (the last axis varies fastest); Monte-Carlo draws are
made here, in the parent, from one numpy.random.default_rng(seed), field by field in file order,
all draws of a field at once -- so the same seed gives the same inputs wherever the runs execute.
Runs are ordered controller by controller (runs of one controller share a compiled loop
structure), point by point inside; ``point`` numbers the grid point / draw, the same for every
controller.  Chunks are consecutive runs; a chunk's id is its position and a hash of its runs.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rrarm.scenario.schema import ScenarioError, parse_scenario
from rrarm.scenario import paths
from rrarm.sweep.inputs import plan_inputs
from rrarm.sweep.metric_check import check_metrics
from rrarm.sweep.spec import DEFAULT_MAX_RUNS, MAX_PLANNED_RUNS, Axis, Draw, SweepError, grid_count, load_sweep

TARGET_CHUNK_STEPS = 2.0e6     # RK4 steps per chunk: a few seconds of compiled work on one core
MAX_CHUNK_RUNS = 50
MIN_CHUNKS = 16                # enough chunks to keep a few workers busy (the plan cannot know how many)


@dataclass(frozen=True)
class Run:
    run: int                   # position in the plan (the table's row)
    point: int                 # grid point or draw, shared by the controllers
    controller: str            # label in the base's compare block, or the controller's type
    inputs: dict               # table column -> number, one per varied field (and entry of a vector)
    scenario: dict             # the run's scenario data (plain JSON types)


@dataclass(frozen=True)
class Chunk:
    id: str
    runs: tuple                # run ids, consecutive


@dataclass(frozen=True)
class Plan:
    name: str
    sweep_path: Path
    base_path: Path
    kind: str                  # "grid" or "monte_carlo"
    metrics: tuple
    input_columns: tuple
    axes: tuple                # grid: (column, values) of each scalar axis, for the heat map
    controllers: tuple
    runs: tuple
    chunks: tuple
    cluster: str | None
    digest: str
    inputs: dict               # plan_inputs: the digests of what the runs depend on
    binned: object = None      # the file's binned: (rrarm.sweep.spec.Binned), or None

    def chunk_runs(self, chunk: Chunk) -> list:
        return [self.runs[i] for i in chunk.runs]


def _digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, allow_nan=False).encode()).hexdigest()


def _plain(value):
    """numpy values -> floats and (nested) lists of floats."""
    return np.asarray(value, float).tolist() if not isinstance(value, (int, float)) else float(value)


def _columns(path: str, value) -> dict:
    """The table columns of one varied value: a number is one column, a vector or matrix one per entry."""
    a = np.asarray(value, float)
    if a.ndim == 0:
        return {path: float(a)}
    return {path + "".join(f"[{i}]" for i in idx): float(a[idx]) for idx in np.ndindex(a.shape)}


class _Base:
    """The base scenario after the overrides: its data, the validated scenario, the defaults."""

    def __init__(self, sweep_path: Path, base_path: Path, data: dict, overrides: dict):
        self.sweep, self.path = sweep_path, base_path
        data = copy.deepcopy(data)
        data.pop("expect", None)           # a sweep checks no regression bounds
        try:
            data = paths.apply_overrides(data, overrides)
        except paths.OverrideError as exc:
            raise SweepError(f"{sweep_path}: overrides.{exc.path}: no such field in the base scenario {base_path} "
                             f"(only mapping keys are added, never list items)") from None
        try:
            self.scenario = parse_scenario(data, str(base_path), folder=base_path.parent)
        except ScenarioError as exc:
            what = " (with the sweep's overrides)" if overrides else ""
            raise SweepError(f"{sweep_path}: base{what}: {exc}") from None
        self.data = data
        self.defaults = self.scenario.model_dump(mode="json", warnings=False)
        self.robot = self.scenario.robot_model

    def value(self, where: str, parts: tuple):
        """The base's value at a dotted path (given in the file, a default of the schema, or the
        robot's parameter); SweepError naming the field when the base has no such field."""
        for source in (self.data, self.defaults):
            found, value = paths.lookup(source, parts)
            if found:
                return value
        if parts[:2] == ("plant", "params") and len(parts) == 3 and "params" in self.defaults.get("plant", {}):
            if parts[2] in self.robot.parameters:
                return self.robot.parameters[parts[2]]
            raise SweepError(f"{self.sweep}: {where}: robot {self.robot.name} has no parameter {parts[2]!r} "
                             f"(known: {' '.join(self.robot.parameter_names)})")
        _, prefix = paths.lookup(self.defaults, parts)
        _, raw_prefix = paths.lookup(self.data, parts)
        prefix = max(prefix, raw_prefix, key=len)
        at = paths.text(prefix) or "the top level"
        raise SweepError(f"{self.sweep}: {where}: no such field in the base scenario {self.path} "
                         f"({paths.text(parts[:len(prefix) + 1])} is not in {at})")

    def constraint(self, parts: tuple) -> str | None:
        """'positive' / 'nonnegative' for a physical parameter, None for anything else."""
        if parts[:2] == ("plant", "params") and len(parts) == 3:
            return self.robot.manifest["parameter_constraints"].get(parts[2])
        if len(parts) == 3 and parts[0] == "events" and parts[2] == "mass":
            return "positive"             # a payload's mass (PayloadSpec)
        if len(parts) == 2 and parts[0] == "plant" and parts[1] in ("m", "k_e", "b"):
            return "positive"             # the mass-spring plant's m, k_e; the linear plant's b
        return None


def _check_support(base: _Base, where: str, parts: tuple, lo: float, hi: float) -> None:
    rule = base.constraint(parts)
    if rule == "positive" and not lo > 0 or rule == "nonnegative" and not lo >= 0:
        need = "positive" if rule == "positive" else "non-negative"
        low = "a normal draw is unbounded below" if lo == -math.inf else f"the values reach down to {lo:g}"
        raise SweepError(f"{base.sweep}: {where}: {paths.text(parts)} must be {need}, but {low}")


def _grid_points(spec, base: _Base):
    """[(path, parts, values, columns_of(value))] of each axis; values already resolved."""
    axes = []
    for key, axis in spec.grid.items():
        where, parts = f"grid.{key}", paths.parse(key)
        value = base.value(where, parts)
        if isinstance(axis, Axis) and axis.scale is not None:
            b = _numeric(base, where, value)
            values = [(_plain(b * f), {f"{key}:scale": float(f)}) for f in axis.scale]
        else:
            raw = axis.values() if isinstance(axis, Axis) else axis
            values = [(_plain(v), _columns(key, v)) for v in raw]
        flat = np.concatenate([np.ravel(np.asarray(v, float)) for v, _ in values])
        _check_support(base, where, parts, float(flat.min()), float(flat.max()))
        axes.append((key, parts, values))
    return axes


def _numeric(base: _Base, where: str, value) -> np.ndarray:
    try:
        a = np.asarray(value, float)
    except (TypeError, ValueError):
        a = None
    if a is None or not np.all(np.isfinite(a)):
        raise SweepError(f"{base.sweep}: {where}: the base scenario's value {value!r} is not numeric; "
                         "give the values instead of a relative rule")
    return a


def _draws(spec, base: _Base, rng) -> list:
    """[(key, parts, [(value, columns)] * draws)], drawn field by field in file order."""
    mc, out = spec.monte_carlo, []
    for key, d in mc.vary.items():
        where, parts = f"monte_carlo.vary.{key}", paths.parse(key)
        value = base.value(where, parts)
        b = _numeric(base, where, value) if d.within_pct is not None else None
        _check_support(base, where, parts, *d.support(b))
        if d.size is not None and isinstance(value, list) and len(value) != d.size:
            raise SweepError(f"{base.sweep}: {where}.size: {d.size} entries, but {paths.text(parts)} has "
                             f"{len(value)} in the base scenario")
        shape = (mc.draws,) + ((d.size,) if d.size else ())
        if d.uniform is not None:
            samples = list(rng.uniform(*d.uniform, size=shape))
        elif d.normal is not None:
            samples = list(rng.normal(*d.normal, size=shape))
        elif d.choice is not None:
            samples = [d.choice[i] for i in rng.integers(len(d.choice), size=mc.draws)]
        else:
            u = rng.uniform(-d.within_pct, d.within_pct, size=(mc.draws, *b.shape))
            samples = list(b * (1 + u / 100))
        out.append((key, parts, [(_plain(v), _columns(key, v)) for v in samples]))
    return out


def _controllers(spec, base: _Base) -> tuple:
    compare = base.data.get("compare")
    if compare is None:
        if spec.controllers is not None:
            raise SweepError(f"{base.sweep}: controllers: the base scenario {base.path} has no compare block")
        return (base.scenario.controller.type,)
    labels = spec.controllers or list(compare)
    for label in labels:
        if label not in compare:
            raise SweepError(f"{base.sweep}: controllers: no controller {label!r} in the compare block of "
                             f"{base.path} (has: {', '.join(compare)})")
    return tuple(labels)


PARSE_PROBE = 20             # runs of a controller parsed in the parent before any starts


def _check_runs_parse(sweep_path: Path, base_path: Path, labels, runs) -> None:
    """SweepError when the first PARSE_PROBE runs of a controller (every run, when it has fewer)
    are all refused by the scenario parser: a sweep whose varied values never make a valid
    scenario (a drawn vector of the wrong size, a value of the wrong type) would otherwise run to
    a table of refused rows.  Stops at the first run that parses (one parse per controller)."""
    for label in labels:
        mine = [r for r in runs if r.controller == label][:PARSE_PROBE]
        first = None
        for r in mine:
            try:
                parse_scenario(r.scenario, str(base_path))
                break
            except ScenarioError as exc:
                first = first or (r.run, str(exc))
        else:
            which = "every run" if len(mine) < PARSE_PROBE else f"the first {PARSE_PROBE} runs"
            who = f" of controller {label}" if len(labels) > 1 else ""
            raise SweepError(f"{sweep_path}: {which}{who} would be refused by the scenario parser, e.g. run "
                             f"{first[0]}: {first[1]}")


def _chunk_size(spec, base: _Base, n_runs: int) -> int:
    """Runs per chunk: the file's chunk_runs, else about TARGET_CHUNK_STEPS RK4 steps of work, but
    at most n_runs / MIN_CHUNKS -- a function of the plan only, so chunk ids do not depend on the
    cluster."""
    if spec.chunk_runs is not None:
        return spec.chunk_runs
    sim = base.scenario.simulation
    by_work = round(TARGET_CHUNK_STEPS / (sim.t_final / sim.dt))
    return int(max(1, min(MAX_CHUNK_RUNS, by_work, math.ceil(n_runs / MIN_CHUNKS))))


def make_plan(sweep_path, yes: bool = False) -> Plan:
    """The plan of a sweep file; SweepError (one line naming the file and the field) for bad input.
    More runs than the file's max_runs, or than DEFAULT_MAX_RUNS without yes=True, are refused."""
    sweep_path = Path(sweep_path)
    spec, base_path, base_data, sweep_data = load_sweep(sweep_path)
    base = _Base(sweep_path, base_path, base_data, spec.overrides)
    labels = _controllers(spec, base)
    # Counted from the file alone, before any value is made (a linspace of 10^12 points is a
    # number here, never an array).
    if spec.grid is not None:
        n_points, where = grid_count(spec), "grid"
    else:
        n_points, where = spec.monte_carlo.draws, "monte_carlo.draws"
    n_runs = n_points * len(labels)
    if n_runs > MAX_PLANNED_RUNS:
        why = (f"the most one sweep file plans ({MAX_PLANNED_RUNS}, --yes or not: each run is planned in memory); "
               "split it into several sweep files")
    elif spec.max_runs is not None:
        why = "max_runs" if n_runs > spec.max_runs else None
    else:
        why = f"the default limit of {DEFAULT_MAX_RUNS} (--yes to run them)" if n_runs > DEFAULT_MAX_RUNS and not yes \
            else None
    if why is not None:
        raise SweepError(f"{sweep_path}: {where}: {n_runs} runs ({n_points} x {len(labels)} controllers) is over {why}")

    if spec.grid is not None:
        fields = _grid_points(spec, base)
        points = itertools.product(*[values for _, _, values in fields])
        scalar = [(key, [v for v, _ in values]) for key, _, values in fields
                  if all(isinstance(v, float) for v, _ in values)]
        axes = tuple((key, tuple(v)) for key, v in scalar)
    else:
        fields = _draws(spec, base, np.random.default_rng(spec.monte_carlo.seed))
        points = zip(*[values for _, _, values in fields])
        axes = ()
    points = list(points)
    columns = tuple(c for _, _, values in fields for c in values[0][1])
    if spec.binned is not None and spec.binned.input not in columns:
        raise SweepError(f"{sweep_path}: binned.input: {spec.binned.input!r} is not an input column of the table "
                         f"(the inputs are {', '.join(columns)})")
    check_metrics(base, labels, spec.metrics, sweep_path)

    runs = []
    for label in labels:
        for k, point in enumerate(points):
            data = copy.deepcopy(base.data)
            inputs = {}
            for (key, parts, _), (value, cols) in zip(fields, point):
                paths.assign(data, parts, copy.deepcopy(value))
                inputs.update(cols)
            if "compare" in data:
                data["controller"] = data.pop("compare")[label]
            runs.append(Run(len(runs), k, label, inputs, data))

    _check_runs_parse(sweep_path, base_path, labels, runs)
    size = _chunk_size(spec, base, len(runs))
    chunks = []
    for k, start in enumerate(range(0, len(runs), size)):
        part = runs[start:start + size]
        h = _digest([spec.metrics, [(r.run, r.controller, r.scenario) for r in part]])
        chunks.append(Chunk(f"{k:05d}-{h[:12]}", tuple(r.run for r in part)))
    inputs = plan_inputs(sweep_data, base_path, base_data, runs)
    digest = _digest([spec.metrics, [c.id for c in chunks], list(columns), inputs])
    return Plan(spec.name, sweep_path, base_path, spec.grid and "grid" or "monte_carlo", tuple(spec.metrics), columns,
                axes, labels, tuple(runs), tuple(chunks), spec.cluster, digest, inputs, spec.binned)
