"""python -m derive [ROBOT.yaml ...] [--out DIR]: derive robots and write their generated folders.

Without a file: every shipped description robots/*.yaml into generated/<name>/ (`make derive`).
With files: each into DIR/<name>/ (default generated/).  Users' robots: rrarm-derive (derive/cli.py).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .description import DescriptionError, load_description
from .write import write_robot

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "robots"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    ap.add_argument("robots", nargs="*", type=Path, help="description files (default: robots/*.yaml)")
    ap.add_argument("--out", type=Path, default=ROOT / "generated", help="parent folder (default: generated/)")
    args = ap.parse_args(argv)
    files = args.robots or sorted(ROBOTS.glob("*.yaml"))
    try:
        descriptions = [(path, load_description(path)) for path in files]
    except DescriptionError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    init = args.out / "__init__.py"
    if not init.exists():
        init.write_text('"""The generated robot folders (package data of rrarm; written by `make derive`)."""\n')
    for path, desc in descriptions:
        t0 = time.perf_counter()
        n_funcs = write_robot(desc, path.read_bytes(), args.out / desc.name)
        print(f"derived {desc.name} ({desc.n} links, theta {desc.theta}): {n_funcs} functions -> "
              f"{args.out / desc.name} in {time.perf_counter() - t0:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
