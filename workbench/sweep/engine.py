"""Run a sweep: check everything, then execute the remaining tasks on Dask and append as they arrive.

Modes: a local Dask cluster (default, one single-threaded worker process per core), an existing
Dask scheduler (``scheduler="tcp://host:8786"``, for users who outgrow one machine; workers need
the workbench installed, not a shared folder), or in-process (``workers=1``, for debugging).
Order of work: validate the spec and plan every point → check the output folder → connect to or
start the cluster → write ``sweep.json`` and skip the run ids already in ``runs.csv`` → run.
A bad input or an unreachable scheduler therefore never writes anything.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator

from workbench.errors import InputError, Problem
from workbench.sweep.plan import Task, plan
from workbench.sweep.spec import read_spec
from workbench.sweep.store import Store
from workbench.sweep.worker import _row, run_chunk


@dataclass
class Progress:
    """Counts after each finished chunk; ``eta_s`` is the estimated time left [s]."""

    ok: int
    failed: int
    total: int
    skipped: int
    elapsed_s: float

    @property
    def remaining(self) -> int:
        return self.total - self.ok - self.failed

    @property
    def eta_s(self) -> float:
        finished = self.ok + self.failed
        return self.elapsed_s / finished * self.remaining if finished else math.nan


@dataclass
class Summary:
    """What a sweep did: counts, wall time [s], where and how it ran."""

    out: Path
    tasks: int
    skipped: int
    ok: int
    failed: int
    wall_s: float
    workers: int
    mode: str


def connect(address: str, timeout: float = 5.0) -> Any:
    """A Dask client of the scheduler at ``address``; a located error within ``timeout`` [s] if none answers."""
    from distributed import Client

    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(Problem("argument --scheduler", "", f"no Dask scheduler answers at '{address}' within "
                                 f"{timeout:g} s ({type(exc).__name__}: {exc})")) from None


def chunks(tasks: list[Task], workers: int, largest: int = 25) -> list[list[Task]]:
    """Split ``tasks`` into about four chunks per worker, at most ``largest`` tasks each.

    Examples
    --------
    >>> [len(c) for c in chunks(list(range(10)), 2)]
    [2, 2, 2, 2, 2]
    """
    size = max(1, min(largest, math.ceil(len(tasks) / max(1, workers * 4))))
    return [tasks[i:i + size] for i in range(0, len(tasks), size)]


def _local(pending: list[Task], record: bool) -> Iterator[list[dict[str, Any]]]:
    for chunk in chunks(pending, 1, largest=25):
        yield run_chunk(chunk, record)


def _dask(client: Any, pending: list[Task], record: bool, workers: int) -> Iterator[list[dict[str, Any]]]:
    from distributed import as_completed

    parts = chunks(pending, workers)
    futures = client.map(run_chunk, parts, record_steps=record, pure=False)
    owner = {f.key: part for f, part in zip(futures, parts)}
    for fut in as_completed(futures):
        try:
            yield fut.result()
        except Exception as exc:  # a worker died or the chunk could not run: record every task of it
            error = f"{type(exc).__name__}: {exc}".replace("\n", " | ")
            yield [{"row": _row(t, None, f"worker: {error}", 0.0), "steps": None} for t in owner[fut.key]]


def local_cluster(n: int, processes: bool = True) -> tuple[Any, Any]:
    """A local Dask cluster of ``n`` single-threaded workers and its client (shared by
    :func:`run_sweep` and :func:`run_tasks`)."""
    import dask
    from distributed import Client, LocalCluster

    # Forked workers start with the workbench already imported; spawned ones spend seconds
    # importing SciPy, python-control and scikit-fuzzy (about 7 s each on a shared 2-core VM).
    method = "fork" if sys.platform == "linux" else dask.config.get("distributed.worker.multiprocessing-method")
    # Dask's own logs stay quiet (shutdown heartbeats); task errors come back through their futures.
    with dask.config.set({"distributed.worker.multiprocessing-method": method}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=None,
                               silence_logs=logging.CRITICAL)
    return cluster, Client(cluster)


def run_sweep(spec_path: str | Path, out: str | Path | None = None, *, workers: int | None = None,
              scheduler: str | None = None, force: bool = False, limit: int | None = None,
              controllers: list[str] | None = None, fmt: str = "csv", processes: bool = True,
              progress: Callable[[Progress], None] | None = None, command: str = "",
              connect_timeout: float = 5.0, retry_failed: bool = False) -> Summary:
    """Run the sweep of ``spec_path`` into ``out`` (default ``runs/sweeps/<name>``); see the module docstring."""
    spec = read_spec(spec_path)
    the_plan = plan(spec, controllers)
    out = Path(out) if out is not None else Path("runs") / "sweeps" / spec.spec.name
    if workers is not None and workers < 1:
        raise InputError(Problem("argument --workers", "", f"must be >= 1, got {workers}"))
    store = Store(out, the_plan, fmt)
    store.guard(force)
    client = cluster = None
    n = workers or (os.cpu_count() or 1)
    try:
        if scheduler:
            client = connect(scheduler, connect_timeout)
            n, mode = max(1, len(client.scheduler_info().get("workers", {}))), f"scheduler {scheduler}"
        elif n > 1:
            cluster, client = local_cluster(n, processes)
            mode = f"local cluster ({n} {'processes' if processes else 'threads'})"
        else:
            mode = "in-process"
        done = store.open(force, command, retry_failed)
        pending = [t for t in the_plan.tasks if t.run_id not in done]
        skipped = len(the_plan.tasks) - len(pending)
        if limit is not None:
            pending = pending[:limit]
        record = spec.spec.record_steps
        state = Progress(0, 0, len(pending), skipped, 0.0)
        t0 = time.perf_counter()
        batches = _dask(client, pending, record, n) if client is not None else _local(pending, record)
        for outcomes in batches:
            store.append(outcomes)
            failed = sum(o["row"]["status"] != "ok" for o in outcomes)
            state = Progress(state.ok + len(outcomes) - failed, state.failed + failed, state.total, skipped,
                             time.perf_counter() - t0)
            if progress:
                progress(state)
        return Summary(out, len(the_plan.tasks), skipped, state.ok, state.failed, time.perf_counter() - t0, n, mode)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def run_tasks(tasks: list[Task], *, workers: int | None = None, scheduler: str | None = None,
              record_steps: bool = False, processes: bool = True, progress: Callable[[Progress], None] | None = None,
              connect_timeout: float = 5.0) -> dict[str, dict[str, Any]]:
    """Run ``tasks`` on the sweep's execution layer (local cluster, ``scheduler`` or in-process for
    ``workers=1``) without a spec or an output folder; returns run id → outcome
    (``{"row": ..., "steps": ...}``, failures recorded as for a sweep). Used by ``workbench grade``."""
    if workers is not None and workers < 1:
        raise InputError(Problem("argument --workers", "", f"must be >= 1, got {workers}"))
    pending = list({t.run_id: t for t in tasks}.values())
    client = cluster = None
    n = workers or (os.cpu_count() or 1)
    try:
        if scheduler:
            client = connect(scheduler, connect_timeout)
            n = max(1, len(client.scheduler_info().get("workers", {})))
        elif n > 1 and len(pending) > 1:
            cluster, client = local_cluster(n, processes)
        done: dict[str, dict[str, Any]] = {}
        state = Progress(0, 0, len(pending), 0, 0.0)
        t0 = time.perf_counter()
        batches = _dask(client, pending, record_steps, n) if client is not None else _local(pending, record_steps)
        for outcomes in batches:
            done.update({o["row"]["run_id"]: o for o in outcomes})
            failed = sum(o["row"]["status"] != "ok" for o in outcomes)
            state = Progress(state.ok + len(outcomes) - failed, state.failed + failed, state.total, 0,
                             time.perf_counter() - t0)
            if progress:
                progress(state)
        return done
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
