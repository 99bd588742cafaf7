"""The sweep file's metric names against what the runs of its base scenario can have, before any
run starts: a name that no controller of the sweep has (joints[5].iae on a 2-joint arm, theta.*
of a PID, segments[1] without an event, task_space of a joint-space law, steps[40] of a reference
that switches 6 times) is refused in one line, instead of a column of NaN.

What a run has is read off a preview of the base (rrarm.scenario.preview: the same plant,
controller, reference and events on a few samples, nothing compiled) and its metrics(), per
controller -- the metrics' own code says what exists, not a copy of its rules here.  Only the
steps depend on the horizon: they are counted from the reference's switch times on the base's
real horizon (rrarm.analysis.steps.switch_times_of, as metrics() does).
"""
from __future__ import annotations

import copy

from rrarm.scenario import paths


def _steps(scenario) -> int:
    """metrics()'s steps entries on the scenario's horizon: one per joint and switch in [0, T)."""
    from rrarm.analysis.steps import switch_times_of
    t_final = float(scenario.simulation.t_final)
    return sum(1 for times in switch_times_of(scenario.reference.build(), t_final).values()
               for s in times if 0.0 <= s < t_final)


def run_layouts(base, labels) -> dict:
    """{label: (metrics of its preview, number of steps)} for the controllers whose preview runs
    (one that is refused or diverges says so in its own rows later)."""
    import rrarm.analysis  # noqa: F401 -- registers SimResult.metrics()
    from rrarm.scenario.preview import run_preview
    from rrarm.scenario.schema import ScenarioError, parse_scenario
    from rrarm.sim.simulate import SimulationDiverged
    out = {}
    for label in labels:
        data = copy.deepcopy(base.data)
        if "compare" in data:
            data["controller"] = data.pop("compare")[label]
        try:
            scenario = parse_scenario(data, str(base.path))
            result = next(iter(run_preview(scenario).values()))
            out[label] = (result.metrics(), _steps(scenario))
        except (ScenarioError, SimulationDiverged, ValueError):
            continue
    return out


def _has(metrics: dict, steps: int, parts: tuple) -> bool:
    if parts[0] == "steps":
        return len(parts) > 1 and isinstance(parts[1], int) and parts[1] < steps
    return paths.lookup(metrics, parts)[0]


def _why(metrics: dict, steps: int, parts: tuple, robot) -> str:
    """Why the path is not in the run's metrics, in the words of what the run has."""
    if parts[0] == "steps":
        if not steps:
            return "the base scenario's reference has no switches on its horizon"
        times = "1 time" if steps == 1 else f"{steps} times"
        return f"the base scenario's reference switches {times} on its horizon (steps[0] to steps[{steps - 1}])"
    found, prefix = paths.lookup(metrics, parts)
    if not prefix:
        return f"its runs have no {parts[0]} metrics"
    _, node = paths.lookup(metrics, prefix)
    where, key = paths.text(prefix), parts[len(prefix)]
    if isinstance(node, list):
        context = {"joints": f" (robot {robot.name} has {robot.n} joints)",
                   "segments": " (one per interval between the base scenario's events)"}.get(prefix[-1], "")
        span = f": {where}[0] to {where}[{len(node) - 1}]" if node else ""
        return f"{where} has {len(node)} entries{span}{context}"
    if isinstance(node, dict):
        return f"{where} has no {key!r} (it has {', '.join(map(str, node))})"
    return f"{where} is a number"


def check_metrics(base, labels, metrics, sweep_path) -> None:
    """SweepError for the first metric that no controller's run has (see the module docstring)."""
    from rrarm.sweep.spec import SweepError
    layouts = run_layouts(base, labels)
    if not layouts:                       # no preview ran: the runs' rows will say why
        return
    for name in metrics:
        parts = paths.parse(name)
        if any(_has(m, k, parts) for m, k in layouts.values()):
            continue
        # the controller whose metrics come closest to the path
        label, (m, k) = max(layouts.items(), key=lambda item: len(paths.lookup(item[1][0], parts)[1]))
        who = f"controller {label}" if len(layouts) == 1 else f"any of the controllers {', '.join(layouts)}"
        raise SweepError(f"{sweep_path}: metrics: {name}: no run of this sweep has it ({who} on the base scenario "
                         f"{base.path}): {_why(m, k, parts, base.robot)}")
