"""The command lines and their output streams: a closed stdout or a reader that goes away, a
cache location that cannot be used (one warning line each, nothing from matplotlib or NumPy),
and divergence with overflowing gains (one error line)."""
from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

pytestmark = pytest.mark.long          # scheduled first (tests/conftest.py)


def _sim(argv, cwd, env=None, stdout=subprocess.PIPE, shell=None):
    return subprocess.run([sys.executable, "-m", "rrarm.cli.sim", *map(str, argv)], cwd=cwd, env=env,
                          stdout=stdout, stderr=subprocess.PIPE, text=True)


def test_schema_into_a_closed_pipe_is_quiet(tmp_path):
    proc = subprocess.run(f"'{sys.executable}' -m rrarm.cli.sim --schema | head -c 10", shell=True, cwd=tmp_path,
                          capture_output=True, text=True)
    assert proc.stdout.startswith("{") and proc.stderr == "", proc.stderr


def test_verify_into_a_closed_pipe_keeps_its_verdict(tmp_path, paths):
    """rich exits 1 when the reader goes away, which would read as "not certified": the status is
    the verdict (0 for every certificate, 1 for the hybrid scenario), however early head stops."""
    # The pipe breaks at a different moment each time; the hybrid scenario's check imports
    # python-control and takes seconds, so it is run twice, the catalogue four times.
    for argv, expected, times in (("", 0, 4), (f"'{paths.scenarios / 'hybrid.yaml'}'", 1, 2)):
        for _ in range(times):
            proc = subprocess.run(f"'{sys.executable}' -m rrarm.cli.verify {argv} | head -n 2 >/dev/null; "
                                  "exit ${PIPESTATUS[0]}", shell=True, executable="/bin/bash", cwd=tmp_path,
                                  capture_output=True, text=True)
            assert proc.returncode == expected and proc.stderr == "", (argv, proc.returncode, proc.stderr)


def test_run_with_stdout_closed_writes_its_outputs_and_warns_once(tmp_path, paths):
    out = tmp_path / "o"
    proc = subprocess.run(f"'{sys.executable}' -m rrarm.cli.sim '{paths.scenarios / 'pd.yaml'}' --out '{out}' "
                          "--t-final 0.1 --no-figures --no-progress >&-", shell=True, cwd=tmp_path,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert (out / "metrics.json").is_file()
    assert proc.stderr.strip().splitlines() == [f"warning: the summary could not be printed (stdout is closed); "
                                                f"the outputs in {out} are complete"], proc.stderr


def test_unusable_cache_is_one_warning_line(tmp_path, paths):
    import os
    env = dict(os.environ, XDG_CACHE_HOME="/dev/null")
    proc = _sim([paths.scenarios / "pd.yaml", "--out", tmp_path / "o", "--t-final", "0.1", "--no-progress"], tmp_path,
                env=env)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: rrarm: cache folder") and "XDG_CACHE_HOME" in lines[0], lines


def test_overflowing_gains_diverge_in_one_error_line(tmp_path, paths):
    data = {"name": "g", "plant": {"type": "rr_arm"}, "reference": {"type": "sinusoid"},
            "controller": {"type": "adaptive", "Gamma": 1.0e308, "K_D": 1.0e308}, "simulation": {"t_final": 0.1}}
    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump(data))
    proc = _sim([path, "--out", tmp_path / "o", "--no-figures", "--no-progress"], tmp_path)
    assert proc.returncode == 3, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "diverged" in errors[0], proc.stderr
    assert "RuntimeWarning" not in proc.stderr and "overflow encountered" not in proc.stderr, proc.stderr
    assert all(line.startswith(("error:", "warning:")) for line in proc.stderr.splitlines()), proc.stderr
