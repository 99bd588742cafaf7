"""rrarm-derive ROBOT.yaml [--out DIR]: a user's robot, from description to a loaded Robot.

- a good description is derived into --out (or the cache, where Robot.load(FILE) finds it) and
  agrees with a shipped robot of the same numbers;
- every kind of bad description exits 2 with one line naming the file and the field, and writes
  nothing;
- it works from an installed wheel, not only from the source checkout.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from derive.cli import main

ROOT = Path(__file__).resolve().parent.parent
GOOD = {"name": "myarm", "links": [{"joint": "revolute", "length": 1.0, "mass": 10.0},
                                   {"joint": "revolute", "length": 0.5, "mass": 2.5}]}


def write(tmp_path, data, name="robot.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def run(capsys, *argv):
    code = main([*map(str, argv)])
    return code, capsys.readouterr()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_derived_robot_loads_and_equals_the_shipped_arm_with_the_same_numbers(tmp_path, capsys):
    """myarm has rr_standard's links and theta: the same dynamics at random states."""
    from rrarm.model.robot import Robot
    out = tmp_path / "myarm"
    code, io = run(capsys, write(tmp_path, GOOD), "--out", out)
    assert code == 0, io.err
    mine, ref = Robot.load(out), Robot.load("rr_standard")
    assert mine.name == "myarm" and mine.n == 2 and mine.theta_names == ref.theta_names
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-2, 2, (3, 2))
        np.testing.assert_allclose(mine.inverse_dynamics(q, qd, qdd), ref.inverse_dynamics(q, qd, qdd), rtol=1e-13)
        np.testing.assert_allclose(mine.Y(q, qd, qd, qdd), ref.Y(q, qd, qd, qdd), rtol=1e-13, atol=1e-13)
    assert mine.H([0.3, 0.4]).shape == (2, 2) and ref.H([0.3, 0.4]).shape == (2, 2)   # both loaded at once


def test_without_out_the_cache_entry_is_what_robot_load_finds(tmp_path, capsys, cache):
    from rrarm.model.generated import GeneratedCodeError
    from rrarm.model.robot import Robot
    desc = write(tmp_path, {**GOOD, "name": "cached_arm"})
    with pytest.raises(GeneratedCodeError, match="rrarm-derive"):
        Robot.load(desc)                                   # not derived yet: says what to run
    code, io = run(capsys, desc)
    assert code == 0, io.err
    robot = Robot.load(desc)
    assert robot.name == "cached_arm" and str(robot.folder).startswith(str(cache))
    assert robot.with_parameters(m2=5.0).parameters["m2"] == 5.0


def test_a_cache_entry_of_an_earlier_version_is_replaced_and_a_foreign_one_kept(tmp_path, capsys, cache):
    """An entry without a marker but with a manifest (written before robot folders had markers) is
    derived again; an entry holding no manifest is not rrarm's: refused, its file kept."""
    from rrfiles.outdir import MARKER
    desc = write(tmp_path, {**GOOD, "name": "old_entry"})
    code, io = run(capsys, desc)
    assert code == 0, io.err
    (entry,) = (cache / "rrarm" / "robots").iterdir()
    (entry / MARKER).unlink()                              # as an earlier version left it
    code, io = run(capsys, desc)
    assert code == 0, io.err
    assert json.loads((entry / MARKER).read_text())["tool"] == "rrarm-derive"
    for name in list(p.name for p in entry.iterdir()):
        shutil.rmtree(entry / name) if (entry / name).is_dir() else (entry / name).unlink()
    (entry / "notes.txt").write_text("mine")
    code, io = run(capsys, desc)
    assert code == 2 and "notes.txt" in io.err and (entry / "notes.txt").read_text() == "mine"


def test_a_prismatic_robot_with_fixed_angles_derives(tmp_path, capsys):
    from rrarm.model.robot import Robot
    data = {"name": "cartesian", "links": [
        {"joint": "prismatic", "length": 0.2, "mass": 5.0},
        {"joint": "prismatic", "length": 0.2, "mass": 2.0, "angle": 1.5707963267948966}]}
    out = tmp_path / "cartesian"
    code, io = run(capsys, write(tmp_path, data), "--out", out)
    assert code == 0, io.err
    robot = Robot.load(out)
    # A Cartesian (PP) robot: constant, diagonal-free H = diag(m1 + m2, m2); gravity on joint 2 only.
    np.testing.assert_allclose(robot.H([0.1, -0.3]), [[7.0, 0.0], [0.0, 2.0]], atol=1e-14)
    np.testing.assert_allclose(robot.G([0.1, -0.3]), [0.0, 2.0 * 9.81], atol=1e-12)


BAD = {
    "unknown key": ({**GOOD, "colour": "red"}, "colour"),
    "unknown link key": ({**GOOD, "links": [{**GOOD["links"][0], "lenght": 1.0}, GOOD["links"][1]]}, "links.0.lenght"),
    "zero links": ({**GOOD, "links": []}, "links"),
    "links not a list": ({**GOOD, "links": {"a": 1}}, "links"),
    "non-positive mass": ({**GOOD, "links": [{**GOOD["links"][0], "mass": 0.0}, GOOD["links"][1]]}, "links.0.mass"),
    "negative mass": ({**GOOD, "links": [GOOD["links"][0], {**GOOD["links"][1], "mass": -2.5}]}, "links.1.mass"),
    "zero length": ({**GOOD, "links": [{**GOOD["links"][0], "length": 0}, GOOD["links"][1]]}, "links.0.length"),
    "negative inertia": ({**GOOD, "links": [{**GOOD["links"][0], "inertia": -1.0}, GOOD["links"][1]]}, "links.0.inertia"),
    "negative friction": ({**GOOD, "links": [{**GOOD["links"][0], "friction": -0.1}, GOOD["links"][1]]}, "links.0.friction"),
    "string mass": ({**GOOD, "links": [{**GOOD["links"][0], "mass": "10"}, GOOD["links"][1]]}, "links.0.mass"),
    "boolean length": ({**GOOD, "links": [{**GOOD["links"][0], "length": True}, GOOD["links"][1]]}, "links.0.length"),
    "nan com": ({**GOOD, "links": [{**GOOD["links"][0], "com": float("nan")}, GOOD["links"][1]]}, "links.0.com"),
    "unknown joint": ({**GOOD, "links": [{**GOOD["links"][0], "joint": "spherical"}, GOOD["links"][1]]}, "links.0.joint"),
    "bad name": ({**GOOD, "name": "My Arm!"}, "name"),
    "missing name": ({"links": GOOD["links"]}, "name"),
    "paper theta on a prismatic arm": ({**GOOD, "theta": "paper", "links": [GOOD["links"][0],
                                        {**GOOD["links"][1], "joint": "prismatic"}]}, "theta"),
    "too many links": ({**GOOD, "links": GOOD["links"] * 7}, "links"),
    "negative gravity": ({**GOOD, "gravity": -9.81}, "gravity"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_description_is_one_line_and_writes_nothing(tmp_path, capsys, cache, case):
    data, field = BAD[case]
    out = tmp_path / "out"
    code, io = run(capsys, write(tmp_path, data), "--out", out)
    lines = io.err.strip().splitlines()
    assert code == 2, io.err
    assert len(lines) == 1 and "Traceback" not in io.err, io.err
    assert str(tmp_path / "robot.yaml") in lines[0] and f": {field}:" in lines[0], lines[0]
    assert not out.exists() and not cache.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("text, what", [
    ("name: a\nname: b\nlinks: []\n", "duplicate key 'name'"),
    ("name: [unclosed\n", "not valid YAML"),
    ("- just\n- a list\n", "expected a mapping"),
    ("!!python/object:os.system {}\n", "not valid YAML"),
    ("", "expected a mapping"),
])
def test_bad_yaml_is_one_line(tmp_path, capsys, text, what):
    code, io = run(capsys, write(tmp_path, text), "--out", tmp_path / "out")
    assert code == 2 and len(io.err.strip().splitlines()) == 1 and what in io.err, io.err


def test_missing_or_binary_file(tmp_path, capsys):
    code, io = run(capsys, tmp_path / "nope.yaml", "--out", tmp_path / "out")
    assert code == 2 and "cannot read" in io.err
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe\x00binary")
    code, io = run(capsys, binary, "--out", tmp_path / "out")
    assert code == 2 and "UTF-8" in io.err


def test_out_that_is_not_a_robot_folder_is_refused_and_kept(tmp_path, capsys):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_text("my work")
    code, io = run(capsys, write(tmp_path, GOOD), "--out", out)
    assert code == 2 and "holds files rrarm did not write (thesis.tex)" in io.err
    assert (out / "thesis.tex").read_text() == "my work"
    for bad in ("", "."):
        code, io = run(capsys, write(tmp_path, GOOD), "--out", bad)
        assert code == 2 and len(io.err.strip().splitlines()) == 1, io.err


def test_rederiving_replaces_an_earlier_robot_folder(tmp_path, capsys):
    from rrarm.model.robot import Robot
    out = tmp_path / "myarm"
    assert run(capsys, write(tmp_path, GOOD), "--out", out)[0] == 0
    changed = {**GOOD, "links": [GOOD["links"][0], {**GOOD["links"][1], "mass": 4.0}]}
    assert run(capsys, write(tmp_path, changed), "--out", out)[0] == 0
    assert yaml.safe_load((out / "description.yaml").read_text())["links"][1]["mass"] == 4.0
    robot = Robot(out)                                     # the re-derived folder, its new defaults
    assert robot.parameters["m2"] == 4.0
    np.testing.assert_allclose(robot.H([0.3, 0.4]), Robot.load("rr_standard", m2=4.0, lc2=0.25,
                                                               I2=4.0 * 0.25 / 12).H([0.3, 0.4]), rtol=1e-13)


def test_rrarm_derive_works_from_an_installed_wheel(tmp_path):
    """The wheel (not the checkout) carries derive/ with its templates: installed into a folder of
    its own and run from elsewhere, rrarm-derive writes a robot that rrarm from the same wheel loads."""
    src = tmp_path / "src"
    for name in ("rrfiles", "rrarm", "generated", "derive"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    wheel_dir = tmp_path / "wheel"
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                           "-w", str(wheel_dir), str(src)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    site = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site),
                           str(next(wheel_dir.glob("rrarm-*.whl")))], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    work = tmp_path / "elsewhere"
    work.mkdir()
    desc = write(work, {**GOOD, "name": "wheel_arm"})
    env = dict(os.environ, PYTHONPATH=str(site), XDG_CACHE_HOME=str(tmp_path / "cache"))
    code = ("import derive, rrarm, sys, pathlib; from derive.cli import main; "
            "assert derive.__file__.startswith(sys.argv[1]) and rrarm.__file__.startswith(sys.argv[1]), "
            "(derive.__file__, rrarm.__file__); "
            "assert main(['robot.yaml']) == 0; r = rrarm.Robot.load('robot.yaml'); "
            # The installed package's shipped robot is never replaced (nor anything inside the package).
            "shipped = pathlib.Path(rrarm.__file__).parent / 'generated' / 'planar3'; "
            "before = sorted((p.name, p.read_bytes()) for p in shipped.iterdir()); "
            "assert main(['robot.yaml', '--out', str(shipped)]) == 2; "
            "assert sorted((p.name, p.read_bytes()) for p in shipped.iterdir()) == before; "
            "assert rrarm.Robot.load('planar3').name == 'planar3'; print(r.name, r.n)")
    proc = subprocess.run([sys.executable, "-c", code, str(site)], cwd=work, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "wheel_arm 2"
    assert "which rrarm-derive does not write into" in proc.stderr, proc.stderr
