"""rrarm-sweep leaves nothing silent and touches nothing of the user's: --resume of a folder whose
runs depend on something that changed (the robot derived again, the base, the sweep file,
rrarm's version) is refused naming it; a second sweep into a folder in use is refused at once;
the marker matches the folder after every combination of --resume / --no-figures; runs are
counted before any grid is built; --workers is capped at the cores; --scheduler pointed at
something that is not a Dask scheduler is one line (fake servers on 127.0.0.1 only)."""
from __future__ import annotations

import json
import shutil
import socket
import threading
import tracemalloc

import pandas as pd
import pytest

TINY = """
name: tiny
base: BASE
overrides: {simulation.t_final: 0.5}
grid: {controller.K_P: [1500.0, 2000.0]}
metrics: [max_abs_e_settled, "joints[1].iae"]
chunk_runs: 1
"""


def _robot_copy(tmp, name: str, source: str, paths_root):
    """A generated robot folder at tmp/name, a copy of generated/<source>."""
    folder = tmp / name
    if folder.exists():
        shutil.rmtree(folder)
    shutil.copytree(paths_root / "generated" / source, folder)
    return folder


def _tiny(folder, paths_root, sweep_file, robot_folder):
    base = folder / "ct.yaml"
    text = (paths_root / "scenarios" / "computed_torque.yaml").read_text().replace("type: rr_arm", "type: arm")
    assert "type: arm" in text
    base.write_text(f"robot: {robot_folder}\n" + text)
    return sweep_file(folder, TINY.replace("BASE", str(base)))


@pytest.fixture(scope="module")
def finished(tmp_path_factory, paths_root, sweep_file, cli, cluster):
    """A tiny sweep over a robot in a folder of its own, run to the end: (folder, sweep file, out)."""
    folder = tmp_path_factory.mktemp("trust")
    robot = _robot_copy(folder, "arm", "rr", paths_root)
    path = _tiny(folder, paths_root, sweep_file, robot)
    out = folder / "out"
    code, _, err = cli(path, "--out", out, "--scheduler", cluster, "--no-progress")
    assert code == 0, err
    return folder, path, out


def _listing(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


def _resume_refused(cli, path, out, what: str):
    before = _listing(out)
    code, _, err = cli(path, "--out", out, "--resume", "--scheduler", "tcp://127.0.0.1:1", "--no-progress")
    assert code == 2, err
    (line,) = err.strip().splitlines()
    assert line.startswith(f"error: {path}: --resume: {out} holds a sweep of another plan, changed since: {what}"), line
    assert _listing(out) == before
    return line


def test_resume_after_the_robot_was_derived_again_is_refused(finished, tmp_path, cli, paths_root):
    """The robot's folder now holds another model (rr_standard: other inertial parameters) under
    the same path: the runs would mix two arms in one table."""
    folder, path, out = finished
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    robot = folder / "arm"
    saved = tmp_path / "arm-saved"
    shutil.copytree(robot, saved)
    try:
        _robot_copy(folder, "arm", "rr_standard", paths_root)
        _resume_refused(cli, path, copy, f"robot {robot}'s generated model (derived again?)")
    finally:
        shutil.rmtree(robot)
        shutil.copytree(saved, robot)


def test_resume_after_the_base_or_the_sweep_file_changed_is_refused(finished, tmp_path, cli):
    folder, path, out = finished
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    base = folder / "ct.yaml"
    text = base.read_text()
    try:
        base.write_text(text.replace("dt: 0.001", "dt: 0.001\n  tau_max: 1.0e4"))
        _resume_refused(cli, path, copy, "the base scenario (or a file it names)")
    finally:
        base.write_text(text)
    sweep = path.read_text()
    try:
        path.write_text(sweep.replace("name: tiny", "name: tiny\ndescription: the same runs, described"))
        _resume_refused(cli, path, copy, "the sweep file")
    finally:
        path.write_text(sweep)


def test_resume_under_another_rrarm_version_is_refused(finished, tmp_path, cli, monkeypatch):
    import rrarm
    _, path, out = finished
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    monkeypatch.setattr(rrarm, "__version__", "99.0")
    _resume_refused(cli, path, copy, f"rrarm's version (0.1.0 -> 99.0)")


def test_an_unchanged_resume_is_accepted(finished, tmp_path, cli, cluster):
    """The other side of the tests above: nothing changed, the resume computes nothing and gives the table."""
    _, path, out = finished
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    code, _, err = cli(path, "--out", copy, "--resume", "--scheduler", cluster, "--no-progress", "--no-figures")
    assert code == 0, err
    pd.testing.assert_frame_equal(pd.read_parquet(copy / "table.parquet"), pd.read_parquet(out / "table.parquet"))


def test_a_folder_in_use_is_refused_at_once(finished, tmp_path, cli):
    """Another process holds the folder's lock (taken here as rrarm-sweep takes it): the second
    sweep is refused before it touches anything, and the holder's lock stays."""
    from rrfiles.outdir import FolderLock, lock_path
    _, path, out = finished
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    lock = FolderLock(copy, str(copy), "rrarm-sweep")
    before = _listing(tmp_path)
    try:
        for extra in ([], ["--resume"]):
            code, _, err = cli(path, "--out", copy, "--scheduler", "tcp://127.0.0.1:1", "--no-progress", *extra)
            assert code == 2, err
            (line,) = err.strip().splitlines()
            assert line == (f"error: {path}: --out: {copy} is in use by another command (rrarm-sim or rrarm-sweep "
                            f"holds {lock_path(copy)}); wait for it to finish or choose another folder")
        assert _listing(tmp_path) == before and lock_path(copy).exists()
    finally:
        lock.release()
    assert not lock_path(copy).exists()


def _marker_covers(out):
    listed = set(json.loads((out / ".rrarm-run").read_text())["files"])
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - {".rrarm-run"}
    assert on_disk <= listed, on_disk - listed


@pytest.mark.parametrize("steps", [
    [[], ["--resume", "--no-figures"], []],                 # the folder the old marker poisoned
    [["--no-figures"], ["--resume"], ["--no-figures"], ["--resume", "--no-figures"], []],
])
def test_the_marker_holds_every_file_whatever_the_flags(steps, tmp_path, finished, cli, cluster):
    _, path, _ = finished
    out = tmp_path / "out"
    figures = False
    for flags in steps:
        code, _, err = cli(path, "--out", out, "--scheduler", cluster, "--no-progress", *flags)
        assert code == 0, (flags, err)
        _marker_covers(out)
        assert (out / "table.parquet").is_file()
        # figures are drawn by a run without --no-figures; a resume keeps those of the run before,
        # a new sweep starts a new folder
        figures = "--no-figures" not in flags or ("--resume" in flags and figures)
        assert (out / "figures" / "distributions.png").is_file() == figures


def test_runs_are_counted_before_any_grid_is_built(tmp_path, sweep_file, cli):
    """10^8 grid points: refused with no more memory than the plan of a small sweep (a linspace
    of 10^8 floats would be 800 MB)."""
    text = ("name: big\nbase: {scenarios}/adaptive.yaml\noverrides: {simulation.t_final: 1.0}\n"
            "grid: {controller.lam: {linspace: [1.0, 2.0, 100000000]}}\nmetrics: [max_abs_e_settled]\n")
    path = sweep_file(tmp_path, text)
    tracemalloc.start()
    try:
        code, _, err = cli(path, "--dry-run", "--yes")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert code == 2 and "100000000 runs" in err and "most one sweep file plans" in err, err
    assert peak < 50e6, f"{peak / 1e6:.0f} MB traced while refusing"


def test_workers_are_capped_at_the_cores(tmp_path, sweep_file, cli, finished):
    from rrarm.sweep.execute import usable_cores
    _, path, _ = finished
    n = usable_cores() + 1
    code, _, err = cli(path, "--workers", n, "--dry-run")
    assert code == 2
    (line,) = err.strip().splitlines()
    assert line.startswith(f"error: {path}: --workers: at most the {n - 1} cores this process may use, got {n}")
    code, out, err = cli(path, "--workers", n, "--oversubscribe", "--dry-run")
    assert code == 0, err


# -- --scheduler: fake servers on 127.0.0.1 ----------------------------------------------------------
class _Server:
    """A TCP server on 127.0.0.1 that does `behave(connection)` for each client, in a thread."""

    def __init__(self, behave):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.behave, self.open = behave, []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.open.append(conn)
            try:
                self.behave(conn)
            except OSError:
                pass

    def close(self):
        self.sock.close()
        for c in self.open:
            c.close()


def _http(conn):          # an HTTP server: waits for a request, says nothing first
    pass


def _banner(conn):        # an SSH-like banner: its first 8 bytes read as a length are exabytes
    conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")


def _closes(conn):
    conn.close()


def _length_only(conn):   # a plausible length, then nothing
    conn.sendall((58).to_bytes(8, "little"))


def _not_a_handshake(conn):   # Dask's framing around a msgpack value that is no handshake
    import msgpack
    frame = msgpack.dumps([1, 2, 3])
    prelude = (1).to_bytes(8, "little") + len(frame).to_bytes(8, "little")
    conn.sendall((len(prelude) + len(frame)).to_bytes(8, "little") + prelude + frame)


@pytest.mark.parametrize("behave, reason", [
    (_http, r"does not answer \(no Dask handshake within 3 s: not a Dask scheduler, or too slow\)"),
    (_banner, r"is not a Dask scheduler \(its first bytes are not a Dask handshake\)"),
    (_closes, r"does not answer \(the connection was closed\)"),
    (_length_only, r"does not answer \(no Dask handshake within 3 s"),
    (_not_a_handshake, r"is not a Dask scheduler \(its first message is not a Dask handshake\)"),
])
@pytest.mark.parametrize("where", ["option", "file"])
def test_something_that_is_not_a_scheduler_is_one_line(behave, reason, where, tmp_path, finished, sweep_file, cli):
    import re
    server = _Server(behave)
    try:
        _, path, _ = finished
        extra = ["--scheduler", server.address]
        if where == "file":
            path = sweep_file(tmp_path, path.read_text() + f"cluster: {server.address}\n")
            extra = []
        code, _, err = cli(path, "--out", tmp_path / "out", "--no-progress", *extra)
    finally:
        server.close()
    assert code == 2, err
    (line,) = err.strip().splitlines()
    field = "--scheduler" if where == "option" else "cluster"
    assert line.startswith(f"error: {path}: {field}: scheduler {server.address} "), line
    assert re.search(reason, line), line
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob(".out*"))


@pytest.mark.parametrize("address", ["localhost", "http://127.0.0.1:8786", "tcp://127.0.0.1:0", "tcp://127.0.0.1:x"])
def test_an_address_that_is_not_one(address, finished, cli, tmp_path):
    _, path, _ = finished
    code, _, err = cli(path, "--out", tmp_path / "out", "--scheduler", address, "--no-progress")
    assert code == 2
    (line,) = err.strip().splitlines()
    assert line == f"error: {path}: --scheduler: {address!r} is not a scheduler address tcp://HOST:PORT"


def test_a_resume_with_nothing_to_resume_says_so(finished, tmp_path, cli, cluster):
    _, path, _ = finished
    code, _, err = cli(path, "--out", tmp_path / "new", "--resume", "--scheduler", cluster, "--no-progress",
                       "--no-figures")
    assert code == 0, err
    assert err.strip().splitlines() == [f"warning: --resume: {tmp_path / 'new'} does not exist; the sweep starts "
                                        "from its first run"]
    assert (tmp_path / "new" / "table.parquet").is_file()
