"""rrarm-tune --write checks what it writes (docs/tuning.md §5): the copy is named for its gains,
tuned on the scenario's own plant by default, and simulated before it is put in place -- a copy
that diverges is not written (exit 3) unless --allow-diverging; rrarm-sim is the independent judge
of both verdicts.  --force replaces regular files only (rrarm.cli.outfile), and options that are
not finite or out of range are one line naming the option."""
from __future__ import annotations

import math
import os
import socket
import stat

import pytest
import yaml

import rrarm
from rrarm.cli.sim import main as sim_main
from rrarm.cli.tune import main

DIVERGES_AT = 16.18          # pid.yaml with gains tuned on eq. 25 at 10 rad/s (measured by rrarm-sim)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    return code, capsys.readouterr()


def listing(folder):
    return sorted(p.name for p in folder.iterdir())


@pytest.fixture(scope="module")
def short_pid(tmp_path_factory, paths):
    """pid.yaml on 20 s (its expect: dropped): long enough for the linear plant's gains to diverge."""
    data = yaml.safe_load((paths.scenarios / "pid.yaml").read_text())
    data["simulation"]["t_final"] = 20.0
    data.pop("expect")
    path = tmp_path_factory.mktemp("src") / "pid.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_the_default_plant_of_an_arm_scenario_is_its_robot_and_the_copy_runs(tmp_path, capsys, short_pid):
    out_file = tmp_path / "tuned.yaml"
    code, out = run(capsys, "--scenario", short_pid, "--write", out_file, "--json", tmp_path / "n.json")
    assert code == 0, out.err
    import json
    doc = json.loads((tmp_path / "n.json").read_text())
    assert doc["plant"].startswith("arm: the scenario's robot rr (its plant's parameters) linearised at q0 = (0, 0)")
    assert doc["check"]["diverged"] is None and doc["check"]["t_final"] == 20.0
    (line,) = out.err.splitlines()
    assert line.startswith(f"checked: {out_file} simulated over its 20 s without diverging")
    assert "the design is linear about q0 = (0, 0)" in line
    # rrarm-sim agrees: the written file runs to the end (exit 0)
    assert sim_main([str(out_file), "--out", str(tmp_path / "run"), "--no-figures", "--no-progress"]) == 0
    capsys.readouterr()
    assert rrarm.load_scenario(out_file).name == "pid_tuned_wc10_pm60"


def test_a_copy_that_diverges_is_not_written(tmp_path, capsys, short_pid):
    out_file = tmp_path / "lin.yaml"
    code, out = run(capsys, "--plant", "linear", "--scenario", short_pid, "--write", out_file, "--json",
                    tmp_path / "n.json")
    assert code == 3, out.err
    errors = [ln for ln in out.err.splitlines() if ln.startswith("error:")]
    assert errors == [ln for ln in out.err.splitlines() if not ln.startswith("warning:")] and len(errors) == 1
    assert errors[0].startswith(f"error: --write: {out_file} simulated over its 20 s: simulation diverged at t = ")
    assert "--allow-diverging" in errors[0]
    assert listing(tmp_path) == []                                   # neither file, no temporary one


def test_allow_diverging_writes_it_and_rrarm_sim_sees_the_same_divergence(tmp_path, capsys, short_pid):
    out_file = tmp_path / "lin.yaml"
    code, out = run(capsys, "--plant", "linear", "--scenario", short_pid, "--write", out_file, "--allow-diverging")
    assert code == 0, out.err
    assert f"warning: --write: {out_file} simulated over its 20 s: simulation diverged at t = {DIVERGES_AT}" in out.err
    assert listing(tmp_path) == ["lin.yaml"]
    code = sim_main([str(out_file), "--out", str(tmp_path / "run"), "--no-figures", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 3 and f"diverged at t = {DIVERGES_AT}" in err, err


# -- --force: regular files only ---------------------------------------------------------------------
def _fifo(path):
    os.mkfifo(path)


def _socket(path):
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(path))
    return s


def _link(path):
    (path.parent / "real.json").write_text("mine\n")
    os.symlink("real.json", path)


def _dangling(path):
    os.symlink("nowhere.json", path)


def _device(path):
    if os.geteuid() != 0:
        pytest.skip("a device node is made by root only")
    os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))          # a copy of /dev/null, in tmp_path


@pytest.mark.parametrize("make, kind", [(_fifo, "a FIFO (named pipe)"), (_socket, "a socket"), (_link, "a symbolic link"),
                                        (_dangling, "a symbolic link"), (_device, "a character device"),
                                        (lambda p: p.mkdir(), "a folder")])
@pytest.mark.parametrize("option", ["json", "write"])
def test_force_replaces_regular_files_only(tmp_path, capsys, paths, make, kind, option):
    target = tmp_path / "target"
    keep = make(target)
    before = os.lstat(target)
    argv = ["--json", target] if option == "json" else ["--scenario", paths.scenarios / "pid.yaml", "--write", target]
    code, out = run(capsys, *argv, "--force")
    assert code == 2, out.err
    (line,) = out.err.splitlines()
    assert line == f"error: --{option}: {target} is {kind}; only a regular file is ever replaced (name another file)"
    after = os.lstat(target)
    assert (after.st_mode, after.st_ino, after.st_rdev) == (before.st_mode, before.st_ino, before.st_rdev)
    if make is _link:
        assert (tmp_path / "real.json").read_text() == "mine\n"
    assert not [p for p in listing(tmp_path) if p.startswith(".")]  # no temporary file left
    if keep is not None:
        keep.close()


def test_the_kind_is_checked_again_at_the_rename(tmp_path):
    """A FIFO put where a regular file was, between the check and the rename, is not replaced."""
    from rrarm.cli.outfile import OutFileError, commit, prepare
    target = tmp_path / "out.json"
    target.write_text("old\n")
    tmp = prepare(target, "new\n", True, "json")
    target.unlink()
    os.mkfifo(target)
    with pytest.raises(OutFileError, match="is a FIFO"):
        commit(tmp, target, True, "json")
    assert stat.S_ISFIFO(os.lstat(target).st_mode) and listing(tmp_path) == ["out.json"]


def test_force_replaces_a_regular_file(tmp_path, capsys):
    target = tmp_path / "n.json"
    target.write_text("old\n")
    code, out = run(capsys, "--json", target, "--force")
    assert code == 0, out.err
    assert target.read_text().startswith("{") and listing(tmp_path) == ["n.json"]


# -- options: finite and in range, named -------------------------------------------------------------
BAD = [
    (["--N", "1e300"], "--N: must be at most 1e+09"),
    (["--N", "inf"], "--N: must be finite"),
    (["--bandwidth", "1e300"], "--bandwidth: must be at most 1e+06"),
    (["--bandwidth=-inf"], "--bandwidth: must be finite"),
    (["--ti-td", "1e300"], "--ti-td: must be at most 1000"),
    (["--ti-td", "1e-9"], "--ti-td: must be at least 0.001"),
    (["--ti-td", "0"], "--ti-td: must be positive"),
    (["--robot", "rr", "--q0", "1e300,0"], "--q0: must be finite numbers of magnitude at most 1e+06"),
]


@pytest.mark.parametrize("argv, start", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_options_out_of_range(capsys, argv, start):
    code, out = run(capsys, *argv)
    assert code == 2
    assert out.err.splitlines() == [line for line in out.err.splitlines() if line.startswith(f"error: {start}")]
    assert len(out.err.splitlines()) == 1, out.err


@pytest.mark.parametrize("b", ["1e-300", "1e300", "1e-100"])
def test_a_linear_plant_beyond_double_precision_names_the_scenario(tmp_path, capsys, paths, b):
    data = yaml.safe_load((paths.scenarios / "compare_linear.yaml").read_text())
    data["plant"]["b"] = float(b)
    source = tmp_path / "lin.yaml"
    source.write_text(yaml.safe_dump(data))
    code, out = run(capsys, "--scenario", source, "--write", tmp_path / "out.yaml")
    assert code == 2, out.err
    (line,) = out.err.splitlines()
    assert line.startswith("error: --scenario: plant: joint 1: the plant 1/(") and "double precision" in line
    assert listing(tmp_path) == ["lin.yaml"]


def test_random_options_are_tuned_or_one_line(capsys):
    """Every combination of extreme option values: exit 0 with finite gains, or exit 2 with one
    line naming an option."""
    import json
    import tempfile
    hypothesis = pytest.importorskip("hypothesis")
    from hypothesis import given, settings
    from hypothesis import strategies as st
    value = st.one_of(st.sampled_from(["0", "-1", "1e-300", "1e-9", "1e-3", "1", "8", "89.99", "1e3", "1e6",
                                       "1e9", "1e300", "inf", "nan"]),
                      st.floats(min_value=1e-12, max_value=1e12).map(repr))
    names = ["--bandwidth", "--phase-margin", "--N", "--ti-td"]

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(st.lists(st.tuples(st.sampled_from(names), value), min_size=1, max_size=4, unique_by=lambda t: t[0]),
           st.sampled_from([[], ["--robot", "rr"], ["--robot", "rp", "--q0", "0.3,0.2"]]))
    def check(options, plant):
        with tempfile.TemporaryDirectory() as tmp:
            argv = [*plant, *[f"{k}={v}" for k, v in options], "--json", f"{tmp}/n.json"]
            code, out = run(capsys, *argv)
            errors = [ln for ln in out.err.splitlines() if not ln.startswith("warning:")]
            if code == 0:
                doc = json.loads(open(f"{tmp}/n.json").read())
                assert all(math.isfinite(j["pid"][k]) and j["pid"][k] > 0 for j in doc["joints"] for k in
                           ("Kp", "Ki", "Kd")), doc
            else:
                assert code == 2, out.err
                assert len(errors) == 1 and errors[0].startswith("error: --"), out.err
                assert os.listdir(tmp) == []
    check()
