"""rrarm-sweep SWEEP.yaml [--out DIR] [--scheduler ADDRESS] [--resume]: run a sweep (docs/sweeps.md)
-- a base scenario over a grid of values or Monte-Carlo draws, every run on Dask -- and write
into DIR (default runs/<sweep name>/) chunks/*.parquet as the chunks finish, then table.parquet,
table.csv and figures/*.png.

Exit codes: 0 done (diverged and refused runs are rows of the table, not failures); 2 bad input
(one line naming the file and the field, before any run starts and with nothing written): the
sweep file, its base scenario, the plan (an unknown dotted path, an empty range, a physical
parameter whose values reach zero or below, too many runs), --out, a scheduler that does not
answer; 1 chunks that could not be computed (a worker lost: the others are written, --resume
computes the rest); 128 + the signal number when interrupted (the chunks written stay; --resume
continues from them).

The folder follows rrfiles.outdir's rules (never a folder of the user's, no links, not the
current or home folder): a new sweep replaces an earlier rrarm folder in one swap before its
first run; the marker lists every file the sweep may write, so the folder stays recognisably
rrarm's while chunks are added one atomic rename at a time.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rrarm-sweep", description="Run a sweep of an rrarm scenario on Dask.")
    ap.add_argument("sweep", type=Path, help="sweep YAML file")
    ap.add_argument("--out", help="output folder (default: runs/<sweep name>/)")
    ap.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (default: the file's cluster: "
                                                            "key, else a local cluster on all cores)")
    ap.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster (default: cores)")
    ap.add_argument("--resume", action="store_true", help="continue an interrupted sweep: skip the chunks written")
    ap.add_argument("--yes", action="store_true", help="allow more runs than the default limit (10000)")
    ap.add_argument("--dry-run", action="store_true", help="check the sweep and print its plan; run nothing")
    ap.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def main(argv=None) -> int:
    from rrfiles.interrupts import Interrupted, interruption, raising_on_signals
    from rrarm.cli.streams import one_line_warnings
    state = {}
    with raising_on_signals(), one_line_warnings():
        try:
            return _main(argv, state)
        except (Interrupted, KeyboardInterrupt) as exc:
            name, code = interruption(exc)
            folder = state.get("folder")
            where = ""
            if folder is not None and folder.path.is_dir():
                where = (f"; {folder.chunks_written()} of {len(folder.plan.chunks)} chunks are in "
                         f"{state['shown']}/chunks, --resume continues")
            print(f"rrarm-sweep: interrupted ({name}){where}", file=sys.stderr)
            return code


def _error(line: str) -> int:
    print(f"error: {line}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _main(argv, state: dict) -> int:
    args = _parser().parse_args(argv)
    from rrfiles.outdir import OutDirError, reason, resolve_target
    from rrarm.sweep.folder import SweepFolder
    from rrarm.sweep.plan import make_plan
    from rrarm.sweep.spec import SweepError
    if args.workers is not None and args.workers < 1:
        return _error(f"{args.sweep}: --workers: must be at least 1, got {args.workers}")
    try:
        plan = make_plan(args.sweep, yes=args.yes)
    except SweepError as exc:
        return _error(str(exc))
    if args.dry_run:
        print(f"{plan.name}: {len(plan.runs)} runs ({', '.join(plan.controllers)}) in {len(plan.chunks)} chunks; "
              f"inputs {', '.join(plan.input_columns)}; metrics {', '.join(plan.metrics)}")
        return EXIT_OK
    raw = args.out if args.out is not None else os.path.join("runs", plan.name)
    state["shown"] = shown = raw.rstrip("/") or raw
    try:
        target = resolve_target(raw, shown)
    except (OutDirError, OSError) as exc:
        return _error(f"{args.sweep}: --out: {exc}")
    folder = SweepFolder(target, plan)
    recorded = folder.recorded_digest() if target.is_dir() else None
    resuming = args.resume and recorded is not None
    if resuming and recorded != plan.digest:
        return _error(f"{args.sweep}: --resume: {shown} holds a sweep of another plan (the sweep file or its base "
                      "scenario changed); run without --resume to start it over")

    from rrarm.sweep.execute import SchedulerError, connect
    address = args.scheduler or plan.cluster
    try:
        client, cluster = connect(address, args.workers)
    except SchedulerError as exc:
        return _error(f"{args.sweep}: {'--scheduler' if args.scheduler else 'cluster'}: {exc}")
    try:
        state["folder"] = folder if resuming else None
        if not resuming:
            _start(folder, target, shown, args)
            state["folder"] = folder
        _marker(folder, args)
        failed = _execute(plan, folder, client, progress=not args.no_progress and sys.stderr.isatty())
    except (OutDirError, OSError) as exc:         # an unwritable --out, a full disk: one line
        return _error(f"{args.sweep}: --out: {reason(exc, shown)}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if failed:
        for chunk_id, why in failed:
            print(f"error: {args.sweep}: chunk {chunk_id} was not computed: {why}", file=sys.stderr)
        print(f"error: {len(failed)} of {len(plan.chunks)} chunks missing; rrarm-sweep {args.sweep} --resume "
              "computes them", file=sys.stderr)
        return EXIT_FAILED
    try:
        return _finish(plan, folder, args, shown)
    except OSError as exc:
        return _error(f"{args.sweep}: --out: {reason(exc, shown)}")


def _start(folder, target: Path, shown: str, args) -> None:
    """A new sweep folder holding plan.json and the marker, swapped in place of an earlier run."""
    from rrfiles.outdir import Stage
    from rrfiles.interrupts import signals_deferred
    from rrarm.sweep.folder import SweepFolder
    stage = None
    try:
        with signals_deferred():
            stage = Stage(target)
        staged = SweepFolder(stage.run, folder.plan)
        staged.write_plan()
        _marker(staged, args)
        stage.install(shown)
    finally:
        if stage is not None:
            stage.discard()


def _marker(folder, args) -> None:
    """rrfiles.outdir's marker, listing every file the sweep may write (temporaries included)."""
    from rrarm import __version__
    from rrfiles.outdir import MARKER, RUN_TOOL
    from rrarm.sweep.figures import figure_names
    from rrarm.sweep.folder import atomic_write, temp_name
    names = folder.files(() if args.no_figures else figure_names(folder.plan)) + [temp_name(MARKER)]
    text = json.dumps({"tool": RUN_TOOL, "version": __version__, "scenario": folder.plan.name,
                       "sweep": folder.plan.digest, "files": sorted(names)}, indent=1) + "\n"
    atomic_write(folder.path / MARKER, lambda p: p.write_text(text))


def _execute(plan, folder, client, progress: bool) -> list:
    from rrarm.sweep.execute import execute
    if not progress:
        return execute(plan, folder, client)
    from rich.markup import escape
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
    with Progress(TextColumn(f"[bold]{escape(plan.name)}"), BarColumn(), MofNCompleteColumn(), TextColumn("runs"),
                  TimeRemainingColumn(), transient=True) as bar:
        task = bar.add_task(plan.name, total=len(plan.runs))
        return execute(plan, folder, client, advance=lambda n: bar.advance(task, n))


def _finish(plan, folder, args, shown: str) -> int:
    from rrarm.sweep.figures import write_figures
    from rrarm.sweep.table import summary
    table = folder.table()
    folder.write_tables(table)
    if not args.no_figures:
        write_figures(plan, table, folder.path)
    try:
        print(summary(plan, table))
        print(f"wrote {shown}/")
    except OSError:
        pass
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
