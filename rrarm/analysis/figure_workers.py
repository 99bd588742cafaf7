"""A run's figures drawn by processes forked before the run starts.  Importing matplotlib and the
figure code takes some 0.3 s of one core; forked before the simulation, the workers spend that
time while the parent simulates (the simulation holds Python's lock and one core), and they start
drawing as soon as the results arrive.  The parent never imports matplotlib then, unless a figure
is left over.

Protocol (one queue of job indices as in rrarm.analysis.parallel_save):
- start(): a temporary file and a pipe per worker are made, then the workers are forked (before
  any thread exists: a child is a copy of the forking thread only).  Each imports the figure code
  and waits on its pipe.
- draw(results): the parent writes the results, pickled, into the file and their size into every
  pipe.  A worker unpickles them, builds the job list (rrarm.analysis.report's, the same order in
  every process) and takes job indices from the queue, pre-filled with 0..MAX_JOBS - 1, until it
  takes one past the last job; it reports each job it finished.  Exit code 0: it saw the end of
  the jobs.
- finish(results, folder): waits for the workers; a job nobody reported finished (a worker that
  failed, a fork that did not happen) is done by the parent, in-process.  So the files are the
  same either way.
- stop(): on any other way out (the run diverged, a signal, an error) the workers are killed and
  reaped, so that none writes into a folder that is being removed.

The one part of a result that does not pickle is meta["plant_model"] (the plant, which refers to
its compiled module): it is sent as None and each worker puts its own scenario.build_plant()
there (the plots read only its wall_x)."""
from __future__ import annotations

import os
import pickle
import signal
import struct
import tempfile
import threading
from dataclasses import replace
from pathlib import Path

from rrarm.analysis.parallel_save import MAX_JOBS, _Queue

_SIZE = struct.Struct("<q")


class FigureWorkers:
    def __init__(self, scenario, folder: Path, workers: int | None = None):
        self.scenario, self.folder = scenario, Path(folder)
        self.pids: list[int] = []
        self.go: list[int] = []
        self.queue = _Queue(MAX_JOBS)
        self.data = tempfile.TemporaryFile()
        self.sent = False
        n = max(1, workers or os.cpu_count() or 1)
        for _ in range(n):
            r, w = os.pipe()
            try:
                pid = os.fork()
            except OSError:                                  # no process to spare: fewer workers
                os.close(r)
                os.close(w)
                break
            if pid == 0:
                code = 1
                try:
                    for fd in (w, *self.go):                 # only its own pipe's read end stays open
                        os.close(fd)
                    code = self._worker(r)
                except BaseException:                        # noqa: BLE001 -- its unfinished job goes to the parent
                    code = 1
                os._exit(code)
            os.close(r)
            self.pids.append(pid)
            self.go.append(w)

    @classmethod
    def start(cls, scenario, folder: Path, workers: int | None = None):
        """The workers, or None where they cannot be forked (no fork, or a thread already runs)."""
        if not hasattr(os, "fork") or threading.active_count() > 1:
            return None
        return cls(scenario, folder, workers)

    # -- in a worker ------------------------------------------------------------------------
    def _worker(self, go: int) -> int:
        from rrarm.analysis.report import _figure_jobs      # matplotlib and the figure code, meanwhile
        head = _read(go, _SIZE.size)
        if len(head) < _SIZE.size:                           # the parent stopped before the results
            return 2
        size = _SIZE.unpack(head)[0]
        results = pickle.loads(_pread(self.data.fileno(), size))
        plant = self.scenario.build_plant()
        for result in results.values():
            if "plant_model" in result.meta:
                result.meta["plant_model"] = plant
        jobs, write = _figure_jobs(results, self.folder)
        while (k := self.queue.take()) is not None and k < len(jobs):
            write(jobs[k])
            self.queue.finished(k)
        return 0

    # -- in the parent ----------------------------------------------------------------------
    def draw(self, results: dict) -> None:
        """Send the run's results to the workers, which draw its figures from now on."""
        sent = {label: replace(r, meta={**r.meta, "plant_model": None}) if "plant_model" in r.meta else r
                for label, r in results.items()}
        data = pickle.dumps(sent, protocol=pickle.HIGHEST_PROTOCOL)
        self.data.write(data)
        self.data.flush()
        for w in self.go:
            try:
                os.write(w, _SIZE.pack(len(data)))
            except OSError:                                  # a worker that is gone: its jobs are left over
                pass
        self._close_pipes()
        self.sent = True

    def finish(self, results: dict) -> None:
        """Wait for the workers; draw in-process whatever none of them finished."""
        codes = []
        while self.pids:                                     # one at a time: stop() reaps the rest
            codes.append(os.waitstatus_to_exitcode(os.waitpid(self.pids[0], 0)[1]))
            self.pids.pop(0)
        finished = self.queue.done()
        self.queue = None
        self.data.close()
        if codes and all(c == 0 for c in codes):
            return
        from rrarm.analysis.report import _figure_jobs
        jobs, write = _figure_jobs(results, self.folder)
        for k, job in enumerate(jobs):
            if k not in finished:
                write(job)

    def stop(self) -> None:
        """Kill and reap whatever workers are left (any way out but finish); idempotent."""
        self._close_pipes()
        for pid in self.pids:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError):
                pass
        self.pids = []
        if self.queue is not None:
            self.queue.done()
            self.queue = None
        self.data.close()

    def _close_pipes(self) -> None:
        for w in self.go:
            os.close(w)
        self.go = []


def _read(fd: int, n: int) -> bytes:
    data = b""
    while len(data) < n and (chunk := os.read(fd, n - len(data))):
        data += chunk
    return data


def _pread(fd: int, n: int) -> bytes:
    parts, offset = [], 0
    while offset < n and (chunk := os.pread(fd, n - offset, offset)):
        parts.append(chunk)
        offset += len(chunk)
    return b"".join(parts)
