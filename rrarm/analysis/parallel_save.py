"""Figures made and written on all cores: matplotlib spends ~0.1-0.2 s of Python per axes on ticks
and text, and a run's figures (26 axes for MRAC on rr) took 2-3 s one after the other.  Forked
children share the parent's memory (copy-on-write: the runs' results, matplotlib once imported;
nothing is pickled).  Every process takes the next job from a pipe until none is left -- build a
figure, write its PNG -- and reports each job it finished on a second pipe; a child leaves with
os._exit.  A job no process reported done (a child that failed, no fork on the platform) is done by
the parent afterwards, in-process; so the files are the same either way, and the figures are spread
by what they cost, not by their number.

``in_parallel`` forks at once and lets the parent do other work (timeseries.csv, metrics.json)
before it joins in; it must be entered before the process starts any thread: a child is a copy of
the forking thread only, and a lock another thread held at the fork would stay held in it."""
from __future__ import annotations

import os
import struct
from contextlib import contextmanager
from pathlib import Path

_INDEX = struct.Struct("<i")      # 4 bytes: a pipe read or write of at most PIPE_BUF bytes is atomic
MAX_JOBS = 4096                   # the pipes hold every index at once (4096 x 4 bytes < 64 KiB)


class _Queue:
    """Job indices in a pipe (taken atomically, one read each) and finished ones in another."""

    def __init__(self, n: int):
        self.todo_r, todo_w = os.pipe()
        os.write(todo_w, b"".join(_INDEX.pack(k) for k in range(n)))
        os.close(todo_w)                                    # readers see the end once all are taken
        self.done_r, self.done_w = os.pipe()

    def take(self) -> int | None:
        data = os.read(self.todo_r, _INDEX.size)
        return _INDEX.unpack(data)[0] if data else None

    def finished(self, k: int) -> None:
        os.write(self.done_w, _INDEX.pack(k))

    def done(self) -> set[int]:
        os.close(self.done_w)
        data = b""
        while chunk := os.read(self.done_r, 65536):
            data += chunk
        os.close(self.done_r)
        os.close(self.todo_r)
        return {k for (k,) in _INDEX.iter_unpack(data)}


def _work(jobs: list, do, queue: _Queue) -> None:
    while (k := queue.take()) is not None:
        do(jobs[k])
        queue.finished(k)


@contextmanager
def in_parallel(jobs: list, do, workers: int | None = None):
    """Fork up to `workers` - 1 children (default: the cores) that start on the jobs at once; yields
    a function the parent calls inside the block to take its part.  On leaving, waits for the
    children and does every job nobody finished.  Every job is done once the block is left
    normally; an error in the block is raised after the children finish."""
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs) or 1))
    if workers == 1 or not hasattr(os, "fork") or len(jobs) > MAX_JOBS:
        yield lambda: [do(job) for job in jobs]
        return
    queue, children, finished = _Queue(len(jobs)), [], set()
    try:
        for _ in range(workers - 1):
            try:
                pid = os.fork()
            except OSError:                                  # no process to spare: the others take more
                break
            if pid == 0:                                     # the child: jobs until none are left, then leave
                code = 0
                try:
                    _work(jobs, do, queue)
                except BaseException:                        # noqa: BLE001 -- its unfinished job goes to the parent
                    code = 1
                os._exit(code)
            children.append(pid)
        yield lambda: _work(jobs, do, queue)
    finally:
        for pid in children:
            os.waitpid(pid, 0)
        finished = queue.done()
    for k, job in enumerate(jobs):                           # whatever no process finished
        if k not in finished:
            do(job)


def save_in_parallel(jobs: list, save, workers: int | None = None) -> None:
    """Call save(job) for every job, on up to `workers` processes (default: the cores).  Every job
    is done when this returns, or it raises what save raised in the parent."""
    with in_parallel(jobs, save, workers) as work:
        work()


def png_path(folder: Path, name) -> Path:
    return folder / (name if str(name).lower().endswith(".png") else f"{name}.png")
