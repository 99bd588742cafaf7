"""The output folder of rrarm's tools (rrarm-sim and rrarm-sweep: run folders; rrarm-export: export folders; rrarm-derive: robot
folders): where they may write, and how a new folder replaces an old one without ever deleting a
file that rrarm did not write.

Every folder holds a marker, `.rrarm-run`, a small JSON file naming the tool, its version and
the files it wrote.  An existing folder is replaced only when it is recognisably the same tool's
folder (its marker, and no file beyond those it lists) or empty: a run never replaces a robot
folder, nor a robot a run.  The run is written into a
hidden folder `.NAME.XXXXXXXX/run` beside the target and swapped into place at the end, under
a lock `.NAME.rrarm-lock` in the same parent folder, so that two writers of the same target
follow one another; the lock file holds LOCK_MARKER and is removed on release.  A file of that name
that rrarm did not write (other content, a folder) is refused before any work, never deleted.
"""
from __future__ import annotations

import ctypes
import errno
import fcntl
import importlib.metadata
import json
import os
import shutil
import tempfile
from contextlib import contextmanager, nullcontext
from pathlib import Path

from rrfiles.interrupts import signals_deferred

MARKER = ".rrarm-run"
RUN_TOOL = "rrarm-sim"          # the marker's tool of run folders (rrarm-sim and rrarm-sweep)
ROBOT_TOOL = "rrarm-derive"     # ... of generated robot folders
# the tools whose folders are run folders of one another: either may replace the other's
RUN_TOOLS = (RUN_TOOL, "rrarm-export", "rrarm-identify")


class OutDirError(Exception):
    """The output folder may not be used; the message is one line naming it."""


def resolve_target(raw: str, shown: str, tool: str = RUN_TOOL, protected=()) -> Path:
    """The absolute folder that `--out raw` names, or OutDirError before any work is done.
    Refused: "", the current folder or any parent of it (".", ".."), the home folder or a parent
    of it, the root, an existing file, a symbolic link of any kind (replacing a link would either
    turn it into a folder or write into a folder the user did not name), a folder inside one of
    the ``protected`` folders (an installed package) or above one, and an existing folder that
    is not ``tool``'s own (check_replaceable)."""
    if raw == "":
        raise OutDirError('"" is not a folder name')
    given = Path(raw)
    if given.is_symlink():
        dangling = "" if given.exists() else "dangling "
        raise OutDirError(f"{shown} is a {dangling}symbolic link (to {os.readlink(given)}); "
                          f"{tool} does not write through links: name the folder itself")
    # Links higher up the path are resolved; the last part stays the name that is replaced.
    target = given.resolve() if given.name in ("", "..") else given.parent.resolve() / given.name
    cwd = Path.cwd().resolve()
    if target.parent == target:
        raise OutDirError(f"{shown} is the root of the file system")
    if target == cwd or target in cwd.parents:
        raise OutDirError(f"{shown} is the current folder or a parent of it; name a folder of its own")
    home = _home()
    if home is not None and (target == home or target in home.parents):
        raise OutDirError(f"{shown} is the home folder or a parent of it; name a folder of its own")
    for folder in protected:
        folder = Path(folder).resolve()
        if target == folder or folder in target.parents or target in folder.parents:
            raise OutDirError(f"{shown} is inside {folder} (or holds it), which {tool} does not write into; "
                              "name a folder of your own")
    check_replaceable(target, shown, tool)
    lock = lock_path(target)
    if os.path.lexists(lock) and not _is_our_lock(lock):
        raise OutDirError(f"{lock} exists and was not written by {tool}; remove it or choose another folder")
    return target


LOCK_MARKER = b"rrarm output lock\n"
_OLD_LOCK_MARKER = b"rrarm-sim output lock\n"     # written by rrarm-sim before rrarm-derive shared the lock


def lock_path(target: Path) -> Path:
    return target.with_name(f".{target.name}.rrarm-lock")


def _is_our_lock(path: Path) -> bool:
    """An rrarm lock: a regular file, empty (just created by another run) or holding the marker."""
    try:
        if path.is_symlink() or not path.is_file():
            return False
        with open(path, "rb") as fh:
            return fh.read(len(_OLD_LOCK_MARKER) + 1) in (b"", LOCK_MARKER, _OLD_LOCK_MARKER)
    except OSError:
        return False


def check_replaceable(target: Path, shown: str, tool: str = RUN_TOOL) -> None:
    """OutDirError unless `target` is absent, an empty folder, or a folder of ``tool``'s."""
    if target.is_symlink() or (target.exists() and not target.is_dir()):
        raise OutDirError(f"{shown} exists and is not a folder")
    if foreign := foreign_files(target, tool):
        raise _foreign_error(shown, foreign, tool, marker_tool(target))


def marker_tool(folder: Path) -> str | None:
    """The tool named by the folder's marker, or None (no marker, or an unreadable one)."""
    try:
        tool = json.loads((folder / MARKER).read_text()).get("tool")
    except (OSError, ValueError, AttributeError):
        return None
    return tool if isinstance(tool, str) else None


def _foreign_error(shown: str, foreign: list[str], tool: str, owner: str | None = None) -> OutDirError:
    names = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
    if owner is not None and owner != tool:
        return OutDirError(f"{shown} is a folder of {owner} ({names}), which {tool} does not replace; "
                           "choose another folder")
    return OutDirError(f"{shown} exists and holds files rrarm did not write ({names}); "
                       "choose another folder or remove them")


def foreign_files(folder: Path, tool: str = RUN_TOOL) -> list[str]:
    """Sorted relative paths in `folder` that its marker does not list (every entry when the
    marker is missing, unreadable or another tool's); [] for a missing or empty folder."""
    if not folder.is_dir():
        return []
    try:
        marker = json.loads((folder / MARKER).read_text())
        listed = set(marker["files"]) if _same_kind(marker.get("tool"), tool) else None
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        listed = None
    if listed is None:
        return sorted(os.listdir(folder))
    foreign = []
    for root, dirs, files in os.walk(folder):
        rel = Path(root).relative_to(folder)
        links = [d for d in dirs if os.path.islink(os.path.join(root, d))]   # not walked into
        foreign += [(rel / f).as_posix() for f in files + links if (rel / f).as_posix() not in listed]
    return sorted(f for f in foreign if f != MARKER)


def write_marker(folder: Path, tool: str = RUN_TOOL, **fields) -> None:
    """The marker of a finished folder, naming ``tool`` and listing every file in it (written
    last); ``fields`` add what the tool records (rrarm-sim: the scenario; rrarm-derive: the robot)."""
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    (folder / MARKER).write_text(json.dumps({"tool": tool, "version": version(), **fields, "files": files},
                                            indent=1) + "\n")


def _same_kind(owner, tool: str) -> bool:
    """Whether a folder whose marker names ``owner`` is ``tool``'s to replace."""
    return owner == tool or (owner in RUN_TOOLS and tool in RUN_TOOLS)


def reason(exc: Exception, shown: str) -> str:
    """The one line for a folder that cannot be used: an OutDirError's message; for an OSError the
    folder and the errno text (ENOSPC: "No space left on device"), not the hidden file it happened
    to be writing."""
    return f"cannot write {shown}: {exc.strerror or exc}" if isinstance(exc, OSError) else str(exc)


def version() -> str:
    """The installed rrarm distribution's version (rrarm/__init__.py's __version__ comes from the same
    pyproject.toml), without importing rrarm."""
    try:
        return importlib.metadata.version("rrarm")
    except importlib.metadata.PackageNotFoundError:     # run from a checkout that was never installed
        return "unknown"


class Stage:
    """The hidden folder `.NAME.XXXXXXXX` beside `target`; the output is written into `.run`.
    Creating it is the test that --out is writable, before any work starts."""

    def __init__(self, target: Path, tool: str = RUN_TOOL):
        self.target, self.tool, self.installed = target, tool, False
        # Parent folders this run creates are removed again if it writes nothing.
        self.created = [p for p in (target.parent, *target.parent.parents) if not p.exists()]
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            self.path = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
            self.run = self.path / "run"
        except BaseException:
            self._remove_created()
            raise
        try:
            self.run.mkdir()           # mode from the umask, unlike mkdtemp's 0700
        except BaseException:
            self.discard()
            raise

    def install(self, shown: str, held: bool = False) -> None:
        """Swap the finished run into place (the previous run ends up in the stage and is
        removed with it).  Signals wait until the swap is complete.  held: the caller holds the
        target's lock already (FolderLock)."""
        with (nullcontext() if held else _locked(self.target)), signals_deferred():
            check_replaceable(self.target, shown, self.tool)
            if not self.target.exists():
                os.rename(self.run, self.target)
            elif _exchange(self.run, self.target):
                # A file dropped into the old folder between the check and the swap is now in
                # the stage: swap back and refuse rather than delete it.
                if foreign := foreign_files(self.run, self.tool):
                    _exchange(self.run, self.target)
                    raise _foreign_error(shown, foreign, self.tool)
            else:                      # no RENAME_EXCHANGE here: two renames, under the lock
                old = self.path / "old"
                os.rename(self.target, old)
                try:
                    if foreign := foreign_files(old, self.tool):
                        raise _foreign_error(shown, foreign, self.tool)
                    os.rename(self.run, self.target)
                except BaseException:
                    os.rename(old, self.target)
                    raise
            self.installed = True
            shutil.rmtree(self.path, ignore_errors=True)

    def discard(self) -> None:
        """Remove the stage (whatever it holds: a partial run, or the replaced old run)."""
        with signals_deferred():
            shutil.rmtree(self.path, ignore_errors=True)
            if not self.installed:
                self._remove_created()

    def _remove_created(self) -> None:
        remove_empty(self.created)


def remove_empty(folders) -> None:
    """rmdir the folders (innermost first); stops at one that someone else filled."""
    for p in folders:
        try:
            p.rmdir()
        except FileNotFoundError:
            continue
        except OSError:
            break


def _home() -> Path | None:
    try:
        return Path.home().resolve()
    except (RuntimeError, KeyError):   # no HOME and no password entry
        return None


_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE), so the target never goes
    missing; False where the C library or the file system cannot."""
    fn = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if fn is None:
        return False
    at_fdcwd = -100
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _acquire(target: Path, wait: bool):
    """The fd of an exclusive flock on `.NAME.rrarm-lock` beside the target, or None when another
    process holds it and wait is False.  A waiter that wakes up holding a deleted file's lock
    (its path no longer names the same file) starts over, so at most one process ever holds the
    lock of the current file."""
    path = lock_path(target)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
            st, now = os.fstat(fd), os.stat(path)
        except BlockingIOError:        # held by another process (wait=False)
            os.close(fd)
            return None
        except FileNotFoundError:      # deleted by the holder we waited for: start over
            os.close(fd)
            continue
        except BaseException:
            os.close(fd)
            raise
        if (now.st_dev, now.st_ino) == (st.st_dev, st.st_ino):
            break
        os.close(fd)
    if st.st_size == 0:
        os.write(fd, LOCK_MARKER)      # what _is_our_lock recognises
    return fd


def _release(target: Path, fd: int) -> None:
    try:
        os.unlink(lock_path(target))   # while still locked: the next opener makes a new file
    except FileNotFoundError:
        pass
    os.close(fd)


@contextmanager
def _locked(target: Path):
    """The lock of the target, waited for (two rrarm-sim runs onto one folder follow one another)."""
    fd = _acquire(target, wait=True)
    try:
        yield
    finally:
        _release(target, fd)


class FolderLock:
    """The target's lock held for a whole command (rrarm-sweep: from before it reads the folder
    until its tables are written), taken without waiting: a second command onto the same folder
    is refused at once (OutDirError) instead of writing into it.  Stage.install(held=True) swaps
    under it."""

    def __init__(self, target: Path, shown: str, tool: str):
        self.target, self.fd = target, None
        # The lock file lives beside the target: parent folders are made for it, and removed
        # again on release when nothing was written into them.
        self.created = [p for p in (target.parent, *target.parent.parents) if not p.exists()]
        with signals_deferred():
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
                self.fd = _acquire(target, wait=False)
            except BaseException:
                self._remove_created()
                raise
        if self.fd is None:
            self._remove_created()
            raise OutDirError(f"{shown} is in use by another command (rrarm-sim or rrarm-sweep holds "
                              f"{lock_path(target)}); "
                              "wait for it to finish or choose another folder")

    def release(self) -> None:
        with signals_deferred():
            if self.fd is not None:
                _release(self.target, self.fd)
                self.fd = None
                self._remove_created()

    def _remove_created(self) -> None:
        remove_empty(self.created)
