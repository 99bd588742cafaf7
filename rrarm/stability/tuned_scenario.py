"""A copy of a scenario file with tuned PID gains (rrarm-tune --scenario FILE --write OUT).

Every controller of the scenario that has PID blocks (`type: pid` or `type: hybrid`, under
`controller:` or in `compare:`) gets `gains:` replaced by the tuned blocks (rrarm.control.pid's
sign: on q - q_d, so negated; Tuning.scenario_gains).  The rest of the mapping is kept, except:

- `name` gets a suffix (rrarm-tune: `_tuned_wc<bandwidth>_pm<phase margin>`; rrarm-sim writes
  runs/<name>/: the copy's run does not replace the original's), and `description` says which
  gains these are (the source's spoke of its own, e.g. "PID (Table II)");
- `expect:` is dropped: its bounds were measured with the old gains;
- a relative `robot:` path is rewritten relative to the new file's folder (it is read relative
  to the scenario file, docs/design.md §4);
- YAML comments are not kept (PyYAML does not read them); a header comment says where the copy
  comes from.

The copy is validated (parse_scenario, naming OUT) before anything is written; the command line
writes it with rrarm.cli.outfile (a temporary file beside OUT, loaded again here with
load_scenario by check_written, then moved into place).  On any failure nothing is left behind.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import yaml

from rrarm.scenario.schema import ScenarioError, load_scenario, parse_scenario
from rrfiles.yaml12 import YAMLRefused, load_mapping

__all__ = ["RunCheck", "TunedScenarioError", "check_runs", "check_written", "tuned_scenario"]


def pid_controller_types() -> tuple:
    """The registered controller types whose spec takes the PID blocks (`gains:` q1..qn, qd1..qdn)."""
    from rrarm.control.registry import controllers
    from rrarm.control.pid import PIDGains
    return tuple(k for k, e in controllers().items() if issubclass(e.spec, PIDGains))


class TunedScenarioError(ValueError):
    """One line; `option` is the command-line option it concerns ('scenario' or 'write')."""

    def __init__(self, option: str, message: str):
        super().__init__(f"--{option}: {message}")
        self.option = option


def tuned_scenario(source: Path, target: Path, gains: dict, header: str, suffix: str = "_tuned",
                   description: str | None = None) -> tuple[dict, str]:
    """(data, YAML text) of the copy of `source` with `gains` (q1..qn, qd1..qdn -> Kp, Ki, Kd, N),
    named `name + suffix` and described by `description` (the source's description spoke of its
    own gains), checked to load as `target` would.  TunedScenarioError on a scenario that does not
    load, has no PID controller or is for a robot of another number of joints."""
    try:
        original = load_scenario(source)
        data = load_mapping(source)
    except (ScenarioError, YAMLRefused) as exc:
        raise TunedScenarioError("scenario", str(exc)) from None
    n = original.robot_model.n
    if len(gains) != 2 * n:
        raise TunedScenarioError("scenario", f"{source}: robot {original.robot_model.name} has {n} joints, "
                                 f"the tuned gains are for {len(gains) // 2}")
    controllers = [data["controller"]] if data.get("controller") is not None else list((data.get("compare") or {}).values())
    pid_types = pid_controller_types()
    with_pid = [c for c in controllers if isinstance(c, dict) and c.get("type") in pid_types]
    if not with_pid:
        raise TunedScenarioError("scenario", f"{source}: controller: no controller of type "
                                 f"{' or '.join(pid_types)} to take the PID gains")
    for c in with_pid:
        c["gains"] = {block: dict(values) for block, values in gains.items()}
    data["name"] = f"{data['name']}{suffix}"
    if description is not None:
        data["description"] = description
    data.pop("expect", None)
    robot = data.get("robot")
    if isinstance(robot, str) and not Path(robot).is_absolute() and (source.parent / robot).exists():
        data["robot"] = os.path.relpath(source.parent / robot, target.parent.resolve())
    try:
        parse_scenario(data, str(target), folder=target.parent)   # OUT need not exist yet
    except ScenarioError as exc:
        raise TunedScenarioError("write", str(exc)) from None
    text = "".join(f"# {line}\n" for line in header.splitlines())
    text += yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)
    return data, text


def check_written(tmp: Path, target: Path) -> None:
    """The temporary copy loads with load_scenario (it is the file that will be OUT)."""
    try:
        load_scenario(tmp)
    except ScenarioError as exc:
        tmp.unlink(missing_ok=True)
        raise TunedScenarioError("write", f"{target}: the written copy does not load: {exc}") from None


@dataclass(frozen=True)
class RunCheck:
    """The written scenario simulated over its whole horizon: `diverged` the one-line reason (with
    the controller's label in a compare scenario) or None; `t_final` [s]; `max_abs_e` the largest
    |q - q_d| after the first `settle` seconds over every joint and controller; `max_dq` the
    largest |q - q0| reached (how far the run goes from the linearisation's rest point q0)."""

    diverged: str | None
    t_final: float
    max_abs_e: float
    max_dq: float


def check_runs(tmp: Path, q0=None, settle: float = 12.0, target: Path | None = None) -> RunCheck:
    """Simulate the written copy (rrarm.scenario.runner, all its controllers) over its horizon;
    TunedScenarioError('write') when it cannot be run at all (a limit of simulate())."""
    import numpy as np

    from rrarm.scenario.runner import run_scenario
    from rrarm.sim.simulate import SimulationDiverged
    scenario = load_scenario(tmp)
    t_final = float(scenario.simulation.t_final)
    try:
        results = run_scenario(scenario)
    except SimulationDiverged as exc:
        return RunCheck(str(exc), t_final, float("nan"), float("nan"))
    except ValueError as exc:                # simulate()'s limits, named by argument
        raise TunedScenarioError("write", f"{target or tmp}: cannot be simulated: {exc}") from None
    max_e, max_dq = 0.0, 0.0
    for result in results.values():
        late = result.t >= min(settle, result.t[-1])
        max_e = max(max_e, float(np.max(np.abs(result.e[late]))))
        if q0 is not None:
            max_dq = max(max_dq, float(np.max(np.abs(result.q - np.asarray(q0, float)))))
    return RunCheck(None, t_final, max_e, max_dq if q0 is not None else float("nan"))
