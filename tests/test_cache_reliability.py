"""Every cached compiled artifact is verified before it is loaded (rrarm.model.ccompile).

    truncated / junk / foreign library in the cache     rebuilt once, same numbers, no warning
    record missing, of another key, unreadable          rebuilt once, same numbers, no warning
    cache folder not usable (a file, read-only, ...)    built in a temporary folder, one warning
    not even a temporary folder                         uncompiled, one warning
    no C compiler                                       uncompiled, one warning for the whole run
    two first runs at once                              both exit 0 with the same numbers
    the build itself                                    library renamed before its record; one rebuild at most

The end-to-end cases run `import rrarm; RRArm().H(...)` and a 0.1 s scenario in a subprocess:
a SIGBUS from loading a truncated library is a failed test there, not a crashed pytest.  Every
subprocess gets its own XDG_CACHE_HOME under tmp_path.
"""
from __future__ import annotations

import itertools
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from rrarm.model import ccompile

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = {"pd": ROOT / "scenarios" / "pd.yaml", "ct": ROOT / "scenarios" / "computed_torque.yaml"}

# The arm's H and a short scenario, and what ran them, as one JSON line.  Warnings are left to the
# interpreter's default handling (stderr), as the CLI does.
PROBE = r"""
import json, sys
import rrarm, rrarm.model.ccompile as cc, rrarm.model.native as rn
H = rrarm.RRArm().H([0.1, 0.2]).tolist()
r = rrarm.simulate(rrarm.load_scenario(sys.argv[1]).with_horizon(0.1))
print(json.dumps({"H": H, "q": r.q.tolist(), "qd": r.qd.tolist(), "tau": r.tau.tolist(),
                  "backend": type(rn.native()).__name__,
                  "process_dir": None if cc._process_dir is None else str(cc._process_dir)}))
"""

# Makes every mkdir under $XDG_CACHE_HOME fail as in a read-only folder (root ignores chmod).
READ_ONLY = r"""
import os
_mkdir, _cache = os.mkdir, os.path.join(os.environ["XDG_CACHE_HOME"], "")
def _read_only_mkdir(path, *args, **kwargs):
    if os.path.join(os.fspath(path), "").startswith(_cache):
        raise PermissionError(13, "Permission denied (simulated read-only folder)", os.fspath(path))
    return _mkdir(path, *args, **kwargs)
os.mkdir = _read_only_mkdir
"""

# Makes the process's own temporary folder impossible (mkdtemp without dir=).
NO_TEMP = r"""
import tempfile
_mkdtemp = tempfile.mkdtemp
def _no_temp(suffix=None, prefix=None, dir=None):
    if dir is None:
        raise PermissionError(13, "Permission denied (simulated)", tempfile.gettempdir())
    return _mkdtemp(suffix, prefix, dir)
tempfile.mkdtemp = _no_temp
"""


def environment(cache: Path, **changes) -> dict:
    env = dict(os.environ, XDG_CACHE_HOME=str(cache))
    for k in ("PYTHONPATH", "RRARM_NO_COMPILE", "PYTHONWARNINGS"):
        env.pop(k, None)
    for k, v in changes.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = str(v)
    return env


def run(tmp_path: Path, cache: Path, scenario: str = "pd", prelude: str = "", **env_changes):
    """Run the probe in a fresh interpreter; (its JSON output, the warning lines of its stderr)."""
    cwd = tmp_path / "cwd"
    cwd.mkdir(exist_ok=True)
    proc = subprocess.run([sys.executable, "-c", prelude + PROBE, str(SCENARIOS[scenario])], cwd=cwd,
                          env=environment(cache, **env_changes), capture_output=True, text=True, timeout=600)
    return finish(proc.returncode, proc.stdout, proc.stderr)


def finish(returncode: int, stdout: str, stderr: str):
    assert returncode == 0, f"probe failed (exit {returncode}):\nstdout:\n{stdout}\nstderr:\n{stderr}"
    return json.loads(stdout.strip().splitlines()[-1]), warning_lines(stderr)


def warning_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if re.search(r"\w+Warning: ", line)]


def assert_same_numbers(out: dict, ref: dict):
    """Exact: a rebuild compiles the same sources with the same compiler to the same bytes."""
    for k in ("H", "q", "qd", "tau"):
        assert out[k] == ref[k], f"{k} differs from the clean run"


def native_lib(cache: Path) -> Path:
    (lib,) = (cache / "rrarm" / "native").glob("*/_rrarm_native*")
    return lib


def loop_lib(cache: Path, key: str) -> Path:
    return cache / "rrarm" / "closed_loop" / key / "rrarm_closed_loop.so"


def assert_rebuilt(lib: Path, clean_lib: Path, corrupted: bytes):
    """The library in place now is the clean build again, and its record vouches for it."""
    data = lib.read_bytes()
    assert data != corrupted, f"{lib} was not rebuilt"
    assert data == clean_lib.read_bytes(), f"the rebuilt {lib.name} differs from the clean build"
    assert ccompile.verified(lib, lib.parent.name, json.loads((lib.parent / ccompile.RECORD).read_text())["sources_sha256"])


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """A cache built from scratch by a pd and a computed-torque run, and their numbers."""
    tmp = tmp_path_factory.mktemp("clean")
    cache = tmp / "cache"
    pd, warnings = run(tmp, cache, "pd")
    assert warnings == [] and pd["backend"] == "LazyBinding", warnings
    (pd_key,) = [p.name for p in (cache / "rrarm" / "closed_loop").iterdir()]
    ct, warnings = run(tmp, cache, "ct")
    assert warnings == []
    (ct_key,) = [p.name for p in (cache / "rrarm" / "closed_loop").iterdir() if p.name != pd_key]
    return SimpleNamespace(cache=cache, pd=pd, ct=ct, pd_key=pd_key, ct_key=ct_key)


@pytest.fixture
def cache(tmp_path, clean):
    """A private copy of the clean cache, to corrupt."""
    shutil.copytree(clean.cache, tmp_path / "cache", symlinks=True)
    return tmp_path / "cache"


def corrupt(lib: Path, how: str) -> bytes:
    data = lib.read_bytes()
    bad = data[: len(data) // 2] if how == "truncated" else b"\x7fELF junk" + os.urandom(4096)
    lib.write_bytes(bad)
    return bad


# -- a corrupted library is rebuilt before it is loaded -------------------------------------------
@pytest.mark.parametrize("how", ["truncated", "junk"])
@pytest.mark.parametrize("which", ["native", "closed_loop"])
def test_corrupted_library_is_rebuilt(tmp_path, clean, cache, which, how):
    """Truncated, the native extension used to kill the process with SIGBUS in the dynamic loader;
    junk in the closed-loop folder gave a traceback on every later run."""
    lib = native_lib(cache) if which == "native" else loop_lib(cache, clean.pd_key)
    bad = corrupt(lib, how)
    out, warnings = run(tmp_path, cache, "pd")
    assert warnings == [], warnings
    assert out["backend"] == "LazyBinding" and out["process_dir"] is None
    assert_same_numbers(out, clean.pd)
    assert_rebuilt(lib, native_lib(clean.cache) if which == "native" else loop_lib(clean.cache, clean.pd_key), bad)


@pytest.mark.parametrize("with_record", [False, True], ids=["library", "library+record"])
def test_library_copied_from_another_key_folder_is_rebuilt(tmp_path, clean, cache, with_record):
    """The computed-torque loop's library in the pd loop's folder used to run silently: exit 0
    with the other scenario's numbers."""
    src, dst = loop_lib(cache, clean.ct_key), loop_lib(cache, clean.pd_key)
    shutil.copy(src, dst)
    if with_record:
        shutil.copy(src.parent / ccompile.RECORD, dst.parent / ccompile.RECORD)
    out, warnings = run(tmp_path, cache, "pd")
    assert warnings == [], warnings
    assert_same_numbers(out, clean.pd)
    assert out["q"] != clean.ct["q"]
    assert_rebuilt(dst, loop_lib(clean.cache, clean.pd_key), src.read_bytes())


@pytest.mark.parametrize("record", ["missing", "other_key", "other_sources", "unreadable"])
def test_native_record_mismatch_is_rebuilt(tmp_path, clean, cache, record):
    """A library whose record is missing (a cache from before the records), names another key or
    other sources, or is not JSON, is not trusted even if the library itself is intact."""
    lib = native_lib(cache)
    path = lib.parent / ccompile.RECORD
    data = json.loads(path.read_text())
    if record == "missing":
        path.unlink()
    elif record == "unreadable":
        path.write_text("{not json")
    else:
        data["key" if record == "other_key" else "sources_sha256"] = "0" * 16
        path.write_text(json.dumps(data))
    before = lib.stat().st_ino
    out, warnings = run(tmp_path, cache, "pd")
    assert warnings == [], warnings
    assert_same_numbers(out, clean.pd)
    assert lib.stat().st_ino != before, "the library was not rebuilt"
    assert json.loads(path.read_text()) == json.loads((native_lib(clean.cache).parent / ccompile.RECORD).read_text())


def test_verified_cache_is_reused_without_a_compiler(tmp_path, clean, cache):
    """The check passes an intact cache: no rebuild (a second process has no compiler), no warning."""
    libs = [native_lib(cache), loop_lib(cache, clean.pd_key)]
    stamps = [(p.stat().st_ino, p.stat().st_mtime_ns) for p in libs]
    out, warnings = run(tmp_path, cache, "pd", CC="/nonexistent/cc")
    assert warnings == [], warnings
    assert out["backend"] == "LazyBinding"
    assert_same_numbers(out, clean.pd)
    assert [(p.stat().st_ino, p.stat().st_mtime_ns) for p in libs] == stamps


# -- an unusable cache folder ---------------------------------------------------------------------
def read_only_case(tmp_path: Path) -> tuple[Path, str]:
    cache = tmp_path / "read_only"
    cache.mkdir()
    if os.geteuid() != 0:
        cache.chmod(0o555)
        return cache, ""
    return cache, READ_ONLY      # root writes through chmod: simulate the refusal


@pytest.mark.parametrize("case", ["file", "below_a_file", "read_only"])
def test_unusable_cache_builds_in_a_temporary_folder(tmp_path, clean, case):
    if case == "read_only":
        cache, prelude = read_only_case(tmp_path)
    else:
        (tmp_path / "a_file").write_text("not a folder")
        cache, prelude = tmp_path / "a_file" / ("sub" if case == "below_a_file" else ""), ""
    try:
        out, warnings = run(tmp_path, cache, "pd", prelude)
    finally:
        if case == "read_only":
            cache.chmod(0o755)
    assert len(warnings) == 1, warnings
    assert "is not usable" in warnings[0] and "temporary folder" in warnings[0] and "XDG_CACHE_HOME" in warnings[0]
    assert out["backend"] == "LazyBinding"
    assert_same_numbers(out, clean.pd)
    assert out["process_dir"] and not Path(out["process_dir"]).exists(), "the temporary folder was not removed at exit"
    if case == "read_only":
        assert list(cache.iterdir()) == []


def test_no_usable_folder_at_all_runs_uncompiled(tmp_path, clean):
    (tmp_path / "a_file").write_text("not a folder")
    out, warnings = run(tmp_path, tmp_path / "a_file", "pd", NO_TEMP)
    assert len(warnings) == 1, warnings
    assert "could not be compiled" in warnings[0], warnings[0]
    assert out["backend"] == "SerializedFunctions"
    for k in ("H", "q", "qd", "tau"):
        np.testing.assert_allclose(out[k], clean.pd[k], rtol=1e-12, atol=1e-12, err_msg=k)


# -- no compiler ----------------------------------------------------------------------------------
@pytest.mark.parametrize("how", ["CC", "PATH"])
def test_missing_compiler_warns_once_per_run(tmp_path, clean, how):
    """The dynamics binding and the closed loop both fall back; the user hears it once."""
    empty = tmp_path / "empty_bin"
    empty.mkdir()
    env = {"CC": "/nonexistent/cc"} if how == "CC" else {"CC": None, "PATH": str(empty)}
    out, warnings = run(tmp_path, tmp_path / "cache", "pd", **env)
    assert len(warnings) == 1, warnings
    assert "could not be compiled" in warnings[0], warnings[0]
    assert out["backend"] == "SerializedFunctions"
    for k in ("H", "q", "qd", "tau"):
        np.testing.assert_allclose(out[k], clean.pd[k], rtol=1e-12, atol=1e-12, err_msg=k)


# -- concurrency ----------------------------------------------------------------------------------
def test_concurrent_first_runs(tmp_path, clean):
    cache = tmp_path / "cache"
    (tmp_path / "cwd").mkdir()
    procs = [subprocess.Popen([sys.executable, "-c", PROBE, str(SCENARIOS["pd"])], cwd=tmp_path / "cwd",
                              env=environment(cache), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    for proc in procs:
        stdout, stderr = proc.communicate(timeout=600)
        out, warnings = finish(proc.returncode, stdout, stderr)
        assert warnings == [], warnings
        assert_same_numbers(out, clean.pd)
    for lib in (native_lib(cache), loop_lib(cache, clean.pd_key)):
        record = json.loads((lib.parent / ccompile.RECORD).read_text())
        assert ccompile.verified(lib, lib.parent.name, record["sources_sha256"])
        assert not [p for p in lib.parent.iterdir() if p.name.startswith(".build-")]


# -- the build, in-process on a tiny library -----------------------------------------------------
TINY_C = "double rrarm_tiny(double x) { return 2.0 * x; }\n"


@pytest.fixture
def tiny(tmp_path, monkeypatch):
    """cached_library on a one-function C file in a private cache; fresh warn-once state."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(ccompile, "_warned", set())
    monkeypatch.setattr(ccompile, "_process_dir", None)
    return lambda: ccompile.cached_library("tiny", "k1", "tiny.so", "h1", written={"tiny.c": TINY_C})


def test_record_is_renamed_after_its_library(tiny, monkeypatch):
    order = []
    real = os.replace

    def replace(src, dst):
        order.append(Path(dst).name)
        real(src, dst)
    monkeypatch.setattr(os, "replace", replace)
    lib = tiny()
    assert order == ["tiny.c", "tiny.so", ccompile.RECORD]
    record = json.loads((lib.parent / ccompile.RECORD).read_text())
    assert record["sha256"] == ccompile.sha256_file(lib) and record["key"] == "k1" == lib.parent.name
    assert record["sources_sha256"] == "h1" and record["command"][0] == shutil.which(ccompile.compiler())


def test_record_of_another_library_is_refused(tiny, tmp_path):
    lib = tiny()
    assert ccompile.verified(lib, "k1", "h1")
    assert not ccompile.verified(lib, "k1", "other sources")
    assert not ccompile.verified(lib, "other key", "h1")
    lib.write_bytes(lib.read_bytes() + b"\0")       # another library under the same record
    assert not ccompile.verified(lib, "k1", "h1")
    assert tiny() == lib and ccompile.verified(lib, "k1", "h1")


def test_rebuild_happens_once(tiny, monkeypatch):
    """If even a fresh build does not verify, give up (the caller falls back), do not loop."""
    builds = []
    real = ccompile._compile
    monkeypatch.setattr(ccompile, "_compile", lambda *a, **k: builds.append(1) or real(*a, **k))
    digests = itertools.count()          # every hash differs: no build ever matches its record
    monkeypatch.setattr(ccompile, "sha256_file", lambda path: str(next(digests)))
    with pytest.raises(ccompile.CompilerError, match="does not match its record"):
        tiny()
    assert len(builds) == 1


def test_warnings_are_issued_once(tiny, monkeypatch, tmp_path):
    (tmp_path / "a_file").write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "a_file"))
    with pytest.warns(RuntimeWarning) as caught:
        first, second = tiny(), tiny()
        ccompile.warn_no_compiler("reason 1")
        ccompile.warn_no_compiler("reason 2")
    messages = [str(w.message) for w in caught]
    assert len(messages) == 2 and "XDG_CACHE_HOME" in messages[0] and "reason 1" in messages[1], messages
    assert first == second and first.is_relative_to(ccompile._process_dir)
