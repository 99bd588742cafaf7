"""A signal soon after start -- while Python is still importing -- ends rrarm-sim and rrarm-verify
with one line and the shell's exit code, never a traceback or a silent kill: `import rrarm` is
light (public names load on first use), so the handlers are installed before the heavy imports.

The signal is sent as soon as the kernel reports the process's handler installed (the SigCgt mask
of /proc/PID/status), not after a fixed delay: on a loaded machine a fixed delay can fire before
the interpreter has started, which no program can handle, and on a fast one after the run."""
from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

EXPECTED = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGHUP: 129}


def _caught(pid: int) -> int:
    """The mask of signals the process has handlers for (0 once it has ended)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return int(line.split()[1], 16)
    except OSError:
        pass
    return 0


def _default_dispositions() -> None:
    """In the child before exec: the signals at their defaults.  An ignored signal stays ignored
    across exec (nohup relies on it, and the commands keep it ignored), and a test worker may have
    inherited one ignored; these tests are about signals that are not."""
    for s in EXPECTED:
        signal.signal(s, signal.SIG_DFL)


def _run_and_signal(argv, sig, cwd):
    proc = subprocess.Popen([sys.executable, *argv], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=_default_dispositions)
    # Python itself catches SIGINT at start-up (KeyboardInterrupt); the others only once rrarm's
    # handlers are in.  Every handled signal is in the mask once they are.
    wanted = sum(1 << (s - 1) for s in EXPECTED)
    while proc.poll() is None and _caught(proc.pid) & wanted != wanted:
        time.sleep(0.001)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=600)
    return proc.returncode, err


@pytest.mark.parametrize("sig", list(EXPECTED), ids=lambda s: s.name)
def test_rrarm_sim_signal_during_start_up(tmp_path, paths, sig):
    code, err = _run_and_signal(["-m", "rrarm.cli.sim", str(paths.scenarios / "mrac.yaml"), "--out",
                                 str(tmp_path / "out"), "--no-progress", "--no-figures"], sig, tmp_path)
    assert code == EXPECTED[sig], (code, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert not list(tmp_path.glob(".*")) and not (tmp_path / "out").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
def test_rrarm_verify_signal(tmp_path, paths, sig):
    code, err = _run_and_signal(["-m", "rrarm.cli.verify", str(paths.scenarios / "hybrid.yaml")], sig, tmp_path)
    assert code == EXPECTED[sig], (code, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_a_signal_while_the_handlers_are_installed_is_one_line(monkeypatch):
    """The race the start-up tests can hit: SIGINT arrives right after its own handler is installed,
    while the others are still being installed.  The command returns 130 with its one line (no
    traceback out of the `with` line), and every handler is the one from before."""
    import rrfiles.interrupts as interrupts
    defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL,
                signal.SIGHUP: signal.SIG_DFL}         # not ignored (see _default_dispositions)
    worker = {s: signal.signal(s, h) for s, h in defaults.items()}
    try:
        _signal_while_installing(monkeypatch, interrupts)
    finally:
        for s, h in worker.items():
            signal.signal(s, h)


def _signal_while_installing(monkeypatch, interrupts):
    import os
    before = {s: signal.getsignal(s) for s in EXPECTED}
    install = signal.signal

    def install_then_signal(sig, handler):
        old = install(sig, handler)
        if sig == signal.SIGINT and callable(handler) and handler not in before.values():
            os.kill(os.getpid(), signal.SIGINT)          # delivered at the next bytecode boundary
        return old
    monkeypatch.setattr(interrupts.signal, "signal", install_then_signal)
    ran, said = [], []
    code = interrupts.run_interruptibly(lambda: ran.append(1) or 0, lambda name, code: said.append(name) or code)
    monkeypatch.undo()
    assert (code, said, ran) == (130, ["SIGINT"], [])
    assert {s: signal.getsignal(s) for s in EXPECTED} == before
