"""rrarm-sweep SWEEP.yaml [--out DIR] [--scheduler ADDRESS] [--resume]: run a sweep (docs/sweeps.md)
-- a base scenario over a grid of values or Monte-Carlo draws, every run on Dask -- and write
into DIR (default runs/<sweep name>/) chunks/*.parquet as the chunks finish, then table.parquet,
table.csv, summary.json (a file with binned:) and figures/*.png.

Exit codes: 0 done (diverged and refused runs are rows of the table, not failures); 2 bad input
(one line naming the file and the field, before any run starts and with nothing written): the
sweep file, its base scenario, the plan (an unknown dotted path, an empty range, a physical
parameter whose values reach zero or below, too many runs, a metric no run can have, runs the
parser would all refuse), --workers above the cores, --out (not rrarm's, or in use by another
sweep), a scheduler that does not answer or is not a Dask scheduler, a --resume of a folder
whose inputs changed; 1 chunks that could not be computed (a worker lost: the others are
written, --resume computes the rest); 128 + the signal number when interrupted (the chunks
written stay; --resume continues from them).

The folder follows rrfiles.outdir's rules (never a folder of the user's, no links, not the
current or home folder) and is locked for the whole command (outdir.FolderLock: a second sweep
into it is refused at once): a new sweep replaces an earlier rrarm folder in one swap before its
first run; the marker lists every file a sweep of the plan may write, whatever the flags, so the
folder stays recognisably rrarm's while chunks are added one atomic rename at a time.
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
    ap.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster (default and "
                                                             "most: the cores this process may use)")
    ap.add_argument("--oversubscribe", action="store_true", help="allow --workers above the number of cores")
    ap.add_argument("--resume", action="store_true", help="continue an interrupted sweep: skip the chunks written")
    ap.add_argument("--yes", action="store_true", help="allow more runs than the default limit (10000)")
    ap.add_argument("--dry-run", action="store_true", help="check the sweep and print its plan; run nothing")
    ap.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def main(argv=None) -> int:
    from rrfiles.interrupts import run_interruptibly
    from rrarm.cli.streams import one_line_warnings
    state = {}

    def body() -> int:
        with one_line_warnings():
            return _main(argv, state)

    def interrupted(name: str, code: int) -> int:
        folder = state.get("folder")
        where = ""
        if folder is not None and folder.path.is_dir():
            where = (f"; {folder.chunks_written()} of {len(folder.plan.chunks)} chunks are in "
                     f"{state['shown']}/chunks, --resume continues")
        print(f"rrarm-sweep: interrupted ({name}){where}", file=sys.stderr)
        return code
    return run_interruptibly(body, interrupted)


def _error(line: str) -> int:
    print(f"error: {line}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _main(argv, state: dict) -> int:
    args = _parser().parse_args(argv)
    from rrfiles.outdir import FolderLock, OutDirError, reason, resolve_target
    from rrarm.sweep.execute import usable_cores
    from rrarm.sweep.folder import SweepFolder
    from rrarm.sweep.plan import make_plan
    from rrarm.sweep.spec import SweepError
    if args.workers is not None and args.workers < 1:
        return _error(f"{args.sweep}: --workers: must be at least 1, got {args.workers}")
    cores = usable_cores()
    if args.workers is not None and args.workers > cores and not args.oversubscribe:
        return _error(f"{args.sweep}: --workers: at most the {cores} cores this process may use, got {args.workers} "
                      "(each worker is a process of its own, ~100 MB; --oversubscribe starts more anyway)")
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
    lock = None
    try:
        target = resolve_target(raw, shown)
        lock = FolderLock(target, shown, "rrarm-sweep")     # held to the end: one sweep per folder
        return _locked_main(args, plan, SweepFolder(target, plan), target, shown, state)
    except (OutDirError, OSError) as exc:         # an unwritable --out, a full disk: one line
        return _error(f"{args.sweep}: --out: {reason(exc, shown)}")
    finally:
        if lock is not None:
            lock.release()


def _locked_main(args, plan, folder, target: Path, shown: str, state: dict) -> int:
    from rrarm.sweep.inputs import changed_inputs
    recorded = folder.recorded() if target.is_dir() else None
    resuming = args.resume and recorded is not None
    if args.resume and recorded is None:
        why = "holds no sweep plan" if target.is_dir() else "does not exist"
        print(f"warning: --resume: {shown} {why}; the sweep starts from its first run", file=sys.stderr)
    if resuming and recorded["digest"] != plan.digest:
        changed = changed_inputs(recorded.get("inputs"), plan.inputs)
        what = "; ".join(changed) if changed else "the plan (its runs, chunks or metrics)"
        return _error(f"{args.sweep}: --resume: {shown} holds a sweep of another plan, changed since: {what}; "
                      "run without --resume to start it over")
    from rrarm.sweep.execute import SchedulerError, connect
    address = args.scheduler or plan.cluster
    try:
        client, cluster = connect(address, args.workers)
    except SchedulerError as exc:
        return _error(f"{args.sweep}: {'--scheduler' if args.scheduler else 'cluster'}: {exc}")
    try:
        state["folder"] = folder if resuming else None
        if not resuming:
            _start(folder, target, shown)
            state["folder"] = folder
        _marker(folder)
        failed = _execute(plan, folder, client, progress=not args.no_progress and sys.stderr.isatty())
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
    return _finish(plan, folder, args, shown)


def _start(folder, target: Path, shown: str) -> None:
    """A new sweep folder holding plan.json and the marker, swapped in place of an earlier run
    (under the folder's lock, which the caller holds)."""
    from rrfiles.outdir import Stage
    from rrfiles.interrupts import signals_deferred
    from rrarm.sweep.folder import SweepFolder
    stage = None
    try:
        with signals_deferred():
            stage = Stage(target)
        staged = SweepFolder(stage.run, folder.plan)
        staged.write_plan()
        _marker(staged)
        stage.install(shown, held=True)
    finally:
        if stage is not None:
            stage.discard()


def _marker(folder) -> None:
    """rrfiles.outdir's marker, listing every file a sweep of this plan may write, whatever the
    flags (--no-figures, --resume: figures written by an earlier run of the plan stay listed),
    temporaries included -- so the folder is rrarm's in every state it can be left in."""
    from rrarm import __version__
    from rrfiles.outdir import MARKER, RUN_TOOL
    from rrarm.sweep.folder import atomic_write, temp_name
    names = folder.files() + [temp_name(MARKER)]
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
