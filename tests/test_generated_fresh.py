"""generated/ -- every shipped robot's folder generated/<robot>/ -- is exactly what `make derive`
writes from the current derive/ and robots/*.yaml, deterministically, and the runtime refuses a
robot folder that was edited by hand (its manifest.json included) or made from other derive/ files
than the ones it records, or from another description -- robot by robot."""
from __future__ import annotations

import filecmp
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import rrarm.model.generated as gf
import rrarm.model.locate as locate
from rrarm import GeneratedCodeError

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)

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
    from derive.sources import robot_sources
    write_generated(der.functions(), out, der.manifest_extra(), "rr", der.prefix, path.read_bytes(),
                    sources=robot_sources("planar", "planar", certificates=True), certificates=True)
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
    # The manifest's self-hash: sha256 of the canonical JSON of every other field (derive/emit.py).
    rest = {k: v for k, v in data.items() if k != "manifest_sha256"}
    text = json.dumps(rest, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    assert data["manifest_sha256"] == hashlib.sha256(text.encode()).hexdigest()


# -- the runtime's checks of the robot folders -----------------------------------------------------
@pytest.fixture
def use_generated(monkeypatch):
    """Point rrarm.model.locate (and so rrarm.model.generated) at another generated/ (the parent of the robot folders);
    manifest()'s per-process cache is cleared before and after."""
    def use(folder: Path):
        monkeypatch.setattr(locate, "generated_dir", lambda: folder)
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


def is_spatial(robot: str) -> bool:
    """From the description itself: a DH table or `kind: spatial` (docs/spatial.md)."""
    text = (ROBOTS / f"{robot}.yaml").read_text()
    return "\ndh:" in text or "\nkind: spatial" in text


def has_certificates(robot: str) -> bool:
    return (GENERATED / robot / "certificates.json").is_file()


# (a change to derive/, which robots it makes stale): judged from the descriptions and the folders'
# contents, not from derive/sources.py.
CHANGES = {
    "planar_module": ("lagrange.py", lambda r: not is_spatial(r)),
    "spatial_module": ("spatial/dynamics.py", is_spatial),
    "dh_reader": ("spatial/dh.py", is_spatial),
    "certificates": ("certificates/core.py", has_certificates),
    "template": ("templates/rrarm_module.c", lambda r: True),
    "writer": ("emit.py", lambda r: True),
    "urdf_reader": ("spatial/urdf.py", lambda r: False),      # no shipped robot is read from a URDF
    "cli_driver": ("cli.py", lambda r: False),                # argument parsing and the folder swap
}


@pytest.mark.parametrize("change", sorted(CHANGES))
def test_stale_derive_is_detected_per_robot(tmp_path, use_generated, change):
    """A change to a derive/ file makes stale exactly the robots derived with it, naming the file;
    the others stay loadable."""
    folder = copy_checkout(tmp_path)
    name, affected = CHANGES[change]
    path = tmp_path / "derive" / name
    path.write_text(path.read_text() + "\n# a change to the derivation\n")
    use_generated(folder)
    stale = set()
    for robot in SHIPPED:
        try:
            gf.manifest(robot)
        except GeneratedCodeError as exc:
            assert re.search(rf"stale: derive/{re.escape(name)} changed.*make derive", str(exc)), str(exc)
            stale.add(robot)
    assert stale == {r for r in SHIPPED if affected(r)}, change
    if change in ("planar_module", "spatial_module", "certificates"):
        assert stale and stale != set(SHIPPED)        # the point: not every robot


def test_unused_new_derive_file_leaves_every_robot_fresh(tmp_path, use_generated):
    """A new file in derive/ that nothing imports changes no robot; once a module a robot uses
    imports it, that module changed and the robot is stale."""
    folder = copy_checkout(tmp_path)
    derive = tmp_path / "derive"
    (derive / "extra_link_model.py").write_text("X = 1\n")
    use_generated(folder)
    assert all(gf.manifest(r)["robot"] == r for r in SHIPPED)
    path = derive / "regressor.py"
    path.write_text(path.read_text() + "\nfrom .extra_link_model import X  # noqa\n")
    gf.manifest.cache_clear()
    with pytest.raises(GeneratedCodeError, match="derive/regressor.py changed"):
        gf.manifest("planar3")


def test_removed_derive_file_is_detected(tmp_path, use_generated):
    folder = copy_checkout(tmp_path)
    (tmp_path / "derive" / "trigfree.py").unlink()
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match=r"derive/trigfree.py, which it was derived with, is gone"):
        gf.manifest("rr")
    assert gf.manifest("puma560")["robot"] == "puma560"


def test_every_derive_import_of_a_robot_is_recorded():
    """Independent of derive/sources.py's closure: every derive module imported (at any depth) by a
    planar derivation in a fresh interpreter is among planar3's recorded sources, and the spatial
    derivation's among puma560's (the dispatch modules aside, which import both)."""
    code = ("import sys, json; from derive.description import load_description; "
            "from derive.{mod} import {fn}; d = load_description('robots/{robot}.yaml'); {call}; "
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('derive'))))")
    runs = {"planar3": dict(mod="pipeline", fn="derive_robot", call="derive_robot(d).functions()"),
            "puma560": dict(mod="spatial.pipeline", fn="SpatialDerivation", call="SpatialDerivation(d).functions()")}
    for robot, kw in runs.items():
        out = subprocess.run([sys.executable, "-c", code.format(robot=robot, **kw)], cwd=ROOT, capture_output=True,
                             text=True, timeout=600, check=True).stdout
        recorded = set(committed_manifest(robot)["derive_sources"])
        for module in json.loads(out.splitlines()[-1]):
            rel = module.split(".")[1:]
            file = "/".join(rel) + ".py" if (DERIVE / ("/".join(rel) + ".py")).is_file() else "/".join(rel + ["__init__.py"])
            assert file in recorded, f"{robot}: derive/{file} was imported by its derivation but is not recorded"


def test_dispatch_imports_are_roots():
    """derive/sources.py follows no import of the dispatching modules (write.py, description.py,
    emit.py): each of those imports must be covered by some robot's roots."""
    from derive.sources import check_dispatch
    assert check_dispatch() == []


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
    """A manifest written by another CasADi version (with its file hashes and its self-hash
    intact, as that version's derive writes it) is refused."""
    from derive.emit import with_self_hash
    folder = copy_checkout(tmp_path, with_derive=False)
    path = folder / robot / "manifest.json"
    data = json.loads(path.read_text())
    data["casadi_version"] = "0.0.1"
    path.write_text(json.dumps(with_self_hash(data)))
    use_generated(folder)
    with pytest.raises(GeneratedCodeError, match="CasADi"):
        gf.manifest(robot)


@pytest.mark.parametrize("robot", SHIPPED)
def test_input_hash_rule_matches_derive(robot):
    """rrarm recomputes a robot's derive_hash from its derive_sources by the rule of derive/sources.py,
    and its manifest's self-hash by the rule of derive/emit.py."""
    from derive.emit import with_self_hash
    from derive.sources import sources_hash
    data = committed_manifest(robot)
    assert gf.sources_hash(data["derive_sources"]) == sources_hash(data["derive_sources"], data["casadi_version"])
    assert gf.sources_hash(data["derive_sources"]) == data["derive_hash"]
    assert gf.self_hash(data) == with_self_hash(data)["manifest_sha256"] == data["manifest_sha256"]


@pytest.mark.parametrize("robot", SHIPPED)
def test_committed_generated_is_fresh(robot):
    """The real generated/<robot>/ passes its own checks in this checkout, and its manifest
    records the current derive/ and robots/<robot>.yaml (so the freshness check really runs)."""
    gf.manifest.cache_clear()
    data = gf.manifest(robot)
    for name, digest in data["derive_sources"].items():
        assert hashlib.sha256((DERIVE / name).read_bytes()).hexdigest() == digest, name
    assert data["description_hash"] == hashlib.sha256((ROBOTS / f"{robot}.yaml").read_bytes()).hexdigest()
    assert gf.generated_dir().resolve() == GENERATED.resolve()
    assert gf.robot_folder(robot).resolve() == (GENERATED / robot).resolve()
    assert filecmp.cmp(gf.robot_folder(robot) / "manifest.json", GENERATED / robot / "manifest.json", shallow=False)
    assert gf.shipped_robots() == SHIPPED
