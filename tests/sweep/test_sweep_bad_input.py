"""Bad sweep input: one line naming the file and the field, exit 2, before any run starts, and
nothing written (no output folder, nothing new in the working folder)."""
from __future__ import annotations

import re
import socket

import pytest

ADAPTIVE = """
name: bad
base: {scenarios}/adaptive.yaml
overrides: {simulation.t_final: 1.0}
"""
COMPARE = """
name: bad
base: {scenarios}/compare.yaml
overrides:
  simulation.t_final: 1.0
  events: [{type: payload, time: 0.5, mass: 1.0}]
"""
METRICS = "metrics: [max_abs_e_settled]\n"
GRID = "grid: {controller.K_D: [50.0, 100.0]}\n"


def _mc(vary: str, draws: int = 2) -> str:
    return f"monte_carlo:\n  seed: 1\n  draws: {draws}\n  vary:\n    {vary}\n"


CASES = {
    # unknown keys, anywhere
    "unknown top-level key": (ADAPTIVE + GRID + METRICS + "grdi: {}\n", r"grdi: Extra inputs are not permitted"),
    "unknown key in monte_carlo": (COMPARE + "monte_carlo:\n  sed: 3\n  seed: 1\n  draws: 2\n  vary:\n    events[0].mass: {uniform: [1.0, 2.0]}\n" + METRICS,
                                   r"monte_carlo\.sed: Extra inputs"),
    "unknown key in a distribution": (COMPARE + _mc("events[0].mass: {uniform: [1.0, 2.0], sigma: 1.0}") + METRICS,
                                      r"monte_carlo\.vary\.events\[0\]\.mass\.sigma: Extra inputs"),
    "neither grid nor monte_carlo": (ADAPTIVE + METRICS, r"grid: give exactly one of 'grid' and 'monte_carlo'"),
    # empty ranges
    "empty list": (ADAPTIVE + "grid: {controller.K_D: []}\n" + METRICS, r"grid: controller\.K_D: empty range"),
    "linspace of no points": (ADAPTIVE + "grid: {controller.lam: {linspace: [1.0, 2.0, 0]}}\n" + METRICS,
                              r"grid\.controller\.lam: linspace: empty range"),
    "uniform low > high": (COMPARE + _mc("events[0].mass: {uniform: [5.0, 1.0]}") + METRICS,
                           r"monte_carlo\.vary\.events\[0\]\.mass: uniform: empty range"),
    "no draws": (COMPARE + _mc("events[0].mass: {uniform: [1.0, 2.0]}", draws=0) + METRICS,
                 r"monte_carlo\.draws: .*greater than or equal to 1"),
    # physical parameters whose values reach zero or below
    "negative payload mass": (COMPARE + _mc("events[0].mass: {uniform: [-1.0, 2.0]}") + METRICS,
                              r"monte_carlo\.vary\.events\[0\]\.mass: events\[0\]\.mass must be positive.*-1"),
    "normal draw of a mass": (COMPARE + _mc("plant.params.m2: {normal: [2.5, 0.1]}") + METRICS,
                              r"monte_carlo\.vary\.plant\.params\.m2: .*must be positive, but a normal draw is unbounded below"),
    "zero link length in a grid": (ADAPTIVE + "grid: {plant.params.L1: [1.0, 0.0]}\n" + METRICS,
                                   r"grid\.plant\.params\.L1: plant\.params\.L1 must be positive"),
    "negative inertia by scale": (ADAPTIVE + "grid: {plant.params.I2: {scale: [1.0, -0.5]}}\n" + METRICS,
                                  r"grid\.plant\.params\.I2: .*must be non-negative"),
    "within 100 % or more": (COMPARE + _mc("plant.params.m1: {within_pct: 100}") + METRICS,
                             r"monte_carlo\.vary\.plant\.params\.m1\.within_pct: .*less than 100"),
    # dotted paths the base scenario does not have
    "unknown controller field": (ADAPTIVE + "grid: {controller.K_X: [1.0]}\n" + METRICS,
                                 r"grid\.controller\.K_X: no such field in the base scenario .*adaptive\.yaml"),
    "event index out of range": (COMPARE + _mc("events[2].mass: {uniform: [1.0, 2.0]}") + METRICS,
                                 r"monte_carlo\.vary\.events\[2\]\.mass: no such field"),
    "unknown robot parameter": (ADAPTIVE + "grid: {plant.params.m9: [1.0]}\n" + METRICS,
                                r"grid\.plant\.params\.m9: robot rr has no parameter 'm9'"),
    "not a dotted path": (ADAPTIVE + "grid: {'controller..K_D': [1.0]}\n" + METRICS, r"grid: .*not a dotted path"),
    # metrics, controllers, base
    "unknown metric": (ADAPTIVE + GRID + "metrics: [max_error]\n", r"metrics: unknown metric 'max_error'"),
    "metric of a list without index": (ADAPTIVE + GRID + "metrics: [joints.iae]\n", r"metrics: .*joints is a list"),
    "controller not in compare": (COMPARE + _mc("events[0].mass: {uniform: [1.0, 2.0]}") + METRICS
                                  + "controllers: [pid, nope]\n", r"controllers: no controller 'nope'"),
    "controllers without compare": (ADAPTIVE + GRID + METRICS + "controllers: [pid]\n",
                                    r"controllers: the base scenario .* has no compare block"),
    "override that breaks the base": (ADAPTIVE.replace("t_final: 1.0", "t_final: -1.0") + GRID + METRICS,
                                      r"base \(with the sweep's overrides\): .*adaptive\.yaml: simulation\.t_final"),
    "missing base": (ADAPTIVE.replace("adaptive.yaml", "nope.yaml") + GRID + METRICS, r"base: .*nope\.yaml: cannot read"),
    # too many runs
    "over the default limit": (ADAPTIVE + "grid: {controller.K_D: {linspace: [1.0, 100.0, 101]}, "
                               "controller.lam: {linspace: [1.0, 10.0, 100]}}\n" + METRICS,
                               r"grid: 10100 runs .* over the default limit of 10000 \(--yes"),
    "over max_runs": (ADAPTIVE + "grid: {controller.K_D: [1.0, 2.0, 3.0, 4.0]}\n" + METRICS + "max_runs: 3\n",
                      r"grid: 4 runs .* over max_runs"),
    "a linspace of 10^12 points": (ADAPTIVE + "grid: {controller.lam: {linspace: [1.0, 2.0, 1000000000000]}}\n"
                                   + METRICS, r"grid: 1000000000000 runs .* over the most one sweep file plans \(250000"),
    "10^4 x 10^4 x 10^4": (ADAPTIVE + "grid: {controller.lam: {linspace: [1.0, 2.0, 10000]}, controller.K_D: "
                           "{geomspace: [1.0, 2.0, 10000]}, controller.Gamma: {linspace: [1.0, 2.0, 10000]}}\n"
                           + METRICS, r"grid: 1000000000000 runs"),
    "10^9 draws": (COMPARE + _mc("events[0].mass: {uniform: [1.0, 2.0]}", draws=10**9) + METRICS,
                   r"monte_carlo\.draws: 3000000000 runs \(1000000000 x 3 controllers\)"),
    "a drawn vector of another length": (COMPARE + _mc("plant.q0: {normal: [0.0, 0.1], size: 3}") + METRICS
                                         + "controllers: [pid]\n",
                                         r"every run would be refused by the scenario parser, e.g. run 0: .*plant\.q0"),
    "a drawn vector of another length than the base's": (
        COMPARE.replace("events:", "plant: {type: rr_arm, q0: [0.0, 0.0]}\n  events:")
        + _mc("plant.q0: {normal: [0.0, 0.1], size: 3}") + METRICS,
        r"monte_carlo\.vary\.plant\.q0\.size: 3 entries, but plant\.q0 has 2"),
    "every value refused": (ADAPTIVE + "grid: {simulation.output_dt: [0.0035, 0.0015]}\n" + METRICS,
                            r"every run would be refused .* run 0: .*output_dt \(0\.0035\) must be a multiple of dt"),
    "a huge drawn vector": (COMPARE + _mc("compare.mrac.adaptive.theta_hat0: {uniform: [0.0, 1.0], size: 100000000}")
                            + METRICS, r"monte_carlo\.vary\..*size: .*less than or equal to 1000"),
    # metrics that no run of the sweep can have (read off a preview of the base)
    "a joint the robot does not have": (ADAPTIVE + GRID + "metrics: [\"joints[5].iae\"]\n",
                                        r"metrics: joints\[5\]\.iae: no run of this sweep has it .*joints has 2 entries: "
                                        r"joints\[0\] to joints\[1\] \(robot rr has 2 joints\)"),
    "theta of a PID": (COMPARE + _mc("events[0].mass: {uniform: [1.0, 2.0]}") + "metrics: [theta.error_norm]\n"
                       + "controllers: [pid]\n", r"metrics: theta\.error_norm: .*controller pid .*no theta metrics"),
    "a segment past the events": (COMPARE + _mc("events[0].mass: {uniform: [1.0, 2.0]}")
                                  + "metrics: [\"segments[2].max_abs_e_settled\"]\n",
                                  r"segments has 2 entries: segments\[0\] to segments\[1\]"),
    "segments without events": (ADAPTIVE + GRID + "metrics: [\"segments[0].max_abs_e_settled\"]\n",
                                r"metrics: segments\[0\].*no segments metrics"),
    "task space of a joint-space law": (ADAPTIVE + GRID + "metrics: [task_space.max_abs_x_e_settled]\n",
                                        r"no task_space metrics"),
    "force of a joint-space law": (ADAPTIVE + GRID + "metrics: [force.rms_force_error]\n", r"no force metrics"),
    "a step past the switches": (COMPARE + _mc("events[0].mass: {uniform: [1.0, 2.0]}")
                                 + "metrics: [\"steps[3].overshoot_pct\"]\n",
                                 r"reference switches 1 time on its horizon \(steps\[0\] to steps\[0\]\)"),
    "steps of a reference without switches": (ADAPTIVE + GRID + "metrics: [\"steps[0].overshoot_pct\"]\n",
                                              r"reference has no switches on its horizon"),
    "a task axis past the task": ("name: bad\nbase: {scenarios}/opspace.yaml\noverrides: {simulation.t_final: 1.0, events: []}\n"
                                  + "grid: {controller.K_D: [50.0, 100.0]}\n"
                                  + "metrics: [\"task_space.axes[2].iae\"]\n", r"task_space\.axes has 2 entries"),
}


def _listing(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_is_one_line_and_exit_2(case, tmp_path, monkeypatch, sweep_file, cli):
    text, pattern = CASES[case]
    path = sweep_file(tmp_path, text)
    monkeypatch.chdir(tmp_path)
    before = _listing(tmp_path)
    code, out, err = cli(path, "--out", tmp_path / "out", "--no-progress")
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {path}: "), lines[0]
    assert re.search(pattern, lines[0]), lines[0]
    assert "Traceback" not in err
    assert _listing(tmp_path) == before, "a refused sweep wrote files"


def test_more_runs_with_yes_are_planned(tmp_path, sweep_file, cli):
    """The default limit is lifted by --yes (the file's max_runs is not: see the case above)."""
    text, _ = CASES["over the default limit"]
    code, out, err = cli(sweep_file(tmp_path, text), "--yes", "--dry-run")
    assert code == 0, err
    assert "10100 runs" in out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("where", ["option", "file"])
def test_a_scheduler_that_does_not_answer(where, tmp_path, monkeypatch, sweep_file, cli):
    address = f"tcp://127.0.0.1:{_free_port()}"
    text = ADAPTIVE + GRID + METRICS + (f"cluster: {address}\n" if where == "file" else "")
    path = sweep_file(tmp_path, text)
    monkeypatch.chdir(tmp_path)
    before = _listing(tmp_path)
    extra = ["--scheduler", address] if where == "option" else []
    code, out, err = cli(path, "--out", tmp_path / "out", "--no-progress", *extra)
    assert code == 2, (out, err)
    (line,) = err.strip().splitlines()
    field = "--scheduler" if where == "option" else "cluster"
    assert line.startswith(f"error: {path}: {field}: scheduler {address} does not answer"), line
    assert _listing(tmp_path) == before


def test_a_folder_of_the_users_is_not_used(tmp_path, sweep_file, cli):
    path = sweep_file(tmp_path, ADAPTIVE + GRID + METRICS)
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    code, _, err = cli(path, "--out", out, "--no-progress")
    assert code == 2
    assert re.search(r"--out: .*holds files rrarm did not write \(notes\.txt\)", err), err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


@pytest.mark.parametrize("where", ["stage", "chunk"])
def test_a_full_disk_is_one_line(where, tmp_path, monkeypatch, sweep_file, cli):
    """An --out that cannot be written (the stage folder) or a disk that fills up while chunks are
    written: one line naming --out and the OS's reason, exit 2, no traceback."""
    import errno

    import rrfiles.outdir as outdir
    from rrarm.sweep.folder import SweepFolder

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    if where == "stage":
        monkeypatch.setattr(outdir, "Stage", full)
    else:
        monkeypatch.setattr(SweepFolder, "write_chunk", full)
    path = sweep_file(tmp_path, ADAPTIVE + GRID + METRICS)
    code, out, err = cli(path, "--out", tmp_path / "out", "--no-progress", "--workers", "1")
    assert code == 2, (out, err)
    (line,) = err.strip().splitlines()
    assert line.startswith(f"error: {path}: --out: cannot write ") and "No space left on device" in line, line
    assert "Traceback" not in err
