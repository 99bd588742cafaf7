"""rrarm-export SCENARIO --out DIR [--no-reference] [--prefix NAME] [--controller LABEL]: the
scenario's controller as a self-contained C99 library (docs/sampled.md): rrarm_ctrl.h (the API,
documented), rrarm_ctrl.c, PREFIX_math.c/.h (the generated arithmetic), example.c, a Makefile, a
CMakeLists.txt, a ctypes wrapper rrarm_ctrl.py and a README.

The step is the one of rrarm's sampled-data loop at simulation.control.rate (or 1/dt without
`control:`), with the torque limit of control.saturation (or simulation.tau_max), the reference
generator included unless --no-reference (then step takes the reference's signals at t).

Exit codes: 0 written; 2 bad input (one line on stderr: the scenario, a controller that cannot be
exported and why, a bad --prefix, an unusable --out), nothing written; 128 + the signal number when
interrupted.  DIR follows rrarm-sim's rules (rrfiles/outdir.py): its marker `.rrarm-run` lists
the files rrarm wrote, an existing DIR is replaced only when it holds nothing else, the folder is
written beside it and swapped into place at the end.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT = 0, 2
TOOL = "rrarm-export"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=TOOL, description="Export a scenario's controller as a C99 library.")
    ap.add_argument("scenario", type=Path, help="scenario YAML file")
    ap.add_argument("--out", required=True, help="output folder (replaced only if rrarm wrote it)")
    ap.add_argument("--no-reference", action="store_true",
                    help="leave the reference generator out: step takes the reference's signals (q_d, qd_d, qdd_d, ...)")
    ap.add_argument("--prefix", default="rrarm_ctrl", help="prefix of the C names (default rrarm_ctrl)")
    ap.add_argument("--controller", metavar="LABEL", help="which controller of a compare scenario")
    return ap


def main(argv=None) -> int:
    from rrfiles.interrupts import Interrupted, interruption, raising_on_signals
    from rrarm.cli.streams import one_line_warnings
    with raising_on_signals(), one_line_warnings():
        try:
            return _main(argv)
        except (Interrupted, KeyboardInterrupt) as exc:
            name, code = interruption(exc)
            print(f"{TOOL}: interrupted ({name}); nothing was written", file=sys.stderr)
            return code


def _main(argv) -> int:
    args = _parser().parse_args(argv)
    from rrfiles.outdir import OutDirError, Stage, resolve_target, write_marker
    from rrarm.export.build import plan_of
    from rrarm.export.files import render
    from rrarm.export.plan import ExportError
    from rrarm.scenario.schema import ScenarioError, load_scenario
    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    shown = args.out.rstrip("/") or args.out
    try:
        target = resolve_target(args.out, shown, tool=TOOL)
    except (OutDirError, OSError) as exc:
        print(f"error: {args.scenario}: --out: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        plan = plan_of(scenario, args.controller, with_reference=not args.no_reference)
        from rrarm import __version__
        files = render(plan, args.prefix, f"{scenario.name}: {scenario.description or 'exported controller'}",
                       str(args.scenario), __version__)
    except (ExportError, ValueError) as exc:
        print(f"error: {args.scenario}: {str(exc).splitlines()[0]}", file=sys.stderr)
        return EXIT_BAD_INPUT
    stage = None
    try:
        stage = Stage(target, TOOL)
        for name, text in files.items():
            (stage.run / name).write_text(text)
        write_marker(stage.run, TOOL, scenario=scenario.name)
        stage.install(shown)
    except (OutDirError, OSError) as exc:
        reason = f"cannot write {shown}: {exc.strerror or exc}" if isinstance(exc, OSError) else str(exc)
        print(f"error: {args.scenario}: --out: {reason}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        if stage is not None:
            stage.discard()
    print(f"wrote {shown}/: {plan.n} joints, {plan.n_states} states, {len(plan.params)} parameters, period "
          f"{plan.period:.6g} s; build and run the example with: make -C {shown} run")
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
