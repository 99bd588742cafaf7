"""Locate and verify a robot's generated folder (docs/design.md §1, docs/robots.md).

A robot is named by:
- a shipped name ('rr', 'planar3', ...): the folder generated/<name>/, shipped as package data of
  rrarm.generated;
- a generated folder (one holding a manifest.json that names a robot), e.g. rrarm-derive --out;
- a description file already derived by rrarm-derive: its cache entry
  $XDG_CACHE_HOME/rrarm/robots/<sha256 of the file, 16 hex digits>/.

Checks, all loud (GeneratedCodeError):
- every file listed in manifest.json has the recorded sha256 (generated code is never edited by hand);
- the CasADi version is the one that wrote the serialized files;
- in a source checkout (derive/ and robots/ beside generated/), the derivation code and the
  robot's description still hash to the manifest's -- the rule of derive/emit.py -- otherwise
  the folder is stale and `make derive` must be run.
"""
from __future__ import annotations

import hashlib
import json
import os
from functools import lru_cache
from importlib import resources
from pathlib import Path

import casadi as ca

DEFAULT_ROBOT = "rr"


class GeneratedCodeError(RuntimeError):
    """A generated folder is missing, edited by hand, stale, or written by another CasADi version."""


def generated_dir() -> Path:
    """The folder of the shipped robots (the package rrarm.generated)."""
    return Path(str(resources.files("rrarm.generated")))


def shipped_robots() -> list[str]:
    return sorted(p.name for p in generated_dir().iterdir() if (p / "manifest.json").is_file())


def user_cache_folder(description: Path) -> Path:
    """Where rrarm-derive puts a description's robot by default (derive/cli.py::cache_folder, which
    cannot import rrarm: the same rule, under rrarm.model.ccompile.cache_root)."""
    from rrarm.model.ccompile import cache_root
    return cache_root() / "robots" / hashlib.sha256(description.read_bytes()).hexdigest()[:16]


def robot_folder(robot=DEFAULT_ROBOT) -> Path:
    """The generated folder of ``robot`` (a shipped name, a generated folder or a derived
    description file); GeneratedCodeError says what to do when there is none."""
    if isinstance(robot, Path) or (isinstance(robot, str) and (os.sep in robot or robot.endswith((".yaml", ".yml")))):
        path = Path(robot)
        if path.is_dir():
            if not (path / "manifest.json").is_file():
                raise GeneratedCodeError(f"{path}: not a generated robot folder (no manifest.json)")
            return path.resolve()
        if path.is_file():
            folder = user_cache_folder(path)
            if not (folder / "manifest.json").is_file():
                raise GeneratedCodeError(f"{path}: this description has not been derived: run `rrarm-derive {path}`")
            return folder
        raise GeneratedCodeError(f"{path}: no such robot folder or description file")
    if not isinstance(robot, str):
        raise GeneratedCodeError(f"a robot is a name, a folder or a description file, got {type(robot).__name__}")
    folder = generated_dir() / robot
    if not (folder / "manifest.json").is_file() and ((folder / "description.yaml").is_file()
                                                     or any(folder.glob("rrarm_*"))):
        # a robot folder without its manifest (deleted or never written): not "no such robot"
        raise GeneratedCodeError(f"{folder / 'manifest.json'} is missing: run `make derive`")
    if not (folder / "manifest.json").is_file():
        raise GeneratedCodeError(f"no shipped robot {robot!r} (shipped: {', '.join(shipped_robots())}); "
                                 "a description file needs `rrarm-derive FILE` first")
    # Resolved, as a folder given by path is: one robot, one key of the per-folder caches
    # (manifest, native binding, symbolic functions), however it was named.
    return folder.resolve()


@lru_cache(maxsize=None)
def _verified_manifest(folder: Path) -> dict:
    path = folder / "manifest.json"
    if not path.is_file():
        raise GeneratedCodeError(f"{path} is missing: run `make derive`")
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise GeneratedCodeError(f"{path} is not a readable manifest ({exc}): run `make derive`") from None
    for name, digest in data["files"].items():
        f = folder / name
        if not f.is_file():
            raise GeneratedCodeError(f"generated file {f} is missing: run `make derive`")
        if hashlib.sha256(f.read_bytes()).hexdigest() != digest:
            raise GeneratedCodeError(f"generated file {f} differs from its manifest entry "
                                     "(edited by hand?): run `make derive`")
    if data["casadi_version"] != ca.__version__:
        raise GeneratedCodeError(f"{folder} was written with CasADi {data['casadi_version']}, "
                                 f"this is CasADi {ca.__version__}: install the pinned version or run `make derive`")
    _check_fresh(folder, data)
    return data


def _check_fresh(folder: Path, data: dict) -> None:
    """In a source checkout, a shipped folder must come from the current derive/ and robots/."""
    root = folder.parent.parent
    derive, description = root / "derive", root / "robots" / f"{data['robot']}.yaml"
    if folder.parent != generated_dir().resolve():
        return
    if (derive / "emit.py").is_file():
        current = derivation_input_hash(derive)
        if current != data["derive_hash"]:
            raise GeneratedCodeError(f"{folder} is stale: derive/ now hashes to {current[:12]}, the folder was "
                                     f"made from {data['derive_hash'][:12]}; run `make derive`")
    if description.is_file() and hashlib.sha256(description.read_bytes()).hexdigest() != data["description_hash"]:
        raise GeneratedCodeError(f"{folder} is stale: {description} changed since it was derived; run `make derive`")


def manifest(robot=DEFAULT_ROBOT) -> dict:
    """The verified manifest of a robot's generated folder (checked once per process)."""
    return _verified_manifest(robot_folder(robot))


manifest.cache_clear = _verified_manifest.cache_clear   # tests point the runtime at other folders


def derivation_input_hash(derive: Path) -> str:
    """sha256 over derive/*.py, derive/templates/*, derive/certificates/*.py and derive/spatial/*.py, and the CasADi
    version (the rule of derive/emit.py::derive_hash)."""
    h = hashlib.sha256()
    for path in sorted([*derive.glob("*.py"), *derive.glob("templates/*"), *derive.glob("certificates/*.py"),
                        *derive.glob("spatial/*.py")]):
        h.update(path.relative_to(derive).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(f"casadi={ca.__version__}".encode())
    return h.hexdigest()


def load_function(name: str, robot=DEFAULT_ROBOT) -> ca.Function:
    """A serialized generated Function by its short name, e.g. load_function('H') -> rrarm_rr_H(q, p) -> H."""
    info = manifest(robot)
    full = name if name.startswith(info["prefix"]) else info["prefix"] + name
    if full not in info["functions"]:
        raise KeyError(f"no generated function {full}; have {sorted(info['functions'])}")
    return ca.Function.load(str(robot_folder(robot) / f"{full}.casadi"))


def files_digest(names, robot=DEFAULT_ROBOT) -> str:
    """sha256 over the manifest's digests of the generated files ``names`` (which manifest() has
    checked against the files): identifies what a build of them was made from, at no extra read."""
    files = manifest(robot)["files"]
    return hashlib.sha256("".join(f"{n}\0{files[n]}\0" for n in names).encode()).hexdigest()
