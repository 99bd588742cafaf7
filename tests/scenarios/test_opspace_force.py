"""Operational-space adaptive control and adaptive force control as scenarios (paper V.B, V.C):
scenarios/opspace.yaml (circle + payload grasp), scenarios/force.yaml (1-DOF eq. 16) and
scenarios/force_wall.yaml (the arm pushing on a wall); rejection of desired paths that leave the
workspace or come near a singular configuration; the damping near singularities in the metrics."""
from __future__ import annotations

import copy
from pathlib import Path
import math
import re

import numpy as np
import pytest
import yaml

import rrarm
from rrarm.model.arm import ArmParameters
from rrarm.model.base_parameters import base_of
from rrarm.cli.sim import main as cli_main
from rrarm.scenario.runner import run_scenario
from rrarm.scenario.schema import ScenarioError, parse_scenario


def load(paths, name) -> dict:
    return yaml.safe_load((paths.scenarios / f"{name}.yaml").read_text())


def run(data) -> rrarm.SimResult:
    return run_scenario(parse_scenario(data))["controller"]


def window(result, t0, t1=math.inf):
    return (result.t >= t0 - 1e-9) & (result.t < t1 - 1e-9)


@pytest.fixture(scope="module")
def opspace_run(paths):
    return run(load(paths, "opspace"))


@pytest.fixture(scope="module")
def force_run(paths):
    return run(load(paths, "force"))


@pytest.fixture(scope="module")
def wall_run(paths):
    return run(load(paths, "force_wall"))


# -- operational-space tracking with a payload grasp ------------------------------------------------------
def test_opspace_task_error_converges_before_the_grasp(opspace_run):
    r = opspace_run
    first = np.abs(r.x_e[window(r, 0, 4)]).max()
    settled = np.abs(r.x_e[window(r, 25, 30)]).max()
    assert first > 1e-3                    # a real transient: theta_hat(0) = 0, no gravity compensation
    assert settled < 1e-5, f"max |x - x_d| in [25, 30) s = {settled:.2e} m"


def test_opspace_payload_grasp_is_felt_and_re_adapted(opspace_run):
    r = opspace_run
    before = np.abs(r.x_e[window(r, 25, 30)]).max()
    after = np.abs(r.x_e[window(r, 30, 35)]).max()
    end = np.abs(r.x_e[window(r, 55)]).max()
    assert after > 100 * before                   # the 2 kg grasp disturbs the tracking ...
    assert end < 5e-4 and end < after / 10        # ... and the law re-converges
    # the estimates move to the new arm's base parameters
    k30 = int(np.flatnonzero(window(r, 30))[0])
    new_b = rrarm.RRArm(ArmParameters(*r.p[-1])).theta_b
    old_b = rrarm.RRArm(ArmParameters(*r.p[0])).theta_b
    assert not np.allclose(new_b, old_b)
    err = lambda k: np.linalg.norm(base_of(r.xc[k]) - new_b) / np.linalg.norm(new_b)  # noqa: E731
    assert err(k30) > 0.05 and err(-1) < 1e-2, (err(k30), err(-1))
    seg = r.metrics()["segments"]
    assert [s["label"] for s in seg] == ["start", "payload 2 kg"]
    assert seg[1]["parameters_end"]["base_parameters"]["relative_error"] < \
        seg[1]["parameters_start"]["base_parameters"]["relative_error"] / 10


def test_opspace_lyapunov_function_never_increases_between_events(opspace_run, paths):
    """V = 1/2 (s_x^T M_x s_x + theta_tilde^T Gamma^-1 theta_tilde) with the TRUE arm's M_x and theta
    (they change at the grasp, so each segment is checked on its own)."""
    r = opspace_run
    spec = load(paths, "opspace")["controller"]
    lam, Gamma = spec["lam"], spec["Gamma"]
    s = (r.signals["xd"] - r.desired["xd_d"]) + lam * r.x_e
    for sel in (window(r, 0, 30), window(r, 30)):
        arm = rrarm.RRArm(ArmParameters(*r.p[sel][0]))
        Mx = arm.Mx_batch(np.ascontiguousarray(r.q[sel]))
        tt = r.xc[sel] - arm.theta
        V = 0.5 * (np.einsum("ni,nij,nj->n", s[sel], Mx, s[sel]) + np.sum(tt**2, axis=1) / Gamma)
        assert np.diff(V).max() <= 1e-9 * V[0], f"V increases by {np.diff(V).max():.3e} (V0 = {V[0]:.3e})"
        assert V[-1] < V[0]


def test_opspace_metrics_report_task_space_and_singularity(opspace_run):
    m = opspace_run.metrics()
    assert m["task_space"]["max_abs_x_e_settled"] is not None
    sing = m["singularity"]
    assert sing["damped_time"] == 0.0 and sing["first_damped_time"] is None and sing["max_mu"] == 0.0
    assert sing["min_singularity_margin"] > 0.1       # the circle keeps |sin q2| > w0


def test_opspace_outputs(opspace_run, tmp_path):
    frame = opspace_run.to_pandas()
    for col in ("x1", "x2", "x_d1", "x_d2", "det_J", "mu2", "theta_hat9"):
        assert col in frame.columns
    from rrarm.analysis.plots import save_figures
    paths = save_figures(opspace_run.plot(), tmp_path)
    names = {p.name for p in paths}
    assert {"task_path.png", "task_errors.png", "singularity.png", "theta_hat.png"} <= names
    assert all(p.stat().st_size > 1000 for p in paths)


# -- near-singularity damping ------------------------------------------------------------------------------
def test_damping_near_a_singularity_is_reported_in_the_metrics(paths):
    """Start nearly stretched (q2 = 0.05, |sin q2| < w0 = 0.2), a centimetre from a circle that
    comes to |x| = 1.49 m (min_distance lowered to 0.01 m to allow it): the law runs damped least
    squares with the adaptation held until the arm leaves the band; the run stays finite,
    converges, and the metrics say so."""
    data = load(paths, "opspace")
    data["plant"]["q0"] = [0.0, 0.05]                  # tip at (1.4995, 0.025) m
    data["reference"].update(center=[1.2, 0.0], radius=0.29, phase=0.0)
    data["controller"]["singularity"]["min_distance"] = 0.01
    data["events"] = []
    data["simulation"]["t_final"] = 20.0
    r = run(data)
    assert np.all(np.isfinite(r.tau)) and np.all(np.isfinite(r.xc))
    m = r.metrics()["singularity"]
    assert m["first_damped_time"] == 0.0
    assert 0 < m["damped_time"] < 1.0 and 0 < m["damped_fraction"] < 0.05
    assert m["min_singularity_margin"] == pytest.approx(np.sin(0.05), rel=1e-6) and m["max_mu"] > 0.02
    assert r.signals["mu2"][-1] == 0.0
    # adaptation held while damped
    damped = r.signals["mu2"] > 0
    assert np.all(r.xc[damped] == 0.0)
    assert np.abs(r.x_e[window(r, 15)]).max() < 1e-3
    assert r.to_pandas()["mu2"].max() > 0


# -- force control: 1-DOF eq. 16 -------------------------------------------------------------------------
@pytest.mark.parametrize("t0, t1", [(3.0, 4.0), (9.5, 11.0), (13.0, 14.0), (25.0, 28.0)],
                         ids=["after-step", "after-ramp", "after-step-down", "after-oscillation"])
def test_force_tracking_converges_after_each_segment(force_run, t0, t1):
    r = force_run
    err = np.abs(r.force_error[window(r, t0, t1)]).max()
    assert err < 1e-3, f"max |f_e - f_d| in [{t0}, {t1}) = {err:.2e} N"


def test_force_step_is_a_real_transient(force_run):
    r = force_run
    assert np.abs(r.force_error[window(r, 1.0, 1.5)]).max() > 5.0


def test_force_mass_estimate_converges_during_the_oscillation(force_run):
    """m_hat(0) = 0; steps and ramps barely excite m xdd, the oscillation does: m_hat -> m = 2 kg."""
    r = force_run
    m_hat = r.state("m_hat")
    k14 = int(np.flatnonzero(window(r, 14.0))[0])
    assert abs(m_hat[k14] - 2.0) > 0.1
    assert abs(m_hat[-1] - 2.0) < 0.01 * 2.0
    assert r.metrics()["mass_estimate"]["rel_error"] < 0.01


def test_force_outputs(force_run, tmp_path):
    frame = force_run.to_pandas()
    assert {"f_d", "f_e", "m_hat"} <= set(frame.columns)
    from rrarm.analysis.plots import save_figures
    names = {p.name for p in save_figures(force_run.plot(), tmp_path)}
    assert {"force.png", "m_hat.png"} <= names
    assert force_run.metrics()["force"]["max_abs_force_error_settled"] is not None


# -- force control: the arm on a wall ---------------------------------------------------------------------
def test_wall_force_tracking_converges_and_the_height_is_held(wall_run):
    r = wall_run
    assert np.abs(r.force_error[window(r, 18)]).max() < 1e-3
    assert np.abs(r.x_e[window(r, 18), 1]).max() < 1e-6
    assert r.signals["f_e"][-1] == pytest.approx(30.0, abs=1e-3)
    # the tip starts 2 cm before the wall: no contact force then
    assert r.signals["f_e"][0] == 0.0


# -- rejected paths ---------------------------------------------------------------------------------------
def _first_time(center, radius, period, phase, pred, t_final):
    t = np.linspace(0, t_final, 2_000_001)
    phi = phase + 2 * np.pi * t / period
    r = np.hypot(center[0] + radius * np.cos(phi), center[1] + radius * np.sin(phi))
    return t[np.argmax(pred(r))]


def _reported(exc) -> tuple[float, tuple[float, float]]:
    m = re.search(r"t = ([-\d.e+]+) s: x_d = \(([-\d.e+]+), ([-\d.e+]+)\) m", str(exc.value))
    assert m, str(exc.value)
    return float(m.group(1)), (float(m.group(2)), float(m.group(3)))


def test_circle_leaving_the_workspace_is_rejected_with_time_and_point(paths):
    data = load(paths, "opspace")
    data["reference"].update(center=[0.7, 0.0], radius=0.9, period=-8.0, phase=math.pi / 2)   # clockwise
    with pytest.raises(ScenarioError, match=r"reference: the desired end-effector path leaves the workspace "
                                            r"at t = .* > L1 \+ L2 = 1.5 m") as exc:
        parse_scenario(data, "opspace.yaml")
    t_rep, (x, y) = _reported(exc)
    t_true = _first_time((0.7, 0.0), 0.9, -8.0, math.pi / 2, lambda r: r > 1.5, 60.0)
    assert abs(t_rep - t_true) <= 0.002 + 1e-6         # sampled every min(output_dt, period / 2000) s
    assert math.hypot(x, y) > 1.5


def test_circle_through_a_singularity_is_rejected_with_time_and_point(paths):
    """A circle inside the workspace that touches |x| = L1 + L2 (the arm stretched) at t = 2 s."""
    data = load(paths, "opspace")
    data["reference"].update(center=[1.25, 0.0], radius=0.25, period=4.0, phase=math.pi)
    with pytest.raises(ScenarioError, match=r"passes within 0.05 m of a singular configuration at t = .*"
                                            r"arm stretched, q2 = 0") as exc:
        parse_scenario(data, "opspace.yaml")
    t_rep, (x, y) = _reported(exc)
    t_true = _first_time((1.25, 0.0), 0.25, 4.0, math.pi, lambda r: r > 1.45, 60.0)
    assert abs(t_rep - t_true) <= 0.002 + 1e-6 and t_rep < 2.0
    assert 1.45 - 1e-3 <= math.hypot(x, y) <= 1.5      # the point is printed to 4 digits


def test_circle_through_the_folded_singularity_is_rejected(paths):
    data = load(paths, "opspace")
    data["reference"].update(center=[0.8, 0.0], radius=0.29)      # comes to |x| = 0.51 m: 1 cm from |L1 - L2|
    with pytest.raises(ScenarioError, match=r"arm folded, q2 = pi"):
        parse_scenario(data)


def test_wall_force_too_large_for_the_workspace_is_rejected(paths):
    data = load(paths, "force_wall")
    data["reference"]["segments"][1]["value"] = 3000.0        # x_d = 1.1 + 3000 / 5000 = 1.7 m
    with pytest.raises(ScenarioError, match=r"leaves the workspace at t = (9\.[5-9]|10\.)"):
        parse_scenario(data)


def test_rejected_path_gives_cli_exit_2_one_line_nothing_written(paths, tmp_path, capsys):
    data = load(paths, "opspace")
    data["reference"].update(center=[1.25, 0.0], radius=0.25, period=4.0, phase=math.pi)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert cli_main([str(bad), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0] and "singular configuration at t = " in err[0]
    assert not out.exists()


# -- consistency of types ---------------------------------------------------------------------------------
@pytest.mark.parametrize("edit, message", [
    (lambda d: d["reference"].update(type="sinusoid") or [d["reference"].pop(k) for k in
                                                          ("center", "radius", "period", "phase")],
     "type opspace needs a circle reference, got sinusoid"),
    (lambda d: d.update(controller={"type": "adaptive"}), "type adaptive tracks joint-space references"),
    (lambda d: d["controller"].update(elbow=-1), "controller.elbow: -1, but plant.q0 has sin q2"),
    (lambda d: d["controller"].update(Gamma=[1.0, 2.0]), "Gamma"),
], ids=["opspace-needs-circle", "adaptive-with-circle", "elbow-branch", "Gamma-shape"])
def test_opspace_inconsistent_scenarios_are_rejected(paths, edit, message):
    data = copy.deepcopy(load(paths, "opspace"))
    edit(data)
    with pytest.raises(ScenarioError, match=re.escape(message)):
        parse_scenario(data)


@pytest.mark.parametrize("name, edit, message", [
    ("force_wall", lambda d: d["controller"].pop("wall_x"), "controller.wall_x: required on plant arm_wall"),
    ("force_wall", lambda d: d["reference"].pop("y_d"), "reference.y_d: required on plant arm_wall"),
    ("force", lambda d: d["reference"].update(y_d=0.3), "reference.y_d: is for a robot plant with a wall (the arm pushing on it) only, not plant mass_spring"),
    ("force", lambda d: d.update(plant={"type": "rr_arm"}), "type force runs on plant mass_spring or arm_wall"),
    ("force", lambda d: d.update(controller={"type": "pd", "K_P": 1.0, "K_D": 1.0}),
     "type pd tracks joint-space references"),
    ("force", lambda d: d["reference"]["segments"][1].update(start=0.5), "overlap or are out of order"),
    ("force", lambda d: d["plant"].update(k_e=-1.0), "plant.k_e"),
    ("force", lambda d: d["reference"]["segments"][0].update(type="impulse"), "reference.segments.0"),
], ids=["wall_x", "y_d-missing", "y_d-extra", "force-on-arm", "pd-on-spring", "overlap", "k_e", "bad-segment"])
def test_force_inconsistent_scenarios_are_rejected(paths, name, edit, message):
    data = copy.deepcopy(load(paths, name))
    edit(data)
    with pytest.raises(ScenarioError, match=re.escape(message)):
        parse_scenario(data, f"{name}.yaml")


def test_force_control_with_mass_and_stiffness_unknown():
    """The law on the measured force never reads k_e: the same controller drives two springs of
    different stiffness to the desired force, and a_hat -> m / k_e for each."""
    import rrarm
    from rrarm.sim.plants import MassSpringPlant
    from rrarm.sim.simulate import simulate
    s = rrarm.load_scenario(Path(__file__).resolve().parents[2] / "scenarios" / "force_unknown_stiffness.yaml")
    (controller,) = s.build_controllers().values()
    assert controller.k_e is None
    for k_e in (1000.0, 3000.0):
        plant = MassSpringPlant(m=2.0, k_e=k_e)
        r = simulate(plant, controller, s.reference.build(), t_final=s.simulation.t_final, dt=s.simulation.dt)
        late = r.t >= 26.0
        assert np.abs(r.signals["f_e"][late] - r.desired["f_d"][late]).max() < 1e-3
        assert abs(r.state("a_hat")[-1] - 2.0 / k_e) < 1e-2 * 2.0 / k_e
        # steps and ramps identify the ratio only roughly; the oscillation (14-24 s) finishes the job
        before = abs(r.state("a_hat")[np.searchsorted(r.t, 13.9)] - 2.0 / k_e)
        assert abs(r.state("a_hat")[-1] - 2.0 / k_e) < before / 10


def test_unknown_stiffness_needs_a_force_sensor():
    """On a plant that measures no contact force the unknown-k_e law refuses to build."""
    import rrarm
    from rrarm.sim.plants import ArmPlant
    from rrarm.sim.simulate import simulate
    s = rrarm.load_scenario(Path(__file__).resolve().parents[2] / "scenarios" / "force_unknown_stiffness.yaml")
    (controller,) = s.build_controllers().values()
    with pytest.raises(ValueError, match="measures the contact force"):
        simulate(ArmPlant(), controller, s.reference.build(), t_final=0.1)
