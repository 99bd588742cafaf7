"""Hostile inputs to rrarm-derive: each one exits 2 with one line naming the file and the field (or
derives what it should), and never deletes, half-writes or leaves behind a file.

- --out: the user's files are never deleted (a marker lists what rrarm-derive wrote; rrfiles.outdir,
  shared with rrarm-sim), a shipped robot folder or a folder inside the installed packages is refused;
- robot names that are no C identifier: refused in a YAML `name:`, made one from a URDF's <robot name>;
- numbers: DH angles pi/0 or a 400-digit multiple of pi; NaN and infinities in a URDF's axis, origin,
  mass, inertia or damping; YAML 1.2 numbers (1e-3) in every description;
- files: /dev/zero, a FIFO, a file over the size limit, an XML entity bomb;
- URDF trees: a closed loop, bad --lock values;
- concurrency and signals: three rrarm-derive into one cache folder; SIGTERM and SIGHUP during a
  derivation (exit 143 / 129, one line, nothing left).
"""
from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from derive.cli import main
from tests.test_derive_cli import cache  # noqa: F401 -- the fixture: XDG_CACHE_HOME in tmp_path

ROOT = Path(__file__).resolve().parent.parent
GOOD = {"name": "myarm", "links": [{"length": 1.0, "mass": 10.0}, {"length": 0.5, "mass": 2.5}]}

ARM = """<?xml version="1.0"?>
<robot name="{name}">
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="{mass}"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.004"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="{origin}" rpy="0 0 0"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
    <dynamics damping="{damping}"/></joint>
  <link name="fore"><inertial><origin xyz="0 0 0.15" rpy="0 0 0"/><mass value="1"/>
    <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/></inertial></link>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  {extra}
</robot>
"""
ARM_VALUES = {"name": "arm", "mass": "2", "origin": "0 0 0.1", "axis": "0 1 0", "damping": "0.1", "ixx": "0.01",
              "extra": ""}


def arm(**changes) -> str:
    return ARM.format(**{**ARM_VALUES, **changes})


def write(folder: Path, name: str, content) -> Path:
    path = folder / name
    path.write_text(content if isinstance(content, str) else yaml.safe_dump(content, sort_keys=False))
    return path


def derive(capsys, *argv):
    code = main([*map(str, argv)])
    io = capsys.readouterr()
    return code, io.err


def one_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def hidden(folder: Path) -> list:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


# -- --out ----------------------------------------------------------------------------------------
def test_the_users_files_in_out_are_never_deleted(tmp_path, capsys):
    out = tmp_path / "robot"
    (out / "data").mkdir(parents=True)
    (out / "notes.txt").write_text("mine")
    (out / "data" / "run1.csv").write_text("t,q\n")
    before = snapshot(out)
    code, err = derive(capsys, write(tmp_path, "robot.yaml", GOOD), "--out", out)
    assert code == 2 and "holds files rrarm did not write (data, notes.txt)" in one_error(err)
    assert snapshot(out) == before and hidden(tmp_path) == []


def test_a_robot_folder_it_wrote_is_replaced_and_lists_its_files(tmp_path, capsys):
    out = tmp_path / "robot"
    assert derive(capsys, write(tmp_path, "robot.yaml", GOOD), "--out", out)[0] == 0
    import json
    marker = json.loads((out / ".rrarm-run").read_text())
    assert marker["tool"] == "rrarm-derive" and marker["robot"] == "myarm"
    assert sorted(marker["files"]) == sorted(p for p in snapshot(out) if p != ".rrarm-run")
    (out / "notes.txt").write_text("added later")          # now it holds a file of the user's
    code, err = derive(capsys, write(tmp_path, "robot.yaml", GOOD), "--out", out)
    assert code == 2 and "(notes.txt)" in one_error(err)
    (out / "notes.txt").unlink()
    assert derive(capsys, write(tmp_path, "robot.yaml", GOOD), "--out", out)[0] == 0
    assert hidden(tmp_path) == []


def test_a_run_folder_of_rrarm_sim_is_not_replaced_by_a_robot(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "metrics.json").write_text("{}")
    (out / ".rrarm-run").write_text('{"tool": "rrarm-sim", "files": ["metrics.json"]}')
    code, err = derive(capsys, write(tmp_path, "robot.yaml", GOOD), "--out", out)
    assert code == 2 and "is a folder of rrarm-sim" in one_error(err)
    assert (out / "metrics.json").read_text() == "{}"


@pytest.mark.parametrize("where", ["shipped", "inside derive"])
def test_shipped_robot_folders_and_package_folders_are_refused(tmp_path, capsys, where):
    out = ROOT / "generated" / "planar3" if where == "shipped" else ROOT / "derive" / "templates" / "x"
    parent = out if out.exists() else out.parent
    before = snapshot(parent)
    code, err = derive(capsys, write(tmp_path, "robot.yaml", GOOD), "--out", out)
    assert code == 2 and "which rrarm-derive does not write into" in one_error(err), err
    assert snapshot(parent) == before and not [p for p in parent.parent.iterdir() if p.name.startswith(".")
                                               and p.name.endswith("rrarm-lock")]
    from rrarm.model.robot import Robot
    assert Robot.load("planar3").name == "planar3"


@pytest.mark.parametrize("bad", ["", "."])
def test_out_of_no_folder_of_its_own(tmp_path, capsys, bad):
    code, err = derive(capsys, write(tmp_path, "robot.yaml", GOOD), "--out", bad)
    assert code == 2 and "--out" in one_error(err)


# -- names ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["arm_", "a__b", "../../x", "bräu", "Arm (v2)", "_arm", "2arm", "a" * 33])
def test_a_yaml_name_that_is_no_c_identifier_is_one_line(tmp_path, capsys, cache, name):
    code, err = derive(capsys, write(tmp_path, "robot.yaml", {**GOOD, "name": name}))
    assert code == 2 and ": name: must be lower-case letters and digits" in one_error(err)
    assert not cache.exists()


@pytest.mark.parametrize("urdf_name, expected", [("Arm (v2)", "arm_v2"), ("../../x", "x"), ("a__b_", "a_b"),
                                                 ("Bräu-Arm", "brau_arm"), ("2dof", "r_2dof"), ("", "robot")])
def test_a_urdf_robot_name_is_made_a_c_identifier(tmp_path, capsys, urdf_name, expected):
    import rrarm
    path = write(tmp_path, "robot.urdf", arm(name=urdf_name))
    code, err = derive(capsys, path, "--tip", "fore", "--out", tmp_path / "out")
    assert code == 0, err
    robot = rrarm.Robot.load(tmp_path / "out")
    assert robot.name == expected and robot.manifest["prefix"] == f"rrarm_{expected}_"


# -- numbers --------------------------------------------------------------------------------------
DH = yaml.safe_load((ROOT / "robots" / "elbow3.yaml").read_text())


@pytest.mark.parametrize("alpha, reason", [("pi/0", "divides by zero"), ("1" * 400 + "*pi", "multiple of pi"),
                                           (1e300, "at most"), ("-pi/00", "divides by zero")])
def test_dh_angles_that_are_no_angle(tmp_path, capsys, alpha, reason):
    data = {**DH, "dh": [{**DH["dh"][0], "alpha": alpha}, *DH["dh"][1:]]}
    path = write(tmp_path, "robot.yaml", data)
    code, err = derive(capsys, path, "--out", tmp_path / "out")
    line = one_error(err)
    assert code == 2 and line.startswith(f"error: {path}: dh.0.alpha: ") and reason in line and len(line) < 300
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("field, change", [
    ("joint shoulder.axis", {"axis": "nan 1 0"}),
    ("joint shoulder.axis", {"axis": "0 inf 0"}),
    ("joint shoulder.origin", {"origin": "0 nan 0.1"}),
    ("link upper.inertial.mass", {"mass": "nan"}),
    ("link upper.inertial.mass", {"mass": "inf"}),
    ("link fore.inertial.inertia", {"ixx": "nan"}),
    ("joint shoulder.dynamics.damping", {"damping": "inf"}),
    ("joint shoulder.dynamics.damping", {"damping": "nan"}),
    ("joint shoulder.dynamics.damping", {"damping": "-1"}),
    ("link upper.inertial.mass", {"mass": "-2"}),
])
def test_nan_and_infinities_in_a_urdf_are_refused_at_derive(tmp_path, capsys, field, change):
    path = write(tmp_path, "robot.urdf", arm(**change))
    code, err = derive(capsys, path, "--tip", "fore", "--out", tmp_path / "out")
    assert code == 2 and one_error(err).startswith(f"error: {path}: {field}: "), err
    assert not (tmp_path / "out").exists() and hidden(tmp_path) == []


def test_descriptions_read_numbers_as_yaml_1_2(tmp_path):
    """`1e-3` and `4e0` are numbers (YAML 1.1 made them strings), `017` is seventeen (not octal 15),
    in planar, DH and URDF-options files alike -- as rrfiles.yaml12 reads scenario files."""
    from derive.description import load_description
    planar = tmp_path / "planar.yaml"
    planar.write_text("name: tiny\nlinks:\n  - {length: 4e0, mass: 1e-3, friction: 017}\n")
    robot = load_description(planar)
    assert robot.links[0].length == 4.0 and robot.links[0].mass == 0.001 and robot.links[0].friction == 17.0
    dh = tmp_path / "dh.yaml"
    dh.write_text(yaml.safe_dump(DH).replace("mass: 4.0", "mass: 4e0", 1))
    assert "mass: 4e0" in dh.read_text() and load_description(dh).bodies[0].mass == 4.0
    urdf = write(tmp_path, "arm.urdf", arm())
    options = tmp_path / "arm.yaml"
    options.write_text("urdf: arm.urdf\ntip: upper\nlock: {elbow: 5e-1}\n")
    robot = load_description(options)
    assert robot.urdf["locked"] == {"elbow": 0.5} and urdf.is_file()


# -- files ----------------------------------------------------------------------------------------
def run_cli(args, cwd, timeout=120, env=None):
    return subprocess.run([sys.executable, "-m", "derive.cli", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, env=env, stdin=subprocess.DEVNULL)


@pytest.mark.parametrize("kind", ["dev_zero", "fifo_yaml", "fifo_urdf"])
def test_devices_and_fifos_are_refused_without_reading(tmp_path, kind):
    if kind == "dev_zero":
        path = Path("/dev/zero")
    else:
        path = tmp_path / ("robot.yaml" if kind == "fifo_yaml" else "robot.urdf")
        os.mkfifo(path)
    extra = ["--tip", "x"] if path.suffix == ".urdf" else []
    proc = run_cli([path, *extra, "--out", tmp_path / "out"], tmp_path, timeout=60)
    assert proc.returncode == 2 and one_error(proc.stderr) == f"error: {path}: not a regular file", proc.stderr


def test_a_file_over_the_size_limit_is_refused(tmp_path, capsys):
    from rrfiles.yaml12 import MAX_FILE_BYTES
    path = write(tmp_path, "robot.urdf", arm(extra="<!--" + "x" * MAX_FILE_BYTES + "-->"))
    code, err = derive(capsys, path, "--tip", "fore", "--out", tmp_path / "out")
    assert code == 2 and f"larger than {MAX_FILE_BYTES} bytes" in one_error(err)


def test_an_xml_entity_bomb_is_refused_before_it_expands(tmp_path, capsys):
    bomb = ('<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa">'
            + "".join(f'<!ENTITY {c} "{("&" + p + ";") * 10}">' for p, c in zip("abcdefgh", "bcdefghi"))
            + ']>\n' + arm(name="&i;").split("\n", 1)[1])
    path = write(tmp_path, "robot.urdf", bomb)
    code, err = derive(capsys, path, "--tip", "fore", "--out", tmp_path / "out")
    assert code == 2 and "document type declaration" in one_error(err)


# -- URDF trees and locks -------------------------------------------------------------------------
def test_a_closed_loop_is_refused_naming_the_link_and_both_joints(tmp_path, capsys):
    loop = ('<joint name="strut" type="revolute"><parent link="base"/><child link="fore"/>'
            '<axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>')
    path = write(tmp_path, "robot.urdf", arm(extra=loop))
    code, err = derive(capsys, path, "--tip", "fore", "--out", tmp_path / "out")
    line = one_error(err)
    assert code == 2 and line.startswith(f"error: {path}: link fore: is the child of two joints, elbow and strut")


@pytest.mark.parametrize("lock, message", [
    ("elbow", "--lock: expected JOINT=VALUE"),
    ("elbow=straight", "--lock elbow: must be a number"),
    ("elbow=nan", "--lock elbow: must be finite"),
    ("knee=0", "--lock knee: no joint 'knee'"),
    ("weld=0", "--lock weld: is a fixed joint"),
])
def test_bad_locks_are_one_line(tmp_path, capsys, lock, message):
    weld = '<link name="tool"/><joint name="weld" type="fixed"><parent link="fore"/><child link="tool"/></joint>'
    path = write(tmp_path, "robot.urdf", arm(extra=weld))
    code, err = derive(capsys, path, "--tip", "tool", "--lock", lock, "--out", tmp_path / "out")
    assert code == 2 and f": {message}" in one_error(err), err


def test_a_lock_given_twice_and_locks_on_a_yaml_description(tmp_path, capsys, cache):
    path = write(tmp_path, "robot.urdf", arm())
    code, err = derive(capsys, path, "--tip", "fore", "--lock", "elbow=0", "--lock", "elbow=1")
    assert code == 2 and "--lock elbow: is given twice" in one_error(err)
    code, err = derive(capsys, write(tmp_path, "robot.yaml", GOOD), "--lock", "elbow=1")
    assert code == 2 and "--lock: only for a URDF" in one_error(err)
    assert not cache.exists()


# -- concurrency and signals ----------------------------------------------------------------------
def test_three_concurrent_derivations_into_the_default_cache(tmp_path, monkeypatch):
    desc = write(tmp_path, "robot.yaml", GOOD)
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))
    procs = [subprocess.Popen([sys.executable, "-m", "derive.cli", str(desc)], cwd=ROOT, env=env, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(3)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    for p in procs:
        p.stdout.close()
        p.stderr.close()
    assert [code for code, _ in results] == [0, 0, 0], results
    robots = tmp_path / "cache" / "rrarm" / "robots"
    [folder] = list(robots.iterdir())
    assert (folder / "manifest.json").is_file() and hidden(robots) == []
    import rrarm
    monkeypatch.setenv("RRARM_NO_COMPILE", "1")          # the serialized functions: nothing to compile
    assert rrarm.Robot.load(folder).H([0.1, 0.2]).shape == (2, 2)


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)])
def test_a_signal_during_derivation_leaves_nothing(tmp_path, sig, code):
    desc = write(tmp_path, "robot.yaml", {"name": "slow", "links": [{"length": 0.5, "mass": 1.0}] * 4})
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "derive.cli", str(desc), "--out", str(out)], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not [p for p in tmp_path.iterdir() if p.name.startswith(".out.")]:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no stage folder appeared"
            time.sleep(0.002)
        # Frozen as soon as the stage folder is seen, the signal queued and delivered on SIGCONT:
        # it lands while the stage exists, however loaded the machine is.
        proc.send_signal(signal.SIGSTOP)
        proc.send_signal(sig)
        proc.send_signal(signal.SIGCONT)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == code, err
    assert err.strip().splitlines()[-1] == f"rrarm-derive: interrupted ({signal.Signals(sig).name})", err
    assert "Traceback" not in err
    assert not out.exists() and hidden(tmp_path) == []


# -- merged bodies ---------------------------------------------------------------------------------
SENSOR = ('<link name="imu"><inertial><mass value="0.1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
          '</inertial></link><joint name="imu_mount" type="fixed"><parent link="upper"/><child link="imu"/>'
          '<origin xyz="0 0.05 0.1"/></joint>')
ROD = ('<link name="rod"><inertial><mass value="0.3"/><inertia ixx="1.2e-4" ixy="0" ixz="0" iyy="1.2e-4" iyz="0" '
       'izz="0"/></inertial></link><joint name="rod_mount" type="fixed"><parent link="fore"/><child link="rod"/>'
       '<origin xyz="0 0 0.3" rpy="0.3 0.2 0.1"/></joint>')
ANTENNA = ('<link name="antenna"><inertial><mass value="0.01"/><inertia ixx="-1" ixy="0" ixz="0" iyy="0" iyz="0" '
           'izz="5"/></inertial></link><joint name="antenna_mount" type="fixed"><parent link="base"/>'
           '<child link="antenna"/></joint>')


def test_sensor_frames_rods_and_a_broken_antenna_on_the_base_derive(tmp_path, capsys, monkeypatch):
    """What the dynamics use is checked after merging: a point-mass sensor (zero inertia), a rod with
    a zero principal moment and a non-physical antenna fixed to the base (which never moves)."""
    import pinocchio as pin
    import rrarm
    monkeypatch.setenv("RRARM_NO_COMPILE", "1")
    path = write(tmp_path, "robot.urdf", arm(extra=SENSOR + ROD + ANTENNA))
    code, err = derive(capsys, path, "--tip", "fore", "--out", tmp_path / "out")
    assert code == 0, err
    robot = rrarm.Robot.load(tmp_path / "out")
    model = pin.buildModelFromUrdf(str(path))
    assert robot.parameters["m1"] == pytest.approx(2.1) and robot.parameters["m2"] == pytest.approx(1.3)
    q = np.array([0.3, -0.8])
    M = pin.crba(model, model.createData(), q)
    np.testing.assert_allclose(robot.H(q), np.triu(M) + np.triu(M, 1).T, rtol=1e-12)


def test_a_merged_body_that_is_not_physical_is_refused_naming_its_links(tmp_path, capsys):
    """Broken variant: the same rod with a moment that breaks the triangle inequality by far more
    than the forearm it is welded to can make up for: refused, naming the body's links and the one
    that is not physical.  (A smaller violation that the merged body absorbs is accepted: the
    dynamics use the merged body.)"""
    path = write(tmp_path, "robot.urdf", arm(extra=ROD.replace('izz="0"', 'izz="0.5"')))
    code, err = derive(capsys, path, "--tip", "fore", "--out", tmp_path / "out")
    line = one_error(err)
    assert code == 2 and line.startswith(f"error: {path}: link fore.inertial.inertia: the moving body (fore, rod) ")
    assert "not physical on their own: rod (violates the triangle inequality" in line


def test_the_lock_line_names_the_joints_and_the_mass_merged(tmp_path, capsys):
    """A branch off the chain (a 0.7 kg gripper finger behind a prismatic joint on the forearm) is
    locked at 0 or --lock's value, and its mass is merged: the line says so."""
    finger = ('<link name="finger"><inertial><mass value="0.7"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" '
              'iyz="0" izz="1e-4"/></inertial></link><joint name="slide" type="prismatic"><parent link="fore"/>'
              '<child link="finger"/><axis xyz="1 0 0"/><limit lower="0" upper="0.05" effort="1" velocity="1"/></joint>')
    path = write(tmp_path, "robot.urdf", arm(extra=finger))
    code, err = derive(capsys, path, "--tip", "fore", "--lock", "slide=0.03", "--out", tmp_path / "out")
    assert code == 0, err
    assert "locked 1 joint (slide=0.03): 0.7 kg behind it merged into the moving links, 0 kg on the fixed base" in err
    import rrarm
    robot = rrarm.Robot.load(tmp_path / "out")
    assert robot.parameters["m2"] == pytest.approx(1.7)
    assert robot.parameters["cx2"] == pytest.approx(0.7 * 0.03 / 1.7)     # the finger slid 3 cm along x
