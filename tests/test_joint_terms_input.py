"""Bad joint terms (docs/robots.md, "Joint terms"): in a planar description, a DH table, the YAML
beside a URDF and the URDF's <dynamics friction>, rrarm-derive exits 2 with one line naming the
file and the field, and writes nothing; at run time (Robot.load, a scenario's plant.params and a
controller's model:) a negative armature or Coulomb friction, a zero gear ratio or eps is refused
naming the parameter."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

import rrarm
from derive.cli import main
from rrarm.cli.sim import main as sim

ROOT = Path(__file__).resolve().parents[1]
PLANAR = {"name": "geared", "theta": "standard",
          "links": [{"length": 1.0, "mass": 2.0}, {"length": 0.5, "mass": 1.0}],
          "joints": [{"armature": 1e-4, "gear_ratio": 50, "coulomb": 0.5}, {"offset": 0.1}]}
DH = yaml.safe_load((ROOT / "robots" / "elbow3.yaml").read_text())
DH["joints"] = [{"armature": 1e-4, "gear_ratio": 50}, {}, {"coulomb": 0.3}]


def edited(base, change):
    data = copy.deepcopy(base)
    change(data)
    return data


def derive(capsys, tmp_path, path):
    out = tmp_path / "out"
    code = main([str(path), "--out", str(out)])
    return code, capsys.readouterr().err.strip(), out


def assert_refused(code, err, out, path, field):
    lines = err.splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert str(path) in lines[0] and f": {field}" in lines[0], lines[0]
    assert not out.exists()


def set_joint(i, **kw):
    return lambda d: d["joints"][i].update(kw)


BAD = {
    "negative armature": (PLANAR, set_joint(0, armature=-1e-4), "joints.0.armature"),
    "zero gear ratio": (PLANAR, set_joint(0, gear_ratio=0), "joints.0.gear_ratio"),
    "negative gear ratio": (PLANAR, set_joint(1, gear_ratio=-3), "joints.1.gear_ratio"),
    "negative coulomb": (PLANAR, set_joint(1, coulomb=-0.2), "joints.1.coulomb"),
    "string offset": (PLANAR, set_joint(1, offset="0.1"), "joints.1.offset"),
    "boolean armature": (PLANAR, set_joint(0, armature=True), "joints.0.armature"),
    "unknown joint key": (PLANAR, set_joint(0, stiction=0.1), "joints.0.stiction"),
    "joints not a list": (PLANAR, lambda d: d.update(joints={"armature": 1.0}), "joints"),
    "too few joints": (PLANAR, lambda d: d["joints"].pop(), "joints"),
    "zero eps": (PLANAR, lambda d: d.update(coulomb_eps=0.0), "coulomb_eps"),
    "negative eps": (PLANAR, lambda d: d.update(coulomb_eps=-0.01), "coulomb_eps"),
    "string eps": (PLANAR, lambda d: d.update(coulomb_eps="small"), "coulomb_eps"),
    "eps without coulomb": (PLANAR, lambda d: (d["joints"][0].pop("coulomb"), d.update(coulomb_eps=0.1)),
                            "coulomb_eps"),
    "paper theta": (PLANAR, lambda d: d.update(theta="paper"), "joints"),
    "dh negative armature": (DH, set_joint(0, armature=-1.0), "joints.0.armature"),
    "dh zero gear ratio": (DH, set_joint(0, gear_ratio=0.0), "joints.0.gear_ratio"),
    "dh unknown joint key": (DH, set_joint(2, inertia=1.0), "joints.2.inertia"),
    "dh joint count": (DH, lambda d: d["joints"].append({}), "joints"),
    "dh zero eps": (DH, lambda d: d.update(coulomb_eps=0), "coulomb_eps"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_joint_terms_in_a_description(tmp_path, capsys, case):
    base, change, field = BAD[case]
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(edited(base, change), sort_keys=False))
    assert_refused(*derive(capsys, tmp_path, path), path, field)


def urdf_options(tmp_path, options: dict, urdf_text: str | None = None) -> Path:
    urdf = tmp_path / "elbow3.urdf"
    urdf.write_text(urdf_text or (ROOT / "robots" / "elbow3.urdf").read_text())
    path = tmp_path / "elbow3_geared.yaml"
    path.write_text(yaml.safe_dump({"urdf": "elbow3.urdf", "tip": "tool0", **options}, sort_keys=False))
    return path


URDF_BAD = {
    "joint not in the chain": ({"joints": {"wrist": {"armature": 1e-4}}}, "joints.wrist"),
    "unknown key": ({"joints": {"waist": {"armature": 1e-4, "backlash": 0.1}}}, "joints.waist.backlash"),
    "negative armature": ({"joints": {"waist": {"armature": -1e-4}}}, "joints.waist.armature"),
    "zero gear": ({"joints": {"elbow": {"gear_ratio": 0}}}, "joints.elbow.gear_ratio"),
    "zero eps": ({"joints": {"elbow": {"coulomb": 0.2}}, "coulomb_eps": 0}, "coulomb_eps"),
    "eps without coulomb": ({"coulomb_eps": 0.1}, "coulomb_eps"),
}


@pytest.mark.parametrize("case", sorted(URDF_BAD))
def test_bad_joints_beside_a_urdf(tmp_path, capsys, case):
    options, field = URDF_BAD[case]
    path = urdf_options(tmp_path, options)
    assert_refused(*derive(capsys, tmp_path, path), path, field)


@pytest.mark.parametrize("value, reason", [("-0.5", "non-negative"), ("lots", "must be a number")])
def test_bad_urdf_friction_attribute(tmp_path, capsys, value, reason):
    text = (ROOT / "robots" / "elbow3.urdf").read_text().replace('<dynamics damping="0.15"/>',
                                                                  f'<dynamics damping="0.15" friction="{value}"/>')
    urdf = tmp_path / "elbow3.urdf"
    urdf.write_text(text)
    code = main([str(urdf), "--tip", "tool0", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert_refused(code, err, tmp_path / "out", urdf, "joint shoulder.dynamics.friction")
    assert reason in err


def test_urdf_friction_and_the_options_joints_are_read(tmp_path, capsys):
    """<dynamics friction> is the Coulomb friction (declared for every joint of the chain), and the
    YAML's joints: add the armature and replace a joint's friction."""
    text = (ROOT / "robots" / "elbow3.urdf").read_text().replace('<dynamics damping="0.15"/>',
                                                                  '<dynamics damping="0.15" friction="0.7"/>')
    path = urdf_options(tmp_path, {"joints": {"waist": {"armature": 2e-4, "gear_ratio": 30},
                                              "elbow": {"coulomb": 0.25}}, "coulomb_eps": 0.02}, text)
    code, err, out = derive(capsys, tmp_path, path)
    assert code == 0, err
    p = rrarm.Robot.load(out).parameters
    assert (p["Fc1"], p["Fc2"], p["Fc3"], p["eps"]) == (0.0, 0.7, 0.25, 0.02)
    assert (p["Im1"], p["gear1"], p["Im2"], p["gear2"]) == (2e-4, 30.0, 0.0, 1.0)
    assert "offset1" not in p


@pytest.mark.parametrize("name, value, says", [("Im1", -1e-4, "Im1 must be non-negative"),
                                               ("Fc2", -0.1, "Fc2 must be non-negative"),
                                               ("gear3", 0.0, "gear3 must be positive"),
                                               ("eps", 0.0, "eps must be positive"),
                                               ("eps", "small", "eps must be a number")])
def test_bad_joint_parameters_at_run_time(name, value, says):
    with pytest.raises(ValueError, match=says):
        rrarm.Robot.load("planar3_geared", **{name: value})
    rrarm.Robot.load("planar3_geared", offset1=-2.0)          # an offset may have either sign


SCENARIO = {"name": "bad_joint_terms", "robot": "planar3_geared", "plant": {"type": "arm"},
            "reference": {"type": "sinusoid", "amplitude": [0.1, 0.1, 0.1], "omega": [1.0, 1.0, 1.0]},
            "controller": {"type": "adaptive", "friction": True},
            "simulation": {"t_final": 0.1, "dt": 0.001}}


@pytest.mark.parametrize("where, field", [("plant", "eps"), ("plant", "gear2"), ("controller", "eps"),
                                          ("controller", "Fc1")])
def test_bad_joint_parameters_in_a_scenario(tmp_path, capsys, where, field):
    data = copy.deepcopy(SCENARIO)
    key = "params" if where == "plant" else "model"
    data[where][key] = {field: 0.0 if field in ("eps", "gear2") else -1.0}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    code = sim([str(path), "--out", str(tmp_path / "run"), "--no-figures"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert str(path) in err[0] and f"{where}.{key}" in err[0] and field in err[0], err[0]
    assert not (tmp_path / "run").exists()


def test_good_scenario_with_the_same_fields_runs(tmp_path, capsys):
    """The same scenario with good values: the refusals above are about the values."""
    data = copy.deepcopy(SCENARIO)
    data["plant"]["params"] = {"eps": 0.02, "gear2": 45.0}
    data["controller"]["model"] = {"eps": 0.02, "Fc1": 1.0}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    assert sim([str(path), "--out", str(tmp_path / "run"), "--no-figures"]) == 0, capsys.readouterr().err
    assert np.isfinite(np.loadtxt(tmp_path / "run" / "timeseries.csv", delimiter=",", skiprows=1)).all()
