"""The files of a sweep folder, each written atomically (a temporary file beside it, then
os.replace), so that an interruption at any moment leaves only whole files:

    plan.json              the plan's digest, its inputs' digests and chunk ids (what --resume checks)
    chunks/<id>.parquet    one per finished chunk (rrarm.sweep.table's columns)
    table.parquet, table.csv, summary.json (binned:), figures/*.png   at the end

Every file the sweep may write -- temporaries included, with fixed names -- is listed up front by
the `listed` callback (the command line writes rrfiles.outdir's marker with it), so the folder is
always one that rrarm recognises as its own, even right after a kill."""
from __future__ import annotations

import json
import os
from pathlib import Path

from rrarm.sweep import table as tables

PLAN_FILE = "plan.json"
TABLES = ("table.parquet", "table.csv")
SUMMARY = "summary.json"       # the binned summary and its statements (a sweep file with binned:)


def temp_name(name: str) -> str:
    """The fixed temporary name of a file of the folder ('chunks/x.parquet' -> 'chunks/.x.parquet.tmp')."""
    head, _, tail = name.rpartition("/")
    return f"{head}/.{tail}.tmp" if head else f".{tail}.tmp"


def atomic_write(path: Path, write) -> None:
    """write(temporary path), then rename it onto path."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass
        raise


class SweepFolder:
    def __init__(self, path: Path, plan):
        self.path, self.plan = Path(path), plan

    def chunk_path(self, chunk) -> Path:
        return self.path / "chunks" / f"{chunk.id}.parquet"

    def files(self) -> list:
        """Every file a sweep of this plan may write (relative names), figures and temporaries
        included, whichever flags a run of it is given."""
        from rrarm.sweep.figures import figure_names
        names = [PLAN_FILE, *TABLES, *([SUMMARY] if self.plan.binned is not None else []),
                 *(f"chunks/{c.id}.parquet" for c in self.plan.chunks), *(f"figures/{f}" for f in figure_names(self.plan))]
        return names + [temp_name(n) for n in names]

    def plan_record(self) -> dict:
        return {"tool": "rrarm-sweep", "name": self.plan.name, "digest": self.plan.digest,
                "inputs": self.plan.inputs, "runs": len(self.plan.runs), "chunks": [c.id for c in self.plan.chunks]}

    def write_plan(self) -> None:
        text = json.dumps(self.plan_record(), indent=1) + "\n"
        atomic_write(self.path / PLAN_FILE, lambda p: p.write_text(text))

    def recorded(self) -> dict | None:
        """plan.json's record (plan_record of the plan that made the folder), or None when there is
        none readable."""
        try:
            record = json.loads((self.path / PLAN_FILE).read_text())
            return record if isinstance(record, dict) and isinstance(record.get("digest"), str) else None
        except (OSError, ValueError):
            return None

    def has_chunk(self, chunk) -> bool:
        """A chunk file that reads back with this chunk's runs (a damaged one is computed again)."""
        path = self.chunk_path(chunk)
        if not path.is_file():
            return False
        try:
            runs = tables.read_parquet(path)["run"].tolist()
        except Exception:                 # noqa: BLE001 -- unreadable: compute the chunk again
            return False
        return runs == list(chunk.runs)

    def write_chunk(self, chunk, frame) -> None:
        (self.path / "chunks").mkdir(exist_ok=True)
        atomic_write(self.chunk_path(chunk), lambda p: tables.write_parquet(frame, p))

    def chunks_written(self) -> int:
        return sum(self.chunk_path(c).is_file() for c in self.plan.chunks)

    def table(self):
        return tables.assemble(self.plan, [tables.read_parquet(self.chunk_path(c)) for c in self.plan.chunks])

    def write_tables(self, table) -> None:
        """table.parquet, table.csv and (with binned:) summary.json."""
        atomic_write(self.path / "table.parquet", lambda p: tables.write_parquet(table, p))
        atomic_write(self.path / "table.csv", lambda p: tables.write_csv(table, p))
        summary = tables.summary_of(self.plan, table)
        if summary is not None:
            from rrarm.sweep.binned import statements
            text = json.dumps({**summary, "statements": statements(summary)}, indent=1) + "\n"
            atomic_write(self.path / SUMMARY, lambda p: p.write_text(text))
