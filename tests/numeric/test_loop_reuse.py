"""One compiled closed loop per structure (rrarm.sim.closed_loop, rrarm.sim.loop_cache,
rrarm.sim.twin): runs that differ only in numbers (gains, the belief's parameters, theta_hat(0),
reference amplitudes, payload, torque limits) reuse the loop, and give what a loop with those
numbers baked in gives (1e-12) for every registered controller kind; a structural change (dt,
controller kind, robot, saturation on/off, a flag) builds another loop and never shares a key;
batched runs equal the runs one at a time, a diverging run of a batch keeps its own time."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import casadi as ca
import numpy as np
import pytest

import rrarm
from rrarm.control import PD, PID, ComputedTorque, ModelReference, SlotineLi
from rrarm.control.base import Stateless, trajectory_desired
from rrarm.control.registry import controllers
from rrarm.scenario.schema import ScenarioError, parse_scenario
from rrarm.sim import loop_cache
from rrarm.sim.batch import simulate_batch
from rrarm.sim.closed_loop import ClosedLoop
from rrarm.sim.plants import ArmPlant
from rrarm.sim.references import Pulse, PulseTrains, Sinusoid
from rrarm.sim.registry import plants, references
from rrarm.sim.simulate import ParameterEvent, SimulationDiverged, simulate

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROBOTS = {"rr": 2, "planar3": 3}
T = 0.3          # short horizons: the claims are about structure, not about long runs

MRAC = Path(__file__).resolve().parents[2] / "scenarios" / "mrac.yaml"   # whatever the working folder


def scenario(robot, ctype, spec, plant, t_final=T):
    n, entry, p = ROBOTS[robot], controllers()[ctype], plants()[plant]
    ref = next(k for k, e in references().items() if entry.tracks(e))
    spec_plant = {"type": p.types[0], **p.example(n)}
    if plant == "arm":             # away from the stretched arm, where task-space laws are singular
        spec_plant["q0"] = [0.3, 1.0, 0.5][:n]
    return parse_scenario({"name": "c", "robot": robot, "plant": spec_plant,
                           "reference": {"type": ref, **references()[ref].example(n, p)},
                           "controller": {"type": ctype, **spec}, "simulation": {"t_final": t_final}})


def parts(s):
    (c,) = s.build_controllers().values()
    return s.build_plant(), c, s.build_reference()


def assert_same_run(a, b, rtol=1e-12):
    for key in ("t", "q", "qd", "tau", "xc", "p"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=rtol, atol=rtol, err_msg=key)
    assert a.desired.keys() == b.desired.keys() and a.signals.keys() == b.signals.keys()
    for key in a.desired:
        np.testing.assert_allclose(a.desired[key], b.desired[key], rtol=rtol, atol=rtol, err_msg=key)
    for key in a.signals:
        np.testing.assert_allclose(a.signals[key], b.signals[key], rtol=rtol, atol=rtol, err_msg=key)


def run(plant, c, ref, **kw):
    return simulate(plant, c, ref, t_final=kw.pop("t_final", T), **kw)


# -- the MRAC of scenarios/mrac.yaml, as rrarm-sim builds it ---------------------------------------
@pytest.fixture(scope="module")
def mrac():
    s = rrarm.load_scenario(MRAC)
    return parts(s)


def with_inner(c: ModelReference, **changes) -> ModelReference:
    return dataclasses.replace(c, inner=dataclasses.replace(c.inner, **changes))


def test_changed_numbers_reuse_the_loop(mrac):
    plant, c, ref = mrac
    base = run(plant, c, ref)
    loops, graphs = loop_cache.build_count(), loop_cache.stats()["graphs"]
    variants = {
        "K_D": (plant, with_inner(c, K_D=c.inner.K_D * 1.7), ref),
        "lam": (plant, with_inner(c, lam=c.inner.lam * 0.5), ref),
        "Gamma": (plant, with_inner(c, Gamma=c.inner.Gamma * 3.0), ref),
        "theta_hat0": (plant, with_inner(c, theta_hat0=np.linspace(0.1, 0.9, 9)), ref),
        "reference model": (plant, dataclasses.replace(c, model=dataclasses.replace(c.model, a_m0=30.0)), ref),
        "pulse amplitude": (plant, c, PulseTrains(dataclasses.replace(ref.r1, high=5.0), ref.r2)),
        "plant": (ArmPlant(plant.robot.with_parameters(m2=4.0), q0=(0.1, -0.2)), c, ref),
    }
    results = {}
    for label, (p, ci, r) in variants.items():
        results[label] = run(p, ci, r)
    payload = plant.payload_vector(plant.parameter_vector(), 1.5)
    results["payload"] = run(plant, c, ref, events=(ParameterEvent(0.1, tuple(payload)),))
    assert loop_cache.build_count() == loops, "a run that changed only numbers set up a new loop"
    assert loop_cache.stats()["graphs"] == graphs
    for label, r in results.items():      # and each change did change the run
        assert not (np.array_equal(r.q, base.q) and np.array_equal(r.xc, base.xc)), label
    # The plant's numbers reach the loop through p and z0 only (its registry entry's inputs):
    # the shared loop equals one built for that plant.
    p2, c2, r2 = variants["plant"]
    assert_same_run(results["plant"], run(p2, c2, r2, parametric=False))


def test_changed_belief_reuses_the_loop():
    """Eq. 22's Y does not depend on p, so the belief shows in computed torque (H, C, G of the model)."""
    plant, sin = ArmPlant(), Sinusoid()
    ct = ComputedTorque(100.0 * np.eye(2), 20.0 * np.eye(2), model=rrarm.Robot.load("rr"))
    base = run(plant, ct, sin)
    loops = loop_cache.build_count()
    wrong = run(plant, dataclasses.replace(ct, model=rrarm.Robot.load("rr", L1=1.2, m2=4.0)), sin)
    gains = run(plant, dataclasses.replace(ct, K_P=50.0 * np.eye(2)), sin)
    assert loop_cache.build_count() == loops
    assert not np.allclose(wrong.q, base.q) and not np.allclose(gains.q, base.q)
    assert_same_run(wrong, run(plant, dataclasses.replace(ct, model=rrarm.Robot.load("rr", L1=1.2, m2=4.0)), sin,
                               parametric=False))


def test_plant_numbers_through_p_and_z0():
    """The plant entries' inputs (rrarm.sim.registry): a linear plant's a1, a0, b (its p) and q0 (z0) are not
    in the key, and the shared loop equals the baked one; a mass-spring k_e, which its logged
    contact force reads directly, is in the key."""
    from rrarm.sim.plants import LinearPlant, MassSpringPlant
    a, b = LinearPlant(3.0, 25.0, 1.0, q0=(0.1, 0.0)), LinearPlant(4.0, 20.0, 2.0, q0=(0.0, 0.3))
    law = PD(50.0 * np.eye(2), 5.0 * np.eye(2))
    assert ClosedLoop(a, law, Sinusoid()).structure.digest == ClosedLoop(b, law, Sinusoid()).structure.digest
    run(a, law, Sinusoid())
    loops = loop_cache.build_count()
    shared = run(b, law, Sinusoid())
    assert loop_cache.build_count() == loops
    assert_same_run(shared, run(b, law, Sinusoid(), parametric=False))
    digest = lambda plant: ClosedLoop(plant, law, Sinusoid()).structure.digest  # noqa: E731
    assert digest(MassSpringPlant(1.0, 1000.0, 0.01)) == digest(MassSpringPlant(2.0, 1000.0, 0.02))
    assert digest(MassSpringPlant(1.0, 1000.0)) != digest(MassSpringPlant(1.0, 2000.0))


def test_saturation_limits_are_numbers(mrac):
    plant, c, ref = mrac
    a = run(plant, c, ref, tau_max=50.0)
    loops = loop_cache.build_count()
    b = run(plant, c, ref, tau_max=(20.0, 1.0))
    assert loop_cache.build_count() == loops
    assert np.abs(b.tau).max(axis=0) == pytest.approx([20.0, 1.0]) and np.abs(a.tau).max() <= 50.0
    assert_same_run(b, run(plant, c, ref, tau_max=(20.0, 1.0), parametric=False))


def structures(mrac):
    """Loops that must not share a key with each other."""
    plant, c, ref = mrac
    planar3 = rrarm.Robot.load("planar3")
    pd = PD(100.0 * np.eye(2), 20.0 * np.eye(2))
    sin = Sinusoid()
    return {
        "mrac": ClosedLoop(plant, c, ref),
        "dt": ClosedLoop(plant, c, ref, dt=2e-3),
        "steps per sample": ClosedLoop(plant, c, ref, steps_per_sample=5),
        "samples per chunk": ClosedLoop(plant, c, ref, samples_per_chunk=100),
        "saturation": ClosedLoop(plant, c, ref, tau_max=(50.0, 50.0)),
        "pd": ClosedLoop(plant, pd, sin),
        "pd gravity": ClosedLoop(plant, dataclasses.replace(pd, gravity_compensation=True), sin),
        "pd dense K_D": ClosedLoop(plant, dataclasses.replace(pd, K_D=np.array([[20.0, 1.0], [1.0, 20.0]])), sin),
        "computed torque": ClosedLoop(plant, ComputedTorque(100.0 * np.eye(2), 20.0 * np.eye(2)), sin),
        "friction": ClosedLoop(plant, with_inner(c, friction=True, Gamma=np.eye(11), theta_hat0=np.zeros(11)), ref),
        "pid": ClosedLoop(plant, dataclasses.replace(c, inner=PID(rrarm.control.TABLE_II)), ref),
        "planar3": ClosedLoop(ArmPlant(planar3), PD(100.0 * np.eye(3), 20.0 * np.eye(3), model=planar3),
                              Sinusoid((0.1, 0.2, 0.3), (1.0, 2.0, 3.0))),
        "rr_standard": ClosedLoop(ArmPlant(rrarm.Robot.load("rr_standard")),
                                  PD(100.0 * np.eye(2), 20.0 * np.eye(2), model=rrarm.Robot.load("rr_standard")),
                                  sin),
        "setpoint": ClosedLoop(plant, pd, rrarm.sim.references.Setpoint((0.1, 0.2))),
    }


def test_structures_never_share_a_key(mrac):
    loops = structures(mrac)
    digests = {label: loop.structure.digest for label, loop in loops.items()}
    assert None not in digests.values()
    seen = {}
    for label, d in digests.items():
        assert d not in seen, f"{label} shares its key with {seen.get(d)}"
        seen[d] = label
    plant, c, ref = mrac
    # ... while numbers share one
    assert ClosedLoop(plant, with_inner(c, K_D=3 * c.inner.K_D), ref).structure.digest == digests["mrac"]
    assert ClosedLoop(plant, c, ref, tau_max=(1.0, 2.0)).structure.digest == digests["saturation"]


def test_structural_changes_build_a_loop(mrac):
    plant, c, ref = mrac
    loop_cache.clear()             # other tests set up some of these structures already
    run(plant, c, ref)
    for label, change in {"dt": dict(dt=2e-3), "saturation": dict(tau_max=80.0)}.items():
        before = loop_cache.build_count()
        run(plant, c, ref, **change)
        assert loop_cache.build_count() == before + 1, label
    before = loop_cache.build_count()
    run(plant, dataclasses.replace(c, inner=PID(rrarm.control.TABLE_II)), ref)
    assert loop_cache.build_count() == before + 1, "controller kind"
    planar3 = rrarm.Robot.load("planar3")
    before = loop_cache.build_count()
    run(ArmPlant(planar3), PD(100.0 * np.eye(3), 20.0 * np.eye(3), model=planar3), Sinusoid((0.1, 0.2, 0.3), (1.0, 2.0, 3.0)))
    assert loop_cache.build_count() == before + 1, "robot"


# -- the shared loop equals a loop with the numbers baked in, every controller kind ----------------
def cases():
    out = []
    for name, entry in controllers().items():
        for robot in ROBOTS:
            # a MuJoCo plant has no compiled loop of its own (tests/mujoco_plant/ runs its loop)
            for plant in (k for k, e in plants().items() if entry.runs_on(e) and k != "mujoco"):
                for k, spec in enumerate(entry.examples(ROBOTS[robot], plants()[plant])):
                    out.append(pytest.param(robot, name, spec, plant, id=f"{robot}-{name}{k}-{plant}"))
    return out


@pytest.mark.parametrize("robot, ctype, spec, plant", cases())
def test_shared_loop_equals_baked_numbers(robot, ctype, spec, plant):
    try:
        s = scenario(robot, ctype, spec, plant)
    except ScenarioError:
        pytest.skip(f"{ctype} does not run on {robot}")
    p, c, ref = parts(s)
    outcome(p, c, ref)                               # the loop of this structure exists now
    other = scaled(c, 1.3)
    loops = loop_cache.build_count()
    shared = outcome(p, other, ref)
    if ClosedLoop(p, c, ref).resolved().structure.parametric:
        assert loop_cache.build_count() == loops, "new numbers built a new loop"
    # the baked graph evaluated by CasADi's VM: the same expressions as a compiled baked loop, without
    # a compile per case (compiled and VM evaluations agree: tests/numeric/test_compiled_units.py)
    baked = outcome(p, other, ref, parametric=False, compiled=False)
    if isinstance(baked, SimulationDiverged):        # (an example far from its task-space path)
        assert isinstance(shared, SimulationDiverged) and shared.time == baked.time
    else:
        assert_same_run(shared, baked)


def outcome(*args, **kw):
    try:
        return run(*args, **kw)
    except SimulationDiverged as exc:
        return exc


def scaled(obj, factor):
    """obj with every float gain of its parametric parts scaled (not the belief's parameters)."""
    if dataclasses.is_dataclass(obj) and getattr(type(obj), "parametric", False):
        changes = {}
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if isinstance(v, float) and f.name not in ("N",):
                changes[f.name] = v * factor
            elif isinstance(v, np.ndarray) and f.name != "theta_hat0":
                changes[f.name] = v * factor
            elif isinstance(v, dict):
                changes[f.name] = {k: scaled(x, factor) for k, x in v.items()}
            elif isinstance(v, tuple) and v and dataclasses.is_dataclass(v[0]):
                changes[f.name] = tuple(scaled(x, factor) for x in v)
            elif dataclasses.is_dataclass(v):
                changes[f.name] = scaled(v, factor)
        return dataclasses.replace(obj, **changes)
    return obj


def test_scaled_changes_the_gains():
    c = SlotineLi(np.eye(2), np.eye(2), np.eye(9), np.zeros(9))
    assert scaled(c, 2.0).K_D[0, 0] == 2.0 and scaled(c, 2.0).Gamma[3, 3] == 2.0


# -- controllers that do not take symbols -----------------------------------------------------------
@dataclass(frozen=True)
class BakedPD(Stateless):
    """Not parametric: its gain is a constant of the graph, so it goes into the key."""

    k: float
    n: int = 2
    name: ClassVar[str] = "baked"
    law = lambda self, t, q, qd, xc, ref: (-self.k * (q - ref["q_d"]) - 10.0 * qd, ca.DM.zeros(0, 1))
    desired = staticmethod(trajectory_desired)


@dataclass(frozen=True)
class FloatPD(BakedPD):
    """Claims to be parametric but converts its gain with float(): falls back to baked numbers."""

    parametric: ClassVar[bool] = True
    law = lambda self, t, q, qd, xc, ref: (-float(self.k) * (q - ref["q_d"]) - 10.0 * qd, ca.DM.zeros(0, 1))


@pytest.mark.parametrize("cls", [BakedPD, FloatPD])
def test_controllers_without_symbols_get_a_loop_per_number(cls):
    plant, ref = ArmPlant(), Sinusoid()
    a = run(plant, cls(100.0), ref)
    before = loop_cache.build_count()
    b = run(plant, cls(300.0), ref)
    assert loop_cache.build_count() == before + 1, "a baked gain must not reuse another gain's loop"
    assert not np.allclose(a.q, b.q)
    assert_same_run(b, run(plant, PD(300.0 * np.eye(2), 10.0 * np.eye(2)), ref), rtol=1e-11)
    before = loop_cache.build_count()
    assert_same_run(b, run(plant, cls(300.0), ref))
    assert loop_cache.build_count() == before


# -- batches -----------------------------------------------------------------------------------------
def test_batch_equals_runs_one_at_a_time(mrac):
    plant, c, ref = mrac
    cs = [with_inner(c, K_D=c.inner.K_D * f, theta_hat0=np.full(9, 0.1 * f)) for f in (0.5, 1.0, 2.0)]
    plants_ = [plant, ArmPlant(plant.robot.with_parameters(m2=3.0)), plant]
    payload = plant.payload_vector(plant.parameter_vector(), 1.0)
    events = [(ParameterEvent(0.1, tuple(payload)),), (ParameterEvent(0.1, tuple(plant.parameter_vector())),), ()]
    events[2] = (ParameterEvent(0.1, tuple(plant.payload_vector(plant.parameter_vector(), 2.0))),)
    for threads in (1, 2):
        batch = simulate_batch(plants_, cs, ref, t_final=T, events=events, n_threads=threads)
        for p, ci, ev, b in zip(plants_, cs, events, batch):
            assert_same_run(b, run(p, ci, ref, events=ev), rtol=1e-15)


def test_two_events_on_one_sample_take_the_last_as_one_run_does(mrac):
    plant, c, ref = mrac
    p0 = plant.parameter_vector()
    one, two = plant.payload_vector(p0, 1.0), plant.payload_vector(p0, 3.0)
    events = (ParameterEvent(0.1, tuple(one)), ParameterEvent(0.1, tuple(two)))
    (b,) = simulate_batch(plant, [c], ref, t_final=T, events=[events])
    assert_same_run(b, run(plant, c, ref, events=events), rtol=1e-15)
    np.testing.assert_array_equal(b.p[-1], two)


def test_a_diverging_run_keeps_its_time(mrac):
    plant, c, ref = mrac
    pd = PD(100.0 * np.eye(2), 20.0 * np.eye(2))
    unstable = PD(-400.0 * np.eye(2), -50.0 * np.eye(2))
    batch = simulate_batch(plant, [pd, unstable, pd], Sinusoid(), t_final=2.0, state_bound=1e3)
    with pytest.raises(SimulationDiverged) as single:
        run(plant, unstable, Sinusoid(), t_final=2.0, state_bound=1e3)
    assert isinstance(batch[1], SimulationDiverged) and batch[1].time == single.value.time
    assert_same_run(batch[0], run(plant, pd, Sinusoid(), t_final=2.0))
    assert_same_run(batch[2], batch[0], rtol=0)


def test_batch_refusals(mrac):
    plant, c, ref = mrac
    with pytest.raises(ValueError, match=r"controllers\[1\]: run 1 is not the structure of run 0"):
        simulate_batch(plant, [c, dataclasses.replace(c, inner=PID(rrarm.control.TABLE_II))], ref, t_final=T)
    p = tuple(plant.parameter_vector())
    with pytest.raises(ValueError, match=r"events\[1\]: the runs of a batch must share their event times"):
        simulate_batch(plant, [c, c], ref, t_final=T, events=[(ParameterEvent(0.1, p),), (ParameterEvent(0.2, p),)])


def test_batch_of_baked_controllers_runs_them_one_at_a_time():
    plant, ref = ArmPlant(), Sinusoid()
    batch = simulate_batch(plant, [BakedPD(100.0), BakedPD(300.0)], ref, t_final=T)
    assert_same_run(batch[1], run(plant, BakedPD(300.0), ref))
    assert not np.allclose(batch[0].q, batch[1].q)


# -- the scenario path, threads, the disk cache, objects without a key --------------------------------
def test_scenarios_that_differ_in_numbers_share_the_loop():
    """rrarm.simulate(scenario), as rrarm-sim and rrarm-sweep call it: no API change, no rebuild."""
    import yaml
    data = yaml.safe_load(MRAC.read_text())
    data["simulation"]["t_final"], data["expect"] = T, {}
    first = rrarm.simulate(parse_scenario(data, "mrac.yaml"))
    loops = loop_cache.build_count()
    data["controller"]["adaptive"].update(K_D=[150.0, 80.0], Gamma=3.0, theta_hat0=[0.5] * 9)
    data["reference"]["r1"]["high"] = 6.0
    data["plant"]["params"] = {"m2": 3.5}
    second = rrarm.simulate(parse_scenario(data, "mrac.yaml"))
    assert loop_cache.build_count() == loops
    assert not np.allclose(first.q, second.q)


def test_concurrent_runs_in_threads(mrac):
    """A threaded sweep (several simulate() calls at once on one loop) gives the sequential numbers."""
    from concurrent.futures import ThreadPoolExecutor
    plant, c, ref = mrac
    cs = [with_inner(c, K_D=c.inner.K_D * (1 + 0.2 * k)) for k in range(4)]
    sequential = [run(plant, ci, ref) for ci in cs]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda ci: run(plant, ci, ref), cs))
    for a, b in zip(sequential, threaded):
        assert_same_run(a, b, rtol=0)


PROBE = r"""
import json, numpy as np, rrarm
from rrarm.control import PD
from rrarm.sim import loop_cache
from rrarm.sim.plants import ArmPlant
from rrarm.sim.references import Sinusoid
r = rrarm.simulate(ArmPlant(), PD({k} * np.eye(2), 20.0 * np.eye(2)), Sinusoid(), t_final=0.2)
print(json.dumps({{**loop_cache.stats(), "q": r.q[-1].tolist()}}))
"""


def test_a_fresh_process_loads_the_structure_from_disk(tmp_path):
    """No expression graph, no compilation: the library is found by the structure's key."""
    import json
    import os
    import subprocess
    import sys
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}

    def probe(gain):
        out = subprocess.run([sys.executable, "-c", PROBE.format(k=gain)], env=env, capture_output=True, text=True,
                             check=True, cwd=os.getcwd())
        return json.loads(out.stdout.strip().splitlines()[-1])
    first, again, other = probe(100.0), probe(100.0), probe(300.0)
    assert first["compilations"] == 1 and first["graphs"] >= 1
    for later in (again, other):
        assert later["disk"] == 1 and later["graphs"] == 0 and later["compilations"] == 0, later
    assert again["q"] == first["q"] and other["q"] != first["q"]
    (folder,) = (tmp_path / "rrarm" / "closed_loop").iterdir()      # one structure, one library
    assert (folder / "rrarm_closed_loop.so").is_file()


class PlainLaw(BakedPD.__mro__[1]):
    """Not a dataclass: nothing states its numbers, so its loop is never cached."""

    n_states = 0

    def __init__(self, k):
        self.k = k

    def law(self, t, q, qd, xc, ref):
        return -self.k * (q - ref["q_d"]) - 10.0 * qd, ca.DM.zeros(0, 1)

    desired = staticmethod(trajectory_desired)


def test_an_object_without_a_key_is_built_for_its_run():
    plant, ref = ArmPlant(), Sinusoid()
    assert ClosedLoop(plant, PlainLaw(100.0), ref).structure.digest is None
    a = run(plant, PlainLaw(100.0), ref)
    before = loop_cache.build_count()
    b = run(plant, PlainLaw(300.0), ref)
    assert loop_cache.build_count() == before + 1
    assert_same_run(b, run(plant, BakedPD(300.0), ref), rtol=1e-11)
    assert not np.allclose(a.q, b.q)


def test_batch_of_one_structure_without_numbers():
    """Identical baked controllers share one key (and no w): one batch, the run's own numbers."""
    plant, ref = ArmPlant(), Sinusoid()
    batch = simulate_batch(plant, [BakedPD(200.0)] * 3, ref, t_final=T, n_threads=2)
    for b in batch:
        assert_same_run(b, run(plant, BakedPD(200.0), ref), rtol=0)


def test_uncompiled_batch_equals_uncompiled_runs(mrac):
    """Without the compiled library the batch maps CasADi's own functions over the runs."""
    plant, c, ref = mrac
    cs = [with_inner(c, K_D=c.inner.K_D * f) for f in (0.5, 2.0)]
    for threads in (1, 2):
        batch = simulate_batch(plant, cs, ref, t_final=0.05, compiled=False, n_threads=threads)
        for ci, b in zip(cs, batch):
            assert_same_run(b, run(plant, ci, ref, t_final=0.05, compiled=False), rtol=1e-15)
