"""Settled numbers never start on a step of the desired signal (rrarm.analysis.metrics' settled_from):
the joint, task-space and force maxima "settled" begin settle_window after the later of the run's
start and the desired signal's last step.  Against constructed runs whose answers are worked out by
hand (the error a known exponential after the step), with the broken variant (the window of 10 % of
the horizon alone, which starts exactly on the step) giving the step itself; and every registered
reference declares the jumps of its desired signals, found by sampling it densely."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from rrarm.analysis import metrics as M
from rrarm.analysis.report import settled_text
from rrarm.sim.references import ForceProfile, ForceRamp, ForceSine, ForceStep
from rrarm.sim.result import SimResult


def grid(t_end: float, dt: float = 1e-3) -> np.ndarray:
    return np.arange(round(t_end / dt) + 1) * dt


STEP, WINDOW = 2.0, 2.0            # a 20 s run: the default window is 2 s, the step at 2 s


def force_step_run(t_step: float = STEP, second: float | None = None) -> SimResult:
    """A wall-force run: f_d steps 0 -> 10 N at t_step (and to 15 N at `second`); f_e follows each step
    with f_d - f_e = D exp(-(t - t_s) / 0.5) (D the step), the tip x(t) likewise 1e-3 of it
    behind x_d, the joints' error 1e-2 of it."""
    t = grid(20.0)
    steps = [ForceStep(t_step, 10.0)] + ([ForceStep(second, 15.0)] if second is not None else [])
    ref = ForceProfile(0.0, tuple(steps))
    f_d = np.where(t >= t_step - 1e-12, 10.0, 0.0)
    lag = np.where(t >= t_step - 1e-12, 10.0 * np.exp(-(t - t_step) / 0.5), 0.0)
    if second is not None:
        f_d = np.where(t >= second - 1e-12, 15.0, f_d)
        lag = np.where(t >= second - 1e-12, 5.0 * np.exp(-(t - second) / 0.5), lag)
    f_e = f_d - lag
    x_d = np.column_stack([1.0 + f_d / 5000.0, np.full_like(t, 0.3)])
    x = x_d - np.column_stack([1e-3 * lag, np.zeros_like(t)])
    q_d = np.column_stack([np.sin(t), np.cos(t)])
    q = q_d + 1e-2 * np.column_stack([lag, lag])
    N = len(t)
    return SimResult(name="wall", t=t, q=q, qd=np.gradient(q, t, axis=0), tau=np.zeros((N, 2)),
                     xc=np.zeros((N, 0)), xc_names=[],
                     desired={"q_d": q_d, "qd_d": np.gradient(q_d, t, axis=0), "qdd_d": np.zeros((N, 2)),
                              "f_d": f_d, "x_d": x_d},
                     p=np.zeros((N, 0)), meta={"reference": ref}, signals={"f_e": f_e, "x": x})


def test_a_force_profile_declares_its_steps_to_a_new_level():
    ref = ForceProfile(5.0, (ForceStep(1.0, 5.0),                 # to the same level: no jump
                             ForceStep(2.0, 10.0), ForceRamp(3.0, 4.0, 20.0), ForceStep(5.0, 20.0),
                             ForceSine(6.0, 7.0, 3.0, 2.0),        # ends at 20 + 3 sin^2(pi / 2) = 23
                             ForceStep(8.0, 23.0), ForceStep(9.0, 0.0)))
    assert ref.desired_steps() == (2.0, 9.0)
    assert ForceProfile().desired_steps() == ()


def test_settled_numbers_start_after_the_step_not_on_it():
    r = force_step_run()
    m = M.metrics(r)
    assert m["settle_window"] == pytest.approx(WINDOW)
    assert m["settled_from"] == pytest.approx(STEP + WINDOW)           # 2 s after the step at 2 s
    # the error at 4 s: D exp(-2 / 0.5), D = 10 N (force), 1e-2 rad (joints), 1e-2 m (task, x axis)
    decay = math.exp(-WINDOW / 0.5)
    assert m["force"]["max_abs_force_error_settled"] == pytest.approx(10.0 * decay, rel=1e-9)
    assert m["max_abs_e_settled"] == pytest.approx(0.1 * decay, rel=1e-9)
    assert m["task_space"]["max_abs_x_e_settled"] == pytest.approx(1e-2 * decay, rel=1e-9)
    assert m["task_space"]["axes"][1]["max_abs_x_e_settled"] == 0.0
    # the broken variant: a window of 10 % of the horizon alone starts on the step, where the
    # "settled" force error is the whole 10 N step
    broken = M.metrics(r, desired_steps=())
    assert broken["settled_from"] == pytest.approx(WINDOW)
    assert broken["force"]["max_abs_force_error_settled"] == pytest.approx(10.0)
    assert broken["max_abs_e_settled"] == pytest.approx(0.1)


def test_the_last_step_counts_and_a_window_may_be_given():
    r = force_step_run(second=11.0)
    m = M.metrics(r)
    assert m["settled_from"] == pytest.approx(13.0)
    assert m["force"]["max_abs_force_error_settled"] == pytest.approx(5.0 * math.exp(-2.0 / 0.5), rel=1e-9)
    m1 = M.metrics(r, settle_window=1.0)
    assert m1["settled_from"] == pytest.approx(12.0)
    assert m1["force"]["max_abs_force_error_settled"] == pytest.approx(5.0 * math.exp(-1.0 / 0.5), rel=1e-9)


def test_no_settled_samples_when_the_last_step_is_too_late():
    r = force_step_run(t_step=19.0)
    m = M.metrics(r)
    assert m["settled_from"] is None
    assert m["max_abs_e_settled"] is None and m["force"]["max_abs_force_error_settled"] is None
    assert "no samples" in settled_text(m)


def test_segments_count_the_steps_inside_them():
    """A payload event at 10 s: the first segment's window follows its own step (2 s + 2 s), the
    second's starts 2 s after the event (no step in it)."""
    from rrarm.sim.simulate import ParameterEvent
    r = force_step_run()
    r.events = (ParameterEvent(10.0, np.zeros(0), "payload"),)
    first, second = M.metrics(r)["segments"]
    assert first["settled_from"] == pytest.approx(4.0) and second["settled_from"] == pytest.approx(12.0)
    assert first["max_abs_e_settled"] == pytest.approx(0.1 * math.exp(-4.0), rel=1e-9)
    assert second["max_abs_e_settled"] == pytest.approx(0.1 * math.exp(-20.0), rel=1e-6)


def test_the_report_says_from_when():
    text = settled_text(M.metrics(force_step_run()))
    assert text == "settled = from t = 4 s (2 s after the start or the desired signal's last step)"


# -- every registered reference declares the jumps of its desired signals ---------------------------------
DESIRED = ("q_d", "x_d", "f_d", "y_d")           # what the errors are measured against (not a command r)
RATE = {"q_d": "qd_d", "x_d": "xd_d", "f_d": "fd_d"}


def jumps(reference, t_end: float, dt: float = 1e-4) -> list[float]:
    """Sample times after which a desired signal changes by more than its rate explains (a trapezoid
    step of the rate; kinks of a ramp cost at most dt times the change of slope)."""
    t = ca.SX.sym("t")
    sig = reference.signals(t)
    keys = [k for k in DESIRED if k in sig]
    f = ca.Function("f", [t], [ca.vertcat(*(ca.vec(sig[k]) for k in keys)),
                               ca.vertcat(*(ca.vec(sig[RATE[k]]) if k in RATE else 0 * ca.vec(sig[k]) for k in keys))])
    ts = np.arange(round(t_end / dt) + 1) * dt
    values, rates = (np.array(v) for v in f.map(len(ts))(ts))
    change = np.abs(np.diff(values, axis=1) - dt * (rates[:, 1:] + rates[:, :-1]) / 2)
    bound = 2 * dt * np.abs(rates).max(axis=1, keepdims=True) + 1e-9
    return sorted({float(ts[k + 1]) for k in np.flatnonzero((change > bound).any(axis=0))})


def _examples():
    from rrarm.sim.registry import plants, references
    out, seen = [], set()
    for kind, entry in references().items():
        for name, plant in plants().items():
            fields = entry.example(2, plant)
            if (kind, repr(fields)) not in seen:     # one case per distinct example
                seen.add((kind, repr(fields)))
                out.append(pytest.param(kind, fields, id=f"{kind}-{name}"))
    return out


@pytest.mark.parametrize("kind, fields", _examples())
def test_every_reference_declares_the_jumps_of_its_desired_signals(kind, fields):
    from rrarm.sim.registry import references
    spec = references()[kind].spec.model_validate({"type": kind, **fields})
    reference = spec.build()
    declared = M.desired_steps_of(reference)
    found = jumps(reference, 1.0)
    assert found == pytest.approx([s for s in declared if s <= 1.0], abs=1e-4), (kind, declared, found)


def test_the_jump_finder_finds_an_undeclared_step():
    profile = ForceProfile(0.0, (ForceStep(0.3, 10.0), ForceRamp(0.5, 0.7, 20.0), ForceSine(0.8, 0.9, 2.0, 0.2)))
    assert jumps(profile, 1.0) == pytest.approx([0.3], abs=1e-4)
    assert M.desired_steps_of(profile) == (0.3,)

    class Undeclared:                                 # the same signals without desired_steps
        signals = profile.signals
    assert M.desired_steps_of(Undeclared()) == () != tuple(jumps(Undeclared(), 1.0))
