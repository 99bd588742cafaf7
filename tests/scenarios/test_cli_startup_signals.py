"""A signal soon after start -- while Python is still importing -- ends rrarm-sim and rrarm-verify
with one line and the shell's exit code, never a traceback or a silent kill: `import rrarm` is
light (public names load on first use), so the handlers are installed within milliseconds."""
from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

EXPECTED = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGHUP: 129}


def _run_and_signal(argv, sig, after, cwd):
    proc = subprocess.Popen([sys.executable, *argv], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    time.sleep(after)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, err


@pytest.mark.parametrize("sig", list(EXPECTED), ids=lambda s: s.name)
def test_rrarm_sim_signal_during_start_up(tmp_path, paths, sig):
    code, err = _run_and_signal(["-m", "rrarm.cli.sim", str(paths.scenarios / "mrac.yaml"), "--out",
                                 str(tmp_path / "out"), "--no-progress", "--no-figures"], sig, 0.3, tmp_path)
    assert code == EXPECTED[sig], (code, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert not list(tmp_path.glob(".*")) and not (tmp_path / "out").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=lambda s: s.name)
def test_rrarm_verify_signal(tmp_path, paths, sig):
    code, err = _run_and_signal(["-m", "rrarm.cli.verify", str(paths.scenarios / "hybrid.yaml")], sig, 0.3, tmp_path)
    assert code == EXPECTED[sig], (code, err)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
