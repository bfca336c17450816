"""What a worker runs: a chunk of :class:`~workbench.sweep.plan.Task` s, one outcome per task.

A run that raises is not lost and does not stop the chunk: its outcome has ``status = "failed"``
and the error (type and message) for ``runs.csv``. Built controllers and sampled references are
cached per worker process, keyed by everything that determines them, and reset before each run
(the controller is still built once per distinct definition, never per step).
"""

from __future__ import annotations

import json
import time
from typing import Any

from workbench.controllers import Controller, ControllerContext, factory
from workbench.files import sha256_text
from workbench.manifest import library_versions
from workbench.scenario import LoadedScenario, Scenario
from workbench.simulate import Result, simulate
from workbench.sweep.files import RunFiles, check_read
from workbench.sweep.plan import Task
from workbench.sweep.steps import select
from workbench.trajectory import Reference

_CACHE: dict[str, Any] = {}
_CACHE_SIZE = 64


def _cached(key: str, make: Any) -> Any:
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = make()
    return _CACHE[key]


def build(task: Task, files: RunFiles) -> tuple[LoadedScenario, Controller, Reference]:
    """The loaded scenario, the (cached, reset) controller and the reference of ``task``; the
    files the controller reads are written into ``files`` (this chunk's private folder)."""
    sc = Scenario.model_validate(task.scenario)
    loaded = LoadedScenario(sc, None, task.scenario_sha256)
    loaded.path = task.scenario_path  # type: ignore[assignment]
    ref_key = sha256_text(json.dumps([task.scenario["trajectory"], sc.simulation.ts, sc.n_steps], sort_keys=True))
    ref = _cached("ref" + ref_key, sc.reference)
    ctl_key = sha256_text(json.dumps([task.controller, task.options, {k: sha256_text(v) for k, v in task.files.items()},
                                      task.scenario["robot"], sc.initial.wheel_speeds, ref_key], sort_keys=True, default=str))
    make = factory(task.controller)

    def fresh() -> Controller:
        what = f"options of controller '{task.controller}'"
        made = make(ControllerContext.for_scenario(sc, ref, files.options(task.options, task.files), source=what))
        check_read(made, task.files, what)
        return made

    controller = _cached("ctl" + ctl_key, fresh)
    return loaded, controller, ref


def _row(task: Task, result: Result | None, error: str, wall: float) -> dict[str, Any]:
    row: dict[str, Any] = {"run_id": task.run_id, "controller": task.controller, "scenario": task.scenario.get("name", ""),
                           "status": "ok" if result is not None else "failed", "error": error,
                           "point": task.point, "sample": task.sample, "wall_time_s": wall}
    row.update(task.values)
    if result is not None:
        row.update(result.metrics)
        row.update(result.meta)
    else:
        row.update({f"version_{k}": v for k, v in library_versions().items()})
    return row


def failed_row(task: Task, error: str, wall: float = 0.0) -> dict[str, Any]:
    """The runs.csv row of a task that did not run or did not finish, with its reason."""
    return _row(task, None, error, wall)


def run_task(task: Task, every: int, files: RunFiles) -> dict[str, Any]:
    """Simulate one task; ``{"row": runs.csv row, "steps": the recorded step columns or None}``
    (``every``: 0 none, 1 all, N every N-th step; :mod:`workbench.sweep.steps`)."""
    if task.error:
        return {"row": failed_row(task, task.error), "steps": None}
    t0 = time.perf_counter()
    try:
        loaded, controller, ref = build(task, files)
        result = simulate(loaded, controller, ref)
    except Exception as exc:  # recorded in runs.csv with its type; the sweep goes on
        return {"row": _row(task, None, f"{type(exc).__name__}: {exc}".replace("\n", " | "), time.perf_counter() - t0),
                "steps": None}
    result.run_id = task.run_id
    return {"row": _row(task, result, "", time.perf_counter() - t0), "steps": select(result.columns, every)}


def _batch_key(task: Task) -> str | None:
    """Tasks with equal keys can be stepped together (:mod:`workbench.sweep.batch`); None: cannot."""
    from workbench.sweep.batch import BATCH_LAWS

    dist = task.scenario.get("disturbance")
    if task.error or task.controller not in BATCH_LAWS or task.scenario["simulation"]["integrator"] != "arc" or \
            (dist is not None and Scenario.model_validate(task.scenario).disturbance.is_active()):  # type: ignore[union-attr]
        return None
    same = {k: v for k, v in task.scenario.items() if k not in ("initial", "name", "description", "notes")}
    return sha256_text(json.dumps([task.controller, task.options, task.files, same], sort_keys=True, default=str))


def run_batch(tasks: list[Task], every: int, files: RunFiles) -> list[dict[str, Any]]:
    """Run tasks that differ only in their initial state together (batched simulation)."""
    from workbench.sweep.batch import simulate_batch

    t0 = time.perf_counter()
    loaded, controller, ref = build(tasks[0], files)
    runs = [LoadedScenario(Scenario.model_validate(t.scenario), t.scenario_path, t.scenario_sha256) for t in tasks]  # type: ignore[arg-type]
    results = simulate_batch(runs, controller, ref)
    wall = (time.perf_counter() - t0) / len(tasks)
    out = []
    for task, result in zip(tasks, results):
        result.run_id = task.run_id
        out.append({"row": _row(task, result, "", wall), "steps": select(result.columns, every)})
    return out


def run_chunk(tasks: list[Task], steps: int | bool, batch: bool = True, version: str | None = None) -> list[dict[str, Any]]:
    """Run ``tasks`` (the unit of work sent to a Dask worker; any number of runs): runs that can
    be batched together are (``batch``), the others one after the other. If a batch raises, its
    runs are repeated one by one, so that each failure is recorded against its own run. ``steps``
    selects the step rows returned (0/False none, 1/True all, N every N-th). ``version``: the
    workbench version of the process that sent the chunk; a worker with another version raises
    :class:`VersionMismatch` instead of running. The files the controllers read live in a private
    folder of this call, removed when it returns (or raises)."""
    check_version(version)
    with RunFiles() as files:
        return _run_chunk(tasks, int(steps), batch, files)


class VersionMismatch(RuntimeError):
    """A worker's workbench version differs from the client's (runs would not be comparable)."""


def worker_version() -> str:
    """The workbench version of this process (what a worker reports to the client)."""
    from workbench._version import __version__

    return __version__


def check_version(expected: str | None) -> None:
    """Raise :class:`VersionMismatch` unless ``expected`` is None or this process's version."""
    if expected is not None and expected != worker_version():
        import socket

        raise VersionMismatch(f"worker on {socket.gethostname()} has workbench {worker_version()}, the sweep was "
                              f"started with {expected}; install the same version on every worker (docs/cluster.md)")


def _run_chunk(tasks: list[Task], every: int, batch: bool, files: RunFiles) -> list[dict[str, Any]]:
    groups: dict[str, list[Task]] = {}
    single: list[Task] = []
    for t in tasks:
        key = _batch_key(t) if batch else None
        (groups.setdefault(key, []) if key is not None else single).append(t)
    done: dict[str, dict[str, Any]] = {}
    for group in groups.values():
        if len(group) < 2:
            single += group
            continue
        try:
            outcomes = run_batch(group, every, files)
        except Exception:  # not swallowed: every run of the batch is repeated alone and records its own error
            outcomes = [run_task(t, every, files) for t in group]
        done.update({o["row"]["run_id"]: o for o in outcomes})
    for t in single:
        done[t.run_id] = run_task(t, every, files)
    return [done[t.run_id] for t in tasks]

