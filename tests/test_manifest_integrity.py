"""manifest.json is covered by a hash like every other generated file (its manifest_sha256 field:
sha256 of the canonical JSON of the other fields, derive/emit.py), and its shape is checked: any
damage -- an edited value, a missing key, a wrong type, junk -- is one line naming the file and what
to run: `make derive` for a shipped robot, `rrarm-derive FILE` for a description derived into the
cache, `rrarm-derive DESCRIPTION --out DIR` for a folder.  Before, `defaults.m1: 10 -> 100` was loaded,
simulated and certified without a word, and a damaged manifest said `robot: 'files'`."""
from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest

import rrarm
import rrarm.model.generated as gf
import rrarm.model.locate as locate
from rrarm import GeneratedCodeError

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"


def _set(path: list, value):
    def edit(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return edit


def _drop(key):
    return lambda data: data.pop(key)


def resign(data: dict) -> dict:
    """What a manifest looks like when its writer (derive/emit.py's rule, recomputed here with the
    standard library) signs it."""
    rest = {k: v for k, v in data.items() if k != "manifest_sha256"}
    text = json.dumps(rest, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return {**rest, "manifest_sha256": hashlib.sha256(text.encode()).hexdigest()}


# name -> (edit of the parsed manifest, or raw text; re-signed afterwards?; what the message says)
DAMAGE = {
    "edited_default": (_set(["defaults", "m1"], 100.0), False, "do not match its manifest_sha256"),
    "edited_int_default": (_set(["defaults", "m1"], 10), False, "do not match its manifest_sha256"),
    "removed_key": (_drop("files"), False, "do not match its manifest_sha256"),
    "no_self_hash": (_drop("manifest_sha256"), False, "no manifest_sha256"),
    "self_hash_wrong_type": (_set(["manifest_sha256"], 12), False, "no manifest_sha256"),
    "junk": ("this is not json {", None, "not valid JSON"),
    "empty": ("", None, "not valid JSON"),
    "array": ("[1, 2, 3]", None, "a JSON list, not an object"),
    "nan": ('{"n": NaN, "manifest_sha256": "00"}', None, "Out of range float values are not JSON compliant"),
    "binary": (b"\xff\xfe\x00junk", None, "not UTF-8 text"),
    # hash-consistent but of the wrong shape (a writer of another version, or a forger): the schema
    "resigned_wrong_type": (_set(["n"], "2"), True, "n: Input should be a valid integer"),
    "resigned_missing_key": (_drop("bodies"), True, "bodies: Field required"),
    "resigned_defaults_mismatch": (lambda d: d["defaults"].pop("m1"), True, "defaults: its keys are not the parameters"),
    "resigned_bad_body": (_set(["bodies", 0, "inertia"], ["nope"]), True, "bodies"),
    "resigned_bad_hash": (_set(["files", "description.yaml"], "abc"), True, "files.description.yaml"),
}


def damage(folder: Path, case: str) -> None:
    path = folder / "manifest.json"
    edit, sign, _ = DAMAGE[case]
    if isinstance(edit, bytes):
        path.write_bytes(edit)
        return
    if isinstance(edit, str):
        path.write_text(edit)
        return
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(resign(data) if sign else data, indent=2))


@pytest.fixture
def shipped_copy(tmp_path, monkeypatch):
    """A copy of generated/ that the runtime takes for the shipped robots (no derive/ beside it)."""
    folder = tmp_path / "generated"
    shutil.copytree(GENERATED, folder, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(locate, "generated_dir", lambda: folder)
    gf.manifest.cache_clear()
    yield folder
    monkeypatch.undo()
    gf.manifest.cache_clear()


@pytest.mark.parametrize("case", sorted(DAMAGE))
def test_damaged_shipped_manifest_is_one_line_with_make_derive(shipped_copy, case):
    damage(shipped_copy / "rr", case)
    with pytest.raises(GeneratedCodeError) as err:
        rrarm.Robot.load("rr")
    msg = str(err.value)
    path = shipped_copy / "rr" / "manifest.json"
    assert "\n" not in msg and msg.startswith(f"{path} is damaged (") and msg.endswith(": run `make derive`")
    assert DAMAGE[case][2] in msg, msg
    assert gf.manifest("planar3")["robot"] == "planar3"          # only that robot's folder


def test_the_untouched_copy_loads(shipped_copy):
    """Broken-variant guard: the copy itself (and a copy re-signed without a change) is accepted."""
    assert rrarm.Robot.load("rr").name == "rr"
    path = shipped_copy / "rp" / "manifest.json"
    path.write_text(json.dumps(resign(json.loads(path.read_text())), indent=1))
    assert rrarm.Robot.load("rp").name == "rp"


def test_edited_default_is_never_simulated(shipped_copy, tmp_path):
    """The hostile case: m1 10 -> 100 in rr's manifest; the scenario is refused in one line."""
    damage(shipped_copy / "rr", "edited_default")
    with pytest.raises(rrarm.ScenarioError) as err:
        rrarm.load_scenario(ROOT / "scenarios" / "pd.yaml")
    assert "\n" not in str(err.value) and "manifest.json is damaged" in str(err.value)


@pytest.mark.parametrize("case", ["edited_default", "junk", "resigned_missing_key"])
def test_damaged_user_folder_names_rrarm_derive_with_its_out(tmp_path, case):
    folder = tmp_path / "my_rp"
    shutil.copytree(GENERATED / "rp", folder, ignore=shutil.ignore_patterns("__pycache__"))
    damage(folder, case)
    with pytest.raises(GeneratedCodeError) as err:
        rrarm.Robot.load(folder)
    msg = str(err.value)
    assert msg.startswith(f"{folder / 'manifest.json'} is damaged")
    assert f"run `rrarm-derive DESCRIPTION --out {folder}` again" in msg and str(folder / "description.yaml") in msg


def test_damaged_cache_entry_names_the_description(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    desc = tmp_path / "my_rp.yaml"
    desc.write_bytes((ROOT / "robots" / "rp.yaml").read_bytes())
    entry = tmp_path / "cache" / "rrarm" / "robots" / hashlib.sha256(desc.read_bytes()).hexdigest()[:16]
    shutil.copytree(GENERATED / "rp", entry, ignore=shutil.ignore_patterns("__pycache__"))
    damage(entry, "edited_default")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(GeneratedCodeError, match=r"is damaged .*: run `rrarm-derive my_rp.yaml`$"):
        rrarm.Robot.load("my_rp.yaml")


def test_rrarm_sim_exits_2_with_one_line(tmp_path, capsys):
    from rrarm.cli.sim import main
    folder = tmp_path / "arm"
    shutil.copytree(GENERATED / "rp", folder, ignore=shutil.ignore_patterns("__pycache__"))
    damage(folder, "edited_default")
    (tmp_path / "s.yaml").write_text((ROOT / "scenarios" / "rp_computed_torque.yaml").read_text()
                                     .replace("robot: rp", "robot: ./arm"))
    assert "robot: ./arm" in (tmp_path / "s.yaml").read_text()
    code = main([str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "robot: " in err[0] and "manifest.json is damaged" in err[0]
    assert not (tmp_path / "out").exists()
