"""Locate and verify a robot's generated folder (docs/design.md §1, docs/robots.md).

A robot is named by a robot reference (rrarm.model.locate: a shipped name, a generated folder,
or a description file already derived by rrarm-derive).  Checks, all loud (GeneratedCodeError,
one line saying which file and what to run):
- manifest.json is readable JSON whose manifest_sha256 matches its contents (the rule of
  derive/emit.py: an edited value, a removed key or a changed type is caught), with the shape the
  runtime reads (rrarm.model.manifest_schema);
- every file listed in manifest.json has the recorded sha256 (generated code is never edited by hand);
- the CasADi version is the one that wrote the serialized files;
- in a source checkout (derive/ and robots/ beside generated/), each derive/ file the robot was
  derived with (its manifest's derive_sources, derive/sources.py) and the robot's description
  still hash to the manifest's -- otherwise that robot's folder is stale and `make derive` must be
  run.  Only that robot's: a change to the spatial pipeline leaves the planar robots fresh.
"""
from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from pathlib import Path

import casadi as ca

from rrarm.model import locate
from rrarm.model.locate import (DEFAULT_ROBOT, GeneratedCodeError, remedy_for, resolve,  # noqa: F401 -- re-exported
                                user_cache_folder)
from rrarm.model.manifest_schema import manifest_problem

SELF_HASH = "manifest_sha256"


def generated_dir() -> Path:
    """The folder of the shipped robots (rrarm.model.locate.generated_dir, which tests redirect)."""
    return locate.generated_dir()


def shipped_robots() -> list[str]:
    return locate.shipped_robots()


def robot_folder(robot=DEFAULT_ROBOT) -> Path:
    """The generated folder of ``robot`` (a robot reference, rrarm.model.locate; relative paths from
    the current folder); GeneratedCodeError says what was tried and what to do when there is none."""
    return resolve(robot).folder


def canonical_json(data: dict) -> str:
    """The rule of derive/emit.py::canonical_json (the text the self-hash is computed over)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def self_hash(data: dict) -> str:
    """sha256 of the manifest without its manifest_sha256 field, written canonically."""
    return hashlib.sha256(canonical_json({k: v for k, v in data.items() if k != SELF_HASH}).encode()).hexdigest()


def _read_manifest(path: Path, remedy: str) -> dict:
    def damaged(why: str) -> GeneratedCodeError:
        return GeneratedCodeError(f"{path} is damaged ({why}): {remedy}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise damaged("not UTF-8 text") from None
    except OSError as exc:
        raise GeneratedCodeError(f"{path} cannot be read ({exc.strerror}): {remedy}") from None
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise damaged(f"not valid JSON: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise damaged(f"a JSON {type(data).__name__}, not an object")
    if not isinstance(data.get(SELF_HASH), str):
        raise damaged(f"no {SELF_HASH}: edited by hand, or written by an older rrarm")
    try:
        digest = self_hash(data)
    except ValueError as exc:                           # NaN or Infinity in the file
        raise damaged(str(exc)) from None
    if digest != data[SELF_HASH]:
        raise damaged(f"its contents do not match its {SELF_HASH}: edited by hand?")
    problem = manifest_problem(text)
    if problem is not None:
        raise damaged(problem)
    return data


@lru_cache(maxsize=None)
def _verified_manifest(folder: Path, remedy: str) -> dict:
    path = folder / "manifest.json"
    if not path.is_file():
        raise GeneratedCodeError(f"{path} is missing: {remedy}")
    data = _read_manifest(path, remedy)
    for name, digest in data["files"].items():
        f = folder / name
        if not f.is_file():
            raise GeneratedCodeError(f"generated file {f} is missing: {remedy}")
        if hashlib.sha256(f.read_bytes()).hexdigest() != digest:
            raise GeneratedCodeError(f"generated file {f} differs from its manifest entry "
                                     f"(edited by hand?): {remedy}")
    if data["casadi_version"] != ca.__version__:
        raise GeneratedCodeError(f"{folder} was written with CasADi {data['casadi_version']}, "
                                 f"this is CasADi {ca.__version__}: install the pinned version or {remedy}")
    _check_fresh(folder, data)
    return data


def _check_fresh(folder: Path, data: dict) -> None:
    """In a source checkout, a shipped folder must come from the current derive/ files it was made
    from and the current robots/<robot>.yaml."""
    if folder.parent != generated_dir().resolve():
        return
    root = folder.parent.parent
    derive = root / "derive"
    if (derive / "emit.py").is_file():
        for name, digest in sorted(data["derive_sources"].items()):
            path = derive / name
            if not path.is_file():
                raise GeneratedCodeError(f"{folder} is stale: derive/{name}, which it was derived with, is gone; "
                                         "run `make derive`")
            if hashlib.sha256(path.read_bytes()).hexdigest() != digest:
                raise GeneratedCodeError(f"{folder} is stale: derive/{name} changed since it was derived; "
                                         "run `make derive`")
    source = data["spatial"]["source"] if isinstance(data.get("spatial"), dict) else ""
    description = root / "robots" / f"{data['robot']}{'.urdf' if source == 'urdf' else '.yaml'}"
    if description.is_file() and hashlib.sha256(description.read_bytes()).hexdigest() != data["description_hash"]:
        raise GeneratedCodeError(f"{folder} is stale: {description} changed since it was derived; run `make derive`")


def manifest(robot=DEFAULT_ROBOT) -> dict:
    """The verified manifest of a robot's generated folder (checked once per process)."""
    return verified_manifest(resolve(robot))


def verified_manifest(ref) -> dict:
    """The verified manifest of a rrarm.model.locate.RobotRef; its errors name what to run for
    the reference as it was given (`rrarm-derive my_arm.yaml` for a description)."""
    return _verified_manifest(ref.folder, ref.remedy)


manifest.cache_clear = _verified_manifest.cache_clear   # tests point the runtime at other folders


def sources_hash(sources: dict, casadi_version: str = ca.__version__) -> str:
    """A robot's derive_hash from its derive_sources (the rule of derive/sources.py::sources_hash)."""
    text = "".join(f"{name}\0{digest}\0" for name, digest in sorted(sources.items()))
    return hashlib.sha256(f"{text}casadi={casadi_version}".encode()).hexdigest()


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
