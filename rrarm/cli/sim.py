"""rrarm-sim SCENARIO.yaml [--out DIR]: run a scenario, write timeseries.csv, metrics.json and the
figures into DIR (default runs/<scenario name>/), print a metrics table.  --animate adds
animation.gif (the arm moving; written into the same hidden folder, so listed in the marker).

Exit codes: 0 success; 2 bad input or an unusable --out (one line on stderr naming the file and
the field, nothing written), including a write that fails (disk full: the errno text); 3 the
simulation diverged (the time is printed, nothing written); 4 with --check, an `expect:` bound of
the scenario failed (one line on stderr per failed bound; the outputs are written, they show
why); 128 + the signal number when
interrupted (130 SIGINT, 143 SIGTERM, 129 SIGHUP; one line on stderr; a signal ignored at start,
as `nohup` does SIGHUP, stays ignored).  A summary table that cannot be printed is one warning
line and exit 0: the outputs are complete by then.  Any other exception is a bug and keeps its
traceback, but the temporary folder is removed first.

The rules that keep the user's files safe (rrfiles/outdir.py):
- rrarm writes a marker `.rrarm-run` into every run folder, listing the files of the run.  An
  existing DIR is replaced only if it is empty or holds the marker and nothing it does not
  list; otherwise exit 2 and nothing is touched.  DIR may not be "", the current folder or a
  parent of it, the home folder or a parent of it, the root, a file, or a symbolic link (even
  one to a run folder: name the folder itself).  All of this is checked before the simulation.
- The run is written into a hidden folder `.DIR.XXXXXXXX` beside DIR, and swapped into place
  (atomically where the file system can) as the last step before the summary is printed, under
  a lock `.DIR.rrarm-lock` (removed again) so that concurrent runs onto DIR follow one another.  The
  summary text is rendered before the swap, so nothing after it can fail but printing.
- Every exit path removes the hidden folder; an earlier run in DIR stays as it was unless the
  swap happened.  SIGTERM and SIGHUP raise like SIGINT does, so that cleanup runs; a signal
  during the swap is held back until the swap is complete.  (SIGKILL cannot be caught: it may
  leave the hidden folder, never a half-replaced DIR.)
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_CHECK_FAILED = 0, 2, 3, 4
EXIT_CODES = """exit codes:
  0    success
  2    bad input, an unusable --out or a failed write: one line on stderr naming the
       file and the field; nothing written
  3    the simulation diverged (the time is printed); nothing written
  4    --check: an expect: bound failed (one line on stderr per failed bound); outputs written
  130, 143, 129  interrupted by SIGINT, SIGTERM, SIGHUP; nothing written"""


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rrarm-sim", description="Run an rrarm scenario file.", epilog=EXIT_CODES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="?", type=Path, help="scenario YAML file")
    # A str, not a Path: Path("") is Path("."), and --out "" must be refused, not read as ".".
    ap.add_argument("--out", help="output folder (default: runs/<scenario name>/); replaced only if an "
                                  "earlier rrarm-sim run wrote it")
    ap.add_argument("--t-final", type=float, help="override the scenario's horizon [s]")
    ap.add_argument("--max-memory", type=float, metavar="MB",
                    help="memory budget for the stored samples (default: rrarm.sim.limits.MAX_MEMORY_MB)")
    ap.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    ap.add_argument("--check", action="store_true", help="exit 4 when an expect: bound of the scenario fails "
                                                        "(one line on stderr per failed bound)")
    ap.add_argument("--animate", action="store_true", help="also write animation.gif, the arm moving "
                                                          "(at most 200 frames; rrarm.analysis.animation)")
    ap.add_argument("--no-progress", action="store_true", help="no live progress display (bar, spinner); "
                                                                "the one-line messages stay")
    ap.add_argument("--schema", action="store_true", help="print the scenario JSON Schema and exit")
    return ap


def command() -> int:
    """The console entry point (`rrarm-sim`): main() under few collections, the objects frozen at
    exit (rrarm.cli.collector), before the default thresholds come back.  Tests and other
    callers use main()."""
    from rrarm.cli.collector import few_collections, frozen_at_exit
    with few_collections():
        return frozen_at_exit(main())


def main(argv=None) -> int:
    from rrfiles.interrupts import run_interruptibly
    from rrarm.cli.streams import one_line_warnings
    state = {}                                       # what the message on a signal needs to know

    def body() -> int:
        with one_line_warnings():
            return _main(argv, state)

    def interrupted(name: str, code: int) -> int:
        # A signal during the swap is held back until it is complete: then say so.
        stage = state.get("stage")
        done = f"; {state['shown']} was written" if stage is not None and stage.installed else ""
        print(f"rrarm-sim: interrupted ({name}){done}", file=sys.stderr)
        return code
    return run_interruptibly(body, interrupted)


def _main(argv, state: dict) -> int:
    args = _parser().parse_args(argv)
    if args.schema:
        from rrarm.cli.streams import print_or_quiet
        from rrarm.scenario.schema import Scenario
        print_or_quiet(json.dumps(Scenario.model_json_schema(), indent=2))   # `--schema | head` is fine
        return EXIT_OK
    if args.scenario is None:
        _parser().print_usage(sys.stderr)
        print("rrarm-sim: error: a scenario file is required", file=sys.stderr)
        return EXIT_BAD_INPUT

    from rrfiles.outdir import OutDirError, reason, resolve_target
    from rrarm.scenario.schema import ScenarioError, load_scenario
    try:
        scenario = load_scenario(args.scenario, max_memory_mb=args.max_memory)
        if args.t_final is not None:
            from rrarm.sim.grid import GridError, check_horizon
            try:
                check_horizon(args.t_final, scenario.simulation.output_dt)    # the grid rule of rrarm.sim.grid
            except GridError as exc:
                raise ScenarioError(f"{args.scenario}: --t-final: {exc}") from None
            scenario = scenario.with_horizon(args.t_final)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    raw = args.out if args.out is not None else os.path.join("runs", scenario.name)
    state["shown"] = shown = raw.rstrip("/") or raw
    try:
        target = resolve_target(raw, shown)
    except (OutDirError, OSError) as exc:            # OSError: an unreadable existing folder
        print(f"error: {args.scenario}: --out: {reason(exc, shown)}", file=sys.stderr)
        return EXIT_BAD_INPUT

    from rrarm.scenario.runner import prepare
    from rrarm.stability.verify import verify_warning
    prepare(scenario)                # the first run's compiles at once, before the checks that use them
    if (warning := verify_warning(scenario)) is not None:
        print(f"warning: {warning}", file=sys.stderr)
    from rrfiles.outdir import FolderLock
    try:
        # Held to the end: a folder another command is writing (a sweep, a second rrarm-sim) is
        # refused at once, not waited for after the whole run.
        lock = FolderLock(target, shown, "rrarm-sim")
    except (OutDirError, OSError) as exc:
        print(f"error: {args.scenario}: --out: {reason(exc, shown)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return _run(args, scenario, target, shown, state)
    finally:
        lock.release()


def _run(args, scenario, target: Path, shown: str, state: dict) -> int:
    from rrfiles.interrupts import signals_deferred
    from rrfiles.outdir import OutDirError, Stage, reason, write_marker
    from rrarm.analysis.report import failed_expectations, summary, write_outputs
    from rrarm.scenario.runner import run_scenario
    from rrarm.sim.simulate import SimulationDiverged
    stage = workers = None
    try:
        # Created before the run, so an unusable --out fails at once; signals wait until the
        # stage is known to the `finally` below.
        try:
            with signals_deferred():
                state["stage"] = stage = Stage(target)
        except OSError as exc:
            print(f"error: {args.scenario}: --out: {reason(exc, shown)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        try:
            if args.animate:             # a drawing that cannot be made fails before the long run
                _preview_animation(scenario, stage.path)
            if not args.no_figures:      # forked now, they import matplotlib while the run goes on
                from rrarm.analysis.figure_workers import FigureWorkers
                workers = FigureWorkers.start(scenario, stage.run)
            from rrarm.model import progress
            # --no-progress: no live display anywhere (the run's bar, a compile's spinner); the
            # lines that say what happens (a first compile's) stay, terminal or not.
            with progress.disabled(args.no_progress):
                results = run_scenario(scenario, progress=progress.live(sys.stderr))
        except SimulationDiverged as exc:
            print(f"error: {args.scenario}: {exc}", file=sys.stderr)
            return EXIT_DIVERGED
        try:
            rendered = []                # the summary, rendered while timeseries.csv is written
            report = write_outputs(scenario, results, stage.run, figures=not args.no_figures, workers=workers,
                                   meanwhile=lambda report: rendered.append(_render(summary, scenario, report)))
            if args.animate:             # before the marker, which lists every file of the run
                from rrarm.analysis.animation import write_animations
                write_animations(results, stage.run, warn=False)    # warned by the preview
            write_marker(stage.run, scenario=scenario.name)
            text, failure = rendered[0]
            failed = failed_expectations(report, args.scenario) if args.check else []
            stage.install(shown, held=True)             # the last step that changes any file
        except (OutDirError, OSError) as exc:
            print(f"error: {args.scenario}: --out: {reason(exc, shown)}", file=sys.stderr)
            return EXIT_BAD_INPUT
    finally:
        if workers is not None:          # any that are left (the run diverged, a signal): killed
            workers.stop()
        if stage is not None:
            stage.discard()
    _print(text, failure, shown)
    for line in failed:
        print(line, file=sys.stderr)
    return EXIT_CHECK_FAILED if failed else EXIT_OK


def _preview_animation(scenario, folder: Path) -> None:
    """--animate drawn on a preview of the run (rrarm.scenario.preview: a few samples, nothing
    compiled) into `folder` (the stage, not the run) and removed: whatever the drawing cannot do
    is found before the whole horizon is simulated.  A run without an arm is one warning line here."""
    from rrarm.analysis.animation import write_animations
    from rrarm.scenario.preview import run_preview
    preview = folder / "animation-preview"
    preview.mkdir()
    try:
        write_animations(run_preview(scenario), preview)
    finally:
        for path in preview.iterdir():
            path.unlink()
        preview.rmdir()


def _render(summary, scenario, report) -> tuple:
    """(text, None), or (None, one line) when the table cannot be rendered: the run's outputs
    are complete and worth more than the table, so that is a warning, not a failure."""
    try:
        return summary(scenario, report), None
    except Exception as exc:                 # noqa: BLE001 -- any bug in the table, reported plainly
        return None, f"{type(exc).__name__}: {exc}".splitlines()[0]


def _print(text, failure, shown: str) -> None:
    try:
        if sys.stdout is None:               # started with stdout closed (`>&-`)
            raise OSError("stdout is closed")
        if text is not None:
            print(text)
        print(f"wrote {shown}/")
        sys.stdout.flush()
    except OSError as exc:                   # stdout closed (`| head`): the outputs are in place
        from rrarm.cli.streams import silence_stdout
        failure = failure or exc.strerror or str(exc)
        silence_stdout()
    if failure is not None:
        print(f"warning: the summary could not be printed ({failure}); the outputs in {shown} are complete",
              file=sys.stderr)


if __name__ == "__main__":
    raise SystemExit(main())
