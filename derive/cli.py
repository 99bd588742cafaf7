"""rrarm-derive DESCRIPTION [--tip LINK] [--lock JOINT=VALUE ...] [--out DIR]: derive a user's robot
into a generated folder.  DESCRIPTION is a planar YAML file, a DH table (YAML with `dh:`), a URDF
file (the chain from its root to --tip LINK; every other movable joint locked, at 0 unless --lock
gives a value) or the small YAML file beside a URDF that names its tip and locked joints (`urdf:`,
derive/spatial/urdf_options.py).  docs/robots.md and docs/spatial.md.

Without --out the folder is the cache entry that ``rrarm.Robot.load("DESCRIPTION")`` looks up:
$XDG_CACHE_HOME/rrarm/robots/<first 16 hex digits of the description's sha256>/ (default
~/.cache; the same rule as rrarm/model/generated.py).

The output folder follows the rules of rrarm-sim's (rrfiles/outdir.py, one implementation): the
folder gets a marker `.rrarm-run` (tool rrarm-derive) listing its files, and an existing folder is
replaced only when it is empty or a robot folder that rrarm-derive wrote (nothing in it beyond
what its marker lists); "", the current folder or one above it, the home folder, a symbolic link,
a file, and any folder inside the installed rrarm, derive or rrfiles packages or the checkout's
generated/ (the shipped robots) are refused before any work.  The robot is written into a hidden
folder beside the target and swapped into place under a lock, so concurrent derivations of one
robot follow one another and nothing is ever half-written.

Exit codes: 0 derived; 2 bad input (one line naming the file and the field, nothing written), an
unusable --out or a write error; 130 / 143 / 129 interrupted by SIGINT / SIGTERM / SIGHUP (one
line, nothing left behind).
"""
from __future__ import annotations

import argparse
import hashlib
import importlib.util
import math
import os
import sys
import time
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT = 0, 2
ROOT = Path(__file__).resolve().parent.parent


def cache_folder(description: bytes) -> Path:
    """The cache entry of a description file's bytes (rrarm.model.generated.user_cache_folder)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rrarm" / "robots" / hashlib.sha256(description).hexdigest()[:16]


def protected_folders() -> list[Path]:
    """Folders rrarm-derive never writes into: the installed packages (found without importing
    rrarm, which derive may not import) and the checkout's generated/, the shipped robots."""
    folders = [Path(__file__).resolve().parent, ROOT / "generated"]
    for package in ("rrarm", "rrfiles"):
        spec = importlib.util.find_spec(package)
        if spec is not None and spec.submodule_search_locations:
            folders += [Path(p) for p in spec.submodule_search_locations]
    return [f for f in folders if f.exists()]


def parse_locks(values: list[str] | None, source) -> dict:
    """--lock JOINT=VALUE (repeatable) as {joint: value}."""
    from .inputs import fail, shown
    locks: dict[str, float] = {}
    for text in values or []:
        name, sep, value = text.partition("=")
        if not sep or not name.strip():
            fail(source, "--lock", f"expected JOINT=VALUE, got {shown(text)}")
        name = name.strip()
        try:
            number = float(value)
        except ValueError:
            fail(source, f"--lock {name}", f"must be a number [rad or m], got {shown(value)}")
        if not math.isfinite(number):
            fail(source, f"--lock {name}", f"must be finite, got {shown(value)}")
        if name in locks:
            fail(source, f"--lock {name}", "is given twice")
        locks[name] = number
    return locks


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rrarm-derive", description="Derive a robot description into generated "
                                 "code (H, C, G, D, Y, base parameters, kinematics).")
    ap.add_argument("description", help="robot description: YAML (planar, a DH table, or the options of a URDF) "
                                        "or URDF")
    ap.add_argument("--tip", help="URDF only: the tip link of the serial chain")
    ap.add_argument("--lock", action="append", metavar="JOINT=VALUE",
                    help="URDF only: hold a joint at VALUE [rad or m] (repeatable; every joint off the chain is "
                         "held, at 0 unless given here)")
    # A str, not a Path: Path("") is Path("."), and --out "" must be refused, not read as ".".
    ap.add_argument("--out", help="output folder (default: the rrarm cache, where Robot.load finds it)")
    return ap


def main(argv=None) -> int:
    from rrfiles.interrupts import run_interruptibly

    def interrupted(name: str, code: int) -> int:
        print(f"rrarm-derive: interrupted ({name})", file=sys.stderr)
        return code
    return run_interruptibly(lambda: _main(argv), interrupted)


def adopt_old_cache_entry(folder: Path) -> None:
    """A cache entry written before robot folders carried a marker (a manifest.json, no marker) is
    rrarm's by construction -- the cache is keyed by the description's bytes and no one else writes
    there -- so it gets the marker of its files and is replaced like any folder of rrarm-derive's.
    Anything else (a marker of another tool, no manifest) is left to the usual refusal."""
    from rrfiles.outdir import MARKER, ROBOT_TOOL, write_marker
    if folder.is_dir() and not folder.is_symlink() and (folder / "manifest.json").is_file() \
            and not (folder / MARKER).exists():
        write_marker(folder, ROBOT_TOOL, robot=None, adopted=True)


def _error(line: str) -> int:
    print(f"error: {line}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _main(argv) -> int:
    from rrfiles.interrupts import signals_deferred
    from rrfiles.outdir import ROBOT_TOOL, OutDirError, Stage, reason, resolve_target, write_marker

    from .inputs import DescriptionError, read_text
    args = _parser().parse_args(argv)
    path = Path(args.description)
    try:
        if args.description == "":
            raise DescriptionError('"": no description file given')
        desc = _load(path, args)
        description = read_text(path, "robot description").encode("utf-8")     # what was read, bounded
    except DescriptionError as exc:
        return _error(str(exc))
    raw = args.out if args.out is not None else str(cache_folder(description))
    shown = raw.rstrip("/") or raw
    try:
        if args.out is None:
            adopt_old_cache_entry(Path(raw))
        target = resolve_target(raw, shown, ROBOT_TOOL, protected=protected_folders())
    except (OutDirError, OSError) as exc:
        return _error(f"{path}: --out: {reason(exc, shown)}")

    from .write import write_robot
    print(f"deriving {desc.name} ({desc.n} joints, theta {desc.theta}) ...", file=sys.stderr)
    if getattr(desc, "notice", ""):
        print(desc.notice, file=sys.stderr)
    t0 = time.perf_counter()
    stage = None
    try:
        try:
            with signals_deferred():
                stage = Stage(target, ROBOT_TOOL)
            n_funcs = write_robot(desc, description, stage.run, command=f"rrarm-derive {path.name}")
            write_marker(stage.run, ROBOT_TOOL, robot=desc.name)
            stage.install(shown)
        except (OutDirError, OSError) as exc:
            return _error(f"{path}: --out: {reason(exc, shown)}")
        except ArithmeticError as exc:          # derive/spatial/base.py: no exact combinations found
            return _error(f"{path}: base parameters: {exc}")
    finally:
        if stage is not None:
            stage.discard()
    try:
        print(f"derived {desc.name}: {n_funcs} functions -> {shown}/ in {time.perf_counter() - t0:.1f} s")
    except OSError:                           # stdout closed: the folder is in place
        pass
    return EXIT_OK


def _load(path: Path, args):
    from .description import load_description
    from .inputs import DescriptionError
    lock = parse_locks(args.lock, path)
    if args.tip is not None and not args.tip:
        raise DescriptionError(f"{path}: --tip: give a link name")
    return load_description(path, tip=args.tip, lock=lock)


if __name__ == "__main__":
    raise SystemExit(main())
