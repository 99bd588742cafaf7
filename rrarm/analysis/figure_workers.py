"""A run's figures drawn by a process forked before the run starts.  Importing matplotlib and the
figure code is a sizeable part of the figures' time (0.6-0.7 s of CPU on the loaded 2-core machine
of bench/RESULTS.md); forked before the simulation, the worker spends it while the parent
simulates (the simulation holds Python's lock and one core), and it starts drawing as soon as the
results arrive.  The parent never imports matplotlib then, unless a figure
is left over.

Protocol:
- start(): a temporary file and a pipe are made, then the worker is forked (before any thread
  exists: a child is a copy of the forking thread only), in a process group of its own.  It
  imports the figure code and waits on the pipe.
- draw(results): the parent writes the results, pickled, into the file and their size into the
  pipe.  The worker unpickles them, builds the job list (rrarm.analysis.report's) and draws it
  with rrarm.analysis.parallel_save.in_parallel, which forks one helper per further core
  (matplotlib is imported once, the helpers share it); every job drawn is reported on the
  parent's pipe of finished jobs.  The worker's exit code is 0 when every job was drawn.
- finish(results): waits for the worker; a job nobody reported finished (a process that failed,
  a fork that did not happen) is done by the parent, in-process.  So the files are the same
  either way.
- stop(): on any other way out (the run diverged, a signal, an error) the worker's process group
  is killed and the worker reaped, so that none writes into a folder that is being removed.

The one part of a result that does not pickle is meta["plant_model"] (the plant, which refers to
its compiled module): it is sent as None and the worker puts its own scenario.build_plant() there
(the plots read only its wall_x)."""
from __future__ import annotations

import os
import pickle
import signal
import struct
import tempfile
import threading
from dataclasses import replace
from pathlib import Path

from rrarm.analysis.parallel_save import _Queue, in_parallel

_SIZE = struct.Struct("<q")


class FigureWorkers:
    def __init__(self, scenario, folder: Path, workers: int | None = None):
        self.scenario, self.folder = scenario, Path(folder)
        self.extra = max(1, workers or os.cpu_count() or 1) - 1
        self.pid: int | None = None
        self.go: int | None = None
        self.queue = _Queue(0)                           # only its pipe of finished jobs is used
        self.data = tempfile.TemporaryFile()
        r, w = os.pipe()
        try:
            pid = os.fork()
        except OSError:                                      # no process to spare: drawn in-process
            os.close(r)
            os.close(w)
            return
        if pid == 0:
            code = 1
            try:
                os.setpgid(0, 0)                             # its own group: stop() kills it with its helpers
                os.close(w)
                code = self._worker(r)
            except BaseException:                            # noqa: BLE001 -- its unfinished jobs go to the parent
                code = 1
            os._exit(code)
        try:
            os.setpgid(pid, pid)                             # (both sides: whichever runs first)
        except OSError:
            pass
        os.close(r)
        self.pid, self.go = pid, w

    @classmethod
    def start(cls, scenario, folder: Path, workers: int | None = None):
        """The workers, or None where they cannot be forked (no fork, or a thread already runs)."""
        if not hasattr(os, "fork") or threading.active_count() > 1:
            return None
        return cls(scenario, folder, workers)

    # -- in the worker ----------------------------------------------------------------------
    def _worker(self, go: int) -> int:
        """Exit code 0 when every job was taken and this process and its helpers finished theirs."""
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

        def draw_and_report(k: int) -> None:
            write(jobs[k])
            self.queue.finished(k)
        # The helpers (one more per core) forked from here by parallel_save, matplotlib imported once;
        # a job a helper did not finish is drawn by this process before it leaves the block.
        with in_parallel(list(range(len(jobs))), draw_and_report, self.extra + 1) as work:
            work()
        return 0

    # -- in the parent ----------------------------------------------------------------------
    def draw(self, results: dict) -> None:
        """Send the run's results to the worker, which draws its figures from now on."""
        if self.go is None:
            return
        sent = {label: replace(r, meta={**r.meta, "plant_model": None}) if "plant_model" in r.meta else r
                for label, r in results.items()}
        data = pickle.dumps(sent, protocol=pickle.HIGHEST_PROTOCOL)
        self.data.write(data)
        self.data.flush()
        try:
            os.write(self.go, _SIZE.pack(len(data)))
        except OSError:                                      # a worker that is gone: its jobs are left over
            pass
        self._close_pipe()

    def finish(self, results: dict) -> None:
        """Wait for the worker; draw in-process whatever it and its helpers did not finish."""
        code, pid = None, self.pid
        if pid is not None:
            code = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
            self.pid = None
        finished = self.queue.done()
        self.queue = None
        self.data.close()
        if code == 0:
            return
        if code is not None:                                 # a helper the failed worker left behind
            try:
                os.killpg(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        from rrarm.analysis.report import _figure_jobs
        jobs, write = _figure_jobs(results, self.folder)
        for k, job in enumerate(jobs):
            if k not in finished:
                write(job)

    def stop(self) -> None:
        """Kill and reap the worker and its helpers (any way out but finish); idempotent."""
        self._close_pipe()
        if self.pid is not None:
            try:
                os.killpg(self.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            try:
                os.waitpid(self.pid, 0)
            except ChildProcessError:
                pass
            self.pid = None
        if self.queue is not None:
            self.queue.done()
            self.queue = None
        self.data.close()

    def _close_pipe(self) -> None:
        if self.go is not None:
            os.close(self.go)
            self.go = None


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
