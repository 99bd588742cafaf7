"""The exported C controller (rrarm-export) computes what rrarm's sampled-data run simulated: for
every controller kind that can be exported -- PD, computed torque, Slotine-Li, opspace, force (on a
wall, and with k_e unknown, the measured contact force a step input), MRAC, PID, hybrid -- on rr,
planar3 and the PUMA 560 (force: planar robots), the library stepped by the harness of
tests/export/harness.py (its own NumPy RK4 plant and sensor path) equals rrarm.simulate's run at
500 Hz (1 kHz where the shipped gains need it, K_D T / H < 2) with noise and quantisation (and one
period of delay where the gains allow it, K_D T / H < 1) to 1e-12 of each signal's scale (measured:
identical, the same arithmetic).  Exported without its reference generator, the step fed the
reference's signals typed out in NumPy does the same.  A broken export -- the sign of the
adaptation flipped -- is caught, and every exportable kind of the registry is covered.
"""
from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

import rrarm
from rrarm.control import SlotineLi
from rrarm.control.registry import controllers
from rrarm.export.build import plan_of
from rrarm.export.files import render
from rrarm.export.plan import ExportPlan
from rrarm.scenario.schema import parse_scenario
from tests.export import harness
from tests.scenarios.test_reference_stepper import NpPulses, NpSinusoid, scaled_error

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-12
T_FINAL, COUNTS = 0.3, 65536
CONTROL = {"rate": 500.0, "delay_samples": 0, "noise": {"q": 1e-5, "qd": 1e-4}, "quantization": COUNTS, "seed": 4}
FAST = {("planar3", "adaptive"), ("planar3", "opspace"), ("planar3", "mrac"), ("planar3", "hybrid"),
        ("puma560", "opspace")}
DELAYED = {("rr", "pd"), ("rr", "force_unknown_stiffness"), ("planar3", "pd"), ("puma560", "mrac")}
H_PUMA = [3.1, 2.0, 0.32, 1.6e-3, 6.4e-4, 4e-5]         # diag H(0) of the PUMA 560 (for PD and PID gains)


def shipped(name: str, controller: dict | None = None, label: str | None = None, **top) -> dict:
    data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    if label is not None:
        data["controller"] = data.pop("compare")[label]
    if controller is not None:
        data["controller"] = controller
    data.update(top)
    return data


def pid_blocks(n: int, scale) -> dict:
    """Table II's joint-1 blocks on every joint, scaled by the joint's inertia."""
    q, qd = {"Kp": -37.81, "Ki": -78.28, "Kd": -4.541, "N": 974.0}, {"Kp": -2.0, "Ki": -315.0, "Kd": 0.0, "N": 100.0}
    out = {}
    for i in range(n):
        out[f"q{i + 1}"] = {k: (v * scale[i] if k != "N" else v) for k, v in q.items()}
        out[f"qd{i + 1}"] = {k: (v * scale[i] if k != "N" else v) for k, v in qd.items()}
    return out


FORCE_STEP = [{"type": "step", "time": 0.05, "value": 10.0}]
PUMA_ADAPTIVE = shipped("puma560_adaptive", label="adaptive")["controller"]
PUMA_MRAC = shipped("puma560_mrac")["controller"]
CASES = {
    ("rr", "pd"): shipped("pd"),
    ("rr", "computed_torque"): shipped("computed_torque", {"type": "computed_torque", "K_P": 400.0, "K_D": 40.0},
                                       saturation=[50.0, 20.0]),
    ("rr", "adaptive"): shipped("adaptive"),
    ("rr", "opspace"): shipped("opspace"),
    ("rr", "force"): shipped("force_wall", reference={"type": "force_profile", "y_d": 0.3, "segments": FORCE_STEP}),
    ("rr", "force_unknown_stiffness"): shipped("force_unknown_stiffness",
                                               reference={"type": "force_profile", "segments": FORCE_STEP}),
    ("rr", "mrac"): shipped("mrac"),
    ("rr", "pid"): shipped("pid"),
    ("rr", "hybrid"): shipped("hybrid"),
    ("planar3", "pd"): shipped("planar3_adaptive", {"type": "pd", "K_P": 100.0, "K_D": 20.0,
                                                     "gravity_compensation": True}),
    ("planar3", "computed_torque"): shipped("planar3_adaptive", {"type": "computed_torque", "K_P": 400.0, "K_D": 40.0}),
    ("planar3", "adaptive"): shipped("planar3_adaptive"),
    ("planar3", "opspace"): shipped("opspace_planar3"),
    ("planar3", "force"): shipped("force_wall_planar3",
                                  reference={"type": "force_profile", "y_d": 0.3, "segments": FORCE_STEP}),
    ("planar3", "mrac"): shipped("planar3_mrac"),
    ("planar3", "pid"): shipped("planar3_mrac", {"type": "pid", "gains": pid_blocks(3, [1.0, 0.5, 0.1])}),
    ("planar3", "hybrid"): shipped("planar3_mrac", {**shipped("planar3_mrac")["controller"], "type": "hybrid",
                                                     "gains": pid_blocks(3, [1.0, 0.5, 0.1])}),
    ("puma560", "pd"): shipped("puma560_adaptive", {"type": "pd", "K_P": [100 * h for h in H_PUMA],
                                                     "K_D": [20 * h for h in H_PUMA], "gravity_compensation": True}),
    ("puma560", "computed_torque"): shipped("puma560_adaptive", label="computed_torque"),
    ("puma560", "adaptive"): shipped("puma560_adaptive", PUMA_ADAPTIVE),
    ("puma560", "opspace"): shipped("opspace_puma560"),
    ("puma560", "mrac"): shipped("puma560_mrac"),
    ("puma560", "pid"): shipped("puma560_mrac", {"type": "pid", "gains": pid_blocks(6, H_PUMA)}),
    ("puma560", "hybrid"): shipped("puma560_mrac", {**PUMA_MRAC, "type": "hybrid", "gains": pid_blocks(6, H_PUMA)}),
}


def scenario_of(case):
    data = copy.deepcopy(CASES[case])
    saturation = data.pop("saturation", None)
    data.pop("compare", None)
    data.pop("expect", None)
    data["events"] = []
    control = {**CONTROL, **({"saturation": saturation} if saturation else {}), "delay_samples": int(case in DELAYED),
               "rate": 1000.0 if case in FAST else CONTROL["rate"]}
    data["simulation"] = {"t_final": T_FINAL, "dt": 0.001, "output_dt": 0.01, "control": control}
    data["name"] = "export_case"
    return parse_scenario(data, str(ROOT / "scenarios" / "export_case.yaml"))


def model_of(scenario):
    plant = scenario.build_plant()
    if plant.kind == "mass_spring":
        return harness.MassSpring(plant.m, plant.k_e, plant.x0, plant.xd0), 1.0 / COUNTS
    wall = (plant.wall_x, plant.k_e) if plant.kind == "arm_wall" else None
    model = harness.ArmModel(rrarm.Robot.load(scenario.robot), np.array(plant.q0), np.array(plant.qd0), wall)
    return model, harness.revolute_resolution(COUNTS)


def exported_run(plan, scenario, folder, t_final=T_FINAL, signals=None):
    module, lib = harness.build(render(plan, "rrarm_ctrl", "test", "export_case.yaml", rrarm.__version__), folder)
    model, resolution = model_of(scenario)
    c = scenario.simulation.control
    return harness.run(module.Controller(library=lib), model, t_final, 0.001, 0.01, c.rate, c.delay_samples,
                       c.noise.q, c.noise.qd, resolution, c.seed, reads_measured=bool(plan.measured),
                       signals=signals), module


@pytest.fixture(scope="module", params=list(CASES), ids=lambda c: f"{c[0]}-{c[1]}")
def case(request, tmp_path_factory):
    scenario = scenario_of(request.param)
    result = rrarm.simulate(scenario)
    plan = plan_of(scenario)
    got, module = exported_run(plan, scenario, tmp_path_factory.mktemp("export"))
    return request.param, scenario, result, plan, got, module


def test_export_equals_the_sampled_run(case):
    name, scenario, result, plan, got, _ = case
    assert np.array_equal(got["t"], result.t)
    errors = {k: scaled_error(got[k], getattr(result, k)) for k in ("q", "qd", "tau", "xc")}
    assert max(errors.values()) < TOL, f"{name}: {errors}"
    assert np.abs(result.q - result.q[0]).max() > 1e-4            # the arm moves
    if result.xc.shape[1] and name[1] not in ("pd", "computed_torque"):
        assert np.abs(result.xc[-1] - result.xc[0]).max() > 1e-8  # and the controller's states do
    assert np.all(np.isfinite(result.q))


def test_the_wrapper_reports_names_and_defaults(case):
    _, scenario, _, plan, _, module = case
    assert module.N == plan.n and module.N_STATES == plan.n_states and module.INPUTS == (
        (("measured", 2),) if plan.measured else ())
    assert module.PERIOD == pytest.approx(1 / scenario.simulation.control.rate, rel=1e-15)


def test_every_exportable_kind_has_a_case():
    kinds = {kind for _, kind in CASES} | {"force"}
    assert {k for k, e in controllers().items() if e.exportable} <= kinds | {"force_unknown_stiffness"}
    for robot in ("rr", "planar3", "puma560"):
        for kind, e in controllers().items():
            if e.exportable and not (kind == "force" and robot == "puma560"):
                assert (robot, kind) in CASES, (robot, kind)


@dataclasses.dataclass(frozen=True)
class FlippedSlotineLi(SlotineLi):
    """Slotine-Li with the sign of its adaptation flipped: theta_hat_dot = +Gamma Y^T s."""

    def law(self, t, q, qd, xc, ref):
        tau, theta_hat_dot = super().law(t, q, qd, xc, ref)
        return tau, -theta_hat_dot


def test_a_flipped_adaptation_is_caught(tmp_path):
    scenario = scenario_of(("rr", "adaptive"))
    result = rrarm.simulate(scenario)
    plan = plan_of(scenario)
    broken = ExportPlan(plan.plant, FlippedSlotineLi(**{f.name: getattr(plan.controller, f.name)
                                                        for f in dataclasses.fields(SlotineLi)}),
                        plan.reference, plan.sampling)
    good, _ = exported_run(plan, scenario, tmp_path / "good")
    bad, _ = exported_run(broken, scenario, tmp_path / "bad", t_final=0.05)    # before it runs away
    assert scaled_error(good["xc"], result.xc) < TOL
    k = len(bad["t"])
    assert scaled_error(bad["xc"], result.xc[:k]) > 1e-6 and scaled_error(bad["tau"], result.tau[:k]) > 1e-9


@pytest.mark.parametrize("case", [("rr", "adaptive"), ("rr", "mrac")], ids=lambda c: c[1])
def test_export_without_the_reference_generator(case, tmp_path):
    """--no-reference: step takes q_d, qd_d, qdd_d (or the pulse command r) at t; fed eq. 23's
    sinusoid or the scenario's pulse trains typed out in NumPy, it reproduces the run."""
    scenario = scenario_of(case)
    result = rrarm.simulate(scenario)
    plan = plan_of(scenario, with_reference=False)
    reference = scenario.build_reference()
    if case[1] == "adaptive":
        sine = NpSinusoid(reference.amplitude, reference.omega)
        assert [name for name, _ in plan.signals] == ["q_d", "qd_d", "qdd_d"]
        signals = lambda t: [sine(t)[k] for k in ("q_d", "qd_d", "qdd_d")]        # noqa: E731
    else:
        pulses = NpPulses(*reference.trains)
        assert [name for name, _ in plan.signals] == ["r"]
        signals = lambda t: [pulses(t)["r"]]                                      # noqa: E731
    got, module = exported_run(plan, scenario, tmp_path, signals=signals)
    assert [name for name, _ in module.INPUTS] == [name for name, _ in plan.signals]
    assert len(plan.params) < len(plan_of(scenario).params)                       # no reference numbers
    errors = {k: scaled_error(got[k], getattr(result, k)) for k in ("q", "qd", "tau", "xc")}
    assert max(errors.values()) < TOL, errors
