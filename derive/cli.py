"""rrarm-derive ROBOT.yaml [--out DIR], rrarm-derive ROBOT.urdf --tip LINK [--out DIR]: derive a
user's robot (planar or spatial YAML, or the chain of a URDF from its root to LINK) into a generated folder.

Without --out the folder is the cache entry that ``rrarm.Robot.load("ROBOT.yaml")`` looks up:
$XDG_CACHE_HOME/rrarm/robots/<first 16 hex digits of the description's sha256>/ (default
~/.cache; the same rule as rrarm/model/generated.py).  The folder is written beside its target
and renamed into place, so it is never half-written; an existing --out folder is replaced only
when it is a generated robot folder (it has a manifest.json naming a robot) or empty.

Exit codes: 0 derived; 2 bad input (one line naming the file and the field, nothing written).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from .description import DescriptionError, description_hash, load_description

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def cache_folder(description_path: Path) -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rrarm" / "robots" / description_hash(description_path)[:16]


def _replaceable(folder: Path) -> bool:
    if not folder.exists():
        return True
    if not folder.is_dir() or folder.is_symlink():
        return False
    entries = list(folder.iterdir())
    if not entries:
        return True
    try:
        return "robot" in json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError):
        return False


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="rrarm-derive", description="Derive a robot description into "
                                 "generated code (H, C, G, D, Y, base parameters, kinematics).")
    ap.add_argument("description", type=Path, help="robot description (YAML: planar, or spatial with a DH table; or URDF)")
    ap.add_argument("--tip", help="URDF only: the tip link of the serial chain")
    ap.add_argument("--out", type=Path, help="output folder (default: the rrarm cache, where Robot.load finds it)")
    args = ap.parse_args(argv)
    try:
        if args.tip is not None and args.description.suffix.lower() != ".urdf":
            raise DescriptionError(f"{args.description}: --tip: only for a URDF file")
        desc = load_description(args.description, tip=args.tip)
        out = args.out if args.out is not None else cache_folder(args.description)
        if str(args.out) in ("", "."):
            raise DescriptionError(f"{args.description}: --out: give a folder of its own, not '{args.out}'")
        if not _replaceable(out):
            raise DescriptionError(f"{args.description}: --out: {out} exists and is not a generated robot "
                                   "folder; choose another folder")
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except DescriptionError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"error: {args.description}: --out: cannot write {args.out}: {exc.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT

    from .write import write_robot
    t0 = time.perf_counter()
    try:
        print(f"deriving {desc.name} ({desc.n} links, theta {desc.theta}) ...", file=sys.stderr)
        n_funcs = write_robot(desc, args.description.read_bytes(), tmp,
                              command=f"rrarm-derive {args.description.name}")
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError):
            print(f"error: {args.description}: --out: cannot write {out}: {exc.strerror or exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if isinstance(exc, KeyboardInterrupt):
            print("rrarm-derive: interrupted", file=sys.stderr)
            return 130
        raise
    print(f"derived {desc.name}: {n_funcs} functions -> {out}/ in {time.perf_counter() - t0:.1f} s")
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
