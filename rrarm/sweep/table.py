"""The results table: one row per run, in plan order --

    run, point, controller, <one column per varied field>, <one per metric>, status, diverged_at, reason

(a vector-valued field has one column per entry, `plant.q0[0]`; a `scale` axis the factor,
`controller.Gamma:scale`).  Chunks are stored as Parquet with these columns and dtypes; the
final table is their concatenation in plan order, so a resumed sweep gives the same table."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd


def columns(plan) -> list:
    return ["run", "point", "controller", *plan.input_columns, *plan.metrics, "status", "diverged_at", "reason"]


def chunk_frame(plan, chunk, rows: list) -> pd.DataFrame:
    """The rows of a chunk (run_chunk's output) with the plan's inputs, as a typed frame."""
    by_id = {row["run"]: row for row in rows}
    if sorted(by_id) != sorted(chunk.runs):
        raise ValueError(f"chunk {chunk.id}: rows for runs {sorted(by_id)}, expected {list(chunk.runs)}")
    records = []
    for run in plan.chunk_runs(chunk):
        row = by_id[run.run]
        records.append({"run": run.run, "point": run.point, "controller": run.controller,
                        **{c: run.inputs.get(c, math.nan) for c in plan.input_columns},
                        **{m: row[m] for m in plan.metrics},
                        "status": row["status"], "diverged_at": row["diverged_at"], "reason": row["reason"]})
    return typed(pd.DataFrame.from_records(records, columns=columns(plan)), plan)


def typed(frame: pd.DataFrame, plan) -> pd.DataFrame:
    dtypes = {"run": np.int64, "point": np.int64, "controller": object, "status": object, "reason": object,
              "diverged_at": np.float64, **{c: np.float64 for c in (*plan.input_columns, *plan.metrics)}}
    return frame.astype(dtypes)


def assemble(plan, frames: list) -> pd.DataFrame:
    """The final table: the chunks' frames in plan order, checked to hold every run once."""
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=columns(plan))
    table = typed(table, plan)
    if table["run"].tolist() != list(range(len(plan.runs))):
        raise ValueError("the chunks do not hold every run of the plan exactly once, in order")
    return table


def write_parquet(table: pd.DataFrame, path) -> None:
    table.to_parquet(path, engine="pyarrow", index=False)


def write_csv(table: pd.DataFrame, path) -> None:
    # repr-exact floats: the CSV reads back to the same numbers as the Parquet file
    table.to_csv(path, index=False, float_format=None)


def read_parquet(path) -> pd.DataFrame:
    return pd.read_parquet(path, engine="pyarrow")


def worst(plan, table: pd.DataFrame):
    """(row, metric) of the ok run with the largest first metric, or (None, metric) if none."""
    metric = plan.metrics[0]
    ok = table[(table["status"] == "ok") & table[metric].notna()]
    if ok.empty:
        return None, metric
    return ok.loc[ok[metric].idxmax()], metric


def summary(plan, table: pd.DataFrame) -> str:
    """A few lines for the terminal: runs by status, and the metrics' median / max per controller."""
    counts = table["status"].value_counts()
    lines = [f"{len(table)} runs: " + ", ".join(f"{counts.get(s, 0)} {s}" for s in ("ok", "diverged", "refused", "failed")
                                                if counts.get(s, 0) or s == "ok")]
    for label in plan.controllers:
        part = table[(table["controller"] == label) & (table["status"] == "ok")]
        stats = []
        for m in plan.metrics:
            v = part[m].dropna()
            stats.append(f"{m} median {v.median():.4g} max {v.max():.4g}" if len(v) else f"{m} -")
        lines.append(f"  {label}: " + "; ".join(stats))
    binned = summary_of(plan, table)
    if binned is not None:
        from rrarm.sweep.binned import statements
        lines += statements(binned)
    return "\n".join(lines)


def summary_of(plan, table: pd.DataFrame) -> dict | None:
    """The binned summary of the table (rrarm.sweep.binned) when the sweep file asks for one."""
    if plan.binned is None:
        return None
    from rrarm.sweep.binned import summarise
    return summarise(table, plan.controllers, plan.metrics, plan.binned.input, plan.binned.edges)
