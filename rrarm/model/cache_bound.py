"""The compile cache's size bound: the least recently used entries are evicted (README, "The
compile cache").

An entry is a folder <cache>/<kind>/<key>/ holding a build record (rrarm.model.ccompile): one
library or object file, its record, the sources kept beside it.  Nothing else under the cache is
an entry -- the robots rrarm-derive wrote (robots/), the benchmarks' builds (bench/) -- and
nothing else is ever removed.

    RRARM_CACHE_MAX_MB    the bound, in megabytes (default 1024; 0 keeps only what is in use)

Every process that verifies or builds an entry holds a shared lock (flock) on the entry's
``.lock`` file until it exits, and a use touches that file's modification time (the "last use"
the order of eviction follows).  An evictor takes the exclusive lock without waiting before it
moves an entry away, so an entry in use by a live process -- this one or any other: a library
loaded, an object file being linked, a build under way -- is never evicted, whatever its age;
the cache may then stay above the bound until those processes exit.  An evicted entry is first
renamed (atomically) out of its key's place, then deleted: a reader finds the library complete
or not at all, and rebuilds it.  Eviction runs after each build, by one process at a time.
"""
from __future__ import annotations

import fcntl
import os
import shutil
import uuid
import warnings
from pathlib import Path

MAX_MB_ENV = "RRARM_CACHE_MAX_MB"
DEFAULT_MAX_MB = 1024
LOCK = ".lock"
RECORD = "build.json"             # rrarm.model.ccompile.RECORD
EVICTING = ".evicting-"           # an entry moved out of its place, being deleted

_held: dict[Path, int] = {}       # entry folder -> fd of its .lock, held shared until exit
_warned = False


def max_bytes() -> float:
    """The bound from RRARM_CACHE_MAX_MB (default 1024 MB); a value that is not a non-negative
    number is reported once and the default used."""
    global _warned
    text = os.environ.get(MAX_MB_ENV, "").strip()
    if not text:
        return DEFAULT_MAX_MB * 2 ** 20
    try:
        mb = float(text)
        if not mb >= 0:               # also refuses NaN
            raise ValueError
    except ValueError:
        if not _warned:
            _warned = True
            warnings.warn(f"rrarm: {MAX_MB_ENV}={text!r} is not a size in megabytes (a number >= 0); "
                          f"using {DEFAULT_MAX_MB}", RuntimeWarning, stacklevel=3)
        return DEFAULT_MAX_MB * 2 ** 20
    return mb * 2 ** 20


# -- use: a shared lock per entry, held until the process exits --------------------------------------
def hold(folder: Path) -> bool:
    """Mark the entry ``folder`` as used now and in use by this process (a shared lock kept until
    exit).  False if the folder does not exist (evicted, or never built)."""
    folder = Path(folder)
    fd = _held.get(folder)
    if fd is not None:
        _touch(fd)
        return True
    for _ in range(3):
        try:
            fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except (FileNotFoundError, NotADirectoryError):
            return False
        except OSError:
            return folder.is_dir()    # no lock file (out of descriptors, read-only): used, but unprotected
        try:
            fcntl.flock(fd, fcntl.LOCK_SH)
        except OSError:
            pass                      # a file system without flock: used, but unprotected
        # An evictor may have moved the folder away between the open and the lock: then the lock
        # is on the moved file, and the entry's place is empty (or rebuilt by someone else).
        try:
            same = os.stat(folder / LOCK).st_ino == os.fstat(fd).st_ino
        except OSError:
            same = False
        if same:
            _touch(fd)
            _held[folder] = fd
            return True
        os.close(fd)
    return False


def held() -> frozenset:
    """The entries this process uses (they are never evicted while it runs)."""
    return frozenset(_held)


def _touch(fd: int) -> None:
    try:
        os.utime(fd)
    except OSError:
        pass


# -- eviction ---------------------------------------------------------------------------------------
def entries(root: Path) -> list[tuple[Path, int, float]]:
    """(folder, bytes, last use) of every entry under the cache root ``root``, and of entries
    left half-deleted (last use 0: they go first)."""
    found = []
    try:
        kinds = [k for k in Path(root).iterdir() if k.is_dir() and not k.is_symlink()]
    except OSError:
        return found
    for kind in kinds:
        try:
            folders = [f for f in kind.iterdir() if f.is_dir() and not f.is_symlink()]
        except OSError:
            continue
        for folder in folders:
            if folder.name.startswith(EVICTING):
                found.append((folder, _size(folder), 0.0))
                continue
            stamp = next((folder / n for n in (LOCK, RECORD) if (folder / n).is_file()), None)
            if stamp is None:
                continue              # not an entry (robots/<hash>/, bench/<name>/, ...)
            try:
                found.append((folder, _size(folder), stamp.stat().st_mtime))
            except OSError:
                continue
    return found


def _size(folder: Path) -> int:
    total = 0
    for base, _dirs, files in os.walk(folder):
        for name in files:
            try:
                total += os.lstat(os.path.join(base, name)).st_size
            except OSError:
                pass
    return total


def enforce(root: Path, bound: float | None = None) -> list[Path]:
    """Evict least recently used entries under ``root`` until their total is within ``bound``
    (default max_bytes()), skipping every entry in use; the evicted folders.  Does nothing while
    another process is evicting."""
    bound = max_bytes() if bound is None else bound
    found = entries(root)
    total = sum(size for _, size, _ in found)
    if total <= bound:
        return []
    try:
        guard = os.open(Path(root) / ".evict.lock", os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError:
        return []
    evicted = []
    try:
        try:
            fcntl.flock(guard, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return []                 # another process is evicting (or no flock here: do nothing)
        for folder, size, _ in sorted(found, key=lambda e: (e[2], str(e[0]))):
            if total <= bound:
                break
            if folder in _held:
                continue
            if folder.name.startswith(EVICTING):
                shutil.rmtree(folder, ignore_errors=True)      # left by an evictor that died
            elif not _evict(folder):
                continue
            evicted.append(folder)
            total -= size
    finally:
        os.close(guard)
    return evicted


def _evict(folder: Path) -> bool:
    """Move the entry out of its place and delete it, if no process uses it; True if it did."""
    try:
        fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError:
        return False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False              # in use
        moved = folder.with_name(f"{EVICTING}{folder.name}-{uuid.uuid4().hex[:8]}")
        try:
            os.rename(folder, moved)
        except OSError:
            return False
        shutil.rmtree(moved, ignore_errors=True)
        return True
    finally:
        os.close(fd)
