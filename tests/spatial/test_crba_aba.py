"""H by the composite-rigid-body algorithm and forward dynamics by the articulated-body algorithm
(derive/spatial/articulated.py) against the recursive Newton-Euler algorithm they replace: H against
its columns RNEA(q, 0, e_j) (+ diag(Ia)), qdd against the solve H qdd = tau_net - RNEA(q, qd, 0), at
random states and random physical parameters, within 1e-10 relative -- the ABA, the form
forward_dynamics takes for the robot (the shorter of ABA and an LDL^T solve) and the emitted
forward_dynamics(q, qd, tau, p) with the viscous and Coulomb friction.  On the shipped spatial robots,
the two-axis DH chains with a prismatic joint, a URDF with x, y and unaligned axes and a prismatic
joint, descriptions with armature, and a 12-joint chain (on which the ABA is the shorter form).
Broken variants (a lever arm of the wrong sign, a velocity product of the wrong sign, the armature
left out of D_i) are caught."""
from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

from derive.description import load_description
from derive.spatial import articulated
from derive.spatial.dh import load_dh
from derive.spatial.dynamics import forward_dynamics, rnea, theta_of_parameters
from derive.spatial.kinematics import kinematics
from derive.spatial.model import parameter_names
from derive.spatial.pipeline import SpatialDerivation, random_parameters
from tests.spatial.test_general_chains import DH, URDF

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-10
STATES = 5

# A 12-joint DH chain: axes alternating by +-pi/2 twists, one prismatic joint, armature and gear
# on every joint, Coulomb friction on some, an offset torque on one.
CHAIN12 = {"name": "chain12", "convention": "standard", "gravity": [0.5, 0.0, -9.81], "dh": [
    {"joint": "prismatic" if i == 4 else "revolute", "a": 0.05 * (i % 3), "alpha": ("pi/2", "-pi/2", 0.4)[i % 3],
     "d": 0.03 * (i % 2), "theta": 0.2 * (i % 2), "mass": 1.0 + 0.1 * i, "com": [0.01, -0.02, 0.03],
     "inertia": [[0.01, 0.001, 0], [0.001, 0.012, 0], [0, 0, 0.008]], "friction": 0.1} for i in range(12)],
    "joints": [{"armature": 1e-4 * (i + 1), "gear_ratio": 20 + i, **({"coulomb": 0.2} if i % 4 == 0 else {}),
                **({"offset": -0.3} if i == 7 else {})}
               for i in range(12)]}


def _urdf_options(tmp_path) -> Path:
    (tmp_path / "elbow3.urdf").write_text((ROOT / "robots" / "elbow3.urdf").read_text())
    path = tmp_path / "elbow3_geared.yaml"
    path.write_text(yaml.safe_dump({"urdf": "elbow3.urdf", "tip": "tool0",
                                    "joints": {"waist": {"armature": 2e-4, "gear_ratio": 30},
                                               "shoulder": {"armature": 1e-4, "gear_ratio": 60},
                                               "elbow": {"coulomb": 0.25}}}, sort_keys=False))
    return path


def _mixed_axes(tmp_path) -> Path:
    path = tmp_path / "mixed.urdf"
    path.write_text(URDF)
    return path


ELBOW3_GEARED_DH = {**yaml.safe_load((ROOT / "robots" / "elbow3.yaml").read_text()),
                    "joints": [{"armature": 1e-4, "gear_ratio": 50}, {}, {"coulomb": 0.3}]}

CASES = {
    "elbow3": lambda tmp: load_description(ROOT / "robots" / "elbow3.yaml"),
    "puma560": lambda tmp: load_description(ROOT / "robots" / "puma560.yaml"),
    "elbow3_urdf": lambda tmp: load_description(ROOT / "robots" / "elbow3.urdf", tip="tool0"),
    "prismatic_standard_dh": lambda tmp: load_dh({**DH, "convention": "standard"}, "standard"),
    "prismatic_modified_dh": lambda tmp: load_dh({**DH, "convention": "modified"}, "modified"),
    "mixed_axes_urdf": lambda tmp: load_description(_mixed_axes(tmp), tip="tcp"),
    "elbow3_dh_armature": lambda tmp: load_dh(ELBOW3_GEARED_DH, "elbow3 geared"),
    "elbow3_urdf_armature": lambda tmp: load_description(_urdf_options(tmp)),
    "chain12": lambda tmp: load_dh(CHAIN12, "chain12"),
}


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def theta_numbers(robot, p) -> np.ndarray:
    """theta at the physical parameters p (random_parameters' order): per link theta(m, c, I_C),
    then Ia = Im gear^2 when the robot declares an armature."""
    n = robot.n
    th = np.array(ca.evalf(theta_of_parameters(n, ca.DM(p[:10 * n])))).ravel()
    if robot.joint_terms.armature is None:
        return th
    names = robot.joint_terms.parameter_names()
    value = dict(zip(names, p[11 * n:]))
    return np.concatenate([th, [value[f"Im{i}"] * value[f"gear{i}"] ** 2 for i in range(1, n + 1)]])


class Reference:
    """The forms against their references, as one CasADi Function of (q, qd, tau_net, theta)."""

    def __init__(self, robot):
        n = self.n = robot.n
        q, qd, tau = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("tau_net", n)
        armature = robot.joint_terms.armature is not None
        theta = ca.SX.sym("theta", 11 * n if armature else 10 * n)
        Ia = theta[10 * n:] if armature else ca.SX.zeros(n)
        kin = kinematics(robot, q)
        zero = ca.DM.zeros(n)
        H_columns = ca.horzcat(*[rnea(robot, kin, theta, zero, ca.DM(np.eye(n)[:, j]), gravity=False)
                                 for j in range(n)]) + ca.diag(Ia)
        H_crba = articulated.crba(kin, theta, n) + ca.diag(Ia)
        bias = rnea(robot, kin, theta, qd, zero, gravity=True)
        qdd_aba = articulated.aba(kin, theta, qd, tau, Ia, robot.gravity)
        qdd_no_armature = articulated.aba(kin, theta, qd, tau, ca.SX.zeros(n), robot.gravity)
        qdd_chosen, self.method, _ = forward_dynamics(robot, kin, theta, H_crba, q, qd, tau, Ia)
        self.f = ca.Function("reference", [q, qd, tau, theta],
                             [H_columns, H_crba, bias, qdd_aba, qdd_chosen, qdd_no_armature])

    def worst(self, robot, rng, states=STATES) -> dict:
        """The largest relative differences over random states and parameters."""
        out = {"H": 0.0, "H_symmetric": True, "aba": 0.0, "chosen": 0.0, "no_armature": np.inf}
        for _ in range(states):
            p = random_parameters(self.n, rng, robot.terms)
            q, qd, tau = rng.uniform(-np.pi, np.pi, self.n), rng.uniform(-2, 2, self.n), rng.uniform(-5, 5, self.n)
            H_columns, H_crba, bias, qdd_aba, qdd_chosen, qdd_no_armature = (
                np.array(v) for v in self.f(q, qd, tau, theta_numbers(robot, p)))
            # the reference: the RNEA-column H (upper triangle mirrored) and the RNEA bias
            H_ref = np.triu(H_columns.T) + np.triu(H_columns.T, 1).T
            qdd_ref = np.linalg.solve(H_ref, tau - bias.ravel())
            out["H"] = max(out["H"], rel(H_crba, H_ref))
            out["H_symmetric"] &= bool(np.array_equal(H_crba, H_crba.T))
            out["aba"] = max(out["aba"], rel(qdd_aba.ravel(), qdd_ref))
            out["chosen"] = max(out["chosen"], rel(qdd_chosen.ravel(), qdd_ref))
            out["no_armature"] = min(out["no_armature"], rel(qdd_no_armature.ravel(), qdd_ref))
        return out


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("crba_aba")
    return {name: load(tmp) for name, load in CASES.items()}


@pytest.fixture(scope="module")
def references(robots):
    return {name: Reference(robot) for name, robot in robots.items()}


@pytest.mark.parametrize("name", sorted(CASES))
def test_crba_and_aba_equal_the_newton_euler_forms(robots, references, name):
    robot = robots[name]
    worst = references[name].worst(robot, np.random.default_rng(11))
    assert worst["H"] < TOL and worst["H_symmetric"], worst
    assert worst["aba"] < TOL and worst["chosen"] < TOL, worst
    if robot.joint_terms.armature is not None:        # the armature enters D_i: leaving it out is seen
        assert worst["no_armature"] > 1e-6, worst


def test_the_long_chain_takes_the_aba_and_the_arms_the_solve(references):
    """The case above covers both forms of forward_dynamics: the ABA is the shorter on the 12-joint
    chain, the LDL^T solve on the 6-joint PUMA 560."""
    assert references["chain12"].method == "aba"
    assert references["puma560"].method == "crba_ldl"


@pytest.mark.parametrize("name", ["puma560", "elbow3_urdf_armature", "chain12"])
def test_emitted_forward_dynamics_with_friction(robots, references, name):
    """forward_dynamics(q, qd, tau, p) as emitted (derive/spatial/pipeline.py: theta(p) with
    Ia = Im gear^2, tau_net = tau - D qd - F(qd)) against H qdd = tau - d qd - Fc tanh(qd / eps) -
    offset - RNEA(q, qd, 0), H the RNEA columns, d, Fc, eps and offset read from p by name."""
    robot, reference = robots[name], references[name]
    deriv = SpatialDerivation(robot)
    fd = deriv.forward_dynamics()
    names = parameter_names(robot.n, robot.terms)
    rng = np.random.default_rng(5)
    n = robot.n
    for _ in range(3):
        p = random_parameters(n, rng, robot.terms)
        by = dict(zip(names, p))
        q, qd, tau = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n)
        H_columns, _, bias, *_ = (np.array(v) for v in reference.f(q, qd, tau, theta_numbers(robot, p)))
        H = np.triu(H_columns.T) + np.triu(H_columns.T, 1).T
        friction = np.array([by[f"d{i}"] * qd[i - 1] + by.get(f"Fc{i}", 0.0) * np.tanh(qd[i - 1] / by.get("eps", 1.0))
                             + by.get(f"offset{i}", 0.0) for i in range(1, n + 1)])
        qdd_ref = np.linalg.solve(H, tau - friction - bias.ravel())
        assert rel(np.array(fd(q, qd, tau, p)).ravel(), qdd_ref) < TOL


_motion_product, _force_to_parent = articulated.motion_product, articulated.force_to_parent


def _wrong_lever(n, f, R, p):
    return _force_to_parent(n, f, R, -p)


def _wrong_velocity_product(w, v, mw, mv):
    cw, cv = _motion_product(w, v, mw, mv)
    return -cw, -cv


@pytest.mark.parametrize("name", ["puma560", "mixed_axes_urdf"])
def test_broken_variants_are_caught(robots, name, monkeypatch):
    """A force carried to the parent with the lever arm -p breaks H and qdd; a velocity product
    c_i = -(v_i x S_i qd_i) breaks the ABA only (H does not depend on qd)."""
    robot = robots[name]
    with monkeypatch.context() as m:
        m.setattr(articulated, "force_to_parent", _wrong_lever)
        worst = Reference(robot).worst(robot, np.random.default_rng(11), states=2)
    assert worst["H"] > 1e-3 and worst["aba"] > 1e-3, worst
    with monkeypatch.context() as m:
        m.setattr(articulated, "motion_product", _wrong_velocity_product)
        worst = Reference(robot).worst(robot, np.random.default_rng(11), states=2)
    assert worst["H"] < TOL and worst["aba"] > 1e-3, worst
