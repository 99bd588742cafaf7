"""Running a sweep: one run (run_one), a chunk of runs (run_chunk, what a Dask worker executes),
and the loop in the parent that submits the chunks not yet written and writes each one as it
finishes (rrarm.sweep.folder: atomically, so an interrupted sweep resumes where it stopped).

Only the metrics travel back from the workers; a run that is refused, diverges or fails is a row
with its status, never the end of the sweep.  run_one uses the public path only (the scenario
parser, rrarm.simulate, SimResult.metrics()): whatever the simulator caches per process between
runs of one loop structure, a sweep gets it without caching anything of its own.
"""
from __future__ import annotations

import math
import os
import uuid

RUN_LOG = "RRARM_SWEEP_RUN_LOG"     # a file run_one appends each run id to (counts the runs computed)
STATUSES = ("ok", "diverged", "refused", "failed")


def run_one(scenario: dict, metrics, source: str = "<sweep run>", run_id: int | None = None,
            folder: str | None = None) -> dict:
    """One run: the scenario data validated by the scenario parser and simulated (a relative
    `robot:` path from ``folder``, the base scenario's folder; rrarm.model.locate); returns the row
    {metric: number (NaN if none), status, diverged_at [s] (NaN unless diverged), reason}:
    ok; diverged (SimulationDiverged, at its time); refused (ScenarioError -- a parameter set that is
    not physical among them -- or a limit of simulate(), with the one-line reason); failed (any
    other exception, its first line)."""
    import rrarm.analysis  # noqa: F401 -- registers SimResult.metrics()
    from rrarm.scenario.runner import simulate
    from rrarm.scenario.schema import ScenarioError, parse_scenario
    from rrarm.sim.simulate import SimulationDiverged
    from rrarm.sweep.metric_names import value_of

    log = os.environ.get(RUN_LOG)
    if log and run_id is not None:
        with open(log, "a") as fh:
            fh.write(f"{run_id}\n")
    row = {name: math.nan for name in metrics}
    row.update(status="ok", diverged_at=math.nan, reason="")
    try:
        result = simulate(parse_scenario(scenario, source, folder=folder))
        values = result.metrics()
    except ScenarioError as exc:
        return {**row, "status": "refused", "reason": str(exc)}
    except SimulationDiverged as exc:
        return {**row, "status": "diverged", "diverged_at": float(exc.time), "reason": str(exc)}
    except ValueError as exc:                # simulate()'s limits, named by argument
        return {**row, "status": "refused", "reason": _first_line(exc)}
    except Exception as exc:                 # noqa: BLE001 -- a bug in one run is that run's row
        return {**row, "status": "failed", "reason": f"{type(exc).__name__}: {_first_line(exc)}"}
    row.update({name: value_of(values, name) for name in metrics})
    return row


def _first_line(exc: BaseException) -> str:
    text = str(exc)
    return text.splitlines()[0] if text else type(exc).__name__


def run_chunk(runs: list, metrics: tuple, source: str, folder: str | None = None) -> list:
    """The rows of a chunk: runs is [(run id, scenario data)], in plan order; source the base
    scenario file (its folder: where relative robot paths are taken from)."""
    if folder is None:
        folder = os.path.dirname(os.path.abspath(source))
    return [{"run": rid, **run_one(data, metrics, f"{source} (run {rid})", rid, folder)} for rid, data in runs]


class SchedulerError(Exception):
    """The scheduler named by --scheduler / cluster: does not answer, or is not a Dask scheduler."""


CONNECT_TIMEOUT = 3.0          # s: the handshake with a scheduler, the raw check and the Client's
HANDSHAKE_MAX_BYTES = 65536    # a Dask handshake is a small dict (about 60 bytes)


def _read_exactly(sock, n: int, deadline: float) -> bytes:
    import socket
    import time
    data = b""
    while len(data) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise socket.timeout
        sock.settimeout(left)
        got = sock.recv(n - len(data))
        if not got:
            raise ConnectionResetError("the connection was closed")
        data += got
    return data


def check_scheduler(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """The raw check before distributed connects (SchedulerError, one line): `address` is
    tcp://HOST:PORT (or HOST:PORT), something listens there, and within `timeout` seconds it sends
    what a Dask comm sends first -- distributed.comm.tcp's frames: an 8-byte length, a prelude of
    frame sizes, and a msgpack handshake dict with the peer's Python version.  Without it, an HTTP
    server keeps distributed waiting and a server with a banner makes it read the banner as a
    length (exabytes)."""
    import socket
    import struct
    import time

    import msgpack
    scheme, _, rest = address.rpartition("://")
    host, _, port = rest.rpartition(":")
    if scheme not in ("", "tcp") or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SchedulerError(f"{address!r} is not a scheduler address tcp://HOST:PORT")
    host = host.strip("[]")
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection((host, int(port)), timeout=timeout) as sock:
            (size,) = struct.unpack("<Q", _read_exactly(sock, 8, deadline))
            if not 16 <= size <= HANDSHAKE_MAX_BYTES:
                raise SchedulerError(f"scheduler {address} is not a Dask scheduler (its first bytes are not a Dask "
                                     "handshake)")
            body = _read_exactly(sock, size, deadline)
    except socket.timeout:
        raise SchedulerError(f"scheduler {address} does not answer (no Dask handshake within {timeout:g} s: "
                             "not a Dask scheduler, or too slow)") from None
    except OSError as exc:
        raise SchedulerError(f"scheduler {address} does not answer ({exc.strerror or exc})") from None
    (n,) = struct.unpack_from("<Q", body)
    try:
        sizes = struct.unpack_from(f"<{n}Q", body, 8) if 1 <= n <= 64 else None
        start = 8 + 8 * n
        handshake = msgpack.loads(body[start:start + sizes[0]], raw=False) if sizes else None
    except Exception:                         # noqa: BLE001 -- whatever it sent, it is not a handshake
        handshake = None
    if not isinstance(handshake, dict) or "python" not in handshake:
        raise SchedulerError(f"scheduler {address} is not a Dask scheduler (its first message is not a Dask "
                             "handshake)")


def connect(address: str | None, workers: int | None = None, timeout: float = CONNECT_TIMEOUT):
    """(client, cluster or None): a distributed.Client of the scheduler at `address` (checked by
    check_scheduler first; SchedulerError when it does not answer within `timeout` s), or of a new
    LocalCluster on loopback with one single-threaded worker process per core (or `workers` of
    them)."""
    import logging

    import dask
    from distributed import Client, LocalCluster
    if address is not None:
        check_scheduler(address, timeout)
        try:
            with dask.config.set({"distributed.comm.timeouts.connect": f"{timeout}s"}):
                return Client(address, timeout=timeout), None
        except Exception as exc:              # noqa: BLE001 -- whatever distributed raises: one line
            why = f"no answer within {timeout:g} s" if isinstance(exc, TimeoutError) else _first_line(exc)
            raise SchedulerError(f"scheduler {address} does not answer ({why})") from None
    cluster = LocalCluster(n_workers=workers or usable_cores(), threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=":0", silence_logs=logging.ERROR)
    try:
        return Client(cluster), cluster
    except BaseException:
        cluster.close()
        raise


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity; os.cpu_count() where there is none)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def execute(plan, folder, client, advance=lambda n: None) -> list:
    """Run the chunks of the plan that the folder does not hold yet, writing each as it finishes.
    Returns [(chunk id, one line)] of chunks that could not be computed (a worker lost, ...);
    their runs are written by a later --resume.  advance(n) is called with the runs of each
    chunk written (a progress bar)."""
    from distributed import as_completed

    from rrarm.sweep.table import chunk_frame
    todo = [c for c in plan.chunks if not folder.has_chunk(c)]
    advance(sum(len(c.runs) for c in plan.chunks) - sum(len(c.runs) for c in todo))
    futures = {}
    for c in todo:
        payload = [(r.run, r.scenario) for r in plan.chunk_runs(c)]
        fut = client.submit(run_chunk, payload, plan.metrics, str(plan.base_path), str(plan.base_path.parent.resolve()),
                            pure=False,
                            key=f"rrarm-sweep-{c.id}-{uuid.uuid4().hex[:8]}")
        futures[fut] = c
    failed = []
    try:
        for fut in as_completed(list(futures)):
            c = futures[fut]
            try:
                rows = fut.result()
            except Exception as exc:         # noqa: BLE001 -- the worker, not a run, failed
                failed.append((c.id, f"{type(exc).__name__}: {_first_line(exc)}"))
                continue
            folder.write_chunk(c, chunk_frame(plan, c, rows))
            advance(len(c.runs))
    finally:
        client.cancel(list(futures), force=True)
    return failed
