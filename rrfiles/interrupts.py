"""Signals as exceptions, for rrarm's command lines (rrarm-sim, rrarm-sweep, rrarm-derive, ...):
SIGINT, SIGTERM and SIGHUP unwind the stack like an exception, so the `finally` that removes the
temporary output folder runs on every exit path.

Python raises KeyboardInterrupt for SIGINT by itself, but by default SIGTERM and SIGHUP end the
process at once, without unwinding, and the hidden temporary folder stays behind.  The compiled
simulation runs in chunks, so Python sees a signal between two chunks (milliseconds); a derivation
sees it between two Python-level steps (CasADi and SymPy calls of up to a few seconds).
"""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(BaseException):
    """A signal arrived.  A BaseException, like KeyboardInterrupt, so that no `except Exception`
    on the way (library code included) swallows it."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        return 128 + self.signum           # the shell's convention: 130 SIGINT, 143 SIGTERM, 129 SIGHUP


def interruption(exc: BaseException) -> tuple[str, int]:
    """(signal name, exit code) of an Interrupted or of Python's own KeyboardInterrupt."""
    return (exc.name, exc.exit_code) if isinstance(exc, Interrupted) else ("SIGINT", 128 + signal.SIGINT)


# One run per process: the state of the handlers installed by raising_on_signals.
_state = {"deferred": 0, "pending": None, "raised": False}


@contextmanager
def raising_on_signals():
    """Within the block, SIGINT, SIGTERM and SIGHUP raise Interrupted; the previous handlers are
    restored on leaving.  Only the first signal raises: later ones (a second Ctrl-C while the
    temporary folder is being removed) are ignored, so they cannot cut the cleanup short.
    A signal that is ignored on entry stays ignored (`nohup` sets SIGHUP so).  Outside the main
    thread Python cannot install handlers, and nothing is changed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _state.update(deferred=0, pending=None, raised=False)

    def handler(signum, frame):
        if _state["raised"]:
            return
        if _state["deferred"]:
            _state["pending"] = _state["pending"] or signum
            return
        _state["raised"] = True
        raise Interrupted(signum)

    previous = {}
    try:
        # Inside the try: a signal that arrives while the handlers are being installed raises out of
        # the `with` line, and the ones installed so far are restored all the same.
        for sig in HANDLED:
            old = signal.getsignal(sig)
            if old == signal.SIG_IGN:
                continue
            previous[sig] = signal.SIG_DFL if old is None else old   # None: set outside Python
            signal.signal(sig, handler)
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def run_interruptibly(body, interrupted) -> int:
    """``body()`` under raising_on_signals; a signal -- also one that arrives while the handlers are
    being installed, before ``body`` starts -- ends it as ``interrupted(name, exit code)`` (which
    prints the command's one line and returns the code).  The try is outside the `with`: a signal
    in the `with` line itself would otherwise escape as a traceback."""
    try:
        with raising_on_signals():
            return body()
    except (Interrupted, KeyboardInterrupt) as exc:
        return interrupted(*interruption(exc))


@contextmanager
def signals_deferred():
    """Hold a signal back until the block ends, so that a few steps that must not be cut in the
    middle -- swapping the new run into place, removing the temporary folder -- complete; then
    raise it.  Deferred in the Python handler, not masked with pthread_sigmask: a signal sent to
    the process may be taken by any thread (BLAS threads), and Python then runs the handler in
    the main thread anyway.  Without the handlers of raising_on_signals it defers nothing."""
    _state["deferred"] += 1
    try:
        yield
    finally:
        _state["deferred"] -= 1
        if not _state["deferred"] and _state["pending"] is not None and not _state["raised"]:
            signum, _state["pending"], _state["raised"] = _state["pending"], None, True
            raise Interrupted(signum)
