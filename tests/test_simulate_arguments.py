"""simulate(), simulate_batch() and ClosedLoop refuse every bad argument a user passes with a
ValueError naming it (rrarm/sim/arguments.py), before any graph is built or compiled -- never a
CasADi assertion from inside the loop.  Nothing here compiles a loop: each call fails first."""
from __future__ import annotations

import numpy as np
import pytest

import rrarm
from rrarm.control.pd import PD
from rrarm.sim.batch import simulate_batch
from rrarm.sim.closed_loop import ClosedLoop
from rrarm.sim.plants import ArmPlant
from rrarm.sim.references import Setpoint, Sinusoid
from rrarm.sim.simulate import ParameterEvent, simulate


@pytest.fixture(scope="module")
def parts():
    rr, planar3 = rrarm.Robot.load("rr"), rrarm.Robot.load("planar3")
    return dict(plant=ArmPlant(rr), controller=PD(100 * np.eye(2), 20 * np.eye(2), model=rr),
                reference=Setpoint((0.1, 0.2)), rr=rr, planar3=planar3,
                controller3=PD(100 * np.eye(3), 20 * np.eye(3), model=planar3))


def call(parts, **kw):
    args = dict(plant=parts["plant"], controller=parts["controller"], reference=parts["reference"], t_final=1.0)
    args.update(kw)
    return simulate(args.pop("plant"), args.pop("controller"), args.pop("reference"), **args)


@pytest.mark.parametrize("kw, message", [
    (dict(samples_per_chunk=0), r"^samples_per_chunk must be an integer >= 1, got 0$"),
    (dict(samples_per_chunk=-5), r"^samples_per_chunk must be an integer >= 1, got -5$"),
    (dict(samples_per_chunk=2.5), r"^samples_per_chunk must be an integer >= 1, got 2.5$"),
    (dict(samples_per_chunk=True), r"^samples_per_chunk must be an integer"),
    (dict(samples_per_chunk="10"), r"^samples_per_chunk must be an integer"),
    (dict(state_bound=0.0), r"^state_bound must be a finite number > 0"),
    (dict(state_bound=float("nan")), r"^state_bound must be a finite number > 0"),
    (dict(state_bound=-1.0), r"^state_bound must be a finite number > 0"),
    (dict(tau_max=-5.0), r"^tau_max must be positive and finite"),
    (dict(tau_max=0.0), r"^tau_max must be positive and finite"),
    (dict(tau_max=[1.0, float("inf")]), r"^tau_max must be positive and finite"),
    (dict(tau_max=[1.0, 2.0, 3.0]), r"^tau_max must be a number or 2 numbers"),
    (dict(tau_max="big"), r"^tau_max must be a number or 2 numbers"),
    (dict(tau_max=[[1.0, 2.0]]), r"^tau_max must be a number or 2 numbers"),
    (dict(progress="yes"), r"^progress must be True or False"),
    (dict(compiled=1), r"^compiled must be True or False"),
    (dict(parametric=None), r"^parametric must be True or False"),
    (dict(name=3), r"^name must be a string"),
    (dict(dt=0.0), r"^dt must be positive"),
    (dict(t_final=-1.0), r"^t_final must be positive"),
    (dict(max_memory_mb=0), r"max_memory_mb"),
])
def test_bad_option_is_named(parts, kw, message):
    with pytest.raises(ValueError, match=message):
        call(parts, **kw)


def test_controller_for_another_robot_is_named(parts):
    """A planar3 controller (3 joints) on the rr plant (2): one line naming both robots."""
    with pytest.raises(ValueError, match=r"^controller: it is for 3 joints \(robot planar3\), the plant has 2 "
                                         r"\(robot rr\)$"):
        call(parts, controller=parts["controller3"])


def test_reference_for_another_number_of_joints_is_named(parts):
    with pytest.raises(ValueError, match=r"^reference: it is for 3 joints, the plant has 2 \(robot rr\)$"):
        call(parts, reference=Sinusoid((0.1, 0.2, 0.3), (1.0, 1.0, 1.0)))
    with pytest.raises(ValueError, match=r"^reference: it is for 2 joints, the plant has 3 \(robot planar3\)$"):
        call(parts, plant=ArmPlant(parts["planar3"]), controller=parts["controller3"])


@pytest.mark.parametrize("what, obj, message", [
    ("plant", object(), r"^plant: a object is not a plant \(no n, n_states"),
    ("controller", "PD", r"^controller: a str is not a controller"),
    ("reference", 3.0, r"^reference: a float is not a reference \(no signals\)$"),
])
def test_not_a_part_is_named(parts, what, obj, message):
    with pytest.raises(ValueError, match=message):
        call(parts, **{what: obj})


@pytest.mark.parametrize("events, message", [
    (ParameterEvent(0.5, (1.0,) * 11), r"^events must be a tuple of ParameterEvent, got ParameterEvent$"),
    ((0.5,), r"^events\[0\] must be a ParameterEvent \(time, p\), got float$"),
    ((ParameterEvent(0.5, (1.0,) * 3),), r"^events\[0\].p must have 11 entries \(the parameters of robot rr\), got 3$"),
    ((ParameterEvent(0.5, (float("nan"),) * 11),), r"^events\[0\].p must be finite$"),
])
def test_bad_events_are_named(parts, events, message):
    with pytest.raises(ValueError, match=message):
        call(parts, events=events)


def test_event_parameters_are_checked_for_physical_consistency(parts):
    """An event's p is a parameter set the run uses: a negative mass or inertia is refused by name."""
    p = dict(parts["rr"].parameters)
    for key, value, message in (("m2", -1.0, r"events\[1\].p: m2 must be positive"),
                                ("I2", -0.1, r"events\[1\].p: (I2 must be non-negative|link 2 \(I2\))")):
        bad = [value if k == key else v for k, v in p.items()]
        ok = list(parts["rr"].payload_parameters(1.0).values())
        with pytest.raises(ValueError, match=message):
            call(parts, events=(ParameterEvent(0.2, tuple(ok)), ParameterEvent(0.5, tuple(bad))))


def test_closed_loop_checks_its_own_arguments(parts):
    base = dict(plant=parts["plant"], controller=parts["controller"], reference=parts["reference"])
    for kw, message in ((dict(samples_per_chunk=0), "samples_per_chunk"), (dict(steps_per_sample=0), "steps_per_sample"),
                        (dict(dt=-1e-3), "dt"), (dict(tau_max=(-1.0, 1.0)), "tau_max"),
                        (dict(controller=parts["controller3"]), "controller: it is for 3 joints")):
        with pytest.raises(ValueError, match=f"^{message}"):
            ClosedLoop(**{**base, **kw})


def test_good_arguments_still_build_a_loop(parts):
    """Broken variant guard: the checks above do not refuse a correct call (the loop is built,
    not compiled or run)."""
    loop = ClosedLoop(parts["plant"], parts["controller"], parts["reference"], dt=1e-3, steps_per_sample=10,
                      samples_per_chunk=5, tau_max=(50.0, 50.0))
    assert loop.nx == 4 and loop.tau_max == (50.0, 50.0)


@pytest.mark.parametrize("kw, message", [
    (dict(n_threads=0), r"^n_threads must be an integer >= 1, got 0$"),
    (dict(n_threads=1.5), r"^n_threads must be an integer >= 1"),
    (dict(samples_per_chunk=0), r"^samples_per_chunk must be an integer >= 1"),
    (dict(state_bound=-1.0), r"^state_bound must be a finite number > 0"),
    (dict(events=ParameterEvent(0.5, (1.0,) * 11)), r"^events must be a tuple"),
    (dict(events=((ParameterEvent(0.5, (1.0,) * 3),), ())), r"^events\[0\]\[0\].p must have 11 entries"),
])
def test_batch_options_are_named(parts, kw, message):
    with pytest.raises(ValueError, match=message):
        simulate_batch(parts["plant"], [parts["controller"], parts["controller"]], parts["reference"], t_final=1.0, **kw)


def test_batch_names_the_run_whose_controller_does_not_fit(parts):
    with pytest.raises(ValueError, match=r"^controllers\[1\]: it is for 3 joints \(robot planar3\)"):
        simulate_batch(parts["plant"], [parts["controller"], parts["controller3"]], parts["reference"], t_final=1.0)
