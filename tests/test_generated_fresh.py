"""generated/ -- every shipped robot's folder generated/<robot>/ -- is exactly what `make derive`
writes from the current derive/ and robots/*.yaml, deterministically, and the runtime refuses a
robot folder that was edited by hand or made from another derive/ or another description."""
from __future__ import annotations

import filecmp
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import rrarm.model.generated as gf
from rrarm import GeneratedCodeError

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
DERIVE = ROOT / "derive"
ROBOTS = ROOT / "robots"
# The shipped robots: one description robots/<name>.yaml each, derived into generated/<name>/.
SHIPPED = sorted(p.stem for p in ROBOTS.glob("*.yaml"))


def prefix_of(robot: str) -> str:
    return f"rrarm_{robot}_"


def committed_manifest(robot: str) -> dict:
    return json.loads((GENERATED / robot / "manifest.json").read_text())


def test_every_description_has_its_committed_folder():
    """The parametrisations below cover every shipped robot: robots/*.yaml and generated/*/ agree."""
    assert {"rr", "rr_standard", "planar3", "rp"} <= set(SHIPPED)
    assert sorted(p.parent.name for p in GENERATED.glob("*/manifest.json")) == SHIPPED
    for robot in SHIPPED:
        data = committed_manifest(robot)
        assert data["robot"] == robot and data["prefix"] == prefix_of(robot)
        assert data["module"] == f"_rrarm_native_{robot}"


def files_of(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file() and "__pycache__" not in p.parts}


def assert_same_tree(got: Path, expected: Path):
    a, b = files_of(got), files_of(expected)
    assert sorted(a) == sorted(b), f"file sets differ: only in {got}: {sorted(set(a) - set(b))}, only in {expected}: {sorted(set(b) - set(a))}"
    differing = [name for name in a if a[name] != b[name]]
    assert not differing, f"{got} differs from {expected} in {differing}"


# -- regeneration is byte-identical and deterministic ----------------------------------------------
# Determinism across hash seeds (set and dict iteration orders) is shown by three derivations that
# must all equal the committed folder: `make derive`'s (its seed was random), the command below
# with a fixed seed, and the in-process ones of test_write_robot_in_process_equals_committed (this
# test process's seed, random unless PYTHONHASHSEED is set).
@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    """`python -m derive --out DIR` with PYTHONHASHSEED=4242."""
    out = tmp_path_factory.mktemp("regenerated") / "run"
    env = dict(os.environ, PYTHONHASHSEED="4242")
    proc = subprocess.run([sys.executable, "-m", "derive", "--out", str(out)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"python -m derive failed:\n{proc.stdout}\n{proc.stderr}"
    return out


def test_regenerated_equals_committed(regenerated):
    assert_same_tree(regenerated, GENERATED)


@pytest.mark.parametrize("robot", SHIPPED)
def test_write_robot_in_process_equals_committed(robot, tmp_path):
    """The library entry point (derive.write.write_robot, what the CLI calls per description)
    gives the same files as the CLI."""
    from derive.description import load_description
    from derive.write import write_robot
    path = ROBOTS / f"{robot}.yaml"
    write_robot(load_description(path), path.read_bytes(), tmp_path / robot)
    assert_same_tree(tmp_path / robot, GENERATED / robot)


def test_write_generated_in_process_equals_committed(tmp_path):
    """The lower entry point (derive.emit.write_generated) gives the committed folder of 'rr',
    certificates included, over a folder that holds the description copy (write_robot's part,
    which write_generated lists in the manifest) and what an earlier derivation left there."""
    from derive.description import load_description
    from derive.emit import write_generated
    from derive.pipeline import derive_robot
    path = ROBOTS / "rr.yaml"
    der = derive_robot(load_description(path))
    out = tmp_path / "rr"
    out.mkdir()
    (out / "description.yaml").write_bytes(path.read_bytes())
    (out / "rrarm_rr_Old.casadi").write_text("left by an earlier derivation\n")
    (out / "certificates.json").write_text("{}\n")
    write_generated(der.functions(), out, der.manifest_extra(), "rr", der.prefix, path.read_bytes(),
                    certificates=True)
    assert_same_tree(out, GENERATED / "rr")


@pytest.mark.parametrize("robot", SHIPPED)
def test_tree_comparison_detects_a_difference(tmp_path, robot):
    """Broken variant: one changed byte in a copy is reported by the comparison above."""
    copy = tmp_path / "generated"
    shutil.copytree(GENERATED, copy, ignore=shutil.ignore_patterns("__pycache__"))
    name = f"{robot}/{prefix_of(robot)}dynamics.c"
    path = copy / name
    data = bytearray(path.read_bytes())
    data[-2] ^= 1
    path.write_bytes(bytes(data))
    with pytest.raises(AssertionError, match=name):
        assert_same_tree(copy, GENERATED)


def test_tree_comparison_detects_a_missing_robot_folder(tmp_path):
    """Broken variant: a robot folder missing from (or left over in) a copy is reported."""
    copy = tmp_path / "generated"
    shutil.copytree(GENERATED, copy, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.rmtree(copy / "planar3")
    with pytest.raises(AssertionError, match="planar3/manifest.json"):
        assert_same_tree(copy, GENERATED)


@pytest.mark.parametrize("robot", SHIPPED)
def test_generated_headers_name_the_command_and_hash(robot):
    """Each generated text file of a robot starts with the banner: the command and the robot's
    input hash, no timestamp."""
    digest = committed_manifest(robot)["input_hash"]
    prefix = prefix_of(robot)
    for name in (f"{prefix}dynamics.c", f"{prefix}dynamics.h", f"{prefix}module.c"):
        first = (GENERATED / robot / name).read_text().splitlines()[0]
        assert "make derive" in first and digest in first, f"{robot}/{name}: first line {first!r}"
    assert f'#define RRARM_INPUT_HASH "{digest}"' in (GENERATED / robot / f"{prefix}module.c").read_text()
    # generated/__init__.py is shared by all robots: it names the command, no robot's hash.
    first = (GENERATED / "__init__.py").read_text().splitlines()[0]
    assert "make derive" in first, f"__init__.py: first line {first!r}"


@pytest.mark.parametrize("robot", SHIPPED)
def test_manifest_records_the_description(robot):
    """description.yaml in the folder is the description file it was derived from, and the
    manifest's hashes follow derive/emit.py's rule: input_hash = H(derive_hash, description_hash)."""
    from derive.emit import input_hash
    data = committed_manifest(robot)
    source = (ROBOTS / f"{robot}.yaml").read_bytes()
    assert (GENERATED / robot / "description.yaml").read_bytes() == source
    assert data["description_hash"] == hashlib.sha256(source).hexdigest()
    assert data["input_hash"] == input_hash(data["derive_hash"], data["description_hash"])
    assert "description.yaml" in data["files"] and "manifest.json" not in data["files"]


# -- the runtime's checks of the robot folders -----------------------------------------------------
@pytest.fixture
def use_generated(monkeypatch):
    """Point rrarm.model.generated at another generated/ (the parent of the robot folders);
    manifest()'s per-process cache is cleared before and after."""
    def use(folder: Path):
        monkeypatch.setattr(gf, "generated_dir", lambda: folder)
        gf.manifest.cache_clear()
    yield use
    monkeypatch.undo()
    gf.manifest.cache_clear()


def copy_checkout(tmp_path: Path, with_derive: bool = True) -> Path:
    """generated/ (and derive/ and robots/ beside it, as in a source checkout) copied into tmp_path."""
    shutil.copytree(GENERATED, tmp_path / "generated", ignore=shutil.ignore_patterns("__pycache__"))
    if with_derive:
        shutil.copytree(DERIVE, tmp_path / "derive", ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copytree(ROBOTS, tmp_path / "robots")
    return tmp_path / "generated"


@pytest.mark.parametrize("robot", SHIPPED)
@pytest.mark.parametrize("with_derive", [True, False], ids=["checkout", "installed"])
def test_unmodified_copy_is_accepted(tmp_path, use_generated, with_derive, robot):
    folder = copy_checkout(tmp_path, with_derive)
    use_generated(folder)
    data = gf.manifest(robot)
    assert data["input_hash"] == committed_manifest(robot)["input_hash"]
    assert gf.shipped_robots() == SHIPPED
    assert gf.robot_folder(robot) == folder / robot
    f = gf.load_function("H", robot)
    assert f.name() == f"{prefix_of(robot)}H"
    assert gf.generated_dir() == folder


def _tweak(path: Path) -> None:
    """A hand edit: a comment appended to a text file, the last byte of a serialized file flipped."""
    data = path.read_bytes()
    if path.suffix in (".c", ".h"):
        path.write_bytes(data + b"\n/* tweak */\n")
    elif path.suffix == ".yaml":
        path.write_bytes(data + b"\n# tweak\n")
    else:
        path.write_bytes(data[:-1] + bytes([data[-1] ^ 1]))


@pytest.mark.parametrize("robot", SHIPPED)
@pytest.mark.parametrize("victim", ["dynamics.c", "dynamics.h", "H.casadi", "module.c", "description.yaml"])
def test_hand_edit_is_detected(tmp_path, use_generated, victim, robot):
    folder = copy_checkout(tmp_path, with_derive=False)
    _tweak(folder / robot / (victim if victim == "description.yaml" else prefix_of(robot) + victim))
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match=r"(?s)edited by hand.*make derive"):
        gf.manifest(robot)
    others = [r for r in SHIPPED if r != robot]           # the check is per robot folder
    assert all(gf.manifest(r)["robot"] == r for r in others)


def test_hand_edited_certificates_are_detected(tmp_path, use_generated):
    """generated/rr/certificates.json is listed in rr's manifest like the generated code."""
    folder = copy_checkout(tmp_path, with_derive=False)
    path = folder / "rr" / "certificates.json"
    path.write_text(path.read_text().replace('"holds": true', '"holds": false', 1))
    assert path.read_bytes() != (GENERATED / "rr" / "certificates.json").read_bytes()
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match=r"(?s)certificates.json.*edited by hand"):
        gf.manifest("rr")


@pytest.mark.parametrize("robot", SHIPPED)
def test_hand_edit_is_detected_by_load_function(tmp_path, use_generated, robot):
    folder = copy_checkout(tmp_path, with_derive=False)
    path = folder / robot / f"{prefix_of(robot)}G.casadi"
    path.write_bytes(path.read_bytes() + b" ")
    use_generated(folder)
    with pytest.raises(GeneratedCodeError):
        gf.load_function("G", robot)


@pytest.mark.parametrize("robot", SHIPPED)
def test_missing_generated_file_is_detected(tmp_path, use_generated, robot):
    folder = copy_checkout(tmp_path, with_derive=False)
    (folder / robot / f"{prefix_of(robot)}C.casadi").unlink()
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match="make derive"):
        gf.manifest(robot)


@pytest.mark.parametrize("robot", SHIPPED)
def test_missing_manifest_is_detected(tmp_path, use_generated, robot):
    folder = copy_checkout(tmp_path, with_derive=False)
    (folder / robot / "manifest.json").unlink()
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match=r"manifest.json is missing.*make derive"):
        gf.manifest(robot)


@pytest.mark.parametrize("robot", SHIPPED)
@pytest.mark.parametrize("change", ["edit", "new_file", "template", "certificates"])
def test_stale_derive_is_detected(tmp_path, use_generated, change, robot):
    """A change to the derivation code makes every robot folder stale."""
    folder = copy_checkout(tmp_path)
    derive = tmp_path / "derive"
    if change == "edit":
        path = derive / "lagrange.py"
        path.write_text(path.read_text() + "\n# a change to the derivation\n")
    elif change == "new_file":
        (derive / "extra_link_model.py").write_text("X = 1\n")
    elif change == "template":
        path = derive / "templates" / "rrarm_module.c"
        path.write_text(path.read_text() + "\n/* template change */\n")
    else:
        path = derive / "certificates" / "core.py"
        path.write_text(path.read_text() + "\n# a change to the certificates\n")
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match=r"(?s)stale.*make derive"):
        gf.manifest(robot)


@pytest.mark.parametrize("robot", SHIPPED)
def test_stale_description_is_detected(tmp_path, use_generated, robot):
    """A change to robots/<robot>.yaml makes that robot's folder stale, and only that one."""
    folder = copy_checkout(tmp_path)
    path = tmp_path / "robots" / f"{robot}.yaml"
    path.write_text(path.read_text().replace("mass: ", "mass: 1", 1))
    assert path.read_bytes() != (ROBOTS / f"{robot}.yaml").read_bytes()
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match=rf"(?s)stale.*{robot}.yaml changed.*make derive"):
        gf.manifest(robot)
    others = [r for r in SHIPPED if r != robot]
    assert all(gf.manifest(r)["robot"] == r for r in others)


@pytest.mark.parametrize("robot", SHIPPED)
def test_other_casadi_version_is_detected(tmp_path, use_generated, robot):
    """A manifest written by another CasADi version (with its file hashes intact) is refused."""
    folder = copy_checkout(tmp_path, with_derive=False)
    path = folder / robot / "manifest.json"
    data = json.loads(path.read_text())
    data["casadi_version"] = "0.0.1"
    path.write_text(json.dumps(data))
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match="CasADi"):
        gf.manifest(robot)


def test_input_hash_rule_matches_derive():
    """rrarm recomputes the derivation code's hash by the same rule as derive/emit.py."""
    from derive.emit import derive_hash
    assert gf.derivation_input_hash(DERIVE) == derive_hash()


@pytest.mark.parametrize("robot", SHIPPED)
def test_committed_generated_is_fresh(robot):
    """The real generated/<robot>/ passes its own checks in this checkout, and its manifest
    records the current derive/ and robots/<robot>.yaml (so the freshness check really runs)."""
    gf.manifest.cache_clear()
    data = gf.manifest(robot)
    assert data["derive_hash"] == gf.derivation_input_hash(DERIVE)
    assert data["description_hash"] == hashlib.sha256((ROBOTS / f"{robot}.yaml").read_bytes()).hexdigest()
    assert gf.generated_dir().resolve() == GENERATED.resolve()
    assert gf.robot_folder(robot).resolve() == (GENERATED / robot).resolve()
    assert filecmp.cmp(gf.robot_folder(robot) / "manifest.json", GENERATED / robot / "manifest.json", shallow=False)
    assert gf.shipped_robots() == SHIPPED
