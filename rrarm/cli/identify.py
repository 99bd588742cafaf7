"""rrarm-identify DATA --robot ROBOT --out DIR: identify a robot's parameters from measured joint
torques; rrarm-identify --design ROBOT --out FILE: write an optimal excitation scenario
(docs/identification.md).

DATA: a CSV or Parquet file with columns t, q1..qn, tau1..taun (optionally qd1..qdn, qdd1..qddn),
or an rrarm-sim run folder.  DIR receives
    parameters.json     base parameters (names, combinations, OLS / WLS values and standard errors,
                        the consistent values), condition number, per-link standard parameters of the
                        consistent and OLS estimates with their pseudo-inertia checks, the physical
                        parameters, theta_hat0 (the identified theta), and with --validate the RMS
                        torque error per joint of each estimate on the second trajectory
    identified.yaml     (planar and DH robots) or identified.urdf (URDF robots): the description with
                        the consistent estimate, for rrarm-derive
    adaptive.yaml       a Slotine-Li scenario on the identified robot from theta_hat0
    validation.png      with --validate: measured vs predicted torque
with rrarm-sim's folder promises (rrfiles/outdir.py): a marker listing the files, written into a
hidden folder and swapped into place, an existing DIR replaced only when rrarm wrote it.

Exit codes: 0 done; 2 bad input (one line naming the file and the column, row or option; nothing
written); 130 / 143 interrupted.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT = 0, 2
TOOL = "rrarm-identify"
DESIGN_HEADER = "# Written by rrarm-identify --design"


class BadInput(Exception):
    """One line for stderr."""


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=TOOL, description="Identify a robot's parameters from measured torques, "
                                 "or design an excitation trajectory (--design).")
    ap.add_argument("data", nargs="?", help="measured data: CSV or Parquet (t, q1.., tau1.., optionally qd1.., "
                                            "qdd1..), or an rrarm-sim run folder")
    ap.add_argument("--robot", help="the robot (a shipped name, a generated folder or a derived description)")
    ap.add_argument("--out", help="output folder (identification) or scenario file (--design)")
    ap.add_argument("--validate", metavar="DATA2", help="a second trajectory: RMS torque error and a figure")
    ap.add_argument("--derivatives", default="butterworth", choices=("butterworth", "savgol"),
                    help="how missing qd / qdd are obtained (zero-phase; default butterworth)")
    ap.add_argument("--cutoff", type=float, default=None, metavar="HZ",
                    help="cut-off frequency of the differentiating filter (default 10 Hz)")
    ap.add_argument("--no-figures", action="store_true", help="no validation.png")
    g = ap.add_argument_group("excitation design (--design ROBOT --out FILE)")
    g.add_argument("--design", metavar="ROBOT", help="write an optimal excitation scenario for ROBOT")
    g.add_argument("--harmonics", type=int, default=5, help="Fourier harmonics per joint (default 5)")
    g.add_argument("--period", type=float, default=10.0, help="base period [s] (default 10)")
    g.add_argument("--periods", type=int, default=2, help="periods the scenario runs (default 2)")
    g.add_argument("--seed", type=int, default=0, help="the optimisation's random start (default 0)")
    for key, what in (("q-min", "lower position limits"), ("q-max", "upper position limits"),
                      ("qd-max", "velocity limits"), ("qdd-max", "acceleration limits")):
        g.add_argument(f"--{key}", metavar="V[,V..]", help=f"{what}: one value or one per joint "
                       "(default: the URDF's, else rrarm.identify.excitation.DEFAULT_LIMITS)")
    g.add_argument("--plant-param", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter of the scenario's plant (the arm the run stands for); repeatable")
    return ap


def main(argv=None) -> int:
    from rrfiles.interrupts import run_interruptibly
    from rrarm.cli.streams import one_line_warnings

    def body() -> int:
        with one_line_warnings():
            try:
                args = _parser().parse_args(argv)
                if args.design is not None:
                    return _design(args)
                return _identify(args)
            except BadInput as exc:
                print(f"error: {exc}", file=sys.stderr)
                return EXIT_BAD_INPUT

    def interrupted(name: str, code: int) -> int:
        print(f"{TOOL}: interrupted ({name})", file=sys.stderr)
        return code
    return run_interruptibly(body, interrupted)


def _robot(value: str, option: str):
    from rrarm.model.robot import Robot
    if not value:
        raise BadInput(f"{option}: name the robot")
    try:
        return Robot.load(Path(value) if Path(value).exists() else value)   # panda.urdf: a file, not a name
    except Exception as exc:            # GeneratedCodeError, a bad folder: one line
        raise BadInput(f"{option}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None


# -- identification ---------------------------------------------------------------------------
def _identify(args) -> int:
    from rrfiles.outdir import OutDirError, resolve_target
    if args.data is None:
        raise BadInput("a data file is required (or --design ROBOT)")
    if args.robot is None:
        raise BadInput(f"{args.data}: --robot: required")
    if args.out is None:
        raise BadInput(f"{args.data}: --out: required")
    robot = _robot(args.robot, f"{args.data}: --robot")
    shown = args.out.rstrip("/") or args.out
    try:
        target = resolve_target(args.out, shown, TOOL)
    except (OutDirError, OSError) as exc:
        raise BadInput(f"{args.data}: --out: {exc}") from None
    from rrarm.identify.derivatives import DEFAULT_CUTOFF_HZ
    cutoff = DEFAULT_CUTOFF_HZ if args.cutoff is None else args.cutoff
    result, validate = _estimate(args, robot, cutoff)
    validation = _write(args, result, validate, target, shown)
    _summary(result, validation, shown)
    return EXIT_OK


def _estimate(args, robot, cutoff):
    from rrarm.identify import DataError, identify, read_measurements
    from rrarm.identify.consistent import SolverError
    from rrarm.identify.derivatives import complete
    from rrarm.identify.least_squares import NotIdentifiable
    from rrarm.identify.regressor import Layout
    p = Layout(robot).size
    try:
        meas = read_measurements(args.data, robot.n, min_samples=p)
        validate = read_measurements(args.validate, robot.n) if args.validate else None
        result = identify(robot, meas, args.derivatives, cutoff)
        if validate is not None:
            validate = complete(validate, args.derivatives, cutoff)
    except NotIdentifiable as exc:
        raise BadInput(f"{args.data}: {exc}") from None
    except (DataError, SolverError) as exc:
        raise BadInput(str(exc)) from None
    return result, validate


def _write(args, result, validate, target: Path, shown: str) -> dict | None:
    from rrfiles.interrupts import signals_deferred
    from rrfiles.outdir import OutDirError, Stage, write_marker
    from rrarm.identify import describe, report
    stage = None
    try:
        with signals_deferred():
            stage = Stage(target, TOOL)
        run = stage.run
        validation = None
        if validate is not None:
            validation = {"data": str(args.validate), "samples": len(validate),
                          "rms_torque_error": report.rms_errors(result, validate)}
            if not args.no_figures:
                report.validation_figure(result, validate, run / "validation.png")
        name = describe.file_name(result.robot)
        (run / name).write_text(describe.description_text(result.robot, result.parameters))
        (run / "adaptive.yaml").write_text(report.adaptive_scenario(result, name))
        report.write_json(run / "parameters.json", report.parameters_document(result, validation))
        write_marker(run, TOOL, robot=result.robot.name)
        stage.install(shown)
        return validation
    except (OutDirError, OSError) as exc:
        reason = f"cannot write {shown}: {exc.strerror or exc}" if isinstance(exc, OSError) else str(exc)
        raise BadInput(f"{args.data}: --out: {reason}") from None
    finally:
        if stage is not None:
            stage.discard()


def _summary(result, validation, shown: str) -> None:
    ols, cons = result.ols, result.consistent
    print(f"{result.robot.name}: {result.samples} samples, {len(result.names)} parameters, "
          f"condition number {ols.condition:.4g} (scaled columns {ols.condition_scaled:.4g})")
    print(f"OLS estimate physical: {'yes' if result.ols_physical() else 'no'}; consistent estimate "
          f"({cons.solver}): smallest pseudo-inertia eigenvalue {cons.min_eigenvalues.min():.3g}")
    if validation is not None:
        rms = validation["rms_torque_error"]["consistent"]
        print("validation RMS torque error per joint (consistent): " + " ".join(f"{v:.4g}" for v in rms))
    print(f"wrote {shown}/")


# -- excitation design ------------------------------------------------------------------------
def _floats(text: str | None, option: str):
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise BadInput(f"--{option}: a number or a comma-separated list, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise BadInput(f"--{option}: must be finite, got {text!r}")
    return values[0] if len(values) == 1 else values


def _design(args) -> int:
    from rrarm.identify.excitation import design, limits_of
    if args.data is not None:
        raise BadInput(f"--design: takes no data file (got {args.data})")
    if args.out is None:
        raise BadInput("--design: --out FILE is required")
    robot = _robot(args.design, "--design")
    target = Path(args.out)
    _check_design_target(target, args.out)
    for option, value, ok in (("harmonics", args.harmonics, args.harmonics >= 2),
                              ("period", args.period, math.isfinite(args.period) and args.period > 0),
                              ("periods", args.periods, args.periods >= 1)):
        if not ok:
            raise BadInput(f"--{option}: {'at least 2' if option == 'harmonics' else 'must be positive'}, got {value}")
    plant = _plant_params(robot, args.plant_param)
    try:
        limits = limits_of(robot, {k: _floats(getattr(args, k), k.replace("_", "-"))
                                   for k in ("q_min", "q_max", "qd_max", "qdd_max")})
    except ValueError as exc:
        raise BadInput(f"--design: {exc}") from None
    result = design(robot, limits, harmonics=args.harmonics, period=args.period, seed=args.seed)
    text = _scenario_text(args, robot, result, plant, target)
    _write_file(target, text, args.out)
    print(f"{robot.name}: condition number {result.condition_start:.4g} (random start) -> {result.condition:.4g}; "
          f"limits: {', '.join(sorted(set(result.limits.source)))}")
    print(f"wrote {args.out}")
    return EXIT_OK


def _plant_params(robot, items: list[str]) -> dict:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in robot.parameter_names:
            raise BadInput(f"--plant-param: {item!r}: NAME=VALUE with NAME one of {' '.join(robot.parameter_names)}")
        number = _floats(value, "plant-param")
        if not isinstance(number, float):
            raise BadInput(f"--plant-param: {item!r}: one number")
        out[key] = number
    try:
        robot.with_parameters(**out)
    except ValueError as exc:
        raise BadInput(f"--plant-param: {exc}") from None
    return out


def _scenario_text(args, robot, result, plant: dict, target: Path) -> str:
    import numpy as np
    import yaml
    ref = result.reference
    values = {k: np.array(v, float).ravel() for k, v in ref.signals(0.0).items()}
    robot_key = args.design
    path = Path(args.design)
    if path.exists():                    # a folder or description: as seen from the scenario file
        rel = os.path.relpath(path.resolve(), target.resolve().parent)
        robot_key = rel if os.sep in rel else f".{os.sep}{rel}"
    doc = {"name": f"{robot.name}_excitation",
           "description": f"Optimal excitation of {robot.name} for identification (Fourier series, "
                          f"{ref.harmonics} harmonics, condition number {result.condition:.4g})",
           "robot": robot_key,
           "plant": {"type": "arm", "q0": [float(v) for v in values["q_d"]], **({"params": plant} if plant else {})},
           "reference": {"type": "fourier", "period": ref.period, "q0": list(ref.q0),
                         "a": [list(r) for r in ref.a], "b": [list(r) for r in ref.b]},
           "controller": {"type": "computed_torque", "K_P": 400.0, "K_D": 40.0},
           "simulation": {"t_final": args.periods * ref.period, "dt": 0.001, "output_dt": 0.01}}
    lim = result.limits
    header = (f"{DESIGN_HEADER} (condition number of the stacked base regressor {result.condition:.6g};\n"
              f"# limits q [{', '.join(f'{a:g}..{b:g}' for a, b in zip(lim.q_min, lim.q_max))}],\n"
              f"# qd {', '.join(f'{v:g}' for v in lim.qd_max)}, qdd {', '.join(f'{v:g}' for v in lim.qdd_max)}).\n")
    return header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120)


def _check_design_target(target: Path, shown: str) -> None:
    """A design file may replace only an earlier design file (its first line), never a user's file."""
    if shown == "" or target.is_dir() or target.is_symlink():
        raise BadInput(f"--out: {shown!r} is {'a folder' if target.is_dir() else 'a symbolic link' if target.is_symlink() else 'not a file name'}; name a file")
    if target.exists():
        try:
            first = target.read_text().splitlines()[:1]
        except (OSError, UnicodeDecodeError):
            first = []
        if not first or not first[0].startswith(DESIGN_HEADER):
            raise BadInput(f"--out: {shown} exists and was not written by rrarm-identify --design; "
                           "choose another file or remove it")


def _write_file(target: Path, text: str, shown: str) -> None:
    """Written beside the target and renamed into place: never half-written."""
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
        try:
            umask = os.umask(0)
            os.umask(umask)
            os.fchmod(fd, 0o666 & ~umask)          # a file's usual mode, not mkstemp's 0600
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            os.replace(tmp, target)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError as exc:
        raise BadInput(f"--out: cannot write {shown}: {exc.strerror or exc}") from None


if __name__ == "__main__":
    raise SystemExit(main())
