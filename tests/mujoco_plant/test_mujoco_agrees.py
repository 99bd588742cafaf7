"""MuJoCo as the plant (rrarm.sim.mujoco_plant, docs/mujoco.md).

Agreement: when MuJoCo's model is rrarm's (scenarios/mujoco/{rr,planar3,puma560}.xml: no armature,
friction, limits or contacts, MuJoCo's RK4 at the scenario's dt), the same compiled controller on
MuJoCo's physics and on rrarm's plant (the sampled-data loop, same rate) gives the same run up to
the round-off of the two dynamics codes.  The tolerance, from that reasoning: both take the same
classical RK4 step of dt with the same held torque; only the accelerations differ, by round-off of
MuJoCo's composite-rigid-body + LDL^T solve against rrarm's generated forward dynamics, about
kappa(H) eps max|qdd| per evaluation (kappa the mass matrix's condition number).  Kept at every
step with no credit for the loop's contraction, the velocity difference after t seconds is at most
t kappa eps max|qdd| and the position difference t^2/2 of that (tolerance_of).  A broken variant,
the same file with MuJoCo's default semi-implicit Euler, differs by O(dt) and is caught.

The model files themselves are checked against rrarm's inverse dynamics (mj_inverse), and each
unmodelled effect of the shipped scenarios (armature, Coulomb friction, a joint limit, a payload)
is shown to act: the run differs from rrarm's plant's the way the physics says."""
from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

import rrarm
from rrarm.sim.mujoco_plant import MODELS

ROOT = Path(__file__).resolve().parents[2]
EPS = np.finfo(float).eps


def run_both(path: Path, horizon: float, model: str | None = None):
    """(MuJoCo's run, rrarm's run) of the scenario on `horizon` seconds; model: another file."""
    s = rrarm.load_scenario(path)
    plant = dict(s._data["plant"])
    if model is not None:
        plant["model"] = model
    mj = s.with_overrides({"plant": plant}).with_horizon(horizon)
    own = {k: v for k, v in plant.items() if k in ("q0", "qd0")}
    ours = s.with_overrides({"plant": {"type": "arm", **own}}).with_horizon(horizon)
    return rrarm.simulate(mj), rrarm.simulate(ours)


def tolerance_of(robot, result) -> tuple[float, float]:
    """(position, velocity) bounds of the round-off difference over the run (module docstring)."""
    kappa = max(np.linalg.cond(robot.H(q)) for q in result.q[::10])
    qdd = np.abs(np.diff(result.qd, axis=0) / np.diff(result.t)[:, None]).max()
    t = result.t[-1]
    velocity = t * kappa * EPS * max(qdd, 1.0)
    return t * velocity / 2 + EPS * max(1.0, np.abs(result.q).max()), velocity


def scenario_with(tmp_path, robot: str, model: Path, controller: dict, reference: dict, rate: float) -> Path:
    import yaml
    data = {"name": "agree", "robot": robot, "plant": {"type": "mujoco", "model": str(model)},
            "reference": reference, "controller": controller,
            "simulation": {"t_final": 2.0, "dt": 0.001, "control": {"rate": rate}}}
    path = tmp_path / f"{robot}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


PUMA = rrarm.load_scenario(ROOT / "scenarios" / "mujoco_puma560.yaml")._data
CASES = {
    "rr-adaptive-1kHz": (ROOT / "scenarios" / "mujoco_rr.yaml", None, 2.0),
    "planar3-pd-500Hz": ("planar3", {"type": "pd", "K_P": 100.0, "K_D": 20.0, "gravity_compensation": True},
                         {"type": "setpoint", "q_d": [0.4, -0.3, 0.2]}, 500.0),
    "puma560-adaptive-500Hz": ("puma560", PUMA["compare"]["adaptive"], PUMA["reference"], 500.0),
}


@pytest.fixture(scope="module", params=list(CASES))
def agreement(request, tmp_path_factory):
    case = CASES[request.param]
    if len(case) == 3:
        path, _, horizon = case
    else:
        robot, controller, reference, rate = case
        path, horizon = scenario_with(tmp_path_factory.mktemp("s"), robot, MODELS / f"{robot}.xml", controller,
                                      reference, rate), 2.0
    mj, ours = run_both(path, horizon)
    return path, mj, ours, rrarm.load_scenario(path).robot_model


def test_mujoco_equals_rrarm_on_the_same_model(agreement):
    path, mj, ours, robot = agreement
    assert mj.meta["plant"] == "mujoco" and mj.meta["integrator"] == "RK4" and ours.meta["plant"] != "mujoco"
    assert mj.q.shape == ours.q.shape and np.abs(mj.q).max() > 0.1      # the arm moves
    tol_q, tol_qd = tolerance_of(robot, ours)
    assert np.abs(mj.q - ours.q).max() <= tol_q
    assert np.abs(mj.qd - ours.qd).max() <= tol_qd
    if ours.xc.size:
        np.testing.assert_allclose(mj.xc, ours.xc, rtol=0, atol=1e3 * tol_qd * max(1.0, np.abs(ours.xc).max()))
    np.testing.assert_allclose(mj.tau, ours.tau, rtol=0, atol=1e3 * tol_qd * max(1.0, np.abs(ours.tau).max()))


def test_euler_is_caught(tmp_path):
    """Broken variant: rr.xml with MuJoCo's default semi-implicit Euler: an O(dt) difference."""
    text = (MODELS / "rr.xml").read_text().replace('integrator="RK4"', 'integrator="Euler"')
    euler = tmp_path / "rr_euler.xml"
    euler.write_text(text)
    mj, ours = run_both(ROOT / "scenarios" / "mujoco_rr.yaml", 2.0, model=str(euler))
    tol_q, _ = tolerance_of(rrarm.Robot.load("rr"), ours)
    assert np.abs(mj.q - ours.q).max() > 1e3 * tol_q


@pytest.mark.parametrize("robot", ["rr", "planar3", "puma560"])
def test_the_exact_models_are_rrarms(robot):
    """mj_inverse of the shipped file = rrarm's inverse dynamics (an engine that is not rrarm)."""
    model = mujoco.MjModel.from_xml_path(str(MODELS / f"{robot}.xml"))
    data, r = mujoco.MjData(model), rrarm.Robot.load(robot)
    rng = np.random.default_rng(11)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-1.5, 1.5, (3, r.n))
        data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(model, data)
        ours = r.inverse_dynamics(q, qd, qdd)
        assert np.abs(data.qfrc_inverse - ours).max() <= 1e-12 * max(1.0, np.abs(ours).max())
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and model.opt.timestep == 0.001
    assert not model.dof_armature.any() and not model.dof_frictionloss.any() and not model.jnt_limited.any()


# -- what the controller does not know ------------------------------------------------------------------
def test_armature_payload_friction_and_limit_act():
    """Each unmodelled effect of a shipped scenario shows in the run as the physics says."""
    sc = ROOT / "scenarios"
    # payload and armature: computed torque (nominal model) tracks far worse than on rrarm's plant
    for name in ("mujoco_payload", "mujoco_armature"):
        mj, ours = run_both(sc / f"{name}.yaml", 6.0)
        late = mj["computed_torque"].t >= 3.0
        assert np.abs(mj["computed_torque"].e[late]).max() > 100 * np.abs(ours["computed_torque"].e[late]).max()
    # Coulomb friction f = 2 N m: PD stops with K_P |e_i| <= f (+ the damping's share at rest: none)
    mj, ours = run_both(sc / "mujoco_friction.yaml", 10.0)
    late = mj.t >= 8.0
    e = np.abs(mj.e[late])
    assert e.max() <= 2.0 / 100.0 * 1.01 and np.abs(mj.qd[late]).max() < 1e-3    # stuck, within the band
    assert e.max() > 100 * np.abs(ours.e[late]).max()                              # rrarm's plant converges
    # the elbow's stop at 0.3 rad: q2 never far beyond it though eq. 23 asks for 0.5
    mj, ours = run_both(sc / "mujoco_limits.yaml", 4.0)
    assert np.abs(mj.q[:, 1]).max() <= 0.3 + 0.01 and np.abs(ours.q[:, 1]).max() > 0.49
    assert np.abs(mj.e[mj.t >= 2.0, 1]).max() > 0.15


def test_meta_names_the_model():
    s = rrarm.load_scenario(ROOT / "scenarios" / "mujoco_limits.yaml").with_horizon(0.1)
    r = rrarm.simulate(s)
    assert r.meta["model"] == str(MODELS / "rr_limits.xml") and r.meta["integrator"] == "EULER"
    assert re.fullmatch(r"[0-9.]+", str(r.meta["timestep"]))


def test_a_urdf_plant_converges_to_rrarm_at_first_order(tmp_path):
    """robots/elbow3.urdf read by MuJoCo's own URDF parser (its timestep set to dt; MuJoCo's
    default semi-implicit Euler, since a URDF names no integrator): its difference from rrarm's
    RK4 plant is Euler's O(dt) error, so halving dt halves it -- ratio 2 + O(dt) (measured 1.997
    for 1 -> 0.5 ms); a difference that did not shrink (a wrong model) fails."""
    import yaml
    diffs = []
    for dt in (0.001, 0.0005):
        data = {"name": "u", "robot": "elbow3",
                "plant": {"type": "mujoco", "model": str(ROOT / "robots" / "elbow3.urdf")},
                "reference": {"type": "setpoint", "q_d": [0.4, 0.3, -0.5]},
                "controller": {"type": "pd", "K_P": 100.0, "K_D": 20.0, "gravity_compensation": True},
                "simulation": {"t_final": 2.0, "dt": dt, "control": {"rate": 500.0}}}
        (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
        s = rrarm.load_scenario(tmp_path / "s.yaml")
        mj, ours = rrarm.simulate(s), rrarm.simulate(s.with_overrides({"plant": {"type": "arm"}}))
        assert mj.meta["integrator"] == "EULER" and mj.meta["timestep"] == dt and np.abs(mj.q).max() > 0.4
        diffs.append(np.abs(mj.q - ours.q).max())
    assert 1.8 <= diffs[0] / diffs[1] <= 2.2, diffs


def test_an_unstable_run_is_a_divergence(tmp_path, monkeypatch):
    """MuJoCo resets an unstable state to qpos0 and goes on: rrarm reports the divergence instead
    (computed torque with K_D = 1e5 at 1 kHz: K_D T far beyond the sampled loop's limit).  MuJoCo
    logs its warning to MUJOCO_LOG.TXT in the current folder: here a temporary one."""
    from rrarm.sim.simulate import SimulationDiverged
    monkeypatch.chdir(tmp_path)
    s = rrarm.load_scenario(ROOT / "scenarios" / "mujoco_limits.yaml").with_overrides(
        {"controller.K_D": 1.0e5}).with_horizon(1.0)
    with pytest.raises(SimulationDiverged, match="unstable|NaN|bound"):
        rrarm.simulate(s)
