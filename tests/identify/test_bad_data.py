"""Bad measured data given to rrarm-identify: one line on stderr naming the file and the column or
row, exit 2, no traceback, nothing written.  The data is of rr_standard (2 joints, 4 base
parameters + 2 frictions); its torques come from the robot itself (what is tested is the input
handling, not the numbers)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rrarm.cli.identify import main
from tests.identify.conftest import fourier

ROBOT = "rr_standard"


def table(n_samples=400, still_joint=None):
    import rrarm
    robot = rrarm.Robot.load(ROBOT, d1=0.3, d2=0.2)
    t, q, qd, qdd = fourier(2, 0, 4.0, 3, 4.0 / n_samples, 1, 0.5)
    if still_joint is not None:
        q[:, still_joint], qd[:, still_joint], qdd[:, still_joint] = 0.3, 0.0, 0.0
    tau = robot.inverse_dynamics_batch(q, qd, qdd)
    cols = {"t": t, "q1": q[:, 0], "q2": q[:, 1], "qd1": qd[:, 0], "qd2": qd[:, 1],
            "qdd1": qdd[:, 0], "qdd2": qdd[:, 1], "tau1": tau[:, 0], "tau2": tau[:, 1]}
    return pd.DataFrame(cols)


def run(tmp_path, capsys, frame=None, text=None, name="data.csv", extra=()):
    path = tmp_path / name
    if text is not None:
        path.write_bytes(text) if isinstance(text, bytes) else path.write_text(text)
    elif name.endswith(".parquet"):
        frame.to_parquet(path)
    else:
        frame.to_csv(path, index=False)
    out = tmp_path / "out"
    code = main([str(path), "--robot", ROBOT, "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert not out.exists() and not any(p.name.startswith(".out") for p in tmp_path.iterdir())
    return lines[0]


def test_good_data_is_accepted(tmp_path, capsys):
    """The baseline the bad variants break: the same table goes through."""
    path = tmp_path / "data.csv"
    table().to_csv(path, index=False)
    assert main([str(path), "--robot", ROBOT, "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "parameters.json").is_file()


def test_nan(tmp_path, capsys):
    f = table()
    f.loc[4, "q2"] = np.nan
    assert run(tmp_path, capsys, f).endswith("data.csv: column q2, row 5: not a finite number")


def test_inf(tmp_path, capsys):
    f = table()
    f.loc[10, "tau1"] = np.inf
    assert "column tau1, row 11: not a finite number" in run(tmp_path, capsys, f)


def test_text_in_a_number_column(tmp_path, capsys):
    text = table().to_csv(index=False).splitlines()
    text[3] = "abc" + text[3][text[3].index(","):]
    assert "column t, row 3: not a finite number" in run(tmp_path, capsys, text="\n".join(text) + "\n")


def test_time_not_increasing(tmp_path, capsys):
    f = table()
    f.loc[20, "t"] = f.loc[19, "t"]
    assert "column t, row 21: time does not increase" in run(tmp_path, capsys, f)


def test_fewer_samples_than_parameters(tmp_path, capsys):
    assert "5 samples, fewer than the 6 parameters" in run(tmp_path, capsys, table().iloc[:5])


def test_a_joint_that_never_moves(tmp_path, capsys):
    msg = run(tmp_path, capsys, table(still_joint=1))
    assert "not identifiable" in msg and "d2" in msg and "d1" not in msg


def test_missing_column(tmp_path, capsys):
    assert "column tau2: missing" in run(tmp_path, capsys, table().drop(columns=["tau2"]))


def test_extra_joint_column(tmp_path, capsys):
    f = table()
    f["q3"] = 0.0
    assert "column q3: unknown (the robot has 2 joints)" in run(tmp_path, capsys, f)


def test_unknown_column(tmp_path, capsys):
    f = table()
    f["temperature"] = 20.0
    assert "column temperature: unknown" in run(tmp_path, capsys, f)


def test_velocities_of_some_joints_only(tmp_path, capsys):
    msg = run(tmp_path, capsys, table().drop(columns=["qd2", "qdd1", "qdd2"]))
    assert "column qd2: missing (qd is given for some joints only)" in msg


def test_duplicate_column(tmp_path, capsys):
    text = table().to_csv(index=False).splitlines()
    text = [line + "," + line.split(",")[1] for line in text]
    text[0] = text[0].rsplit(",", 1)[0] + ",q1"
    assert "column q1: appears twice" in run(tmp_path, capsys, text="\n".join(text) + "\n")


def test_uneven_sampling_needs_given_derivatives(tmp_path, capsys):
    f = table().drop(columns=["qd1", "qd2", "qdd1", "qdd2"])
    f.loc[30:, "t"] += 0.003
    assert "column t, row 31: the sampling is not uniform" in run(tmp_path, capsys, f)


def test_cutoff_above_nyquist(tmp_path, capsys):
    f = table().drop(columns=["qd1", "qd2", "qdd1", "qdd2"])
    assert "--cutoff: must be between 0 and the Nyquist frequency" in run(tmp_path, capsys, f, extra=("--cutoff", "1e6"))


def test_parquet_nan(tmp_path, capsys):
    f = table()
    f.loc[7, "qdd1"] = np.nan
    assert "data.parquet: column qdd1, row 8: not a finite number" in run(tmp_path, capsys, f, name="data.parquet")


def test_unreadable_parquet(tmp_path, capsys):
    assert "not a readable" in run(tmp_path, capsys, text=b"not parquet at all", name="data.parquet")


def test_missing_file(tmp_path, capsys):
    out = tmp_path / "out"
    assert main([str(tmp_path / "nope.csv"), "--robot", ROBOT, "--out", str(out)]) == 2
    assert "nope.csv: no such file" in capsys.readouterr().err and not out.exists()


def test_unknown_robot(tmp_path, capsys):
    path = tmp_path / "data.csv"
    table().to_csv(path, index=False)
    assert main([str(path), "--robot", "no_such_robot", "--out", str(tmp_path / "out")]) == 2
    assert "--robot: no shipped robot 'no_such_robot'" in capsys.readouterr().err


@pytest.mark.parametrize("bad", ["folder", "foreign"])
def test_out_folder_of_the_user_is_refused(tmp_path, capsys, bad):
    path = tmp_path / "data.csv"
    table().to_csv(path, index=False)
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main([str(path), "--robot", ROBOT, "--out", str(out)]) == 2
    assert "holds files rrarm did not write (notes.txt)" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "mine" and sorted(p.name for p in out.iterdir()) == ["notes.txt"]


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_fifo_or_a_device_is_refused_without_reading(tmp_path, capsys, kind):
    """A FIFO with no writer would block the read forever, /dev/zero would never end."""
    import os
    if kind == "fifo":
        data = tmp_path / "data.csv"
        os.mkfifo(data)
    else:
        data = Path("/dev/zero")
    out = tmp_path / "out"
    assert main([str(data), "--robot", ROBOT, "--out", str(out)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.endswith(f"{data}: not a regular file (a table is a CSV or Parquet file)") and not out.exists()
