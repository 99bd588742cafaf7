"""The command lines' output streams: warnings as one line each, and output to a closed pipe.

Python prints a warning as two lines (the location, then the source line that raised it), and
NumPy's floating-point warnings ("overflow encountered in add") come from deep inside a check
whose own result already says what went wrong (an eigenvalue that did not converge, a state that
diverged): on the command line a warning is one line `warning: ...`, NumPy's floating-point
chatter is left out, and `rrarm-sim --schema | head` ends quietly instead of with BrokenPipeError.
Matplotlib's logged warnings about its own cache folder (an unusable $XDG_CACHE_HOME makes it
use a temporary one, in two long lines) are left out too: rrarm's cache warning already says it.
"""
from __future__ import annotations

import logging
import os
import sys
import warnings
from contextlib import contextmanager

NUMPY_FLOATING = r"(overflow|underflow|invalid value|divide by zero) encountered"


@contextmanager
def one_line_warnings():
    old = warnings.formatwarning
    warnings.formatwarning = lambda message, category, filename, lineno, line=None: f"warning: {message}\n"
    mpl = logging.getLogger("matplotlib")
    mpl_level = mpl.level
    mpl.setLevel(logging.ERROR)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=NUMPY_FLOATING, category=RuntimeWarning)
        try:
            yield
        finally:
            warnings.formatwarning = old
            mpl.setLevel(mpl_level)


def silence_stdout() -> None:
    """Point stdout at /dev/null after its reader went away, so that Python's flush at exit (or
    rich's next write) raises no second error."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def print_or_quiet(text: str) -> None:
    """print(text); a reader that went away (closed pipe, closed stdout) is not an error."""
    try:
        if sys.stdout is None:
            return
        print(text)
        sys.stdout.flush()
    except OSError:                          # BrokenPipeError among them
        silence_stdout()
