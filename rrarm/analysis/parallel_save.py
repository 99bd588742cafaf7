"""Figures written on all cores: matplotlib spends ~0.1-0.2 s of Python per axes on ticks and text,
and a run's five figures (23 axes for MRAC on rr) took 2-3 s one after the other.  The built
figures are shared with forked children (copy-on-write: nothing is pickled); each child writes its
share of the PNG files and leaves with os._exit, the parent writes the first share and waits.  A
child that fails (or a platform without fork) leaves its figures to the parent, written in-process;
so the files are the same either way."""
from __future__ import annotations

import os
from pathlib import Path


def save_in_parallel(jobs: list, save, workers: int | None = None) -> None:
    """Call save(job) for every job, on up to `workers` processes (default: the cores).  Every job
    is done when this returns, or it raises what save raised in the parent."""
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    if workers == 1 or not hasattr(os, "fork"):
        for job in jobs:
            save(job)
        return
    shares = [jobs[k::workers] for k in range(workers)]
    children = {}
    try:
        for share in shares[1:]:
            try:
                pid = os.fork()
            except OSError:                                  # no process to spare: the parent writes it
                shares[0] = shares[0] + share
                continue
            if pid == 0:                                     # the child: its share, then leave at once
                code = 0
                try:
                    for job in share:
                        save(job)
                except BaseException:                        # noqa: BLE001 -- reported by the exit code
                    code = 1
                os._exit(code)
            children[pid] = share
        for job in shares[0]:
            save(job)
    finally:
        failed = []
        for pid, share in children.items():
            _, status = os.waitpid(pid, 0)
            if not (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0):
                failed += share
    for job in failed:                                       # whatever a child could not write
        save(job)


def png_path(folder: Path, name) -> Path:
    return folder / (name if str(name).lower().endswith(".png") else f"{name}.png")
