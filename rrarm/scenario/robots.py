"""The robot of a scenario (its top-level `robot:` key).

parse_scenario resolves the key once -- by the one rule of robot references, rrarm.model.locate:
a value that looks like a path is a path from the scenario file's folder, a bare name is a shipped
robot (refused when a robot folder of that name sits beside the scenario) -- and passes the Robot
to every field validator in the validation context; how the specs read it (robot_of,
check_params, belief, vector) is rrarm.model.spec_robot, below the layers that define specs
(control, sim)."""
from __future__ import annotations

from rrarm.model.spec_robot import DEFAULT, load_cached, robot_of  # noqa: F401 -- schema's names


def load_robot(value, folder=None):
    """The Robot of a scenario's `robot:` value; ValueError (one line) when there is none.
    folder: the scenario file's folder (relative paths, the ambiguity of bare names); None: the
    current folder, names not checked against it (a scenario given as data)."""
    from rrarm.model.locate import resolve
    if not isinstance(value, str) or not value:
        raise ValueError(f"must be a robot name or a path, got {value!r}")
    try:
        return load_cached(resolve(value, folder))
    except Exception as exc:       # GeneratedCodeError, a broken manifest, a non-physical default, ...: one line
        raise ValueError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
