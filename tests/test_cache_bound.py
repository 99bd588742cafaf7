"""The compile cache's size bound (rrarm.model.cache_bound): least recently used entries go first,
the total ends within the bound, and an entry in use -- by this process or by another one -- is
never evicted.  No timing: the last use of an entry is the modification time of its .lock file,
set here explicitly.

    entries of known sizes and last uses, bound B      the oldest evicted until total <= B
    the newest entries                                 kept (the bound is met before them)
    an entry this process uses (held)                  kept although it is the oldest
    an entry another live process holds                kept; evicted once that process exits
    robots/ (rrarm-derive's output), bench/            never entries, never removed
    RRARM_CACHE_MAX_MB unset / a number / junk         1024 MB / that / one warning and 1024
    a build that overflows the bound                   evicts the least recently used
"""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rrarm.model import cache_bound, ccompile


def make_entry(root: Path, kind: str, key: str, size: int, used: float) -> Path:
    """An entry as ccompile leaves one: a library of ``size`` bytes, its record, its .lock whose
    modification time is the last use ``used``."""
    folder = root / kind / key
    folder.mkdir(parents=True)
    (folder / "lib.so").write_bytes(b"\0" * size)
    (folder / cache_bound.RECORD).write_text("{}")
    (folder / cache_bound.LOCK).write_text("")
    os.utime(folder / cache_bound.LOCK, (used, used))
    return folder


@pytest.fixture
def root(tmp_path, monkeypatch):
    """An empty cache root; this process holds nothing in it."""
    monkeypatch.setattr(cache_bound, "_held", {})
    return tmp_path / "rrarm"


def test_least_recently_used_go_first_until_within_the_bound(root):
    # last uses in an order unlike the keys' and the kinds' order
    sizes_uses = {("closed_loop", "a"): (4000, 50.0), ("function", "b"): (3000, 10.0),
                  ("native", "c"): (2000, 40.0), ("function_lib", "d"): (1000, 20.0), ("closed_loop", "e"): (500, 30.0)}
    folders = {k: make_entry(root, *k, size, used) for k, (size, used) in sizes_uses.items()}
    # With their 2-byte records: a 4002, b 3002, c 2002, d 1002, e 502, total 10510.  Bound 6000, by
    # last use: b (10) -> 7508, d (20) -> 6506, e (30) -> 6004, c (40) -> 4002 <= 6000; a (50) stays.
    evicted = cache_bound.enforce(root, bound=6000)
    assert [f.parent.name + "/" + f.name for f in evicted] == ["function/b", "function_lib/d", "closed_loop/e",
                                                                  "native/c"]
    assert [k for k, f in folders.items() if f.exists()] == [("closed_loop", "a")]
    assert sum(size for _, size, _ in cache_bound.entries(root)) <= 6000
    assert not [p for kind in root.iterdir() if kind.is_dir() for p in kind.iterdir()
                if p.name.startswith(cache_bound.EVICTING)], "a moved entry was left behind"


def test_within_the_bound_nothing_is_evicted(root):
    for k in range(3):
        make_entry(root, "closed_loop", f"k{k}", 100, float(k))
    assert cache_bound.enforce(root, bound=10_000) == []
    assert len(cache_bound.entries(root)) == 3


def test_the_bound_is_met_by_the_oldest_alone(root):
    """Broken variant of the order: evicting the newest first would remove 'new' here."""
    old = make_entry(root, "closed_loop", "old", 5000, 1.0)
    new = make_entry(root, "closed_loop", "new", 5000, 2.0)
    cache_bound.enforce(root, bound=6000)
    assert not old.exists() and new.exists()


def test_an_entry_this_process_uses_is_kept(root):
    used = make_entry(root, "closed_loop", "used", 5000, 1.0)        # the oldest
    other = make_entry(root, "closed_loop", "other", 5000, 2.0)
    assert cache_bound.hold(used)
    os.utime(used / cache_bound.LOCK, (1.0, 1.0))                    # still the oldest after the use
    cache_bound.enforce(root, bound=6000)
    assert used.exists() and not other.exists()


HOLDER = textwrap.dedent("""
    import sys, time
    from rrarm.model import cache_bound
    assert cache_bound.hold(sys.argv[1])
    print("held", flush=True)
    sys.stdin.readline()            # hold until told to exit
""")


def test_an_entry_another_process_uses_is_kept_until_it_exits(root):
    busy = make_entry(root, "closed_loop", "busy", 5000, 1.0)
    idle = make_entry(root, "closed_loop", "idle", 5000, 2.0)
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(busy)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        os.utime(busy / cache_bound.LOCK, (1.0, 1.0))
        cache_bound.enforce(root, bound=6000)
        assert busy.exists() and not idle.exists()
    finally:
        holder.communicate("\n", timeout=60)
    assert cache_bound.enforce(root, bound=0) == [busy] and not busy.exists()


def test_folders_that_are_not_entries_are_never_touched(root):
    derived = root / "robots" / "0123456789abcdef"
    derived.mkdir(parents=True)
    (derived / "manifest.json").write_text("{}")
    (derived / "rrarm_x_dynamics.c").write_bytes(b"\0" * 5000)
    bench = root / "bench" / "pinocchio-loop"
    bench.mkdir(parents=True)
    (bench / "loop").write_bytes(b"\0" * 5000)
    make_entry(root, "closed_loop", "k", 5000, 1.0)
    cache_bound.enforce(root, bound=0)
    assert (derived / "manifest.json").is_file() and (bench / "loop").is_file()
    assert not (root / "closed_loop" / "k").exists()


def test_the_bound_from_the_environment(monkeypatch):
    monkeypatch.setattr(cache_bound, "_warned", False)
    monkeypatch.delenv(cache_bound.MAX_MB_ENV, raising=False)
    assert cache_bound.max_bytes() == cache_bound.DEFAULT_MAX_MB * 2 ** 20 == 1024 * 2 ** 20
    monkeypatch.setenv(cache_bound.MAX_MB_ENV, "2.5")
    assert cache_bound.max_bytes() == 2.5 * 2 ** 20
    monkeypatch.setenv(cache_bound.MAX_MB_ENV, "0")
    assert cache_bound.max_bytes() == 0


@pytest.mark.parametrize("value", ["many", "-1", "nan", "1e3 MB"])
def test_a_bound_that_is_not_a_size_is_one_warning(monkeypatch, value):
    monkeypatch.setattr(cache_bound, "_warned", False)
    monkeypatch.setenv(cache_bound.MAX_MB_ENV, value)
    with pytest.warns(RuntimeWarning, match=f"{cache_bound.MAX_MB_ENV}=.*not a size in megabytes") as caught:
        assert cache_bound.max_bytes() == cache_bound.DEFAULT_MAX_MB * 2 ** 20
        assert cache_bound.max_bytes() == cache_bound.DEFAULT_MAX_MB * 2 ** 20
    assert len(caught) == 1


TINY_C = "double rrarm_tiny_{k}(double x) {{ return {k}.0 * x; }}\n"


def test_a_build_over_the_bound_evicts_the_least_recently_used(tmp_path, monkeypatch):
    """End to end through ccompile: three builds under a bound that holds two of them; the build
    evicts the entry used longest ago that this process does not use."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(cache_bound, "_held", {})
    root = ccompile.cache_root()
    stale = make_entry(root, "tiny", "stale", 30_000, 1.0)           # another process's, long unused
    first = ccompile.cached_library("tiny", "k1", "tiny.so", "h1", written={"tiny.c": TINY_C.format(k=1)})
    size = sum(s for f, s, _ in cache_bound.entries(root) if f == first.parent)
    monkeypatch.setenv(cache_bound.MAX_MB_ENV, str(2.5 * size / 2 ** 20))
    second = ccompile.cached_library("tiny", "k2", "tiny.so", "h2", written={"tiny.c": TINY_C.format(k=2)})
    assert not stale.exists(), "the stale entry was not evicted"
    assert first.is_file() and second.is_file(), "an entry this process uses was evicted"
    assert ccompile.verified(second, "k2", "h2")
