"""The numbers the docs quote about a sweep, regenerated from its table (docs/sweeps.md, "Numbers
in the docs"): every block of a Markdown file between

    <!-- sweep-report TABLE.csv SWEEP.yaml KIND [metrics=m1,m2] -->
    ...
    <!-- end sweep-report -->

is the output of this module for that table (paths relative to the Markdown file), so a claim in
the README cannot drift from the run it rests on.  KIND is

- binned: per metric, the rrarm.sweep.binned table (the sweep file's `binned:` input and edges);
- overall: per controller, each metric's median / max over the ok runs;
- grid: the first metric over a 2-D grid (rows the first axis, columns the second), a run that
  did not finish shown by its status (`diverged 1.89 s`).

    python -m rrarm.sweep.report README.md docs/sweeps.md          # rewrite the blocks
    python -m rrarm.sweep.report --check README.md docs/sweeps.md  # exit 1 if one differs

`make sweep-report` runs the shipped sweeps, copies their tables into docs/data/ and rewrites the
blocks; tests/sweep/test_docs_numbers.py checks them against the committed tables.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import pandas as pd

from rrarm.sweep.binned import markdown, summarise

BLOCK = re.compile(r"(<!-- sweep-report (?P<args>[^>]*?) -->\n)(?P<body>.*?)(<!-- end sweep-report -->)", re.S)


def read_table(path) -> pd.DataFrame:
    """A table.csv as rrarm-sweep wrote it (empty cells are NaN, 'nan' text is not)."""
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def _fmt(x) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.3g}"


def _controllers(table) -> list:
    return list(pd.unique(table["controller"]))


def overall(table, metrics) -> str:
    controllers = _controllers(table)
    ok = table[table["status"] == "ok"]
    rows = ["| controller | " + " | ".join(f"{m} median / max" for m in metrics) + " |",
            "|" + "---|" * (1 + len(metrics))]
    for c in controllers:
        part = ok[ok["controller"] == c]
        cells = []
        for m in metrics:
            v = part[m].dropna()
            cells.append(f"{_fmt(v.median())} / {_fmt(v.max())}" if len(v) else "-")
        rows.append(f"| {c} | " + " | ".join(cells) + " |")
    counts = table["status"].value_counts()
    rows.append("")
    rows.append(f"{len(table)} runs: " + ", ".join(f"{counts[s]} {s}" for s in ("ok", "diverged", "refused", "failed")
                                                  if s in counts) + ".")
    return "\n".join(rows)


def grid(table, metric: str, inputs) -> str:
    (ya, xa) = inputs[:2]
    ys, xs = sorted(pd.unique(table[ya])), sorted(pd.unique(table[xa]))
    rows = [f"| {ya} \\ {xa} | " + " | ".join(f"{x:g}" for x in xs) + " |", "|" + "---|" * (1 + len(xs))]
    for y in ys:
        cells = []
        for x in xs:
            run = table[(table[ya] == y) & (table[xa] == x)].iloc[0]
            if run["status"] == "ok":
                cells.append(_fmt(run[metric]))
            elif run["status"] == "diverged":
                cells.append(f"diverged {run['diverged_at']:.3g} s")
            else:
                cells.append(str(run["status"]))
        rows.append(f"| {y:g} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def render(args: str, folder: Path) -> str:
    """The body of one block: `args` as written after 'sweep-report'."""
    from rrarm.sweep.spec import load_sweep
    words = args.split()
    table_path, sweep_path, kind = folder / words[0], folder / words[1], words[2]
    options = dict(w.split("=", 1) for w in words[3:])
    spec = load_sweep(sweep_path)[0]
    table = read_table(table_path)
    metrics = options["metrics"].split(",") if "metrics" in options else list(spec.metrics)
    if kind == "overall":
        return overall(table, metrics)
    if kind == "grid":
        return grid(table, metrics[0], list(spec.grid))
    if kind == "binned":
        b = spec.binned
        summary = summarise(table, _controllers(table), metrics, b.input, b.edges)
        return "\n\n".join(f"{m}:\n\n{markdown(summary, m)}" for m in metrics)
    raise ValueError(f"unknown sweep-report kind {kind!r} (binned, overall, grid)")


def regenerate(text: str, folder: Path) -> str:
    """The Markdown text with every sweep-report block rendered again."""
    return BLOCK.sub(lambda m: m.group(1) + render(m.group("args"), folder) + "\n" + m.group(4), text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rrarm.sweep.report", description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", type=Path, help="Markdown files with sweep-report blocks")
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 when a block is not up to date")
    args = ap.parse_args(argv)
    stale = []
    for path in args.files:
        text = path.read_text()
        new = regenerate(text, path.parent)
        if new != text:
            stale.append(path)
            if not args.check:
                path.write_text(new)
    for path in stale:
        print(f"{path}: {'out of date' if args.check else 'rewritten'}", file=sys.stderr)
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
