"""rrarm-tune: PID gains (paper eq. 27) per joint for a crossover frequency and a phase margin
(rrarm.stability.tuning, docs/tuning.md), compared with the paper's Table II on the same plant.

    rrarm-tune [--plant linear] --bandwidth 10 --phase-margin 60 --N 100
    rrarm-tune --robot rr --q0 0.3,0.5 --bandwidth 10 --phase-margin 60 --json tuned.json
    rrarm-tune --bandwidth 10 --scenario scenarios/pid.yaml --write pid_tuned.yaml

--plant linear: eq. 25 per joint (2 joints, or the joints of --scenario's robot); --robot NAME
(implies --plant arm): the robot linearised at the rest point --q0 (default zeros).  With
--scenario and neither, the scenario's own plant is tuned: its linear plant, or its robot with
the plant's parameters linearised at the plant's q0.  --write copies --scenario with the tuned
gains (rrarm.stability.tuned_scenario), named for them (`<name>_tuned_wc10_pm60`), and simulates
the copy over its horizon before it is put in place: a copy that diverges is not written
(exit 3) unless --allow-diverging.  --json writes the numbers.  Both go through
rrarm.cli.outfile: a temporary file beside the target, moved into place only when everything
succeeded; an existing file is replaced only with --force, and only if it is a regular file.

Exit codes: 0 tuned; 2 bad input -- an option not finite or out of range, an unknown robot, a q0
of the wrong size, an unreachable target, a plant that cannot be tuned in double precision, a
scenario that does not load, an unwritable output (one line on stderr naming the option, nothing
written); 3 the --write scenario diverges when simulated (nothing written); 128 + the signal
number when interrupted.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGES = 0, 2, 3
Q0_MAX = 1e6             # |q0| [rad or m]: beyond it sin and cos of an angle lose their digits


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
    ap.add_argument("--force", action="store_true", help="replace an existing --write / --json file (a regular "
                    "file only: never a link, a FIFO or a device)")
    ap.add_argument("--allow-diverging", action="store_true", help="write the --write scenario even when its "
                    "simulation diverges (it is simulated before it is written)")
    return ap


def main(argv=None) -> int:
    from rrfiles.interrupts import run_interruptibly
    from rrarm.cli.streams import one_line_warnings

    def body() -> int:
        with one_line_warnings():
            try:
                return _main(argv)
            except _UsageError as exc:
                print(f"rrarm-tune: error: {exc}", file=sys.stderr)
                return EXIT_BAD_INPUT

    def interrupted(name: str, code: int) -> int:
        print(f"rrarm-tune: interrupted ({name}); nothing written", file=sys.stderr)
        return code
    return run_interruptibly(body, interrupted)


def _q0(text: str | None, robot) -> "list[float]":
    if text is None:
        return [0.0] * robot.n
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--q0: must be {robot.n} comma-separated numbers, got {text!r}") from None
    if len(values) != robot.n:
        raise ValueError(f"--q0: robot {robot.name} has {robot.n} joints, got {len(values)} values")
    if not all(math.isfinite(v) and abs(v) <= Q0_MAX for v in values):
        raise ValueError(f"--q0: must be finite numbers of magnitude at most {Q0_MAX:g}, got {text!r}")
    return values


def _plants(args, scenario):
    """(plants, description, linearisation or None, option): the joint models and the option they
    come from (named when they cannot be tuned); ValueError naming the option.  Without --plant
    and --robot a --scenario's own plant is tuned: its linear plant (a1, a0, b), or its robot with
    the plant's parameters linearised at the plant's q0 (or --q0); else eq. 25 per joint."""
    from rrarm.stability.plant_models import linear_plant_joints, linearise_arm
    if args.plant == "linear" and args.robot is not None:
        raise ValueError("--robot: only with --plant arm (the linear plant is eq. 25 per joint)")
    kind = None if scenario is None else scenario.plant.kind
    if args.plant is not None or args.robot is not None:
        arm = args.plant == "arm" or args.robot is not None
    else:
        arm = kind == "arm"
    if kind is not None and kind != ("arm" if arm else "linear"):
        print(f"warning: --scenario: its plant is {kind!r}, the gains are tuned on the "
              f"{'linearised arm' if arm else 'linear plant'}", file=sys.stderr)
    if not arm:
        if args.q0 is not None:
            raise ValueError("--q0: only with --plant arm, --robot or an arm --scenario")
        n = 2 if scenario is None else scenario.robot_model.n
        own = kind == "linear"
        a1, a0, b = (scenario.plant.a1, scenario.plant.a0, scenario.plant.b) if own else (3.0, 25.0, 1.0)
        try:
            plants = linear_plant_joints(n, a1, a0, b)
        except ValueError as exc:
            raise ValueError(f"--scenario: plant: {exc}") from None
        return plants, f"linear: eq. 25, {b:g}/(s^2 + {a1:g} s + {a0:g}) per joint", None, \
            "scenario: plant" if own else "plant"
    from rrarm.scenario.robots import load_robot
    own = args.robot is None and kind == "arm"
    if own:                             # the scenario's plant: its robot with its true parameters
        from rrarm.model.spec_robot import belief
        robot = belief(scenario.robot_model, scenario.plant.params)
    else:
        try:
            robot = load_robot(args.robot or "rr")
        except ValueError as exc:
            raise ValueError(f"--robot: {exc}") from None
    if scenario is not None and scenario.robot_model.name != robot.name:
        print(f"warning: --scenario: its robot is {scenario.robot_model.name}, the gains are tuned on {robot.name}",
              file=sys.stderr)
    if args.q0 is None and own and scenario.plant.q0 is not None:
        q0 = [float(v) for v in scenario.plant.q0]
    else:
        q0 = _q0(args.q0, robot)
    lin = linearise_arm(robot, q0)
    text = ", ".join(f"{v:g}" for v in q0)
    whose = f"the scenario's robot {robot.name} (its plant's parameters)" if own else f"robot {robot.name}"
    return (lin.joints(), f"arm: {whose} linearised at q0 = ({text}), 1/(H_ii s^2 + d_i s + dG_i/dq_i)", lin,
            "q0" if args.q0 is not None else "scenario: plant" if own else "robot")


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
    from rrarm.cli.outfile import OutFileError
    from rrarm.stability.tuned_scenario import TunedScenarioError
    from rrarm.stability.tuning import Target, TuningError, tune
    if (args.write is None) != (args.scenario is None):
        option = "write" if args.write is None else "scenario"
        print(f"error: --{option}: --scenario and --write go together", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        target = Target(args.bandwidth, args.phase_margin, args.N, args.ti_td)
        plants, description, lin, source = _plants(args, _scenario(args.scenario))
        tuning = tune(plants, target, description, lin, option=source)
        outputs, check = _prepare_outputs(args, tuning, lin)
    except _Diverges as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_DIVERGES
    except (TuningError, TunedScenarioError, OutFileError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from rrarm.cli.outfile import commit
    from rrfiles.interrupts import signals_deferred
    try:
        with signals_deferred():                    # both files, or (on the first failure) what came before
            for tmp, path in outputs:
                commit(tmp, path, args.force, "write" if path == args.write else "json")
    except OutFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        for tmp, _ in outputs:
            tmp.unlink(missing_ok=True)
    _render(tuning, lin)
    if tuning.coupled_stable is False:
        print("warning: the coupled linearised arm is unstable with these gains (each joint's loop is "
              "tuned on its diagonal model): lower --bandwidth or raise --phase-margin", file=sys.stderr)
    if check is not None:
        print(_check_line(args, tuning, lin, check), file=sys.stderr)
    for _, path in outputs:
        _say(f"wrote {path}")
    return EXIT_OK


class _Diverges(Exception):
    """The --write scenario diverges when simulated (exit 3, nothing written)."""


def _check_line(args, tuning, lin, check) -> str:
    """One line on what the simulation of the written scenario showed, and how far it is from
    what the linear design covers."""
    where = f"{args.write} simulated over its {check.t_final:g} s"
    if check.diverged is not None:
        return f"warning: --write: {where}: {check.diverged} (written anyway: --allow-diverging)"
    line = f"checked: {where} without diverging, max |q - q_d| after 12 s {check.max_abs_e:.3g}"
    if lin is not None:
        q0 = ", ".join(f"{v:g}" for v in lin.q0)
        line += (f"; the design is linear about q0 = ({q0}) and the run moves up to {check.max_dq:.3g} from it"
                 " (the margins above hold for small motions only)")
    else:
        line += f"; the design is for the plant {tuning.plant.split(': ', 1)[-1]}"
    return line


def _header(args, tuning) -> tuple[str, str, str]:
    """(header comment, name suffix, description) of the written scenario."""
    t = tuning.target
    what = f"crossover {t.bandwidth:g} rad/s, phase margin {t.phase_margin:g} deg, N {t.N:g}, Ti/Td {t.ti_td:g}"
    header = (f"Written by rrarm-tune from {args.scenario}: PID gains (eq. 27, docs/tuning.md) for {what}\n"
              f"on the plant {tuning.plant}.\nThe source's comments are not kept; its expect: bounds "
              f"were dropped (they were for the old gains).")
    description = f"PID gains tuned by rrarm-tune for {what} on the plant {tuning.plant} (from {args.scenario.name})"
    return header, f"_tuned_wc{t.bandwidth:g}_pm{t.phase_margin:g}", description


def _prepare_outputs(args, tuning, lin) -> tuple[list, object]:
    """([(temporary file, target)] of --write and --json, written and checked; nothing in place
    yet), and the RunCheck of the written scenario (None without --write).  _Diverges when it
    diverges and --allow-diverging was not given."""
    from rrarm.cli.outfile import check_target, prepare
    from rrarm.stability.tuned_scenario import check_runs, check_written, tuned_scenario
    outputs, check = [], None
    try:
        if args.json is not None:
            if args.write is not None and args.json.resolve() == args.write.resolve():
                raise ValueError("--json: the same file as --write")
            check_target(args.json, args.force, "json")      # before the simulation below
        if args.write is not None:
            header, suffix, description = _header(args, tuning)
            _, text = tuned_scenario(args.scenario, args.write, tuning.scenario_gains(), header, suffix, description)
            tmp = prepare(args.write, text, args.force, "write")
            outputs.append((tmp, args.write))
            check_written(tmp, args.write)
            check = check_runs(tmp, None if lin is None else lin.q0, target=args.write)
            if check.diverged is not None and not args.allow_diverging:
                raise _Diverges(f"--write: {args.write} simulated over its {check.t_final:g} s: {check.diverged}; "
                                "not written (a lower --bandwidth or a larger --phase-margin, or --allow-diverging "
                                "to write it anyway)")
        if args.json is not None:
            doc = {"scenario": None if args.scenario is None else str(args.scenario), **tuning.as_dict()}
            if check is not None:
                doc["check"] = {"diverged": check.diverged, "t_final": check.t_final,
                                "max_abs_e_after_12s": None if check.diverged else check.max_abs_e,
                                "max_abs_q_minus_q0": None if check.diverged or lin is None else check.max_dq}
            outputs.append((prepare(args.json, json.dumps(doc, indent=2) + "\n", args.force, "json"), args.json))
    except BaseException:
        for tmp, _ in outputs:
            tmp.unlink(missing_ok=True)
        raise
    return outputs, check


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
