"""Which files of derive/ a robot's generated folder is made from.

The manifest records them as ``derive_sources`` ({path relative to derive/: sha256}); in a source
checkout the runtime rehashes exactly those files (rrarm/model/generated.py), so a change to the
spatial pipeline makes the spatial robots stale and no planar one, and a change to a certificate
module makes stale only the robot that carries the certificates (docs/robots.md, "Freshness").

A robot's files are the ROOTS of what it goes through -- the writer (COMMON), its pipeline (planar
or spatial), the reader of its description (a planar YAML needs description.py only, a DH table
spatial/dh.py, a URDF spatial/urdf.py) and, for the robot that carries them, the certificates --
and every derive module these import, at module level or inside a function (read with ast), with
the package __init__.py files on the way.  The DISPATCH modules are hashed for every robot but
their imports are not followed: they choose a pipeline, a reader or the certificates per robot,
and the roots name that choice (``check_dispatch`` says when a dispatch import is not a root).
"""
from __future__ import annotations

import ast
import hashlib
from pathlib import Path

DERIVE = Path(__file__).resolve().parent

COMMON = ("emit.py", "c_reads.py", "write.py", "description.py", "inputs.py", "joints.py", "shared.py",
          "sources.py", "templates/rrarm_module.c")
PIPELINES = {"planar": ("pipeline.py",), "spatial": ("spatial/pipeline.py",)}
READERS = {"planar": (), "dh": ("spatial/dh.py",), "urdf": ("spatial/urdf.py", "spatial/urdf_options.py")}
CERTIFICATES = ("certificates/emit.py",)
DISPATCH = ("emit.py", "write.py", "description.py")


def _module_file(module: str) -> Path | None:
    """derive/a/b.py or derive/a/b/__init__.py of the module 'derive.a.b' (None outside derive/)."""
    parts = module.split(".")
    if parts[0] != "derive":
        return None
    base = DERIVE.joinpath(*parts[1:])
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _package_of(path: Path) -> list[str]:
    """['derive', 'spatial'] of derive/spatial/dh.py and of derive/spatial/__init__.py."""
    return list(path.relative_to(DERIVE.parent).parent.parts)


def imported_files(path: Path) -> set[Path]:
    """The derive/ files that `path` imports anywhere in its body (relative imports resolved;
    ``from . import x`` may name a module)."""
    package = _package_of(path)
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package[: len(package) - node.level + 1] + ([node.module] if node.module else [])) \
                if node.level else (node.module or "")
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        for target in targets:
            found = _module_file(target)
            if found is not None:
                out.add(found)
    return out


def _packages(path: Path) -> set[Path]:
    """The __init__.py of every package from derive/ down to path's folder."""
    out, folder = set(), path.parent
    while folder == DERIVE or DERIVE in folder.parents:
        if (folder / "__init__.py").is_file():
            out.add(folder / "__init__.py")
        folder = folder.parent
    return out


def closure(roots) -> list[Path]:
    """The root files and every derive/ file they import, transitively (DISPATCH modules hashed,
    their imports not followed), sorted."""
    todo = [DERIVE / r for r in roots]
    seen: set[Path] = set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        if path.suffix != ".py":
            continue
        todo += sorted(_packages(path) - seen)
        if path.relative_to(DERIVE).as_posix() not in DISPATCH:
            todo += sorted(imported_files(path) - seen)
    return sorted(seen)


def roots(pipeline: str, reader: str, certificates: bool) -> tuple:
    """The roots of a robot: pipeline 'planar' | 'spatial', reader 'planar' | 'dh' | 'urdf'."""
    return (*COMMON, *PIPELINES[pipeline], *READERS[reader], *(CERTIFICATES if certificates else ()))


def robot_sources(pipeline: str, reader: str, certificates: bool) -> dict[str, str]:
    """{path relative to derive/: sha256 of its bytes} of every file the robot is made from."""
    return {p.relative_to(DERIVE).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in closure(roots(pipeline, reader, certificates))}


def sources_hash(sources: dict[str, str], casadi_version: str) -> str:
    """The robot's derive_hash: sha256 over its sources' (path, sha256) in path order and the CasADi
    version (the serialized files depend on it) -- rrarm/model/generated.py::sources_hash is the
    same rule."""
    text = "".join(f"{name}\0{digest}\0" for name, digest in sorted(sources.items()))
    return hashlib.sha256(f"{text}casadi={casadi_version}".encode()).hexdigest()


def check_dispatch() -> list[str]:
    """Imports of the DISPATCH modules that no robot's roots cover (a pipeline, reader or
    certificate module added without a root): 'write.py -> spatial/new.py' each; [] when none."""
    covered = set()
    for pipeline in PIPELINES:
        for reader in READERS:
            for certificates in (False, True):
                covered |= set(closure(roots(pipeline, reader, certificates)))
    out = []
    for name in DISPATCH:
        for target in sorted(imported_files(DERIVE / name)):
            if target not in covered:
                out.append(f"{name} -> {target.relative_to(DERIVE).as_posix()}")
    return out
