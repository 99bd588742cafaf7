"""What the runs of a sweep depend on, recorded in its folder's plan.json so that `--resume`
refuses a folder whose runs would come from something else -- and says what: the sweep file, the
base scenario (its content and the robot description files its runs name), a robot's generated
model (derived again, e.g. with another mass: its manifest.json differs), rrarm's version.
Without this a resume after `make derive` mixed two robots in one table."""
from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path


def _content_digest(obj) -> str:
    """The digest of a file's canonical content (its data as loaded: comments and layout do not count)."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=repr).encode()).hexdigest()


def _bytes_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def plan_inputs(sweep_data: dict, base_path: Path, base_data: dict, runs) -> dict:
    """What every run depends on, each by its digest, so that --resume can say which one changed:
    the sweep file's content, the base scenario's content and the description files its runs'
    `robot:` values name, each robot's generated manifest.json (it hashes the robot's inputs; a
    robot derived again with another mass has another), and rrarm's version."""
    from rrarm.model.spec_robot import DEFAULT
    from rrarm.scenario.robots import load_robot
    robots, files = {}, {}
    for value in sorted({str(r.scenario.get("robot", DEFAULT)) for r in runs}):
        try:
            robot = load_robot(value, str(base_path))
        except ValueError as exc:              # such runs are refused rows; the reason is what is known
            robots[value] = f"unloadable: {exc}"
            continue
        robots[value] = _bytes_digest(Path(robot.folder) / "manifest.json")
        for where in (base_path.parent / value, Path(value)):
            if where.is_file():                # a description that the run derives
                files[value] = _bytes_digest(where)
                break
    version = sys.modules["rrarm"].__version__          # the package (a parent: always imported)
    return {"sweep": _content_digest(sweep_data), "base": _content_digest([base_data, files]), "robots": robots,
            "rrarm": version}


INPUT_WHAT = {"sweep": "the sweep file", "base": "the base scenario (or a file it names)",
              "robots": "a robot's generated model (derived again?)", "rrarm": "rrarm's version"}


def changed_inputs(recorded: dict | None, now: dict) -> list[str]:
    """What differs between a folder's recorded inputs and the plan's (INPUT_WHAT's words); every
    input when the folder recorded none (planned by an older rrarm)."""
    if not isinstance(recorded, dict):
        return ["everything (the folder's plan records no inputs)"]
    out = []
    for key, what in INPUT_WHAT.items():
        if recorded.get(key) != now[key]:
            if key == "robots" and isinstance(recorded.get(key), dict):
                names = sorted(k for k in {*recorded[key], *now[key]} if recorded[key].get(k) != now[key].get(k))
                what = f"robot {', '.join(names)}'s generated model (derived again?)"
            elif key == "rrarm":
                what = f"rrarm's version ({recorded.get(key)} -> {now[key]})"
            out.append(what)
    return out
