"""Writing a file the user named on the command line (rrarm-tune --json FILE, --write OUT.yaml):
the one helper every command uses for it, so that no command can destroy what is not its to
replace.

- The text goes to a hidden temporary file beside the target (`.NAME.XXXXXXXX.tmp`, same
  folder, so the final rename is atomic), is flushed to disk, and only then moved into place.
  On any failure the temporary file is removed and the target is as it was.
- Without --force an existing target of any kind is refused (os.link puts the file in place,
  and it refuses an existing name, so a file that appears meanwhile is not overwritten either).
- With --force only a regular file is replaced.  A folder, a symbolic link (replacing it would
  turn the link into a file), a FIFO, a socket or a device node (as root, `--json /dev/null
  --force` would put a regular file in place of the device) is refused in one line.  The kind is
  checked again right before the rename (os.lstat: links are not followed).

Every refusal is OutFileError, one line that starts with the option (`--json: ...`).
"""
from __future__ import annotations

import errno
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["OutFileError", "check_target", "commit", "prepare", "write_file"]

# A file system without hard links (some network and FUSE mounts) answers os.link so.
_NO_LINKS = (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV, errno.EMLINK)
_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISLNK, "a symbolic link"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"))


class OutFileError(ValueError):
    """One line, starting with the option it concerns (`--json: ...`)."""

    def __init__(self, option: str, message: str):
        super().__init__(f"--{option}: {message}")
        self.option = option


def _kind(path: Path) -> str | None:
    """None when nothing is at path; 'a regular file', 'a folder', 'a symbolic link', ... otherwise."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"unreadable ({exc.strerror or exc})"
    if stat.S_ISREG(mode):
        return "a regular file"
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def check_target(path: Path, force: bool, option: str) -> None:
    """OutFileError unless `path` may be written: absent, or (with force) a regular file."""
    kind = _kind(path)
    if kind is None:
        return
    if kind != "a regular file":
        raise OutFileError(option, f"{path} is {kind}; only a regular file is ever replaced (name another file)")
    if not force:
        raise OutFileError(option, f"{path} exists (give --force to replace it)")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def prepare(path: Path, text: str, force: bool, option: str) -> Path:
    """The checked target's content in a temporary file beside it (flushed to disk); its path."""
    path = Path(path)
    check_target(path, force, option)
    fd, tmp = None, None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.chmod(tmp, 0o666 & ~_umask())      # mkstemp's 0600 would make the file private
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fd = None
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        if fd is not None:
            os.close(fd)
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise OutFileError(option, f"cannot write {path}: {exc.strerror or exc}") from None
    return Path(tmp)


def commit(tmp: Path, path: Path, force: bool, option: str) -> None:
    """Move the temporary file onto `path`: with force os.replace, once the target is checked
    again to be a regular file (or absent); else os.link, which refuses a target that appeared
    meanwhile.  The temporary file is gone afterwards either way."""
    path = Path(path)
    try:
        check_target(path, force, option)
        if force:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)
            except OSError as exc:
                if exc.errno not in _NO_LINKS:
                    raise
                check_target(path, force, option)       # no hard links here: check, then rename
                os.replace(tmp, path)
    except FileExistsError:
        raise OutFileError(option, f"{path} exists (give --force to replace it)") from None
    except OutFileError:
        raise
    except OSError as exc:
        raise OutFileError(option, f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        Path(tmp).unlink(missing_ok=True)


def write_file(path: Path, text: str, force: bool, option: str) -> None:
    """prepare + commit of one file."""
    commit(prepare(path, text, force, option), path, force, option)
