"""Locate and verify the committed generated/ folder (shipped as the package rrarm.generated).

Two checks, both loud:
- every file listed in manifest.json has the recorded sha256 (generated/ is never edited by hand);
- in a source checkout (derive/ beside generated/), the derivation inputs still hash to the
  manifest's input_hash -- the same rule as derive/emit.py::input_hash -- otherwise generated/ is
  stale and `make derive` must be run.
"""
from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from importlib import resources
from pathlib import Path

import casadi as ca


class GeneratedCodeError(RuntimeError):
    """generated/ is missing, edited by hand, stale, or written by another CasADi version."""


def generated_dir() -> Path:
    return Path(str(resources.files("rrarm.generated")))


@lru_cache(maxsize=1)
def manifest() -> dict:
    """The verified manifest of generated/ (checked once per process)."""
    folder = generated_dir()
    path = folder / "manifest.json"
    if not path.is_file():
        raise GeneratedCodeError(f"{path} is missing: run `make derive`")
    data = json.loads(path.read_text())
    for name, digest in data["files"].items():
        f = folder / name
        if not f.is_file():
            raise GeneratedCodeError(f"generated file {f} is missing: run `make derive`")
        if hashlib.sha256(f.read_bytes()).hexdigest() != digest:
            raise GeneratedCodeError(f"generated file {f} differs from its manifest entry "
                                     "(edited by hand?): run `make derive`")
    if data["casadi_version"] != ca.__version__:
        raise GeneratedCodeError(f"generated/ was written with CasADi {data['casadi_version']}, "
                                 f"this is CasADi {ca.__version__}: install the pinned version or run `make derive`")
    derive = folder.parent / "derive"
    if (derive / "emit.py").is_file():
        current = derivation_input_hash(derive)
        if current != data["input_hash"]:
            raise GeneratedCodeError(f"generated/ is stale: derive/ now hashes to {current[:12]}, "
                                     f"generated/ was made from {data['input_hash'][:12]}; run `make derive`")
    return data


def derivation_input_hash(derive: Path) -> str:
    """sha256 over derive/*.py, derive/templates/* and derive/certificates/*.py, and the CasADi
    version (the rule of derive/emit.py::input_hash)."""
    h = hashlib.sha256()
    for path in sorted([*derive.glob("*.py"), *derive.glob("templates/*"), *derive.glob("certificates/*.py")]):
        h.update(path.relative_to(derive).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(f"casadi={ca.__version__}".encode())
    return h.hexdigest()


def load_function(name: str) -> ca.Function:
    """A serialized generated Function, e.g. load_function('H') -> rrarm_H(q, p) -> H."""
    info = manifest()["functions"]
    full = name if name.startswith("rrarm_") else f"rrarm_{name}"
    if full not in info:
        raise KeyError(f"no generated function {full}; have {sorted(info)}")
    return ca.Function.load(str(generated_dir() / f"{full}.casadi"))


def files_digest(names) -> str:
    """sha256 over the manifest's digests of the generated files ``names`` (which manifest() has
    checked against the files): identifies what a build of them was made from, at no extra read."""
    files = manifest()["files"]
    return hashlib.sha256("".join(f"{n}\0{files[n]}\0" for n in names).encode()).hexdigest()
