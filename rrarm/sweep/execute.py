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
    """The scheduler named by --scheduler / cluster: does not answer."""


def connect(address: str | None, workers: int | None = None, timeout: float = 3.0):
    """(client, cluster or None): a distributed.Client of the scheduler at `address` (SchedulerError
    when it does not answer within `timeout` s), or of a new LocalCluster on loopback with one
    single-threaded worker process per core (or `workers` of them)."""
    import logging

    from distributed import Client, LocalCluster
    if address is not None:
        try:
            return Client(address, timeout=timeout), None
        except (OSError, TimeoutError, ValueError) as exc:
            why = _first_line(exc) if not isinstance(exc, TimeoutError) else f"no answer within {timeout:g} s"
            raise SchedulerError(f"scheduler {address} does not answer ({why})") from None
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=":0", silence_logs=logging.ERROR)
    try:
        return Client(cluster), cluster
    except BaseException:
        cluster.close()
        raise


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
