"""Build C sources into shared libraries in the per-user cache, and verify each one before it is loaded.

Cache layout: $XDG_CACHE_HOME/rrarm/<kind>/<key>/ (default ~/.cache) holds one library and its
record build.json: the library's sha256, the key, the hash of the sources it was built from and
the compiler command.  A cached library is loaded only if its bytes hash to the record's sha256
and the record names the expected key and sources.  The check must come before dlopen: a
truncated shared library can SIGBUS inside the dynamic loader, and a library copied from another
key folder would silently compute something else.  A library that fails the check is rebuilt
once, in place.

Builds are atomic: compiled in a temporary folder beside the target, then renamed, the library
first and its record second.  A record therefore never names a library that is not in place yet;
a reader that sees a library and a record from two different builds gets a hash mismatch and
rebuilds.  One process builds an entry at a time (an exclusive flock on its .build.lock): the
others wait, then find it built, so each library is compiled once however many processes (a
second rrarm-sim, pytest-xdist workers) want it at once.  (Builds are reproducible -- the same
sources and compiler give the same bytes, checked with gcc.)

A cache that cannot be written (XDG_CACHE_HOME is a file, a read-only folder, ...) is replaced by
a temporary folder of the process, removed at exit, with one warning.

The cache is bounded in size, least recently used entries evicted, never one in use by a live
process (rrarm.model.cache_bound).  A build says on stderr what it compiles and why, in one line
(``what`` of cached_library): a first run that compiles for seconds is never silent.
"""
from __future__ import annotations

import atexit
import fcntl
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import warnings
from contextlib import contextmanager
from pathlib import Path

from rrarm.model import cache_bound

# -O3 without -ffast-math: results stay bit-comparable with CasADi's own evaluation.
CFLAGS = ("-O3", "-fPIC", "-shared", "-Wall", "-Werror")
RECORD = cache_bound.RECORD
# Held exclusively while one process builds an entry (cache_bound.LOCK is the shared in-use lock).
BUILD_LOCK = ".build.lock"


class CompilerError(RuntimeError):
    """No C compiler, the compiler rejected the generated code, or nowhere to build."""


def cache_root() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rrarm"


def compiler() -> str:
    cc = os.environ.get("CC") or "cc"
    if shutil.which(cc) is None:
        raise CompilerError(f"C compiler '{cc}' not found (set CC)")
    return cc


# -- one warning per topic and process --------------------------------------------------------
# The dynamics binding and every closed loop of a run hit the same missing compiler (or the same
# unusable cache); the user needs to hear it once.
_warned: set[str] = set()


def _warn_once(topic: str, message: str) -> None:
    if topic not in _warned:
        _warned.add(topic)
        warnings.warn(message, RuntimeWarning, stacklevel=4)


def warn_no_compiler(reason: str) -> None:
    """The process's one warning that generated C runs uncompiled (shared by the dynamics
    binding and the closed loops)."""
    _warn_once("uncompiled", f"rrarm: the generated C could not be compiled ({reason}); running "
                             "uncompiled, on CasADi's serialized functions (slow)")


# -- records ----------------------------------------------------------------------------------
def sha256_file(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def verified(lib: Path, key: str, sources_hash: str) -> bool:
    """True iff ``lib`` is exactly the library its folder's record vouches for, built for ``key``
    from the sources hashing to ``sources_hash``.  The record is read before the library: the
    writer renames them in the opposite order."""
    try:
        record = json.loads((lib.parent / RECORD).read_text())
        return (isinstance(record, dict) and record.get("library") == lib.name
                and record.get("key") == key == lib.parent.name
                and record.get("sources_sha256") == sources_hash
                and record.get("sha256") == sha256_file(lib))
    except (OSError, ValueError):
        return False


# -- building -----------------------------------------------------------------------------------
def build_shared_library(sources: list[Path], target: Path, include_dirs=(), flags=CFLAGS) -> Path:
    """Compile ``sources`` into ``target`` (atomically), without cache or record; return ``target``."""
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        tmp_target = Path(tmp) / target.name
        _compile(compiler(), sources, tmp_target, include_dirs, flags)
        os.replace(tmp_target, target)
    return target


def _compile(cc: str, sources, output, include_dirs, flags, cwd=None) -> list[str]:
    # Libraries (-l...) after the sources: with --as-needed a library named before the objects
    # that use it is dropped.  An object file (-c) links nothing.
    libs = [f for f in flags if f.startswith("-l")]
    opts = [f for f in flags if not f.startswith("-l")]
    link = [] if "-c" in opts else [*libs, "-lm"]
    cmd = [cc, *opts, *(f"-I{d}" for d in include_dirs), *map(str, sources), "-o", str(output), *link]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if proc.returncode != 0:
        raise CompilerError(f"compiling generated C failed:\n{' '.join(cmd)}\n{proc.stderr}")
    return cmd


def find_library(kind: str, key: str, name: str, sources_hash: str) -> Path | None:
    """The verified library ``<cache>/<kind>/<key>/<name>`` (or in this process's fallback
    folder) if one is in place, else None; never builds.  A caller that finds none builds its
    sources and calls cached_library with the same key and hash."""
    for root in (cache_root(), _process_dir):
        if root is None or not (root / kind / key / RECORD).is_file():
            continue
        # Held before it is checked: from now on no other process evicts it (cache_bound).
        if cache_bound.hold(root / kind / key) and verified(root / kind / key / name, key, sources_hash):
            return root / kind / key / name
    return None


def cached_library(kind: str, key: str, name: str, sources_hash: str, sources=(), written=None,
                   include_dirs=(), flags=CFLAGS, objects=(), what: str | None = None) -> Path:
    """The verified library ``<cache>/<kind>/<key>/<name>``, built first if it is missing or fails
    its check.  ``sources`` are compiled from where they are; ``written`` ({file name: text}) are
    written into the build folder first and kept beside the library; ``objects`` (verified object
    files, see cached_object) are linked in.  ``sources_hash`` identifies all of them (and the
    record stores it).  ``what`` names the build in the line announcing it (None: announced by
    the caller, or not at all).  Raises CompilerError when nothing can be built."""
    lib = cache_root() / kind / key / name
    present = (lib.parent / RECORD).is_file()
    if present and cache_bound.hold(lib.parent) and verified(lib, key, sources_hash):
        return lib
    # Checked before touching the file system: without a compiler there is nothing to rebuild.
    job = dict(name=name, key=key, sources_hash=sources_hash, cc=shutil.which(compiler()), sources=sources,
               written=written or {}, include_dirs=include_dirs, flags=flags, objects=objects)
    try:
        try:
            built = _locked_build(lib, kind, what, job)
        except FileNotFoundError:
            built = _locked_build(lib, kind, what, job)      # the folder was evicted under the build: once more
    except OSError as exc:
        folder = _process_folder(exc) / kind / key
    else:
        try:
            cache_bound.enforce(cache_root())
        except OSError:
            pass                                   # the bound is kept at a later build
        return built
    if verified(folder / name, key, sources_hash):
        return folder / name
    _announce_job(kind, what, job)
    try:
        return _build(folder, **job)
    except OSError as exc:
        raise CompilerError(f"building in {folder} failed ({exc})") from exc


def cached_object(kind: str, key: str, name: str, sources_hash: str, written, include_dirs=(),
                  flags=CFLAGS, what: str | None = None) -> Path:
    """As cached_library, for an object file ``name`` compiled from ``written`` (flags: without
    -shared, with -c), to be linked into libraries by cached_library(objects=...)."""
    flags = (*(f for f in flags if f != "-shared"), "-c")
    return cached_library(kind, key, name, sources_hash, written=written, include_dirs=include_dirs,
                          flags=flags, what=what)


# -- what is being compiled, on stderr ----------------------------------------------------------------
def reason(kind: str, key: str, first: str = "first use") -> str:
    """Why the entry <kind>/<key> is being built: a first use, or a cached copy that failed its check."""
    return "the cached copy failed its check" if (cache_root() / kind / key / RECORD).is_file() else first


# C of this size and more takes gcc about two seconds or longer (-O3; a PUMA 560 regressor, 120 kB:
# 1.9 s): such a build is announced, a smaller one (a planar robot's loop, 70-80 kB: 0.8 s) is not.
ANNOUNCE_BYTES = 128 * 1024


def announce(what: str, why: str, size: int) -> None:
    """One line on stderr, for a build of ``size`` bytes of C of at least ANNOUNCE_BYTES: what is
    compiled and why (a first use, or a cached copy that failed its check).  Printed whether or
    not stderr is a terminal: a log of a first run says where its seconds went."""
    if size >= ANNOUNCE_BYTES:
        print(f"rrarm: compiling {what} ({why}; cached in {cache_root()})", file=sys.stderr, flush=True)


@contextmanager
def compiling(what: str):
    """On a terminal, a transient spinner with the elapsed time while ``what`` compiles (the line of
    announce() stays); elsewhere nothing."""
    stream = sys.stderr
    if not (hasattr(stream, "isatty") and stream.isatty()):
        yield
        return
    from rich.console import Console
    from rich.markup import escape
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn
    with Progress(SpinnerColumn(), TextColumn(f"compiling {escape(what)}"), TimeElapsedColumn(),
                  console=Console(file=stream), transient=True) as bar:
        bar.add_task(what, total=None)
        yield


def _locked_build(lib: Path, kind: str, what: str | None, job: dict) -> Path:
    """Build ``lib`` under its folder's build lock: one process builds, the others wait and then
    find it built (a second rrarm-sim, a test worker), so each library is compiled once however
    many processes want it at the same time.  The entry is held (cache_bound.hold, a shared lock
    on another file) before the wait: no process evicts it meanwhile."""
    folder = lib.parent
    folder.mkdir(parents=True, exist_ok=True)
    cache_bound.hold(folder)
    with _build_lock(folder):
        if verified(lib, job["key"], job["sources_hash"]):
            return lib
        _announce_job(kind, what, job)
        return _build(folder, **job)


def _announce_job(kind: str, what: str | None, job: dict) -> None:
    if what is not None:
        size = sum(len(t) for t in job["written"].values()) + sum(os.path.getsize(f) for f in job["sources"])
        announce(what, reason(kind, job["key"]), size)


@contextmanager
def _build_lock(folder: Path):
    """An exclusive flock on ``folder/BUILD_LOCK`` while the library is built.  The lock file
    stays (empty; unlinking it would let a waiter lock a file that no longer has the path)."""
    fd = os.open(folder / BUILD_LOCK, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)              # releases the lock


def _build(folder: Path, name, key, sources_hash, cc, sources, written, include_dirs, flags, objects=()) -> Path:
    """Compile into a temporary folder inside ``folder``, then rename the written sources, the
    library and its record into place, in that order.  A stale library or record is replaced,
    never deleted first: a concurrent reader must not find the library missing.  The entry is
    held (cache_bound) from before the build: no other process evicts it meanwhile."""
    folder.mkdir(parents=True, exist_ok=True)
    cache_bound.hold(folder)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
        tmp = Path(tmp)
        for fname, text in written.items():
            (tmp / fname).write_text(text)
        # Run inside the build folder on relative names, so that neither the library nor the
        # recorded command depends on the folder's random name (builds stay byte-identical).
        # Objects are named by their absolute paths (the cache's own layout, not random).
        cmd = _compile(cc, [*map(os.path.abspath, sources), *written, *map(os.path.abspath, objects)], name,
                       [os.path.abspath(d) for d in include_dirs], flags, cwd=tmp)
        record = {"library": name, "key": key, "sources_sha256": sources_hash,
                  "sha256": sha256_file(tmp / name), "command": cmd}
        (tmp / RECORD).write_text(json.dumps(record, indent=1) + "\n")
        for fname in written:
            os.replace(tmp / fname, folder / fname)
        os.replace(tmp / name, folder / name)
        os.replace(tmp / RECORD, folder / RECORD)
    # No fsync needed: a library left truncated by a crash fails this same check at the next load.
    if not verified(folder / name, key, sources_hash):
        raise CompilerError(f"{folder / name} does not match its record right after being built "
                            "(changed by another process?)")
    return folder / name


# -- the fallback folder --------------------------------------------------------------------------
_process_dir: Path | None = None


def _process_folder(reason: OSError) -> Path:
    """This process's temporary build folder (made on first need, removed at exit), announced by
    one warning.  Raises CompilerError if not even that can be made."""
    global _process_dir
    if _process_dir is None:
        try:
            path = Path(tempfile.mkdtemp(prefix="rrarm-"))
        except OSError as exc:
            raise CompilerError(f"cache folder {cache_root()} is not usable ({reason}) and neither is a "
                                f"temporary folder ({exc})") from exc
        atexit.register(_remove, path, os.getpid())
        _process_dir = path
        _warn_once("cache", f"rrarm: cache folder {cache_root()} is not usable ({reason}); building in a "
                            "temporary folder for this process; set XDG_CACHE_HOME to a writable folder")
    return _process_dir


def _remove(path: Path, owner: int) -> None:
    if os.getpid() == owner:        # a forked child exiting must not remove its parent's libraries
        shutil.rmtree(path, ignore_errors=True)
