"""rrarm-tune: PID gains (paper eq. 27) per joint for a crossover frequency and a phase margin
(rrarm.stability.tuning, docs/tuning.md), compared with the paper's Table II on the same plant.

    rrarm-tune [--plant linear] --bandwidth 10 --phase-margin 60 --N 100
    rrarm-tune --robot rr --q0 0.3,0.5 --bandwidth 10 --phase-margin 60 --json tuned.json
    rrarm-tune --bandwidth 10 --scenario scenarios/pid.yaml --write pid_tuned.yaml

--plant linear: eq. 25 per joint (2 joints, or the joints of --scenario's robot); --robot NAME
(implies --plant arm): the robot linearised at the rest point --q0 (default zeros).  --write
copies --scenario with the tuned gains (rrarm.stability.tuned_scenario); --json writes the
numbers.  Neither replaces an existing file without --force; both are written to a temporary
file first and moved into place only when everything succeeded.

Exit codes: 0 tuned; 2 bad input -- an option out of range, an unknown robot, a q0 of the wrong
size, an unreachable target, a scenario that does not load, an unwritable output (one line on
stderr naming the option, nothing written); 128 + the signal number when interrupted.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT = 0, 2


class _UsageError(Exception):
    """argparse's own errors (an unknown option, a value that is not a number), as one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _UsageError(message)


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="rrarm-tune", description="PID gains (eq. 27) for a crossover frequency and a "
                 "phase margin, compared with Table II.")
    ap.add_argument("--plant", choices=("linear", "arm"), help="eq. 25 per joint (default), or a robot "
                    "linearised at --q0 (--robot, default rr)")
    ap.add_argument("--robot", help="a robot (shipped name or generated folder); implies --plant arm")
    ap.add_argument("--q0", help="rest point of the linearisation, comma-separated, n values (default zeros); "
                    "a leading minus needs =: --q0=-1.2,0.4")
    ap.add_argument("--bandwidth", type=float, default=10.0, help="crossover frequency w_c [rad/s] (default 10)")
    ap.add_argument("--phase-margin", type=float, default=60.0, help="phase margin [deg], in (0, 90) (default 60)")
    ap.add_argument("--N", type=float, default=100.0, help="derivative filter coefficient of eq. 27 (default 100)")
    ap.add_argument("--ti-td", type=float, default=4.0, help="Ti/Td, the ratio fixed by choice (default 4)")
    ap.add_argument("--scenario", type=Path, help="scenario whose pid/hybrid controller takes the gains (with --write)")
    ap.add_argument("--write", type=Path, metavar="OUT.yaml", help="write the copy of --scenario here")
    ap.add_argument("--json", type=Path, metavar="FILE", help="write the numbers as JSON")
    ap.add_argument("--force", action="store_true", help="replace an existing --write / --json file")
    return ap


def main(argv=None) -> int:
    from rrfiles.interrupts import Interrupted, interruption, raising_on_signals
    from rrarm.cli.streams import one_line_warnings
    with raising_on_signals(), one_line_warnings():
        try:
            return _main(argv)
        except _UsageError as exc:
            print(f"rrarm-tune: error: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except (Interrupted, KeyboardInterrupt) as exc:
            name, code = interruption(exc)
            print(f"rrarm-tune: interrupted ({name}); nothing written", file=sys.stderr)
            return code


def _q0(text: str | None, robot) -> "list[float]":
    if text is None:
        return [0.0] * robot.n
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--q0: must be {robot.n} comma-separated numbers, got {text!r}") from None
    if len(values) != robot.n:
        raise ValueError(f"--q0: robot {robot.name} has {robot.n} joints, got {len(values)} values")
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"--q0: must be finite, got {text!r}")
    return values


def _plants(args, scenario):
    """(plants, description, linearisation or None); ValueError naming the option.  With a
    scenario: the linear plant takes its a1, a0, b when the scenario's plant is linear, and its
    number of joints."""
    from rrarm.stability.plant_models import linear_plant_joints, linearise_arm
    arm = args.plant == "arm" or args.robot is not None
    if args.plant == "linear" and args.robot is not None:
        raise ValueError("--robot: only with --plant arm (the linear plant is eq. 25 per joint)")
    kind = None if scenario is None else scenario.plant.kind
    if kind is not None and kind != ("arm" if arm else "linear"):
        print(f"warning: --scenario: its plant is {kind!r}, the gains are tuned on the "
              f"{'linearised arm' if arm else 'linear plant'}", file=sys.stderr)
    if not arm:
        if args.q0 is not None:
            raise ValueError("--q0: only with --plant arm or --robot")
        n = 2 if scenario is None else scenario.robot_model.n
        a1, a0, b = (scenario.plant.a1, scenario.plant.a0, scenario.plant.b) if kind == "linear" else (3.0, 25.0, 1.0)
        return (linear_plant_joints(n, a1, a0, b),
                f"linear: eq. 25, {b:g}/(s^2 + {a1:g} s + {a0:g}) per joint", None)
    from rrarm.scenario.robots import load_robot
    try:
        robot = load_robot(args.robot or "rr")
    except ValueError as exc:
        raise ValueError(f"--robot: {exc}") from None
    if scenario is not None and scenario.robot_model.name != robot.name:
        print(f"warning: --scenario: its robot is {scenario.robot_model.name}, the gains are tuned on {robot.name}",
              file=sys.stderr)
    q0 = _q0(args.q0, robot)
    lin = linearise_arm(robot, q0)
    text = ", ".join(f"{v:g}" for v in q0)
    return lin.joints(), f"arm: robot {robot.name} linearised at q0 = ({text}), 1/(H_ii s^2 + d_i s + dG_i/dq_i)", lin


def _scenario(path: Path | None):
    from rrarm.scenario.schema import ScenarioError, load_scenario
    if path is None:
        return None
    try:
        return load_scenario(path)
    except ScenarioError as exc:
        raise ValueError(f"--scenario: {exc}") from None


def _main(argv) -> int:
    args = _parser().parse_args(argv)
    from rrarm.stability.tuned_scenario import TunedScenarioError
    from rrarm.stability.tuning import Target, TuningError, tune
    if (args.write is None) != (args.scenario is None):
        option = "write" if args.write is None else "scenario"
        print(f"error: --{option}: --scenario and --write go together", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        target = Target(args.bandwidth, args.phase_margin, args.N, args.ti_td)
        plants, description, lin = _plants(args, _scenario(args.scenario))
        tuning = tune(plants, target, description, lin)
        outputs = _prepare_outputs(args, tuning)
    except (TuningError, TunedScenarioError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from rrarm.stability.tuned_scenario import commit
    from rrfiles.interrupts import signals_deferred
    try:
        with signals_deferred():                    # both files, or (on the first failure) what came before
            for tmp, path in outputs:
                commit(tmp, path, args.force, "write" if path == args.write else "json")
    except TunedScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        for tmp, _ in outputs:
            tmp.unlink(missing_ok=True)
    _render(tuning, lin)
    if tuning.coupled_stable is False:
        print("warning: the coupled linearised arm is unstable with these gains (each joint's loop is "
              "tuned on its diagonal model): lower --bandwidth or raise --phase-margin", file=sys.stderr)
    for _, path in outputs:
        _say(f"wrote {path}")
    return EXIT_OK


def _prepare_outputs(args, tuning) -> list:
    """[(temporary file, target)] of --write and --json, written and checked; nothing in place yet."""
    from rrarm.stability.tuned_scenario import check_written, prepare, tuned_scenario
    outputs = []
    try:
        if args.write is not None:
            t = tuning.target
            header = (f"Written by rrarm-tune from {args.scenario}: PID gains (eq. 27, docs/tuning.md) for crossover "
                      f"{t.bandwidth:g} rad/s, phase margin {t.phase_margin:g} deg, N {t.N:g}, Ti/Td {t.ti_td:g}\n"
                      f"on the plant {tuning.plant}.\nThe source's comments are not kept; its expect: bounds "
                      f"were dropped (they were for the old gains).")
            _, text = tuned_scenario(args.scenario, args.write, tuning.scenario_gains(), header)
            tmp = prepare(args.write, text, args.force, "write")
            outputs.append((tmp, args.write))
            check_written(tmp, args.write)
        if args.json is not None:
            if args.write is not None and args.json.resolve() == args.write.resolve():
                raise ValueError("--json: the same file as --write")
            doc = {"scenario": None if args.scenario is None else str(args.scenario), **tuning.as_dict()}
            outputs.append((prepare(args.json, json.dumps(doc, indent=2) + "\n", args.force, "json"), args.json))
    except BaseException:
        for tmp, _ in outputs:
            tmp.unlink(missing_ok=True)
        raise
    return outputs


# -- the table -----------------------------------------------------------------------------------
def _say(text: str) -> None:
    from rrarm.cli.streams import print_or_quiet
    print_or_quiet(text)


def _f(x: float, spec: str = ".4g") -> str:
    return "inf" if x == math.inf else "-" if not math.isfinite(x) else format(x, spec)


def _poles(poles) -> str:
    return ", ".join(f"{p.real:.4g}" if abs(p.imag) < 1e-9 else f"{p.real:.4g}{p.imag:+.4g}j"
                     for p in poles if p.imag >= -1e-9)          # one of each conjugate pair


def _render(tuning, lin) -> None:
    import os

    from rich.console import Console
    from rich.table import Table
    from rich.text import Text
    class _Console(Console):
        def on_broken_pipe(self) -> None:
            # rich exits with status 1 when the reader goes away (`rrarm-tune | head`); the
            # numbers and the files are complete, so go quiet and exit 0.
            from rrarm.cli.streams import silence_stdout
            self.quiet = True
            silence_stdout()

    if sys.stdout is None:                  # started with stdout closed (`>&-`): nothing to show
        return
    columns = os.environ.get("COLUMNS", "")
    width = None if sys.stdout.isatty() else int(columns) if columns.isdigit() else 160
    console = _Console(width=width, highlight=False, markup=False)
    t = tuning.target
    table = Table(title=f"rrarm-tune: w_c = {t.bandwidth:g} rad/s, PM = {t.phase_margin:g} deg, N = {t.N:g}, "
                        f"Ti/Td = {t.ti_td:g}\nplant {tuning.plant}", show_lines=True)
    for col in ("joint", "plant", "PID", "Kp", "Ki", "Kd", "N", "crossover [rad/s]", "PM [deg]",
                "GM [dB]", "closed-loop poles", "stable"):
        table.add_column(col, overflow="fold")
    for j in tuning.joints:
        rows = [("tuned (r - y)", j.pid, j.loop),
                (f"  scenario q{j.joint} (q - q_d)", _negated(j.pid), None)]
        if j.table_ii is not None:
            from rrarm.control.pid import TABLE_II
            rows += [(f"Table II q{j.joint} (q - q_d)", TABLE_II[f"q{j.joint}"], j.table_ii),
                     (f"  + qd{j.joint} (qd - qd_d)", TABLE_II[f"qd{j.joint}"], None)]
        for label, pid, measured in rows:
            cells = [str(j.joint), j.plant.text(), label, _f(pid.Kp), _f(pid.Ki), _f(pid.Kd), _f(pid.N)]
            if measured is None:
                cells += [""] * 5
            else:
                cells += [", ".join(_f(w) for w in measured.wgc) or "none",
                          ", ".join(_f(p, ".3f") for p in measured.pm) or "-", _f(measured.gm_db, ".3g"),
                          _poles(measured.poles), "yes" if measured.stable else "NO"]
            table.add_row(*(Text(c) for c in cells))
    try:
        console.print(table)
        if any(j.table_ii is not None for j in tuning.joints):
            console.print("Table II's loop is that of both blocks of the joint, C_eq = -(C_q + s C_qd) on r - y: "
                          "the printed gains are on q - q_d, hence negative.")
        if lin is not None:
            console.print(f"coupled linearised arm with the tuned PIDs: "
                          f"{'stable' if tuning.coupled_stable else 'UNSTABLE'} (poles {_poles(tuning.coupled_poles)})")
    except OSError:                          # a closed pipe: the numbers (and the files) are complete
        from rrarm.cli.streams import silence_stdout
        silence_stdout()


def _negated(pid):
    from rrarm.control.pid import PIDBlock
    return PIDBlock(-pid.Kp, -pid.Ki, -pid.Kd, pid.N)


if __name__ == "__main__":
    raise SystemExit(main())
