"""Bad input of a MuJoCo plant: rrarm-sim exits 2 with one line on stderr naming the scenario file,
the model file and what is wrong (the joint, the timestep), and writes nothing."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from rrarm.cli.sim import main
from rrarm.sim.mujoco_plant import MODELS

ROOT = Path(__file__).resolve().parents[2]


def scenario(tmp_path, model: str, robot: str = "rr", dt: float = 0.001) -> Path:
    data = yaml.safe_load((ROOT / "scenarios" / "mujoco_limits.yaml").read_text())
    data["plant"]["model"] = model
    data["simulation"].update(dt=dt, t_final=0.2, control={"rate": 100.0})
    if robot != "rr":
        data["robot"] = robot
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def refused(tmp_path, capsys, path) -> str:
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--no-progress", "--no-figures"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err and not out.exists()
    assert err.startswith(f"error: {path}: ")
    return err


def test_missing_model_file(tmp_path, capsys):
    err = refused(tmp_path, capsys, scenario(tmp_path, "nowhere/arm.xml"))
    assert "plant.model" in err and f"{tmp_path / 'nowhere' / 'arm.xml'}: no such model file" in err


@pytest.mark.parametrize("text", ["<mujoco><worldbody><body></mujoco>", "not xml at all",
                                  '<mujoco><worldbody><body><joint type="sphere"/></worldbody></mujoco>'])
def test_invalid_mjcf(tmp_path, capsys, text):
    bad = tmp_path / "bad.xml"
    bad.write_text(text)
    err = refused(tmp_path, capsys, scenario(tmp_path, "bad.xml"))
    assert f"{bad}: not a MuJoCo model (MJCF or URDF)" in err or f"{bad}: " in err


def test_unreadable_model(tmp_path, capsys):
    folder = tmp_path / "a_folder.xml"
    folder.mkdir()
    err = refused(tmp_path, capsys, scenario(tmp_path, "a_folder.xml"))
    assert f"{folder}: no such model file" in err


def test_joint_count_mismatch(tmp_path, capsys):
    err = refused(tmp_path, capsys, scenario(tmp_path, str(MODELS / "planar3.xml")))
    assert "planar3.xml: 3 joints (joint1, joint2, joint3" in err and "robot rr has 2" in err


def test_joint_type_mismatch(tmp_path, capsys):
    text = (MODELS / "rr.xml").read_text().replace('name="joint2" type="hinge"', 'name="joint2" type="slide"')
    (tmp_path / "slide.xml").write_text(text)
    err = refused(tmp_path, capsys, scenario(tmp_path, "slide.xml"))
    assert "slide.xml: joint joint2: must be a hinge joint" in err


def test_joints_not_a_chain(tmp_path, capsys):
    """Two joints on sibling bodies (the second not carried by the first)."""
    text = """<mujoco><worldbody>
      <body name="a"><joint name="ja" axis="0 0 1"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>
      <body name="b"><joint name="jb" axis="0 0 1"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>
    </worldbody><option timestep="0.001"/></mujoco>"""
    (tmp_path / "tree.xml").write_text(text)
    err = refused(tmp_path, capsys, scenario(tmp_path, "tree.xml"))
    assert "tree.xml: joint jb: its body is not carried by joint ja's" in err


def test_dt_not_the_timestep(tmp_path, capsys):
    err = refused(tmp_path, capsys, scenario(tmp_path, str(MODELS / "rr_limits.xml"), dt=0.002))
    assert "plant.model" in err and "option timestep = 0.001 s, but simulation.dt = 0.002 s" in err


def test_a_good_model_runs(tmp_path, capsys):
    """The same helpers accept the shipped file (the refusals above are the model's)."""
    out = tmp_path / "out"
    assert main([str(scenario(tmp_path, str(MODELS / "rr_limits.xml"))), "--out", str(out), "--no-progress",
                 "--no-figures"]) == 0
    assert (out / "metrics.json").is_file()
