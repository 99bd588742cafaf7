"""Physical consistency of every parameter set a run uses (rrarm/model/physical.py, docs/robots.md):
m > 0; a planar link's I >= 0; a spatial link's inertia tensor about its centre of mass positive
semi-definite with the triangle inequality of its principal moments (relative tolerance 1e-9).
Refused in one line naming the link and its parameters by Robot.load (ValueError), a scenario
(ScenarioError), rrarm-verify (exit 2, never "certified") and a sweep row (status refused).

The references: inertia tensors of explicit mass distributions (point clouds: physical by
construction) and, for the converse, the six point masses that realise any principal moments
obeying the triangle inequality -- so the check accepts exactly the tensors some body has."""
from __future__ import annotations

import io
import textwrap
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

import rrarm
from rrarm.model.physical import INERTIA_RTOL, body_problem

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
BODY = {"link": 6, "mass": "m6", "com": ["cx6", "cy6", "cz6"],
        "inertia": ["Ixx6", "Ixy6", "Ixz6", "Iyy6", "Iyz6", "Izz6"]}
KEYS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def values(tensor, mass=1.0) -> dict:
    out = {"m6": mass, "cx6": 0.0, "cy6": 0.0, "cz6": 0.0}
    out.update({name: float(tensor[i, j]) for name, (i, j) in zip(BODY["inertia"], KEYS)})
    return out


def cloud_inertia(masses, points) -> np.ndarray:
    """I about the centre of mass of point masses: sum m (|r|^2 E - r r^T), r from the centre."""
    c = (masses[:, None] * points).sum(0) / masses.sum()
    r = points - c
    return sum(m * (x @ x * np.eye(3) - np.outer(x, x)) for m, x in zip(masses, r))


def six_point_body(moments, R) -> np.ndarray:
    """The inertia of six equal point masses at +-s_k along the axes R e_k, where the second moments
    s_k^2 m = (l_i + l_j - l_k) / 2 realise the principal moments l (they exist iff the triangle
    inequality holds): the tensor of an actual mass distribution, built without the check."""
    l1, l2, l3 = moments
    second = np.array([l2 + l3 - l1, l1 + l3 - l2, l1 + l2 - l3]) / 2     # sum m x_k^2 along axis k
    m = 1.0 / 6
    points, masses = [], []
    for k in range(3):
        for sign in (1, -1):
            points.append(sign * np.sqrt(second[k] / (2 * m)) * R[:, k])
            masses.append(m)
    return cloud_inertia(np.array(masses), np.array(points))


@pytest.mark.parametrize("seed", range(20))
def test_tensors_of_mass_distributions_are_accepted(seed):
    rng = np.random.default_rng(seed)
    k = rng.integers(1, 12)
    tensor = cloud_inertia(rng.uniform(0.1, 2.0, k), rng.normal(size=(k, 3)))
    assert body_problem(BODY, values(tensor)) is None


@pytest.mark.parametrize("seed", range(20))
def test_every_tensor_obeying_the_triangle_inequality_is_a_body_and_accepted(seed):
    rng = np.random.default_rng(100 + seed)
    a, b = np.sort(rng.uniform(0.01, 1.0, 2))
    c = rng.uniform(b, a + b)                                 # l1 + l2 >= l3 >= l2 >= l1
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    tensor = R @ np.diag([a, b, c]) @ R.T
    assert np.allclose(six_point_body((a, b, c), R), tensor, atol=1e-12)   # a real body has it
    assert body_problem(BODY, values(tensor)) is None


@pytest.mark.parametrize("seed", range(10))
def test_triangle_violations_are_refused(seed):
    rng = np.random.default_rng(200 + seed)
    a, b = np.sort(rng.uniform(0.01, 1.0, 2))
    c = (a + b) * (1 + rng.uniform(0.01, 1.0))               # beyond the triangle: no body has it
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    problem = body_problem(BODY, values(R @ np.diag([a, b, c]) @ R.T))
    assert problem is not None and "triangle inequality" in problem and problem.startswith("link 6 (Ixx6 ")


def test_indefinite_tensor_with_positive_diagonal_is_refused():
    """The subtle case: every diagonal entry positive (a check of Ixx, Iyy, Izz >= 0 passes it),
    eigenvalues -1, 1, 3."""
    tensor = np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    assert np.all(np.diag(tensor) > 0) and np.linalg.eigvalsh(tensor)[0] < 0
    problem = body_problem(BODY, values(tensor))
    assert problem is not None and "not positive semi-definite (eigenvalues -1, 1, 3)" in problem


def test_tolerance_accepts_rounding_and_refuses_real_errors():
    """A thin rod (one zero moment) and a tensor rounded to 1e-12 pass; a moment wrong by more
    than INERTIA_RTOL of the largest does not."""
    rod = np.diag([0.0, 0.5, 0.5])
    assert body_problem(BODY, values(rod)) is None
    assert body_problem(BODY, values(rod - 1e-12 * np.diag([1, 0, 0]))) is None
    assert body_problem(BODY, values(np.diag([-10 * INERTIA_RTOL * 0.5, 0.5, 0.5]))) is not None
    assert body_problem(BODY, values(np.diag([0.1, 0.1, 0.2 * (1 + 10 * INERTIA_RTOL)]))) is not None
    assert body_problem(BODY, values(np.zeros((3, 3)))) is None         # a point mass


@pytest.mark.parametrize("mass", [0.0, -1.0])
def test_mass_must_be_positive(mass):
    assert body_problem(BODY, values(np.eye(3), mass)) == f"link 6 (m6): mass must be positive, got {mass:g}"


def test_planar_link():
    body = {"link": 2, "mass": "m2", "com": ["lc2"], "inertia": ["I2"]}
    assert body_problem(body, {"m2": 1.0, "lc2": 0.2, "I2": 0.0}) is None
    assert body_problem(body, {"m2": 1.0, "lc2": 0.2, "I2": -0.1}) == "link 2 (I2): inertia must be non-negative, got -0.1"


# -- every shipped robot's manifest declares its bodies, and its defaults are physical --------------
@pytest.mark.parametrize("robot", ["rr", "rr_standard", "planar3", "rp", "elbow3", "puma560"])
def test_manifest_bodies_and_defaults(robot):
    r = rrarm.Robot.load(robot)
    bodies = r.manifest["bodies"]
    assert [b["link"] for b in bodies] == list(range(1, r.n + 1))
    spatial = r.manifest.get("kind") == "spatial"
    for i, b in enumerate(bodies, start=1):
        assert b["mass"] == f"m{i}"
        if spatial:
            assert b["com"] == [f"c{a}{i}" for a in "xyz"] and b["inertia"][0] == f"Ixx{i}" and len(b["inertia"]) == 6
        else:
            assert b["com"] == [f"lc{i}"] and b["inertia"] == [f"I{i}"]


# -- Robot.load, scenarios, rrarm-verify, sweeps ----------------------------------------------------
def test_robot_load_refuses_the_indefinite_puma_wrist():
    with pytest.raises(ValueError, match=r"^robot puma560: link 6 \(Ixx6 Ixy6 Ixz6 Iyy6 Iyz6 Izz6\): inertia not "
                                         r"positive semi-definite \(eigenvalues -1, -1, -1\)$"):
        rrarm.Robot.load("puma560", Ixx6=-1.0, Iyy6=-1.0, Izz6=-1.0)
    with pytest.raises(ValueError, match=r"link 3 .*triangle inequality"):
        rrarm.Robot.load("puma560").with_parameters(Izz3=0.2)
    with pytest.raises(ValueError, match=r"I2 must be non-negative"):
        rrarm.Robot.load("planar3", I2=-0.5)


def puma_scenario(tmp_path, plant_params=None, model=None) -> Path:
    text = (SCENARIOS / "puma560_adaptive.yaml").read_text()
    if plant_params:
        text = text.replace("plant:\n  type: arm\n", f"plant:\n  type: arm\n  params: {plant_params}\n")
    if model:
        text = text.replace("    type: computed_torque   # believes the nominal arm throughout\n",
                            f"    type: computed_torque\n    model: {model}\n")
    path = tmp_path / "puma.yaml"
    path.write_text(text)
    return path


def test_scenario_refuses_a_non_physical_truth_and_belief(tmp_path):
    path = puma_scenario(tmp_path, plant_params="{Ixx6: -1.0, Iyy6: -1.0, Izz6: -1.0}")
    with pytest.raises(rrarm.ScenarioError) as err:
        rrarm.load_scenario(path)
    assert str(err.value) == (f"{path}: plant.params: link 6 (Ixx6 Ixy6 Ixz6 Iyy6 Iyz6 Izz6): inertia not positive "
                              "semi-definite (eigenvalues -1, -1, -1)")
    path = puma_scenario(tmp_path, model="{Izz3: 0.5}")
    with pytest.raises(rrarm.ScenarioError, match=r"compare.computed_torque.model: link 3 \(Ixx3 .*triangle inequality"):
        rrarm.load_scenario(path)


def test_scenario_checks_the_plant_after_each_payload(tmp_path, monkeypatch):
    """Broken variant: a payload rule that made a tensor indefinite is caught when the scenario is
    loaded (a correct grasp keeps the parameters physical, so the rule is broken on purpose)."""
    from rrarm.sim.plants import ArmPlant
    assert rrarm.load_scenario(SCENARIOS / "puma560_adaptive.yaml").events
    real = ArmPlant.payload_vector

    def broken(self, p, mass):
        out = real(self, p, mass)
        out[self.robot.parameter_names.index("Ixx6")] = -1.0
        return out
    monkeypatch.setattr(ArmPlant, "payload_vector", broken)
    with pytest.raises(rrarm.ScenarioError, match=r"events\[0\]: the plant after the payload: link 6 .*not positive"):
        rrarm.load_scenario(SCENARIOS / "puma560_adaptive.yaml")


def test_verify_exits_2_for_non_physical_parameters(tmp_path):
    from rrarm.cli.verify import main
    path = puma_scenario(tmp_path, plant_params="{Ixx6: -1.0, Iyy6: -1.0, Izz6: -1.0}")
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main([str(path)])
    assert code == 2 and "certified" not in out.getvalue()
    lines = err.getvalue().strip().splitlines()
    assert len(lines) == 1 and "plant.params: link 6" in lines[0] and str(path) in lines[0]


def test_sweep_rows_with_non_physical_draws_are_refused(tmp_path):
    """elbow3's link 3 has principal moments near (0.002, 0.028, 0.028): Izz3 outside about
    [0.026, 0.030] breaks the triangle inequality, and below 0 positive semi-definiteness."""
    from rrarm.sweep.execute import run_one
    from rrarm.sweep.plan import make_plan
    (tmp_path / "base.yaml").write_text(textwrap.dedent("""\
        name: elbow3_pd
        robot: elbow3
        plant: {type: arm}
        reference: {type: sinusoid, amplitude: [0.1, 0.1, 0.1], omega: [1.0, 1.0, 1.0]}
        controller: {type: pd, K_P: 50.0, K_D: 10.0}
        simulation: {t_final: 0.2, dt: 0.001}
        """))
    grid = [-0.01, 0.0, 0.028, 0.05]
    (tmp_path / "sweep.yaml").write_text(textwrap.dedent(f"""\
        name: izz3
        base: base.yaml
        grid: {{plant.params.Izz3: {grid}}}
        metrics: [max_abs_e_settled]
        """))
    plan = make_plan(tmp_path / "sweep.yaml")
    defaults = rrarm.Robot.load("elbow3").parameters
    statuses = []
    for run, izz in zip(plan.runs, grid):
        tensor = np.array([[defaults["Ixx3"], defaults["Ixy3"], defaults["Ixz3"]],
                           [defaults["Ixy3"], defaults["Iyy3"], defaults["Iyz3"]],
                           [defaults["Ixz3"], defaults["Iyz3"], izz]])
        eig = np.linalg.eigvalsh(tensor)
        physical = eig[0] >= 0 and eig[0] + eig[1] >= eig[2]
        row = run_one(run.scenario, plan.metrics, f"{plan.base_path} (run {run.run})", folder=str(tmp_path))
        assert row["status"] == ("ok" if physical else "refused"), (izz, row)
        if not physical:
            assert "plant.params: link 3 (Ixx3 Ixy3 Ixz3 Iyy3 Iyz3 Izz3): inertia" in row["reason"]
        statuses.append(row["status"])
    assert statuses == ["refused", "refused", "ok", "refused"]
