"""Shared pieces of the sweep tests: sweep files written into a temporary folder (their base
scenarios are the shipped ones, by absolute path), a real distributed cluster started here, and
the file run_one appends its run ids to (RRARM_SWEEP_RUN_LOG, set before any worker starts so
that every worker process inherits it)."""
from __future__ import annotations

import io
import os
import textwrap
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


def write_sweep(folder: Path, text: str, name: str = "sweep.yaml") -> Path:
    """A sweep file in folder; '{scenarios}' in the text is the shipped scenarios folder."""
    path = folder / name
    path.write_text(textwrap.dedent(text).replace("{scenarios}", str(SCENARIOS)))
    return path


def run_cli(*args) -> tuple[int, str, str]:
    """rrarm-sweep in this process: (exit code, stdout, stderr)."""
    from rrarm.cli.sweep import main
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="session")
def paths_root():
    return ROOT


@pytest.fixture(scope="session")
def sweep_file():
    return write_sweep


@pytest.fixture(scope="session")
def cli():
    return run_cli


@pytest.fixture(scope="session")
def run_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("runlog") / "runs.txt"
    path.write_text("")
    old = os.environ.get("RRARM_SWEEP_RUN_LOG")
    os.environ["RRARM_SWEEP_RUN_LOG"] = str(path)
    yield path
    if old is None:
        os.environ.pop("RRARM_SWEEP_RUN_LOG", None)
    else:
        os.environ["RRARM_SWEEP_RUN_LOG"] = old


@pytest.fixture(scope="session")
def cluster(run_log):
    """The address of a distributed.LocalCluster of 2 single-threaded worker processes on loopback."""
    import logging

    from distributed import LocalCluster
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=":0", silence_logs=logging.ERROR) as c:
        yield c.scheduler_address
