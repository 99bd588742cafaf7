"""A copy of a scenario file with tuned PID gains (rrarm-tune --scenario FILE --write OUT).

Every controller of the scenario that has PID blocks (`type: pid` or `type: hybrid`, under
`controller:` or in `compare:`) gets `gains:` replaced by the tuned blocks (rrarm.control.pid's
sign: on q - q_d, so negated; Tuning.scenario_gains).  The rest of the mapping is kept, except:

- `name` gets the suffix `_tuned` (rrarm-sim writes runs/<name>/: the copy's run does not replace
  the original's);
- `expect:` is dropped: its bounds were measured with the old gains;
- a relative `robot:` path is rewritten relative to the new file's folder (it is read relative
  to the scenario file, docs/design.md §4);
- YAML comments are not kept (PyYAML does not read them); a header comment says where the copy
  comes from.

The copy is validated (parse_scenario, naming OUT) before anything is written; then written to
a hidden temporary file beside OUT, loaded again with load_scenario and moved into place (os.link,
which refuses an existing OUT, or os.replace with force).  On any failure nothing is left behind.
"""
from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

import yaml

from rrarm.scenario.schema import ScenarioError, load_scenario, parse_scenario
from rrfiles.yaml12 import YAMLRefused, load_mapping

__all__ = ["TunedScenarioError", "check_written", "commit", "prepare", "tuned_scenario"]

PID_TYPES = ("pid", "hybrid")
# A file system without hard links (some network and FUSE mounts) answers os.link so.
_NO_LINKS = (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV, errno.EMLINK)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class TunedScenarioError(ValueError):
    """One line; `option` is the command-line option it concerns ('scenario' or 'write')."""

    def __init__(self, option: str, message: str):
        super().__init__(f"--{option}: {message}")
        self.option = option


def tuned_scenario(source: Path, target: Path, gains: dict, header: str) -> tuple[dict, str]:
    """(data, YAML text) of the copy of `source` with `gains` (q1..qn, qd1..qdn -> Kp, Ki, Kd, N),
    checked to load as `target` would.  TunedScenarioError on a scenario that does not load, has
    no PID controller or is for a robot of another number of joints."""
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
    with_pid = [c for c in controllers if isinstance(c, dict) and c.get("type") in PID_TYPES]
    if not with_pid:
        raise TunedScenarioError("scenario", f"{source}: controller: no controller of type "
                                 f"{' or '.join(PID_TYPES)} to take the PID gains")
    for c in with_pid:
        c["gains"] = {block: dict(values) for block, values in gains.items()}
    data["name"] = f"{data['name']}_tuned"
    data.pop("expect", None)
    robot = data.get("robot")
    if isinstance(robot, str) and not Path(robot).is_absolute() and (source.parent / robot).exists():
        data["robot"] = os.path.relpath(source.parent / robot, target.parent.resolve())
    try:
        parse_scenario(data, str(target))
    except ScenarioError as exc:
        raise TunedScenarioError("write", str(exc)) from None
    text = "".join(f"# {line}\n" for line in header.splitlines())
    text += yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)
    return data, text


def prepare(target: Path, text: str, force: bool, option: str) -> Path:
    """Write `text` into a hidden temporary file beside `target`; its path.  Refuses an existing
    target without `force`; TunedScenarioError(option) when the folder cannot be written."""
    if target.is_dir():
        raise TunedScenarioError(option, f"{target} is a folder")
    if not force and (target.exists() or target.is_symlink()):
        raise TunedScenarioError(option, f"{target} exists (give --force to replace it)")
    fd, tmp = None, None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.chmod(tmp, 0o666 & ~_umask())      # mkstemp's 0600 would make OUT private
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fd = None
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        if fd is not None:
            os.close(fd)
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise TunedScenarioError(option, f"cannot write {target}: {exc.strerror or exc}") from None
    return Path(tmp)


def check_written(tmp: Path, target: Path) -> None:
    """The temporary copy loads with load_scenario (it is the file that will be OUT)."""
    try:
        load_scenario(tmp)
    except ScenarioError as exc:
        tmp.unlink(missing_ok=True)
        raise TunedScenarioError("write", f"{target}: the written copy does not load: {exc}") from None


def commit(tmp: Path, target: Path, force: bool, option: str) -> None:
    """Move the temporary file onto `target`: os.replace with force, else os.link (which fails if
    target appeared meanwhile); the temporary file is gone afterwards either way."""
    try:
        if force:
            os.replace(tmp, target)
        else:
            try:
                os.link(tmp, target)
            except OSError as exc:
                if exc.errno not in _NO_LINKS:
                    raise
                if target.exists() or target.is_symlink():    # no hard links here: check, then replace
                    raise FileExistsError from None
                os.replace(tmp, target)
    except FileExistsError:
        raise TunedScenarioError(option, f"{target} exists (give --force to replace it)") from None
    except OSError as exc:
        raise TunedScenarioError(option, f"cannot write {target}: {exc.strerror or exc}") from None
    finally:
        tmp.unlink(missing_ok=True)
