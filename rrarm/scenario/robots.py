"""The robot of a scenario (its top-level `robot:` key).

parse_scenario resolves the key once (a shipped name, a generated folder, or a description
derived by rrarm-derive; a relative path is taken from the scenario file's folder first) and
passes the Robot to every field validator in the validation context; how the specs read it
(robot_of, check_params, belief, vector) is rrarm.model.spec_robot, below the layers that define
specs (control, sim)."""
from __future__ import annotations

from pathlib import Path

from rrarm.model.spec_robot import DEFAULT, load_cached, robot_of  # noqa: F401 -- schema's names


def load_robot(value: str, source: str | None = None):
    """The Robot of a scenario's `robot:` value; ValueError (one line) when there is none."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"must be a robot name or a path, got {value!r}")
    key = value
    if source and ("/" in value or value.endswith((".yaml", ".yml"))) and not Path(value).is_absolute():
        beside = Path(source).parent / value
        if beside.exists():
            key = str(beside)
    try:
        return load_cached(key)
    except Exception as exc:       # GeneratedCodeError, a broken manifest, ...: one line
        raise ValueError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
