"""rrarm-identify end to end on MuJoCo's measurements: the files of DIR, the identified
description derived by rrarm-derive (the panda's URDF; a planar YAML) and its dynamics equal to
the estimate's predictions, the adaptive scenario it writes loads and runs, a rerun replaces the
folder, and an rrarm-sim run folder is read as data."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from rrarm.cli.identify import main
from tests.identify.mujoco_models import PANDA_TIP


def write_csv(path, t, q, tau, qd=None, qdd=None):
    cols = {"t": t}
    n = q.shape[1]
    for name, arr in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        if arr is not None:
            cols.update({f"{name}{i + 1}": arr[:, i] for i in range(n)})
    pd.DataFrame(cols).to_parquet(path) if path.suffix == ".parquet" else pd.DataFrame(cols).to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def panda_run(panda, tmp_path_factory):
    folder = tmp_path_factory.mktemp("panda_run")
    t, q, qd, qdd, tau = panda.data(seed=11, periods=2)
    data = write_csv(folder / "data.parquet", t, q, tau, qd, qdd)
    t2, q2, qd2, qdd2, tau2 = panda.data(seed=12, harmonics=3)
    val = write_csv(folder / "val.csv", t2, q2, tau2, qd2, qdd2)
    out = folder / "identified"
    assert main([str(data), "--robot", str(panda.robot.folder), "--out", str(out), "--validate", str(val)]) == 0
    return out, (q2, qd2, qdd2, tau2)


def test_outputs(panda_run, panda):
    out, _ = panda_run
    files = sorted(p.name for p in out.iterdir())
    assert files == [".rrarm-run", "adaptive.yaml", "identified.urdf", "parameters.json", "validation.png"]
    doc = json.loads((out / "parameters.json").read_text())
    assert len(doc["parameters"]) == len(panda.robot.manifest["theta_b"]) + 7
    assert all(r["physical"]["consistent"] for r in doc["links"])
    assert len(doc["theta_hat0"]["values"]) == 70
    rms = np.array(doc["validation"]["rms_torque_error"]["consistent"])
    assert rms.shape == (7,) and rms.max() < 1e-6          # noise-free MuJoCo data
    marker = json.loads((out / ".rrarm-run").read_text())
    assert marker["tool"] == "rrarm-identify" and set(marker["files"]) == set(files) - {".rrarm-run"}
    assert (out / "validation.png").stat().st_size > 1000


def test_identified_urdf_derives_and_matches_mujoco(panda_run, panda, tmp_path):
    """rrarm-derive takes identified.urdf; the derived robot's torques are MuJoCo's (noise-free data),
    and MuJoCo itself loads the file and agrees."""
    import rrarm
    from derive.cli import main as derive
    from tests.identify.mujoco_models import inverse_dynamics, panda_model
    out, (q, qd, qdd, tau) = panda_run
    assert derive([str(out / "identified.urdf"), "--tip", PANDA_TIP, "--out", str(tmp_path / "gen")]) == 0
    robot = rrarm.Robot.load(str(tmp_path / "gen"))
    assert robot.name == "panda_identified"
    ours = robot.inverse_dynamics_batch(q, qd, qdd)
    assert np.abs(ours - tau).max() <= 1e-6 * np.abs(tau).max()
    mj = inverse_dynamics(panda_model(out / "identified.urdf"), q, qd, qdd)
    assert np.abs(mj - tau).max() <= 1e-6 * np.abs(tau).max()


def test_adaptive_scenario_loads(panda_run, tmp_path):
    """(It runs in test_planar_yaml_from_an_rrarm_sim_run: a 7-joint loop takes minutes to compile.)"""
    import shutil

    import rrarm
    from derive.cli import main as derive
    out, _ = panda_run
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    assert derive([str(copy / "identified.urdf"), "--tip", PANDA_TIP]) == 0      # into the cache, as the header says
    scenario = rrarm.load_scenario(copy / "adaptive.yaml")
    (controller,) = scenario.build_controllers().values()
    np.testing.assert_allclose(np.asarray(controller.initial_state(), float).ravel()[:70],
                               json.loads((out / "parameters.json").read_text())["theta_hat0"]["values"])


def test_rerun_replaces_its_own_folder(panda, tmp_path, capsys):
    t, q, qd, qdd, tau = panda.data(seed=3, dt=0.05)
    data = write_csv(tmp_path / "d.csv", t, q, tau, qd, qdd)
    out = tmp_path / "o"
    for _ in range(2):
        assert main([str(data), "--robot", str(panda.robot.folder), "--out", str(out), "--no-figures"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".rrarm-run", "adaptive.yaml", "identified.urdf", "parameters.json"]
    assert "wrote" in capsys.readouterr().out


def test_planar_yaml_from_an_rrarm_sim_run(tmp_path):
    """A planar robot: a design scenario run by rrarm-sim, its run folder given as DATA (velocities
    differentiated by the filter), identified.yaml derived by rrarm-derive, its parameters the estimate's."""
    import rrarm
    from derive.cli import main as derive
    from rrarm.cli.sim import main as sim
    design = tmp_path / "excite.yaml"
    assert main(["--design", "rr_standard", "--harmonics", "3", "--periods", "1", "--plant-param", "m2=3.0",
                 "--plant-param", "d1=0.3", "--out", str(design)]) == 0
    assert sim([str(design), "--out", str(tmp_path / "run"), "--no-figures", "--no-progress"]) == 0
    out = tmp_path / "id"
    assert main([str(tmp_path / "run"), "--robot", "rr_standard", "--out", str(out)]) == 0
    doc = json.loads((out / "parameters.json").read_text())
    truth = rrarm.Robot.load("rr_standard", m2=3.0, d1=0.3)
    est = np.array([p["consistent"] for p in doc["parameters"]])
    true = np.append(truth.theta_b, [0.3, 0.0])
    assert np.abs(est - true).max() <= 2e-3 * np.abs(true).max()       # differentiated from 10-digit CSV
    assert derive([str(out / "identified.yaml"), "--out", str(tmp_path / "gen")]) == 0
    robot = rrarm.Robot.load(str(tmp_path / "gen"))
    np.testing.assert_allclose(robot.theta_b, est[:4], rtol=1e-9)
    assert robot.parameters["d1"] == pytest.approx(doc["physical_parameters"]["d1"])
    derive([str(out / "identified.yaml")])                          # into the cache, for adaptive.yaml
    result = rrarm.simulate(rrarm.load_scenario(out / "adaptive.yaml").with_horizon(1.0))
    e = np.abs(result.q - result.desired["q_d"])
    assert e.max() < 0.1 and e[-10:].max() < e.max()            # the start-up transient decays
