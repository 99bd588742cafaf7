"""rrarm-sim never deletes the user's data, and every failure is one line (rrarm/cli.py, the rules
in its docstring): what --out it refuses, a marker in every run folder, signals and exceptions
removing the temporary folder, concurrent runs onto one folder, write errors, markup in scenario
text, an unwritable --out.  Runs are short (pd --t-final 0.1: well under a second in-process);
the signal tests start rrarm-sim in a subprocess on a long mrac run and stop it early."""
from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import rrfiles.outdir as outdir
from rrarm.cli.sim import main

RRARM_SIM = Path(sys.executable).with_name("rrarm-sim")
QUICK = ("--t-final", "0.1", "--no-figures", "--no-progress")


def run(capsys, scenario, *argv):
    code = main([str(scenario), *map(str, argv), *QUICK])
    return code, capsys.readouterr()


def hidden(parent: Path) -> list[str]:
    """Temporary folders, old folders and lock files beside the targets."""
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.fixture
def pd_yaml(paths):
    return paths.scenarios / "pd.yaml"


def no_run_at_all(monkeypatch):
    """From here on the simulation must not start (refusals happen before any work)."""
    def fail(*a, **k):
        raise AssertionError("the simulation ran")
    monkeypatch.setattr("rrarm.scenario.runner.run_scenario", fail)


@pytest.fixture
def no_run(monkeypatch):
    """Refusals happen before any work: the simulation must not start."""
    no_run_at_all(monkeypatch)


# -- 1. data loss: the marker, and what an existing folder may hold ------------------------------
def test_run_folder_holds_a_marker_listing_its_files(tmp_path, capsys, paths):
    code, cap = run(capsys, paths.scenarios / "pd.yaml", "--out", tmp_path / "r")
    assert code == 0, cap.err
    marker = json.loads((tmp_path / "r" / ".rrarm-run").read_text())
    assert marker["tool"] == "rrarm-sim" and marker["version"] and marker["scenario"] == "pd"
    assert marker["files"] == ["metrics.json", "timeseries.csv"]
    assert hidden(tmp_path) == []


def test_folder_with_a_users_file_is_refused_and_untouched(tmp_path, capsys, pd_yaml, no_run):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_text("two years of work")
    (out / "b.bib").write_text("refs")
    before = snapshot(out)
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 2
    assert one_line(cap.err) == (f"error: {pd_yaml}: --out: {out} exists and holds files rrarm did not write "
                                 "(b.bib, thesis.tex); choose another folder or remove them")
    assert snapshot(out) == before and hidden(tmp_path) == [] and cap.out == ""


def test_run_folder_with_an_extra_file_is_refused(tmp_path, capsys, pd_yaml):
    out = tmp_path / "r"
    assert run(capsys, pd_yaml, "--out", out)[0] == 0
    (out / "notes.txt").write_text("mine")
    (out / "sub").mkdir()
    (out / "sub" / "data.csv").write_text("mine too")
    before = snapshot(out)
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 2 and "(notes.txt, sub/data.csv)" in one_line(cap.err)
    assert snapshot(out) == before and hidden(tmp_path) == []


@pytest.mark.parametrize("marker", ["not json", '{"tool": "other", "files": []}', '["a list"]'])
def test_foreign_or_broken_marker_is_not_a_run_folder(tmp_path, capsys, pd_yaml, marker, no_run):
    out = tmp_path / "r"
    out.mkdir()
    (out / ".rrarm-run").write_text(marker)
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 2 and "(.rrarm-run)" in one_line(cap.err)
    assert (out / ".rrarm-run").read_text() == marker


def test_empty_folder_and_a_run_folder_missing_files_are_replaced(tmp_path, capsys, pd_yaml):
    out = tmp_path / "r"
    out.mkdir()
    assert run(capsys, pd_yaml, "--out", out)[0] == 0
    (out / "metrics.json").unlink()               # the user deleted a file of the run: still ours
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 0, cap.err
    assert (out / "metrics.json").is_file() and hidden(tmp_path) == []


def test_file_dropped_into_the_folder_during_the_run_is_kept(tmp_path, capsys, pd_yaml, monkeypatch):
    """Checked before the run and again, under the lock, when the run is swapped in."""
    out = tmp_path / "r"
    assert run(capsys, pd_yaml, "--out", out)[0] == 0
    import rrarm.analysis.report
    write = rrarm.analysis.report.write_outputs

    def write_and_meddle(scenario, results, folder, **kwargs):
        (out / "late.txt").write_text("written while rrarm ran")
        return write(scenario, results, folder, **kwargs)
    monkeypatch.setattr(rrarm.analysis.report, "write_outputs", write_and_meddle)
    before = snapshot(out)
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 2 and "(late.txt)" in one_line(cap.err)
    assert snapshot(out) == {**before, "late.txt": b"written while rrarm ran"} and hidden(tmp_path) == []


@pytest.mark.parametrize("exchange", [True, False], ids=["rename_exchange", "two_renames"])
def test_file_dropped_in_between_check_and_swap_is_kept(tmp_path, capsys, pd_yaml, monkeypatch, exchange):
    """The last moment: after the check under the lock, before the swap.  The old folder is
    looked at once more after the swap, and swapped back."""
    out = tmp_path / "r"
    assert run(capsys, pd_yaml, "--out", out)[0] == 0
    before = snapshot(out)
    check = outdir.check_replaceable

    def check_then_meddle(target, shown, tool):
        check(target, shown, tool)
        (target / "late.txt").write_text("just in time")
    monkeypatch.setattr(outdir, "check_replaceable", check_then_meddle)
    if not exchange:
        monkeypatch.setattr(outdir, "_exchange", lambda a, b: False)
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 2 and "(late.txt)" in one_line(cap.err)
    assert snapshot(out) == {**before, "late.txt": b"just in time"} and hidden(tmp_path) == []


@pytest.mark.parametrize("how", [".", "..", "", "cwd", "ancestor", "home", "home_parent", "root",
                                 "file", "dangling_link", "link_to_run", "link_to_file"])
def test_dangerous_out_is_refused_before_any_work(tmp_path, capsys, pd_yaml, monkeypatch, no_run, how):
    work = tmp_path / "a" / "work"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / ".rrarm-run").write_text('{"tool": "rrarm-sim", "files": []}')
    (tmp_path / "file.txt").write_text("x")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    (tmp_path / "to_run").symlink_to(tmp_path / "run")
    (tmp_path / "to_file").symlink_to(tmp_path / "file.txt")
    arg = {"cwd": str(work), "ancestor": str(tmp_path / "a"), "home": str(tmp_path / "home"),
           "home_parent": str(tmp_path), "root": "/", "file": str(tmp_path / "file.txt"),
           "dangling_link": str(tmp_path / "dangling"), "link_to_run": str(tmp_path / "to_run"),
           "link_to_file": str(tmp_path / "to_file")}.get(how, how)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    code, cap = run(capsys, pd_yaml, "--out", arg)
    assert code == 2
    assert one_line(cap.err).startswith(f"error: {pd_yaml}: --out: ")
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


def test_default_out_is_checked_too(tmp_path, capsys, pd_yaml, monkeypatch, no_run):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "pd").mkdir(parents=True)
    (tmp_path / "runs" / "pd" / "results-from-2019.csv").write_text("x")
    code, cap = main([str(pd_yaml), *QUICK]), capsys.readouterr()
    assert code == 2 and "runs/pd exists and holds files rrarm did not write (results-from-2019.csv)" in cap.err


# -- 2. signals and exceptions remove the temporary folder ------------------------------------------
def _default_signals():
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):   # not inherited as ignored (nohup, &)
        signal.signal(sig, signal.SIG_DFL)


def start(args, cwd) -> subprocess.Popen:
    return subprocess.Popen([str(RRARM_SIM), *map(str, args), "--no-figures", "--no-progress"], cwd=cwd,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=_default_signals)


def wait_for(condition, proc, timeout=600.0, poll=0.02):
    deadline = time.monotonic() + timeout
    while not condition():
        assert proc.poll() is None, f"rrarm-sim ended early ({proc.returncode}): {proc.communicate()}"
        assert time.monotonic() < deadline, "timed out"
        time.sleep(poll)


def stages(parent: Path, name: str) -> list[Path]:
    return [p for p in parent.iterdir() if p.name.startswith(f".{name}.") and p.is_dir()]


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_signal_removes_the_temporary_folder_and_keeps_the_previous_run(tmp_path, paths, sig, code):
    out = tmp_path / "r"
    first = subprocess.run([str(RRARM_SIM), str(paths.scenarios / "pd.yaml"), "--out", str(out), *QUICK],
                           capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL)
    assert first.returncode == 0, first.stderr
    before = snapshot(out)
    # mrac over 4000 s runs for seconds; it is frozen (SIGSTOP) as soon as its temporary folder is
    # seen, the signal is queued while it is frozen and delivered when it continues: the signal
    # lands while the folder exists however loaded the machine is, without a sleep to guess.
    proc = start([paths.scenarios / "mrac.yaml", "--out", out, "--t-final", "4000"], tmp_path)
    try:
        wait_for(lambda: stages(tmp_path, "r"), proc, poll=0.002)
        proc.send_signal(signal.SIGSTOP)
        proc.send_signal(sig)
        proc.send_signal(signal.SIGCONT)
        _, err = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == code, err
    assert one_line(err) == f"rrarm-sim: interrupted ({signal.Signals(sig).name})"
    assert hidden(tmp_path) == [] and snapshot(out) == before


def test_signal_during_the_swap_waits_until_it_is_complete(tmp_path, capsys, pd_yaml, monkeypatch):
    """The swap is not cut in half: a SIGTERM sent in the middle of it is delivered after it,
    and the message says the folder was written."""
    out = tmp_path / "r"
    assert run(capsys, pd_yaml, "--out", out)[0] == 0
    exchange = outdir._exchange

    def exchange_and_signal(a, b):
        os.kill(os.getpid(), signal.SIGTERM)
        return exchange(a, b)
    monkeypatch.setattr(outdir, "_exchange", exchange_and_signal)
    previous = signal.getsignal(signal.SIGTERM)
    code, cap = main([str(pd_yaml), "--out", str(out), "--t-final", "0.2", "--no-figures", "--no-progress"]), \
        capsys.readouterr()
    assert signal.getsignal(signal.SIGTERM) == previous, "the handler was not restored"
    assert code == 143 and one_line(cap.err) == f"rrarm-sim: interrupted (SIGTERM); {out} was written"
    assert len((out / "timeseries.csv").read_text().splitlines()) == 22      # header + 0.2 s at 10 ms
    assert outdir.foreign_files(out) == [] and hidden(tmp_path) == []


@pytest.mark.parametrize("exc, code", [("diverged", 3), ("bug", None), ("interrupt", 130)])
def test_exceptions_remove_the_temporary_folder(tmp_path, capsys, pd_yaml, monkeypatch, exc, code):
    from rrarm.sim.simulate import SimulationDiverged
    out = tmp_path / "r"
    assert run(capsys, pd_yaml, "--out", out)[0] == 0
    before = snapshot(out)
    seen = []

    def fail(*a, **k):
        seen.extend(stages(tmp_path, "r"))
        raise {"diverged": SimulationDiverged(0.05, "state is NaN/Inf"), "bug": RuntimeError("a bug"),
               "interrupt": KeyboardInterrupt()}[exc]
    monkeypatch.setattr("rrarm.scenario.runner.run_scenario", fail)
    if code is None:                                       # a bug keeps its traceback
        with pytest.raises(RuntimeError):
            run(capsys, pd_yaml, "--out", out)
    else:
        got, cap = run(capsys, pd_yaml, "--out", out)
        assert got == code and one_line(cap.err)
    assert seen, "the temporary folder was not there during the run"
    assert hidden(tmp_path) == [] and snapshot(out) == before


# -- 3. concurrent runs onto the same folder --------------------------------------------------------
def test_a_folder_in_use_is_refused_at_once(tmp_path, capsys, pd_yaml, monkeypatch):
    """Another command holds the folder (as rrarm-sweep holds its folder for the whole sweep): the
    run is refused before it starts, in one line, and nothing of the holder's is touched -- it used
    to run to the end and then wait for the holder, and replace its folder after it."""
    out = tmp_path / "r"
    code, io = run(capsys, pd_yaml, "--out", out)
    assert code == 0, io.err
    before = snapshot(out)
    no_run_at_all(monkeypatch)                             # refused before the simulation starts
    lock = outdir.FolderLock(out, str(out), "rrarm-sweep")
    try:
        code, io = run(capsys, pd_yaml, "--out", out)
        assert code == 2
        assert one_line(io.err) == (f"error: {pd_yaml}: --out: {out} is in use by another command (rrarm-sim or "
                                    f"rrarm-sweep holds {outdir.lock_path(out)}); wait for it to finish or choose "
                                    "another folder")
        assert snapshot(out) == before and outdir.lock_path(out).exists()
    finally:
        lock.release()
    assert hidden(tmp_path) == []


def test_concurrent_runs_leave_one_complete_folder(tmp_path, paths):
    """Runs started together onto one folder: each either writes the folder or is refused in its
    one line (the folder is in use); the folder is one complete run, nothing is left beside it."""
    out = tmp_path / "r"
    for _ in range(2):
        procs = [start([paths.scenarios / name, "--out", out, "--t-final", "0.1"], tmp_path)
                 for name in ("pd.yaml", "computed_torque.yaml", "pd.yaml")]
        done = [(p, *p.communicate(timeout=600)) for p in procs]
        for proc, _, err in done:
            assert proc.returncode in (0, 2), err
            if proc.returncode == 2:
                assert "is in use by another command" in one_line(err)
        assert any(p.returncode == 0 for p, _, _ in done), [e for _, _, e in done]
        assert outdir.foreign_files(out) == [] and (out / "timeseries.csv").is_file()
        assert hidden(tmp_path) == [], "old folders, temporary folders or lock files left behind"


def test_replacing_without_rename_exchange(tmp_path, capsys, pd_yaml, monkeypatch):
    """The fallback where renameat2 is missing (or the file system refuses): two renames."""
    out = tmp_path / "r"
    assert run(capsys, pd_yaml, "--out", out)[0] == 0
    (out / "timeseries.csv").write_text("old")
    monkeypatch.setattr(outdir, "_exchange", lambda a, b: False)
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 0, cap.err
    assert (out / "timeseries.csv").read_text() != "old" and hidden(tmp_path) == []


# -- 4. write errors ----------------------------------------------------------------------------------
@pytest.mark.parametrize("previous", [False, True])
def test_disk_full_is_one_line_and_leaves_no_partial_output(tmp_path, capsys, pd_yaml, monkeypatch, previous):
    out = tmp_path / "r"
    if previous:
        assert run(capsys, pd_yaml, "--out", out)[0] == 0
    before = snapshot(out) if previous else None

    def full(results, path):
        path.write_text("t,q1\n0,")                        # half a file, then the disk is full
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    monkeypatch.setattr("rrarm.analysis.report.write_timeseries", full)
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 2
    assert one_line(cap.err) == f"error: {pd_yaml}: --out: cannot write {out}: No space left on device"
    assert hidden(tmp_path) == []
    assert (snapshot(out) == before) if previous else not out.exists()


def test_missing_parent_folders_are_removed_again_on_failure(tmp_path, capsys, pd_yaml, monkeypatch):
    def broken(results, path):
        raise OSError(errno.EIO, os.strerror(errno.EIO))
    monkeypatch.setattr("rrarm.analysis.report.write_timeseries", broken)
    code, cap = run(capsys, pd_yaml, "--out", tmp_path / "new" / "deeper" / "r")
    assert code == 2 and "Input/output error" in one_line(cap.err)
    assert list(tmp_path.iterdir()) == []


# -- 5. text from files is printed as text ---------------------------------------------------------
def test_markup_in_the_description_is_printed_as_it_is(tmp_path, capsys, pd_yaml):
    text = pd_yaml.read_text().replace(
        "description: PD set-point regulation with gravity compensation (paper IV.A)",
        'description: "a [/bold] b [s]kept[/s] [red]c"')
    assert "[/bold]" in text
    scenario = tmp_path / "markup.yaml"
    scenario.write_text(text)
    code, cap = run(capsys, scenario, "--out", tmp_path / "r")
    assert code == 0, cap.err
    assert "pd: a [/bold] b [s]kept[/s] [red]c" in cap.out
    assert cap.err == ""


def test_a_failing_summary_is_one_warning_after_complete_outputs(tmp_path, capsys, pd_yaml, monkeypatch):
    def broken(scenario, report):
        raise ValueError("the table broke\nsecond line")
    monkeypatch.setattr("rrarm.analysis.report.summary", broken)
    out = tmp_path / "r"
    code, cap = run(capsys, pd_yaml, "--out", out)
    assert code == 0
    assert one_line(cap.err) == (f"warning: the summary could not be printed (ValueError: the table broke); "
                                 f"the outputs in {out} are complete")
    assert outdir.foreign_files(out) == [] and (out / "metrics.json").is_file()
    assert cap.out == f"wrote {out}/\n" and hidden(tmp_path) == []


# -- 6. an unwritable --out exits 2 before running ----------------------------------------------------
@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores file permissions")
def test_read_only_parent_exits_2_before_running(tmp_path, capsys, pd_yaml, no_run):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o555)
    try:
        code, cap = run(capsys, pd_yaml, "--out", parent / "r")
    finally:
        parent.chmod(0o755)
    assert code == 2 and "Permission denied" in one_line(cap.err)
    assert list(parent.iterdir()) == []


def test_permission_denied_while_staging_exits_2_before_running(tmp_path, capsys, pd_yaml, monkeypatch, no_run):
    """The same path without relying on permissions (root ignores them): mkdtemp refused."""
    import tempfile

    def denied(*a, **k):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
    monkeypatch.setattr(tempfile, "mkdtemp", denied)
    code, cap = run(capsys, pd_yaml, "--out", tmp_path / "sub" / "r")
    assert code == 2
    assert one_line(cap.err) == f"error: {pd_yaml}: --out: cannot write {tmp_path / 'sub' / 'r'}: Permission denied"
    assert list(tmp_path.iterdir()) == []


# -- the lock file is rrarm's own -------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["file", "folder"])
def test_a_users_file_at_the_lock_name_is_refused_and_kept(capsys, paths, tmp_path, kind):
    """A `.NAME.rrarm-lock` that rrarm did not write (a note, a folder) is never deleted: exit 2
    before any work, one line naming it."""
    out = tmp_path / "r4"
    lock = outdir.lock_path(out)
    if kind == "file":
        lock.write_text("my notes\n")
    else:
        lock.mkdir()
    code = main([str(paths.scenarios / "pd.yaml"), "--out", str(out), "--t-final", "0.1", "--no-progress",
                 "--no-figures"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "not written by rrarm" in err, err
    assert not out.exists()
    assert (lock.read_text() == "my notes\n") if kind == "file" else lock.is_dir()


def test_a_stale_rrarm_lock_is_reused(capsys, paths, tmp_path):
    """A lock left by a killed run (the marker, or empty) does not block the next run."""
    out = tmp_path / "r5"
    outdir.lock_path(out).write_bytes(outdir.LOCK_MARKER)
    code = main([str(paths.scenarios / "pd.yaml"), "--out", str(out), "--t-final", "0.1", "--no-progress",
                 "--no-figures"])
    assert code == 0, capsys.readouterr().err
    assert (out / "metrics.json").is_file() and not outdir.lock_path(out).exists()
