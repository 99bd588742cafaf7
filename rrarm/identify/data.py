"""Measured data for identification (docs/identification.md): a CSV or Parquet table with the
columns ``t, q1..qn, tau1..taun`` and optionally ``qd1..qdn`` and ``qdd1..qddn``, or an rrarm-sim
run folder (its timeseries.csv: t, q, qd and tau are taken, the run's other columns -- desired
signals, errors, estimates -- are what rrarm-sim writes beside them).

Refused, with one line naming the file and the column or row (DataError):
- a column missing, an unknown column (a table of another robot: ``q8`` for 7 joints), a
  duplicate column; velocities or accelerations for some joints only;
- a value that is not a finite number (NaN, inf, text), naming the column and the row;
- time not strictly increasing (the row where it fails);
- fewer samples than the parameters to identify (rrarm.identify.least_squares checks the rank).
Rows are numbered as a user counts them in the file: row 1 is the first data row.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

RUN_MARKER = ".rrarm-run"


class DataError(ValueError):
    """Bad measured data; the message is one line naming the file and the column or row."""


@dataclass(frozen=True)
class Measurements:
    """N samples of n joints.  qd / qdd are None when the file has none (rrarm.identify.derivatives
    obtains them)."""

    t: np.ndarray                  # (N,) [s], strictly increasing
    q: np.ndarray                  # (N, n) joint positions [rad, or m for a prismatic joint]
    tau: np.ndarray                # (N, n) joint torques [N m, or N]
    qd: np.ndarray | None = None   # (N, n)
    qdd: np.ndarray | None = None  # (N, n)
    source: str = "<data>"

    @property
    def n(self) -> int:
        return self.q.shape[1]

    def __len__(self) -> int:
        return self.t.shape[0]


def columns_for(n: int) -> dict[str, list[str]]:
    """The column names of each signal for a robot of n joints."""
    return {"t": ["t"], **{k: [f"{k}{i}" for i in range(1, n + 1)] for k in ("q", "qd", "qdd", "tau")}}


def read_table(path: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    """(column names in file order, columns as float arrays) of a CSV or Parquet file.  Text that
    is not a number becomes NaN and is reported by check_finite with its row."""
    import pandas as pd
    suffix = path.suffix.lower()
    if path.exists() and not path.is_file():      # a FIFO would block the read, /dev/zero never end
        raise DataError(f"{path}: not a regular file (a table is a CSV or Parquet file)")
    try:
        if suffix in (".parquet", ".pq"):
            frame = pd.read_parquet(path)
        else:
            frame = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except (OSError, ValueError, ImportError) as exc:
        raise DataError(f"{path}: not a readable {'Parquet' if suffix in ('.parquet', '.pq') else 'CSV'} "
                        f"table ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    except Exception as exc:        # noqa: BLE001 -- pandas and pyarrow raise many kinds on broken files
        raise DataError(f"{path}: not a readable table ({type(exc).__name__})") from None
    names = [str(c) for c in frame.columns]
    seen = set()
    for name in names:
        if name in seen or name.split(".")[0] in seen and name.rsplit(".", 1)[-1].isdigit():
            raise DataError(f"{path}: column {name.split('.')[0]}: appears twice")
        seen.add(name)
    values = {}
    for name in names:
        col = frame[name]
        values[name] = pd.to_numeric(col, errors="coerce").to_numpy(dtype=float, na_value=np.nan)
    return names, values


def _first_bad(values: np.ndarray) -> int | None:
    bad = np.flatnonzero(~np.isfinite(values))
    return int(bad[0]) if bad.size else None


def read_measurements(path, n: int, min_samples: int = 1) -> Measurements:
    """The measurements of a robot with n joints in `path` (a CSV or Parquet file, or an rrarm-sim
    run folder); DataError on any of the faults listed in the module docstring."""
    path = Path(path)
    run = path.is_dir()
    if run:
        path = _run_table(path)
    names, values = read_table(path)
    expected = columns_for(n)
    known = {c for cols in expected.values() for c in cols}
    if not run:
        for name in names:
            if name not in known:
                hint = ""
                for key in ("qdd", "qd", "tau", "q"):
                    if name.startswith(key) and name[len(key):].isdigit():
                        hint = f" (the robot has {n} joints)"
                        break
                raise DataError(f"{path}: column {name}: unknown{hint}; expected t, q1..q{n}, tau1..tau{n}, "
                                f"optionally qd1..qd{n}, qdd1..qdd{n}")
    for key in ("t", "q", "tau"):
        for name in expected[key]:
            if name not in values:
                raise DataError(f"{path}: column {name}: missing (expected t, q1..q{n}, tau1..tau{n})")
    optional = {}
    for key in ("qd", "qdd"):
        present = [c for c in expected[key] if c in values]
        if present and len(present) != n:
            missing = next(c for c in expected[key] if c not in values)
            raise DataError(f"{path}: column {missing}: missing ({key} is given for some joints only)")
        optional[key] = bool(present)
    if optional["qdd"] and not optional["qd"]:
        raise DataError(f"{path}: column qd1: missing (accelerations are given, velocities are not)")
    used = [c for key in ("t", "q", "qd", "qdd", "tau") for c in expected[key] if c in values]
    for name in used:
        row = _first_bad(values[name])
        if row is not None:
            raise DataError(f"{path}: column {name}, row {row + 1}: not a finite number")
    t = values["t"]
    steps = np.diff(t)
    if steps.size and not np.all(steps > 0):
        row = int(np.flatnonzero(~(steps > 0))[0]) + 1
        raise DataError(f"{path}: column t, row {row + 1}: time does not increase ({t[row - 1]!r} -> {t[row]!r})")
    if t.size < min_samples:
        raise DataError(f"{path}: {t.size} samples, fewer than the {min_samples} parameters to identify")

    def stack(key):
        return np.column_stack([values[c] for c in expected[key]]) if optional.get(key, True) else None

    return Measurements(t.copy(), stack("q"), stack("tau"), stack("qd"), stack("qdd"), str(path))


def _run_table(folder: Path) -> Path:
    """The timeseries of an rrarm-sim run folder (its marker names the tool)."""
    try:
        marker = json.loads((folder / RUN_MARKER).read_text())
    except (OSError, ValueError):
        marker = None
    if not isinstance(marker, dict) or marker.get("tool") != "rrarm-sim":
        raise DataError(f"{folder}: a folder, and not an rrarm-sim run folder (no {RUN_MARKER} marker); "
                        "name a CSV or Parquet file")
    table = folder / "timeseries.csv"
    if not table.is_file():
        raise DataError(f"{folder}: the run folder has no timeseries.csv")
    return table
