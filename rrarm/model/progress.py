"""Whether a live display -- a progress bar, a compile's spinner -- may be drawn on a stream: only
on a terminal, and not inside ``disabled()`` (rrarm-sim --no-progress).  A line that says what is
happening (a first compile's one line) is not a live display: it is printed either way, so a log
of a run, or --no-progress, keeps it."""
from __future__ import annotations

from contextlib import contextmanager

_enabled = [True]


def live(stream) -> bool:
    """True iff a live display may be drawn on ``stream`` (a terminal, and not disabled)."""
    isatty = getattr(stream, "isatty", None)
    return _enabled[-1] and isatty is not None and bool(isatty())


@contextmanager
def disabled(off: bool = True):
    """Within the block, live() is False everywhere when ``off`` (nested blocks restore)."""
    _enabled.append(_enabled[-1] and not off)
    try:
        yield
    finally:
        _enabled.pop()
