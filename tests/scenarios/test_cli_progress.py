"""What rrarm-sim shows while it works: a live display (the run's progress bar, a compile's spinner) only
on a terminal and never with --no-progress (rrarm.model.progress.live); a line that says what is
happening (a first compile's "rrarm: compiling ...") reaches stderr whether or not it is a terminal,
--no-progress or not."""
from __future__ import annotations

import os
import threading

import pytest

import rrarm.scenario.runner as runner
from rrarm.cli.sim import main
from rrarm.model import progress

COMPILE_LINE = "rrarm: compiling the closed loop of computed_torque (first use)"


@pytest.fixture
def tty():
    """A terminal (the slave side of a pseudo-terminal) as a text stream, and a function that closes
    it and returns everything written to it (drained on a thread meanwhile: a write never blocks)."""
    master, slave = os.openpty()
    stream = os.fdopen(slave, "w", buffering=1)
    seen = []
    drain = threading.Thread(target=lambda: _drain(master, seen), daemon=True)
    drain.start()

    def written() -> bytes:
        if not stream.closed:
            stream.close()                    # the reader sees the end (EIO) and stops
        drain.join()
        return b"".join(seen)

    yield stream, written
    written()
    os.close(master)


def _drain(fd: int, into: list) -> None:
    while True:
        try:
            chunk = os.read(fd, 4096)
        except OSError:                       # the slave side closed
            return
        if not chunk:
            return
        into.append(chunk)


def test_live_only_on_a_terminal_and_not_when_disabled(tty, tmp_path):
    stream, _written = tty
    with open(tmp_path / "log", "w") as log:
        assert progress.live(stream) and not progress.live(log)
    with progress.disabled():
        assert not progress.live(stream)
        with progress.disabled(False):        # a nested block cannot switch it back on
            assert not progress.live(stream)
    assert progress.live(stream)
    with progress.disabled(False):
        assert progress.live(stream)


@pytest.fixture
def observed(monkeypatch):
    """run_scenario wrapped: it records what the run was told (its progress argument, and whether
    the compile layer may draw a spinner, live(stderr)) and prints the compile layer's one line."""
    import sys
    real = runner.run_scenario
    calls = []

    def run_scenario(scenario, progress=False):
        calls.append({"progress": progress, "live": runner_live()})
        print(COMPILE_LINE, file=sys.stderr, flush=True)
        return real(scenario, progress=False)

    def runner_live():
        return progress.live(sys.stderr)

    monkeypatch.setattr(runner, "run_scenario", run_scenario)
    return calls


def _run(paths, tmp_path, *extra):
    return main([str(paths.scenarios / "computed_torque.yaml"), "--t-final", "1", "--no-figures",
                 "--out", str(tmp_path / "out"), *extra])


@pytest.mark.parametrize("extra", [(), ("--no-progress",)], ids=["default", "no-progress"])
def test_on_a_terminal_the_compile_line_stays_and_no_progress_stops_live_displays(tty, observed, paths, tmp_path,
                                                                                 monkeypatch, extra):
    stream, written = tty
    monkeypatch.setattr("sys.stderr", stream)
    assert _run(paths, tmp_path, *extra) == 0
    monkeypatch.undo()
    [call] = observed
    wanted = not extra
    assert call == {"progress": wanted, "live": wanted}
    assert COMPILE_LINE.encode() in written()


@pytest.mark.parametrize("extra", [(), ("--no-progress",)], ids=["default", "no-progress"])
def test_off_a_terminal_the_compile_line_is_printed_and_nothing_live(observed, paths, tmp_path, capsys, extra):
    assert _run(paths, tmp_path, *extra) == 0
    [call] = observed
    assert call == {"progress": False, "live": False}
    assert COMPILE_LINE in capsys.readouterr().err.splitlines()
