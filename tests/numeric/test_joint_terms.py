"""Armature, Coulomb friction and offsets (docs/robots.md, "Joint terms") against two engines that
are not rrarm, on a planar robot (planar3_geared, shipped) and a spatial one (the PUMA 560's DH
table with a `joints:` section, derived here):

- Pinocchio with ``model.armature`` = Im_i gear_i^2 (computed here from the parameters; crba, aba
  and rnea add it to the diagonal of M): H, forward and inverse dynamics, with the Coulomb
  friction and offsets F = Fc tanh(qd / eps) + offset written here in NumPy and added where they
  enter (Pinocchio has no joint friction);
- MuJoCo with ``dof_armature``, ``dof_damping`` and ``dof_frictionloss``: mj_inverse on states with
  |qd_i| >= 0.3 rad/s, 30 eps and more, where tanh(qd / eps) = sign(qd) to double precision and
  MuJoCo's frictionloss -- a dry-friction constraint of force at most Fc, not a smooth function --
  is saturated at Fc sign(qd).  MuJoCo has no offset torque: it is added in NumPy.  Near qd = 0 the
  two models differ (tanh there is a slope Fc / eps, MuJoCo's constraint sticks): the broken
  variant shows it;
- the regressor identities Y theta = H qrdd + C qrd + G (armature in theta) and
  Y_f theta_f = ... + D qrd + F(qd), and Y_b's rank.
"""
from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import yaml

import rrarm
from tests.identify.mujoco_models import puma_model
from tests.numeric.test_robots_vs_pinocchio import pinocchio_model
from tests.spatial import pin_models

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-10
PUMA_JOINTS = [{"armature": 2.0e-4, "gear_ratio": 62.6, "coulomb": 6.3, "offset": 0.4},
               {"armature": 2.0e-4, "gear_ratio": 107.8, "coulomb": 5.5, "offset": -0.8},
               {"armature": 2.0e-4, "gear_ratio": 53.7, "coulomb": 2.6},
               {"armature": 3.3e-5, "gear_ratio": 76.0, "coulomb": 1.0},
               {"armature": 3.3e-5, "gear_ratio": 71.9, "coulomb": 0.8, "offset": 0.1},
               {"armature": 3.3e-5, "gear_ratio": 76.7, "coulomb": 0.9}]


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def joint_arrays(params: dict, n: int) -> dict:
    """Per joint, from the parameters by name: reflected armature, viscous, Coulomb, offset; eps."""
    get = lambda key, default=0.0: np.array([params.get(f"{key}{i}", default) for i in range(1, n + 1)])  # noqa: E731
    return {"armature": get("Im") * get("gear", 1.0) ** 2, "d": get("d"), "Fc": get("Fc"),
            "offset": get("offset"), "eps": params.get("eps", 1.0)}


def F_numpy(terms: dict, qd) -> np.ndarray:
    return terms["Fc"] * np.tanh(np.asarray(qd) / terms["eps"]) + terms["offset"]


@pytest.fixture(scope="module")
def puma_geared(tmp_path_factory):
    """The PUMA 560 of robots/puma560.yaml with PUMA_JOINTS, derived into a temporary folder."""
    from derive.cli import main
    folder = tmp_path_factory.mktemp("puma_geared")
    data = yaml.safe_load((ROOT / "robots" / "puma560.yaml").read_text())
    data.update(name="puma560_geared", joints=PUMA_JOINTS, coulomb_eps=0.005)
    source = folder / "puma560_geared.yaml"
    source.write_text(yaml.safe_dump(data, sort_keys=False))
    assert main([str(source), "--out", str(folder / "out")]) == 0
    return rrarm.Robot.load(folder / "out"), source


@pytest.fixture(scope="module")
def planar():
    return rrarm.Robot.load("planar3_geared")


def planar_mujoco(robot, terms: dict) -> mujoco.MjModel:
    """planar3_geared in MuJoCo: link i a body at (L_{i-1}, 0, 0) of the previous one, a hinge about
    z, its centre of mass at (lc_i, 0, 0), the moment I_i about z (and I_i / 2 about x and y, which
    a motion in the plane never uses); gravity -g along y; the joints' armature and frictionloss."""
    p = robot.parameters
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, -p["g"], 0.0]
    parent, at = spec.worldbody, [0.0, 0.0, 0.0]
    for i in range(1, robot.n + 1):
        body = parent.add_body(name=f"link{i}", pos=at)
        body.add_joint(name=f"joint{i}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                       armature=float(terms["armature"][i - 1]), frictionloss=float(terms["Fc"][i - 1]))
        body.mass, body.ipos = p[f"m{i}"], [p[f"lc{i}"], 0.0, 0.0]
        body.inertia = [p[f"I{i}"] / 2, p[f"I{i}"] / 2, p[f"I{i}"]]
        body.explicitinertial = True
        parent, at = body, [p[f"L{i}"], 0.0, 0.0]
    return spec.compile()


def with_joint_terms(model: mujoco.MjModel, terms: dict) -> mujoco.MjModel:
    """The model with the joint terms; compile it with the armature and frictionloss already in
    (planar_mujoco, puma_model's arguments): the frictionloss constraint's impedance uses the
    compiled dof_invweight0, so a light wrist joint's friction force saturates at Fc only when the
    armature was there at compile time."""
    model.dof_armature[:] = terms["armature"]
    model.dof_damping[:] = terms["d"]
    model.dof_frictionloss[:] = terms["Fc"]
    model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)    # frictionloss is a constraint
    return model


def mj_inverse(model, q, qd, qdd) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(model, data)
    return data.qfrc_inverse.copy()


def fast_states(n: int, rng, count: int = 12):
    """(q, qd, qdd) with 0.3 <= |qd_i| <= 2 (tanh(qd / eps) = sign(qd) for eps <= 0.01)."""
    for _ in range(count):
        q = rng.uniform(-np.pi, np.pi, n)
        qd = rng.uniform(0.3, 2.0, n) * rng.choice([-1.0, 1.0], n)
        yield q, qd, rng.uniform(-3, 3, n)


# -- Pinocchio --------------------------------------------------------------------------------------
def test_planar_armature_coulomb_offset_against_pinocchio_is_covered(planar):
    """planar3_geared is among the shipped robots that tests/numeric/test_robots_vs_pinocchio.py
    checks with model.armature and F at random parameters; here its shipped parameters declare all
    three kinds, so that comparison is not vacuous."""
    t = joint_arrays(planar.parameters, planar.n)
    assert t["armature"].min() > 0 and t["Fc"].min() > 0 and np.abs(t["offset"]).min() > 0
    assert planar.manifest["joint_terms"]["declared"] == ["armature", "coulomb", "offset"]


def test_spatial_against_pinocchio_with_armature(puma_geared):
    robot, source = puma_geared
    rng = np.random.default_rng(11)
    base = robot.parameters
    for k in range(6):
        params = dict(base)
        if k:                    # random joint terms, the links as described
            for i in range(1, robot.n + 1):
                params.update({f"Im{i}": rng.uniform(0, 1e-3), f"gear{i}": rng.uniform(1, 120),
                               f"Fc{i}": rng.uniform(0, 5), f"offset{i}": rng.uniform(-1, 1), f"d{i}": rng.uniform(0, 2)})
            params["eps"] = rng.uniform(0.001, 0.5)
        r = robot.with_parameters(**params)
        t = joint_arrays(params, r.n)
        model, _ = pin_models.dh_model(source, params)
        model.armature = t["armature"]
        data = model.createData()
        q, qd, qdd, tau = rng.uniform(-np.pi, np.pi, (4, r.n))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        F = F_numpy(t, qd)
        D = np.diag(t["d"])
        assert rel(r.H(q), M) < TOL
        assert rel(r.F(qd), F) < TOL
        assert rel(r.inverse_dynamics(q, qd, qdd), pin.rnea(model, data, q, qd, qdd) + D @ qd + F) < TOL
        assert rel(r.forward_dynamics(q, qd, tau), pin.aba(model, data, q, qd, tau - D @ qd - F)) < TOL
        # the broken variant: the rigid links alone (Pinocchio without armature) are not this H
        rigid, _ = pin_models.dh_model(source, params)
        assert rel(r.H(q), np.triu(pin.crba(rigid, rigid.createData(), q))
                   + np.triu(pin.crba(rigid, rigid.createData(), q), 1).T) > 1e-4


# -- MuJoCo ------------------------------------------------------------------------------------------
def test_planar_against_mujoco_inverse_dynamics(planar):
    t = joint_arrays(planar.parameters, planar.n)
    model = with_joint_terms(planar_mujoco(planar, t), t)
    worst = 0.0
    for q, qd, qdd in fast_states(planar.n, np.random.default_rng(5)):
        worst = max(worst, rel(planar.inverse_dynamics(q, qd, qdd), mj_inverse(model, q, qd, qdd) + t["offset"]))
    assert worst < 1e-8, worst


def test_spatial_against_mujoco_inverse_dynamics(puma_geared):
    robot, source = puma_geared
    t = joint_arrays(robot.parameters, robot.n)
    model = with_joint_terms(puma_model(t["d"], source, t["armature"], t["Fc"]), t)
    worst = 0.0
    for q, qd, qdd in fast_states(robot.n, np.random.default_rng(6)):
        worst = max(worst, rel(robot.inverse_dynamics(q, qd, qdd), mj_inverse(model, q, qd, qdd) + t["offset"]))
    assert worst < 1e-8, worst


def test_mujoco_comparison_detects_a_missing_term(planar):
    """Broken variants: MuJoCo without the armature, or without the frictionloss, disagrees."""
    t = joint_arrays(planar.parameters, planar.n)
    q, qd, qdd = next(fast_states(planar.n, np.random.default_rng(5)))
    ours = planar.inverse_dynamics(q, qd, qdd)
    for key in ("armature", "Fc"):
        changed = {**t, key: 0 * t[key]}
        model = with_joint_terms(planar_mujoco(planar, changed), changed)
        assert rel(ours, mj_inverse(model, q, qd, qdd) + t["offset"]) > 1e-3, key


def test_smooth_and_dry_friction_differ_near_rest(planar):
    """Where |qd| ~ eps the smooth Fc tanh(qd / eps) is not MuJoCo's dry friction: the regime of the
    comparison above matters (and is the documented one)."""
    t = joint_arrays(planar.parameters, planar.n)
    model = with_joint_terms(planar_mujoco(planar, t), t)
    q, qdd = np.array([0.2, -0.4, 0.6]), np.array([1.0, -2.0, 3.0])
    qd = 0.3 * t["eps"] * np.ones(3)
    gap = np.abs(planar.inverse_dynamics(q, qd, qdd) - (mj_inverse(model, q, qd, qdd) + t["offset"]))
    assert gap.max() > 0.1 * t["Fc"].max()


# -- the regressors ------------------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["planar", "spatial"])
def test_regressor_identities_with_joint_terms(which, planar, puma_geared):
    robot = planar if which == "planar" else puma_geared[0]
    t = joint_arrays(robot.parameters, robot.n)
    rng = np.random.default_rng(9)
    rows = []
    for _ in range(40):
        q, qd, qrd, qrdd = rng.uniform(-2, 2, (4, robot.n))
        tau_r = robot.H(q) @ qrdd + robot.C(q, qd) @ qrd + robot.G(q)
        assert rel(robot.Y(q, qd, qrd, qrdd) @ robot.theta, tau_r) < TOL
        assert rel(robot.Y_b(q, qd, qrd, qrdd) @ robot.theta_b, tau_r) < TOL
        Yf = robot.Y_friction(q, qd, qrd, qrdd)
        assert rel(Yf @ robot.theta_friction, tau_r + t["d"] * qrd + F_numpy(t, qd)) < TOL
        # the Coulomb columns are the plant's smooth form at the measured qd, the offsets' ones
        k = robot.theta_friction_names.index("Fc1")
        assert rel(Yf[:, k:k + robot.n], np.diag(np.tanh(qd / t["eps"]))) < TOL
        rows.append(robot.Y(q, qd, qrd, qrdd))
    W = np.vstack(rows)
    assert np.linalg.matrix_rank(W, tol=1e-9 * np.linalg.norm(W, 2)) == len(robot.theta_b)
    assert [n for n in robot.theta_names if n.startswith("Ia")] == [f"Ia{i}" for i in range(1, robot.n + 1)]
    assert math.isclose(robot.theta[robot.theta_names.index("Ia2")], t["armature"][1], rel_tol=1e-14)


# -- certificates --------------------------------------------------------------------------------------
def _verify(overrides: dict):
    from rrarm.stability.verify import verify_scenario
    scenario = rrarm.load_scenario(ROOT / "scenarios" / "planar3_geared_adaptive.yaml").with_overrides(overrides)
    (check,) = verify_scenario(scenario)
    rows = [c for c in check.conditions if c.subject.startswith("F(qd)")]
    return check, rows


def test_certificate_with_the_joint_terms_estimated():
    check, rows = _verify({})
    assert check.certificate == "adaptive_joint_space" and rows and all(r.met for r in rows)


def test_certificate_refused_when_the_law_leaves_coulomb_friction_out():
    """friction: false on planar3_geared (its viscous d set to 0, so only F is left out): the
    Coulomb friction and offsets are a disturbance the proof does not cover; with them zero the
    row is met (the refusal is about F, not about the robot)."""
    no_d = {f"plant.params.d{i}": 0.0 for i in range(1, 4)}
    base = {"controller.friction": False, "controller.Gamma": 10.0, **no_d}
    _, rows = _verify(base)
    assert rows and not any(r.met for r in rows) and "ultimate boundedness" in rows[0].value
    zero = {**base, **{f"plant.params.Fc{i}": 0.0 for i in range(1, 4)},
            **{f"plant.params.offset{i}": 0.0 for i in range(1, 4)}}
    _, rows = _verify(zero)
    assert rows and all(r.met for r in rows)
