"""Robot references: what a scenario's or a sweep's `robot:` value, or Robot.load's argument,
names -- one rule for all of them (docs/design.md §4, "Robot references").

- A value that looks like a path is always a path: a pathlib.Path, or a string with a path
  separator, a leading '.' or '~', or a suffix (`./planar3`, `arms/my_arm`, `my_arm.yaml`,
  `ok2.urdf`).  A relative path is taken from ``base`` -- the scenario file's folder (a sweep: its
  base scenario's), the current folder for Robot.load.  It names
    a folder: a generated robot folder (holding manifest.json), e.g. `rrarm-derive --out DIR`;
    a file: a robot description, whose robot rrarm-derive put into the cache
      $XDG_CACHE_HOME/rrarm/robots/<first 16 hex digits of the file's sha256>/.
- Anything else is a bare name: a shipped robot, generated/<name>/ of the package rrarm.generated.
  A bare name that is a shipped robot and also a robot folder in ``base`` is refused as ambiguous
  (`./name` names the folder).  A bare name that is no shipped robot is refused, saying where it
  looked and what in ``base`` it may have meant.

``resolve(value, base)`` -> RobotRef, or GeneratedCodeError (one line) naming what was tried.
"""
from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

DEFAULT_ROBOT = "rr"
DESCRIPTION_SUFFIXES = (".yaml", ".yml", ".urdf")


class GeneratedCodeError(RuntimeError):
    """A robot reference that names no usable generated folder: none found, or one that is
    damaged, edited by hand, stale, or written by another CasADi version."""


def generated_dir() -> Path:
    """The folder of the shipped robots (the package rrarm.generated)."""
    return Path(str(resources.files("rrarm.generated")))


def shipped_robots() -> list[str]:
    return sorted(p.name for p in generated_dir().iterdir() if (p / "manifest.json").is_file())


def shipped_folder(name: str = DEFAULT_ROBOT) -> Path:
    """generated/<name>/ of a shipped robot (resolved), without looking anywhere else."""
    return (generated_dir() / name).resolve()


def user_cache_folder(description: Path) -> Path:
    """Where rrarm-derive puts a description's robot by default (derive/cli.py::cache_folder, which
    cannot import rrarm: the same rule, under rrarm.model.ccompile.cache_root)."""
    from rrarm.model.ccompile import cache_root
    return cache_root() / "robots" / hashlib.sha256(description.read_bytes()).hexdigest()[:16]


def looks_like_path(value) -> bool:
    """A Path, or a string with a separator, a leading '.' or '~', or a suffix."""
    if isinstance(value, Path):
        return True
    seps = [s for s in (os.sep, os.altsep, "/") if s]
    return any(s in value for s in seps) or value.startswith((".", "~")) or Path(value).suffix != ""


def _robot_like(folder: Path) -> bool:
    """A folder that is, or was meant to be, a generated robot folder."""
    try:
        return folder.is_dir() and ((folder / "manifest.json").exists() or any(
            (folder / f"description{s}").exists() for s in DESCRIPTION_SUFFIXES) or any(folder.glob("rrarm_*")))
    except OSError:
        return False


@dataclass(frozen=True)
class RobotRef:
    """Where a robot reference points: its generated folder, how it was named (kind 'shipped',
    'folder' or 'description'), and the description file for kind 'description'."""

    folder: Path
    kind: str
    given: str
    description: Path | None = None

    @property
    def remedy(self) -> str:
        """What to run when the folder is missing, damaged or stale."""
        if self.kind == "description":
            tip = " --tip LINK" if self.description.suffix.lower() == ".urdf" else ""
            return f"run `rrarm-derive {self.given}{tip}`"
        return remedy_for(self.folder)


def remedy_for(folder: Path) -> str:
    """What to run for a generated folder known by its path only."""
    from rrarm.model.ccompile import cache_root
    folder = Path(folder)
    if folder.parent.resolve() == generated_dir().resolve():
        return "run `make derive`"
    kept = next((folder / f"description{s}" for s in DESCRIPTION_SUFFIXES if (folder / f"description{s}").is_file()),
                None)
    copy = f" (a copy of its description is {kept})" if kept is not None else ""
    if folder.parent.resolve() == (cache_root() / "robots").resolve():
        return f"run `rrarm-derive` on its description file again{copy}"
    return f"run `rrarm-derive DESCRIPTION --out {folder}` again{copy}"


def resolve(value=DEFAULT_ROBOT, base=None) -> RobotRef:
    """The RobotRef of a robot reference (module docstring).  base: the folder a relative path is
    taken from and a bare name is checked against; None: the current folder, no ambiguity check
    (the references rrarm makes itself, e.g. the default robot)."""
    if isinstance(value, os.PathLike) and not isinstance(value, Path):
        value = Path(os.fspath(value))
    if not isinstance(value, (str, Path)) or value == "":
        raise GeneratedCodeError(f"a robot is a shipped name, a generated folder or a description file, "
                                 f"got {value!r}")
    if looks_like_path(value):
        return _path_ref(value, base)
    return _name_ref(value, base)


def _path_ref(value, base) -> RobotRef:
    given = str(value)
    path = Path(value).expanduser()
    if not path.is_absolute():
        path = Path(base if base is not None else os.getcwd()) / path
    path = Path(os.path.abspath(path))
    where = given if str(path) == given else f"{given} ({path})"
    if path.is_dir():
        if not (path / "manifest.json").is_file():
            raise GeneratedCodeError(f"{where}: not a generated robot folder (no manifest.json in it): "
                                     f"{remedy_for(path)}")
        return RobotRef(path.resolve(), "folder", given)
    if path.is_file():
        folder = user_cache_folder(path)
        ref = RobotRef(folder.resolve() if folder.exists() else folder, "description", given, path)
        if not (folder / "manifest.json").is_file():
            raise GeneratedCodeError(f"{where}: this description has not been derived (looked for its cache folder "
                                     f"{folder}): {ref.remedy}, or load the folder given to its --out")
        return ref
    raise GeneratedCodeError(f"{where}: no such robot folder or description file")


def _name_ref(name: str, base) -> RobotRef:
    folder = generated_dir() / name
    beside = Path(base) / name if base is not None else None
    if (folder / "manifest.json").is_file():
        if beside is not None and _robot_like(beside):
            raise GeneratedCodeError(f"robot {name!r} is ambiguous: a shipped robot and the robot folder {beside}; "
                                     f"write './{name}' for the folder, or rename it")
        return RobotRef(folder.resolve(), "shipped", name)
    if _robot_like(folder):
        # a shipped robot's folder without its manifest (deleted or never written): not "no such robot"
        raise GeneratedCodeError(f"{folder / 'manifest.json'} is missing: run `make derive`")
    hints = []
    if beside is not None:
        if _robot_like(beside):
            hints.append(f"for the folder {beside} write './{name}'")
        hints += [f"for the description {beside.with_name(name + s)} write '{name}{s}'"
                  for s in DESCRIPTION_SUFFIXES if beside.with_name(name + s).is_file()]
    hint = "; " + "; ".join(hints) if hints else "; a description file needs `rrarm-derive FILE` first"
    raise GeneratedCodeError(f"no shipped robot {name!r} (looked for {folder / 'manifest.json'}; shipped: "
                             f"{', '.join(shipped_robots())}){hint}")
