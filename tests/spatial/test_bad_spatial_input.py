"""Bad spatial descriptions and URDF files: rrarm-derive exits 2 with one line naming the file and
the field, and writes nothing."""
from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from derive.cli import main
from derive.description import RobotDescription, load_description

ROOT = Path(__file__).resolve().parents[2]
GOOD = yaml.safe_load((ROOT / "robots" / "elbow3.yaml").read_text())
URDF = (ROOT / "robots" / "elbow3.urdf").read_text()


def derive(capsys, tmp_path, path, *extra):
    out = tmp_path / "out"
    code = main([str(path), *extra, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    return code, err, out


def edited(change):
    data = copy.deepcopy(GOOD)
    change(data)
    return data


DH_CASES = {
    "not symmetric": (lambda d: d["dh"][1].update(inertia=[[0.004, 0.002, 0], [0.001, 0.065, 0], [0, 0, 0.065]]),
                      "dh.1.inertia: is not symmetric"),
    "not positive semi-definite": (lambda d: d["dh"][0].update(inertia=[[0.06, 0, 0], [0, -0.01, 0], [0, 0, 0.06]]),
                                   "dh.0.inertia: is not positive semi-definite"),
    "triangle inequality": (lambda d: d["dh"][2].update(inertia=[[0.002, 0, 0], [0, 0.002, 0], [0, 0, 0.028]]),
                            "dh.2.inertia: violates the triangle inequality"),
    "no convention": (lambda d: d.pop("convention"), "convention: Field required"),
    "bad convention": (lambda d: d.update(convention="craig"), "convention: Input should be 'standard' or 'modified'"),
    "zero mass": (lambda d: d["dh"][0].update(mass=0.0), "dh.0.mass: Input should be greater than 0"),
    "string mass": (lambda d: d["dh"][0].update(mass="4"), "dh.0.mass: must be a number"),
    "bad alpha": (lambda d: d["dh"][0].update(alpha="half pi"), "dh.0.alpha: must be a number or a multiple of pi"),
    "com of 2": (lambda d: d["dh"][0].update(com=[0, 1]), "dh.0.com: must be a list of 3 numbers"),
    "unknown key": (lambda d: d["dh"][0].update(length=1.0), "dh.0.length: Extra inputs are not permitted"),
    "joint type": (lambda d: d["dh"][0].update(joint="spherical"), "dh.0.joint: Input should be 'revolute' or 'prismatic'"),
    "negative friction": (lambda d: d["dh"][0].update(friction=-1.0), "dh.0.friction: Input should be greater than or equal to 0"),
    "gravity of 2": (lambda d: d.update(gravity=[0, -9.81]), "gravity: must be a list of 3 numbers"),
    "no joints": (lambda d: d.update(dh=[]), "dh: needs at least one joint"),
}


@pytest.mark.parametrize("case", sorted(DH_CASES))
def test_bad_dh_description(case, capsys, tmp_path):
    change, message = DH_CASES[case]
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(edited(change)))
    code, err, out = derive(capsys, tmp_path, path)
    assert code == 2
    assert err == f"error: {path}: {message}" or (err.startswith(f"error: {path}: {message}") and "\n" not in err)
    assert not out.exists()


def urdf_edit(old, new):
    assert old in URDF
    return URDF.replace(old, new, 1)


URDF_CASES = {
    "floating": (urdf_edit('<joint name="shoulder" type="revolute">', '<joint name="shoulder" type="floating">'),
                 "tool0", "joint shoulder.type: 'floating' is not supported"),
    "planar": (urdf_edit('<joint name="elbow" type="continuous">', '<joint name="elbow" type="planar">'),
               "tool0", "joint elbow.type: 'planar' is not supported"),
    "mimic": (urdf_edit('<dynamics damping="0.1"/>', '<dynamics damping="0.1"/>\n    <mimic joint="shoulder"/>'),
              "tool0", "joint elbow: mimic joints are not supported"),
    "missing tip": (URDF, "gripper", "--tip: no link 'gripper'"),
    "not positive semi-definite": (urdf_edit('ixx="0.004" ixy="0.001"', 'ixx="-0.004" ixy="0.001"'),
                                   "tool0", "link link2.inertial.inertia: the moving body (link2) is not positive "
                                            "semi-definite"),
    "triangle": (urdf_edit('ixx="0.002" ixy="0" ixz="0.0003" iyy="0.028"', 'ixx="0.002" ixy="0" ixz="0.0003" iyy="0.002"'),
                 "tool0", "link link3.inertial.inertia: the moving body (link3, tool0) violates the triangle inequality"),
    "massless link": (urdf_edit('<mass value="3.0"/>', '<mass value="0.0"/>'),
                      "tool0", "link link2.inertial.mass: a moving link needs a positive mass"),
    "tip on the base": (URDF, "base_link", "--tip: no revolute, continuous or prismatic joint"),
    "not xml": ("<robot name='x'><link name='a'>", "a", "urdf: not well-formed XML"),
    # the reader's own rules (urdfdom's): no default fills in what a file leaves out of a body
    "no mass": (urdf_edit('<mass value="4.0"/>', ''), "tool0", "link link1.inertial.mass: is missing"),
    "no mass value": (urdf_edit('<mass value="4.0"/>', '<mass/>'), "tool0", "link link1.inertial.mass.value: is missing"),
    "no inertia": (urdf_edit('<inertia ixx="0.06" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.06"/>', ''),
                   "tool0", "link link1.inertial.inertia: is missing"),
    "no ixx": (urdf_edit('<inertia ixx="0.06" ixy="0"', '<inertia ixy="0"'), "tool0",
               "link link1.inertial.inertia.ixx: is missing"),
    "inertia text": (urdf_edit('iyy="0.01"', 'iyy="heavy"'), "tool0",
                     "link link1.inertial.inertia.iyy: must be numbers, got 'heavy'"),
    "two numbers": (urdf_edit('<origin xyz="0 0 0.4" rpy="1.5707963267948966 0 0"/>', '<origin xyz="0 0.4"/>'),
                    "tool0", "joint shoulder.origin.xyz: must have 3 numbers, got '0 0.4'"),
    "rpy text": (urdf_edit('<origin xyz="0 0 0.4" rpy="1.5707963267948966 0 0"/>', '<origin rpy="a b c"/>'),
                 "tool0", "joint shoulder.origin.rpy: must be numbers, got 'a b c'"),
    "axis count": (urdf_edit('<axis xyz="0 0 1"/>', '<axis xyz="0 1"/>'), "tool0",
                   "joint waist.axis.xyz: must have 3 numbers, got '0 1'"),
    "no parent": (urdf_edit('<parent link="link1"/>', ''), "tool0", "joint shoulder.parent: is missing"),
    "no child link": (urdf_edit('<child link="link2"/>', '<child/>'), "tool0", "joint shoulder.child: is missing"),
    "no joint type": (urdf_edit('<joint name="shoulder" type="revolute">', '<joint name="shoulder">'), "tool0",
                      "joint shoulder.type: None is not a URDF joint type"),
    "unnamed link": (urdf_edit('<link name="link1">', '<link>'), "tool0", "link: a <link> without a name"),
    "root": (URDF.replace("<robot", "<robots", 1).replace("</robot>", "</robots>"), "tool0",
             "urdf: the root element is <robots>, not <robot>"),
}

@pytest.mark.parametrize("case", sorted(URDF_CASES))
def test_bad_urdf(case, capsys, tmp_path):
    text, tip, message = URDF_CASES[case]
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    code, err, out = derive(capsys, tmp_path, path, "--tip", tip)
    assert code == 2, err
    assert err.startswith(f"error: {path}: {message}") and "\n" not in err, err
    assert not out.exists()


# urdfdom (Pinocchio's URDF parser) reports each of these bodies as an error; the Pinocchio build here
# then goes on with what it could read (the link without its inertial, or with its mass and no
# inertia): a silently lighter robot, which rrarm refuses instead.
URDFDOM_ERRORS = {"no mass": "Inertial element must have a mass element",
                  "no mass value": "mass element must have value attribute",
                  "no inertia": "Inertial element must have inertia element",
                  "no ixx": "inertia element missing ixx attribute"}


@pytest.mark.parametrize("case", sorted(URDFDOM_ERRORS))
def test_urdfdom_calls_the_same_incomplete_bodies_errors(case, capfd):
    pin = pytest.importorskip("pinocchio")
    pin.buildModelFromXML(URDF)
    assert "Error" not in capfd.readouterr().err          # the file as shipped reads cleanly
    pin.buildModelFromXML(URDF_CASES[case][0])
    err = capfd.readouterr().err
    assert URDFDOM_ERRORS[case] in err and "link1" in err, err


def test_urdf_needs_a_tip_and_yaml_refuses_one(capsys, tmp_path):
    code, err, _ = derive(capsys, tmp_path, ROOT / "robots" / "elbow3.urdf")
    assert code == 2 and "--tip: name the chain's tip link" in err
    code, err, _ = derive(capsys, tmp_path, ROOT / "robots" / "elbow3.yaml", "--tip", "tool0")
    assert code == 2 and "--tip: only for a URDF" in err


def test_planar_descriptions_still_planar():
    assert isinstance(load_description(ROOT / "robots" / "planar3.yaml"), RobotDescription)
    assert type(load_description(ROOT / "robots" / "elbow3.yaml")).__name__ == "SpatialRobot"
