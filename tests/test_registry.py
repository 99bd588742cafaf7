"""The one registry (rrarm.model.registry) and what the entries declare.

- Registration refuses an entry that leaves a required property out, or gives a value outside its
  choices, in one line naming the kind, the entry and the property (every required property of
  every kind, from a valid entry with that property removed).
- A reference's Bound holds: sup |signal| over densely sampled times is within what the entry
  declares, for every registered reference on its examples and the shipped scenarios' references;
  a bound too small (a broken variant) is caught.
- A plant's inputs: every field declared to enter through z0 and p leaves the structure key
  unchanged when it changes, and the loop shared with the original plant gives (at the new z0 and
  p) the derivative and the logged signals of a loop built for the new plant; declaring the
  mass-spring's k_e (which its logged force reads) an input is caught.
- Certificates: every certificate of certificates.json that a controller can name has an entry
  (its lemmas), and every controller example names a registered certificate; a certificate
  without an entry is "not certified".
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import rrarm
from rrarm.control.registry import CONTROLLERS, ControllerEntry, controllers
from rrarm.model.arm import ArmParameters, as_robot
from rrarm.model.robot import Robot
from rrarm.model.registry import REQUIRED, RegistryError
from rrarm.scenario.schema import parse_scenario
from rrarm.sim.closed_loop import ClosedLoop
from rrarm.sim.registry import PLANTS, Bound, Inputs, PlantEntry, ReferenceEntry, plants, references
from rrarm.stability.certificate_registry import CERTIFICATES, CertificateEntry

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = {"rr": 2, "planar3": 3}


def required_properties(entry_type) -> list[str]:
    return [f.name for f in dataclasses.fields(entry_type) if f.default is REQUIRED]


def one_of_each():
    return [controllers()["adaptive"], plants()["arm"], references()["sinusoid"],
            CERTIFICATES["adaptive_joint_space"]]


# -- registration ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("entry, prop", [(e, p) for e in one_of_each() for p in required_properties(type(e))],
                         ids=lambda v: v if isinstance(v, str) else f"{type(v).__name__}:{v.name}")
def test_an_entry_without_a_required_property_is_refused(entry, prop):
    with pytest.raises(RegistryError) as err:
        dataclasses.replace(entry, **{prop: REQUIRED})
    message = str(err.value)
    assert message.startswith(f"{entry.what} entry {entry.name!r}: property {prop!r} is required (")
    assert "\n" not in message


def test_every_kind_declares_the_properties_of_the_task():
    assert set(required_properties(ControllerEntry)) >= {"space", "consumes", "certified_law", "exportable",
                                                         "certificate"}
    assert set(required_properties(ReferenceEntry)) >= {"space", "bounded", "signals"}
    assert "inputs" in required_properties(PlantEntry)
    assert required_properties(CertificateEntry) == ["lemmas"]


@pytest.mark.parametrize("change, message", [
    (lambda e: dataclasses.replace(e, space="both"), "property 'space' must be one of 'joint', 'task', got 'both'"),
    (lambda e: dataclasses.replace(e, exportable=False), "property 'export_note' is required when exportable is False"),
    (lambda e: dataclasses.replace(e, consumes=()), "property 'consumes' must be a non-empty tuple"),
    (lambda e: dataclasses.replace(e, plant_spaces=("wall",)), "property 'plant_spaces' must be a non-empty tuple"),
    (lambda e: dataclasses.replace(e, name="other"), "property 'spec' must have the field type: Literal['other']"),
    (lambda e: dataclasses.replace(e, certified_law=None), "property 'certified_law' must be a function"),
], ids=["space", "export_note", "consumes", "plant_spaces", "spec", "certified_law"])
def test_a_controller_entry_with_a_wrong_value_is_refused(change, message):
    with pytest.raises(RegistryError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        change(controllers()["pd"])


def test_wrong_plant_reference_and_certificate_values_are_refused():
    arm, sinusoid = plants()["arm"], references()["sinusoid"]
    with pytest.raises(RegistryError, match=r"plant entry 'arm': property 'inputs' names m9, not a field of ArmPlant"):
        dataclasses.replace(arm, inputs=Inputs(z0=("q0",), p=("m9",)))
    with pytest.raises(RegistryError, match=r"property 'inputs' must be Inputs\(z0=..., p=...\)"):
        dataclasses.replace(arm, inputs=("q0",))
    with pytest.raises(RegistryError, match="reference entry 'sinusoid': property 'bounded' must be a Bound or None"):
        dataclasses.replace(sinusoid, bounded="amplitude")
    with pytest.raises(RegistryError, match="property 'bounded' bounds r, not one of its signals"):
        dataclasses.replace(sinusoid, bounded=Bound("amplitude", of=("r",)))
    with pytest.raises(ValueError, match="unsupported call"):
        Bound("open('x')")
    with pytest.raises(ValueError, match="not an expression"):
        Bound("amplitude *")
    with pytest.raises(RegistryError, match="certificate entry 'x': property 'lemmas' names 'skew': the lemmas are"):
        CertificateEntry("x", lemmas=("skew",))
    with pytest.raises(RegistryError, match="a controller registry takes ControllerEntry, got PlantEntry"):
        CONTROLLERS.register(arm)
    with pytest.raises(KeyError, match="no plant 'wall' is registered"):
        PLANTS["wall"]


# -- references: the declared bound holds ------------------------------------------------------------------
def _scenario_with(ref_name: str, robot: str = "rr", reference: dict | None = None):
    """A scenario whose reference is `ref_name` (its example), with a controller that tracks it."""
    entry = references()[ref_name]
    name, ctrl = next((k, e) for k, e in controllers().items() if e.tracks(entry))
    plant = next(p for p in plants().values() if ctrl.runs_on(p) and (p.robot or robot == "rr"))
    n = ROBOTS[robot]
    return parse_scenario({"name": "b", "robot": robot, "plant": {"type": plant.types[0], **plant.example(n)},
                           "reference": reference or {"type": ref_name, **entry.example(n, plant)},
                           "controller": {"type": name, **ctrl.examples(n, plant)[0]},
                           "simulation": {"t_final": 0.1}})


def sampled_sup(reference, signals, t_final: float) -> dict:
    """max over t of |signal| per entry, on a grid of 20,001 times (plus each period's quarter points)."""
    t = ca.SX.sym("t")
    sig = reference.signals(t)
    f = ca.Function("s", [t], [sig[k] for k in signals])
    times = np.linspace(0.0, t_final, 20001)
    out = f.map(len(times))(times)
    out = out if isinstance(out, (list, tuple)) else [out]
    return {k: np.abs(np.array(v)).max(axis=1) for k, v in zip(signals, out)}


def bound_cases():
    out = []
    for name, entry in references().items():
        if entry.bounded is None:
            continue
        for robot in ROBOTS:
            out.append(pytest.param(name, robot, None, id=f"{name}-{robot}"))
    for path in ("force.yaml", "compare.yaml", "opspace_elbow3.yaml"):     # ramps and a sine; pulse levels; 3-D
        out.append(pytest.param(None, None, path, id=path))
    return out


def _reference_of(name, robot, path):
    if path is not None:
        s = rrarm.load_scenario(ROOT / "scenarios" / path)
        return references()[s.reference.type], s.build_reference(), s.simulation.t_final
    return references()[name], _scenario_with(name, robot).build_reference(), 30.0


@pytest.mark.parametrize("name, robot, path", bound_cases())
def test_the_declared_bound_holds(name, robot, path):
    entry, reference, t_final = _reference_of(name, robot, path)
    bounds = entry.bounds(reference)
    sup = sampled_sup(reference, tuple(bounds), t_final)
    for k, b in bounds.items():
        assert np.all(np.isfinite(b)), k
        assert np.all(sup[k] <= b * (1 + 1e-9) + 1e-12), (k, sup[k], b)


def test_a_bound_too_small_is_caught():
    """Broken variant: the sinusoid's bound without the powers of omega (|qd_d| <= A) does not hold."""
    entry, reference, t_final = _reference_of("sinusoid", "rr", None)
    broken = dataclasses.replace(entry, bounded=Bound("(abs(amplitude), abs(amplitude), abs(amplitude))"))
    bounds = broken.bounds(reference)
    sup = sampled_sup(reference, tuple(bounds), t_final)
    assert not all(np.all(sup[k] <= b * (1 + 1e-9) + 1e-12) for k, b in bounds.items())


# -- plants: the fields declared as inputs reach the loop only through z0 and p -----------------------------
def perturbed(value):
    """Another value of a plant's input field: numbers moved, a robot's every parameter scaled."""
    if isinstance(value, (Robot, ArmParameters)):
        robot = as_robot(value)
        return robot.with_parameters(**{k: 1.1 * v for k, v in robot.parameters.items()})
    if isinstance(value, tuple):
        return tuple(float(v) + 0.1 for v in value)
    return 1.3 * float(value) + 0.1


def input_cases():
    out = []
    for kind, entry in plants().items():
        for robot in (ROBOTS if entry.robot or kind == "linear" else ("rr",)):
            for field in entry.inputs.fields:
                out.append(pytest.param(kind, robot, field, id=f"{kind}-{robot}-{field}"))
    return out


def _loops(kind, robot, field):
    entry = plants()[kind]
    ctrl_name, ctrl = next((k, c) for k, c in controllers().items() if c.runs_on(entry))
    ref = next(k for k, e in references().items() if ctrl.tracks(e))
    n = ROBOTS[robot]
    s = parse_scenario({"name": "i", "robot": robot, "plant": {"type": entry.types[0], **entry.example(n)},
                        "reference": {"type": ref, **references()[ref].example(n, entry)},
                        "controller": {"type": ctrl_name, **ctrl.examples(n, entry)[0]},
                        "simulation": {"t_final": 0.1}})
    plant, (c,), r = s.build_plant(), s.build_controllers().values(), s.build_reference()
    other = dataclasses.replace(plant, **{field: perturbed(getattr(plant, field))})
    return ClosedLoop(plant, c, r), ClosedLoop(other, c, r)


def assert_inputs_only_through_z0_and_p(kind, robot, field):
    shared, own = _loops(kind, robot, field)
    assert shared.structure.digest == own.structure.digest, f"{field} changed the structure key"
    assert not np.array_equal(shared.initial(), own.initial()), f"{field} reached neither z0 nor p"
    baked = dataclasses.replace(own, parametric=False)
    rng = np.random.default_rng(5)
    p = own.plant.parameter_vector()
    for _ in range(3):
        x, t = own.initial()[:own.nx] + rng.uniform(-0.2, 0.2, own.nx), rng.uniform(0.0, 2.0)
        np.testing.assert_allclose(np.array(shared.ode(x, t, p, shared.w)), np.array(baked.ode(x, t, p, baked.w)),
                                   rtol=1e-12, atol=1e-12, err_msg="derivative")
        a, b = shared.signals(x, t, shared.w), baked.signals(x, t, baked.w)
        for u, v in zip(a if isinstance(a, (list, tuple)) else [a], b if isinstance(b, (list, tuple)) else [b]):
            np.testing.assert_allclose(np.array(u), np.array(v), rtol=1e-12, atol=1e-12, equal_nan=True,
                                       err_msg="logged signals")


@pytest.mark.parametrize("kind, robot, field", input_cases())
def test_declared_inputs_enter_only_through_z0_and_p(kind, robot, field):
    assert_inputs_only_through_z0_and_p(kind, robot, field)


def test_an_input_the_graph_reads_is_caught():
    """Broken variant: the mass-spring's k_e declared among p (its logged contact force k_e x reads
    the field): the shared loop logs the old k_e."""
    entry = plants()["mass_spring"]
    wrong = dataclasses.replace(entry, inputs=Inputs(z0=entry.inputs.z0, p=(*entry.inputs.p, "k_e")))
    PLANTS.register(wrong)
    try:
        with pytest.raises(AssertionError, match="logged signals"):
            assert_inputs_only_through_z0_and_p("mass_spring", "rr", "k_e")
    finally:
        PLANTS.register(entry)


# -- certificates ----------------------------------------------------------------------------------------
def test_every_nameable_certificate_has_an_entry():
    from rrarm.stability.certificates import load_certificates
    doc = load_certificates()["certificates"]
    for name, entry in CERTIFICATES.items():
        if entry.check is None and entry.record is None:
            assert name in doc, f"entry {name} names no record of certificates.json"
    proved = {k for k, rec in doc.items() if rec["kind"] in ("certificate", "limit")}
    assert proved <= set(CERTIFICATES), f"records without an entry (their lemmas): {sorted(proved - set(CERTIFICATES))}"
    for name, ctrl in controllers().items():
        for kind, plant in plants().items():
            if not ctrl.runs_on(plant):
                continue
            for robot in (ROBOTS if plant.robot or kind == "linear" else ("rr",)):
                for spec in ctrl.examples(ROBOTS[robot], plant):
                    ref = next(k for k, e in references().items() if ctrl.tracks(e))
                    s = parse_scenario({"name": "c", "robot": robot,
                                        "plant": {"type": plant.types[0], **plant.example(ROBOTS[robot])},
                                        "reference": {"type": ref, **references()[ref].example(ROBOTS[robot], plant)},
                                        "controller": {"type": name, **spec}, "simulation": {"t_final": 0.1}})
                    (c,) = s.build_controllers().values()
                    inner = getattr(c, "inner", c)
                    cert = ctrl.certificate_of(inner, plant)
                    assert not cert.available or cert.name in CERTIFICATES, (name, kind, cert.name)


def test_a_certificate_without_an_entry_is_not_certified():
    from rrarm.stability.certificate_registry import register_certificate, unregister_certificate
    from rrarm.stability.verify import verify_scenario
    s = rrarm.load_scenario(ROOT / "scenarios" / "adaptive.yaml")
    (check,) = verify_scenario(s)
    assert check.ok and check.certificate == "adaptive_joint_space_no_friction"
    entry = CERTIFICATES["adaptive_joint_space_no_friction"]
    unregister_certificate(entry.name)
    try:
        (check,) = verify_scenario(s)
    finally:
        register_certificate(entry)
    assert not check.ok
    assert check.failures == ["certificate registered: not met (no entry 'adaptive_joint_space_no_friction')"]


def test_a_certificate_entry_without_a_record_is_not_certified():
    """An entry that names no record of certificates.json (and gives none) is one row, not a crash."""
    from rrarm.stability.certificate_registry import register_certificate
    from rrarm.stability.verify import verify_scenario
    s = rrarm.load_scenario(ROOT / "scenarios" / "adaptive.yaml")
    entry = CERTIFICATES["adaptive_joint_space_no_friction"]
    register_certificate(dataclasses.replace(entry, name="adaptive_joint_space_no_friction_v2"))
    adaptive = controllers()["adaptive"]
    CONTROLLERS.register(dataclasses.replace(adaptive, certificate=lambda c, plant: dataclasses.replace(
        adaptive.certificate_of(c, plant), name="adaptive_joint_space_no_friction_v2")))
    try:
        (check,) = verify_scenario(s)
    finally:
        CONTROLLERS.register(adaptive)
        CERTIFICATES.unregister("adaptive_joint_space_no_friction_v2")
    assert not check.ok and len(check.failures) == 1
    assert "no certificate 'adaptive_joint_space_no_friction_v2' in" in check.failures[0]
