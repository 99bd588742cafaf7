"""Robot references (docs/design.md §4, rrarm/model/locate.py): one rule for a scenario's `robot:`,
a sweep's base scenario and Robot.load.  A value that looks like a path is a path (from the
scenario file's folder; for Robot.load the current folder), a bare name is a shipped robot, a bare
name that is also a robot folder beside the scenario is refused as ambiguous, and every failure
says where it looked.

The user's folder named `planar3` below holds the robot rp (2 joints), so which robot was loaded
is visible in n: the shipped planar3 has 3 joints."""
from __future__ import annotations

import os
import shutil
import textwrap
from pathlib import Path

import pytest

import rrarm
from rrarm.model.locate import generated_dir, resolve

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"

SCENARIO = """\
name: ref_test
robot: {robot}
plant: {{type: arm}}
reference: {{type: sinusoid, amplitude: {amplitude}, omega: {omega}}}
controller: {{type: pd, K_P: 100.0, K_D: 20.0}}
simulation: {{t_final: 0.5, dt: 0.001}}
"""


def scenario_text(robot: str, n: int = 2) -> str:
    return SCENARIO.format(robot=robot, amplitude=[0.1] * n, omega=[1.0] * n)


@pytest.fixture
def project(tmp_path):
    """tmp/work/{planar3/ (a generated folder of the robot rp), s.yaml}; tmp/other/ empty."""
    work = tmp_path / "work"
    work.mkdir()
    shutil.copytree(GENERATED / "rp", work / "planar3", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "other").mkdir()
    return work


def write(folder: Path, robot: str, n: int = 2, name: str = "s.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(scenario_text(robot, n))
    return path


# -- a path is a path, from the scenario file's folder ---------------------------------------------
@pytest.mark.parametrize("how", ["relative", "absolute", "from_elsewhere"])
def test_dot_slash_folder_is_the_users_folder_however_the_scenario_is_named(project, monkeypatch, how):
    """`robot: ./planar3` is the folder beside the scenario -- also when the scenario path itself is
    relative (Path('.') / './planar3' once collapsed to the bare name and ran the shipped planar3)."""
    path = write(project, "./planar3")
    if how == "relative":
        monkeypatch.chdir(project)
        given = "s.yaml"
    elif how == "absolute":
        given = str(path)
    else:
        monkeypatch.chdir(project.parent / "other")
        given = os.path.relpath(path)
    scenario = rrarm.load_scenario(given)
    assert scenario.robot_model.name == "rp" and scenario.robot_model.n == 2
    assert scenario.robot_model.folder == (project / "planar3").resolve()


@pytest.mark.parametrize("value", ["./planar3", "planar3/", "./planar3/", "../work/planar3", "sub/../planar3"])
def test_every_path_spelling_names_the_folder(project, monkeypatch, value):
    (project / "sub").mkdir()
    monkeypatch.chdir(project)
    assert rrarm.load_scenario(write(project, value).name).robot_model.name == "rp"


def test_absolute_robot_path(project, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path / "other")
    path = write(tmp_path / "other", str(project / "planar3"))
    assert rrarm.load_scenario(path).robot_model.name == "rp"


def test_cli_runs_the_users_folder_from_a_relative_scenario_path(project, monkeypatch, capsys):
    """rrarm-sim s.yaml (relative) with `robot: ./planar3`: the run's robot is the folder's (rp)."""
    from rrarm.cli.sim import main
    write(project, "./planar3")
    monkeypatch.chdir(project)
    assert main(["s.yaml", "--out", "run", "--no-figures", "--no-progress"]) == 0
    header = (project / "run" / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert "q2" in header and "q3" not in header


# -- a bare name is a shipped robot; beside a robot folder of that name it is ambiguous -------------
def test_bare_name_is_the_shipped_robot(tmp_path):
    path = write(tmp_path / "other", "planar3", n=3)
    robot = rrarm.load_scenario(path).robot_model
    assert robot.name == "planar3" and robot.n == 3


@pytest.mark.parametrize("beside", ["manifest", "description_only", "functions_only"])
def test_bare_name_beside_a_robot_folder_is_ambiguous(project, beside):
    """A folder beside the scenario that is, or was meant to be, a robot folder (its manifest, or
    only a description copy or generated files left) makes the bare name ambiguous."""
    folder = project / "planar3"
    if beside == "description_only":
        shutil.rmtree(folder)
        folder.mkdir()
        (folder / "description.yaml").write_text("name: x\n")
    elif beside == "functions_only":
        (folder / "manifest.json").unlink()
    path = write(project, "planar3", n=3)
    with pytest.raises(rrarm.ScenarioError) as err:
        rrarm.load_scenario(path)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{path}: robot: ") and "ambiguous" in msg and "./planar3" in msg


def test_a_folder_that_is_no_robot_folder_is_not_ambiguous(tmp_path):
    """`--out rr` of rrarm-sim (a run folder) beside a scenario does not make `robot: rr` ambiguous."""
    (tmp_path / "other" / "planar3").mkdir(parents=True)
    (tmp_path / "other" / "planar3" / "timeseries.csv").write_text("t\n")
    assert rrarm.load_scenario(write(tmp_path / "other", "planar3", n=3)).robot_model.n == 3


def test_scenario_without_robot_key_is_rr_even_beside_an_rr_folder(tmp_path):
    """The default robot is rrarm's own reference, not the user's: never ambiguous."""
    shutil.copytree(GENERATED / "rp", tmp_path / "rr", ignore=shutil.ignore_patterns("__pycache__"))
    path = tmp_path / "s.yaml"
    path.write_text(scenario_text("rr").replace("robot: rr\n", ""))
    assert rrarm.load_scenario(path).robot_model.name == "rr"


def test_unknown_bare_name_says_where_it_looked_and_what_was_meant(project):
    shutil.move(project / "planar3", project / "my_arm")
    (project / "my_arm.yaml").write_text("name: my_arm\n")
    path = write(project, "my_arm")
    with pytest.raises(rrarm.ScenarioError) as err:
        rrarm.load_scenario(path)
    msg = str(err.value)
    assert "no shipped robot 'my_arm'" in msg and str(generated_dir() / "my_arm" / "manifest.json") in msg
    assert "write './my_arm'" in msg and "write 'my_arm.yaml'" in msg and "\n" not in msg


@pytest.mark.parametrize("value, why", [
    ("./nothing", "no such robot folder or description file"),
    ("nothing.yaml", "no such robot folder or description file"),
    ("./empty", "not a generated robot folder (no manifest.json in it)"),
])
def test_missing_paths_say_what_they_are(tmp_path, value, why):
    (tmp_path / "empty").mkdir()
    path = write(tmp_path, value)
    with pytest.raises(rrarm.ScenarioError, match=f"robot: .*{value.lstrip('./')}.*{why.split('(')[0]}"):
        rrarm.load_scenario(path)


# -- description files: their cache folder, looked up by hash ---------------------------------------
@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path / "cache" / "rrarm" / "robots"


@pytest.mark.parametrize("name", ["ok2.urdf", "my_arm.yaml", "arm.yml"])
def test_a_description_is_looked_up_in_its_cache_folder(tmp_path, cache, name):
    """`robot: ok2.urdf` is a description file (it has a suffix), never a shipped name: once derived
    (here: its cache folder put in place by hand), its folder is found by the file's sha256."""
    import hashlib
    desc = tmp_path / name
    desc.write_bytes((ROOT / "robots" / "elbow3.urdf").read_bytes() + name.encode())
    entry = cache / hashlib.sha256(desc.read_bytes()).hexdigest()[:16]
    with pytest.raises(rrarm.GeneratedCodeError) as err:
        resolve(name, tmp_path)
    msg = str(err.value)
    assert "has not been derived" in msg and str(entry) in msg and f"rrarm-derive {name}" in msg
    assert ("--tip LINK" in msg) == name.endswith(".urdf")
    shutil.copytree(GENERATED / "elbow3", entry, ignore=shutil.ignore_patterns("__pycache__"))
    ref = resolve(name, tmp_path)
    assert ref.kind == "description" and ref.folder == entry.resolve() and ref.description == desc


def test_robot_load_of_a_derived_description(tmp_path, cache, monkeypatch):
    import hashlib
    desc = tmp_path / "my_rp.yaml"
    desc.write_bytes((ROOT / "robots" / "rp.yaml").read_bytes())
    shutil.copytree(GENERATED / "rp", cache / hashlib.sha256(desc.read_bytes()).hexdigest()[:16],
                    ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.chdir(tmp_path)
    assert rrarm.Robot.load("my_rp.yaml").name == "rp"


# -- Robot.load: the same rule, from the current folder ---------------------------------------------
def test_robot_load_of_a_bare_folder_name_says_where_it_looked(project, monkeypatch):
    """Robot.load('out_dir') for a folder given to rrarm-derive --out: not a shipped name; the
    message names the shipped folder it tried and how to name the folder."""
    shutil.move(project / "planar3", project / "out_dir")
    monkeypatch.chdir(project)
    with pytest.raises(rrarm.GeneratedCodeError) as err:
        rrarm.Robot.load("out_dir")
    msg = str(err.value)
    assert "no shipped robot 'out_dir'" in msg and "out_dir/manifest.json" in msg and "write './out_dir'" in msg
    assert rrarm.Robot.load("./out_dir").name == "rp"
    assert rrarm.Robot.load(Path("out_dir")).name == "rp"


def test_robot_load_is_ambiguous_beside_a_robot_folder_of_a_shipped_name(project, monkeypatch):
    monkeypatch.chdir(project)
    with pytest.raises(rrarm.GeneratedCodeError, match="ambiguous.*'./planar3'"):
        rrarm.Robot.load("planar3")
    assert rrarm.Robot.load("./planar3").n == 2
    monkeypatch.chdir(project.parent / "other")
    assert rrarm.Robot.load("planar3").n == 3


@pytest.mark.parametrize("value", [3, ["rr"], ""])
def test_robot_load_refuses_what_is_no_reference(value):
    with pytest.raises(rrarm.GeneratedCodeError, match="a robot is a shipped name"):
        rrarm.Robot.load(value)


# -- sweeps: the base scenario's folder -------------------------------------------------------------
def test_sweep_base_scenario_robot_path_is_from_its_folder(project, tmp_path, monkeypatch):
    """A sweep in another folder whose base scenario says `robot: ./planar3`: its runs (and the plan's
    base) use the folder beside the base scenario, whatever the current folder."""
    from rrarm.sweep.execute import run_chunk
    from rrarm.sweep.plan import make_plan
    base = write(project, "./planar3")
    sweep = tmp_path / "other" / "sweep.yaml"
    sweep.write_text(textwrap.dedent(f"""\
        name: ref_sweep
        base: {os.path.relpath(base, sweep.parent)}
        grid: {{controller.K_D: [10.0, 20.0]}}
        metrics: [max_abs_e_settled]
        """))
    monkeypatch.chdir(tmp_path)
    plan = make_plan(sweep)
    rows = run_chunk([(r.run, r.scenario) for r in plan.runs], plan.metrics, str(plan.base_path),
                     str(plan.base_path.parent.resolve()))
    assert [r["status"] for r in rows] == ["ok", "ok"], rows
    ambiguous = write(project, "planar3", n=3, name="amb.yaml")
    sweep.write_text(sweep.read_text().replace(base.name, ambiguous.name))
    from rrarm.sweep.spec import SweepError
    with pytest.raises(SweepError, match="robot: .*ambiguous"):
        make_plan(sweep)
