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
from workbench.metrics import UNITS
from workbench.scenario import LoadedScenario, Scenario
from workbench.simulate import Result, simulate
from workbench.sweep.files import materialise
from workbench.sweep.plan import Task
from workbench.trajectory import Reference

_CACHE: dict[str, Any] = {}
_CACHE_SIZE = 64


def _cached(key: str, make: Any) -> Any:
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = make()
    return _CACHE[key]


def build(task: Task) -> tuple[LoadedScenario, Controller, Reference]:
    """The loaded scenario, the (cached, reset) controller and the reference of ``task``."""
    sc = Scenario.model_validate(task.scenario)
    loaded = LoadedScenario(sc, None, task.scenario_sha256)
    loaded.path = task.scenario_path  # type: ignore[assignment]
    ref_key = sha256_text(json.dumps([task.scenario["trajectory"], sc.simulation.ts, sc.n_steps], sort_keys=True))
    ref = _cached("ref" + ref_key, sc.reference)
    options = dict(task.options, **{k: str(materialise(v)) for k, v in task.files.items()})
    ctl_key = sha256_text(json.dumps([task.controller, task.options, {k: sha256_text(v) for k, v in task.files.items()},
                                      task.scenario["robot"], ref_key], sort_keys=True, default=str))
    make = factory(task.controller)
    controller = _cached("ctl" + ctl_key, lambda: make(ControllerContext(
        sc.robot, sc.simulation.ts, ref, options, source=f"options of controller '{task.controller}'")))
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


def run_task(task: Task, record_steps: bool) -> dict[str, Any]:
    """Simulate one task; ``{"row": runs.csv row, "steps": columns or None}``."""
    t0 = time.perf_counter()
    try:
        loaded, controller, ref = build(task)
        result = simulate(loaded, controller, ref)
    except Exception as exc:  # recorded in runs.csv with its type; the sweep goes on
        return {"row": _row(task, None, f"{type(exc).__name__}: {exc}".replace("\n", " | "), time.perf_counter() - t0),
                "steps": None}
    result.run_id = task.run_id
    return {"row": _row(task, result, "", time.perf_counter() - t0), "steps": result.columns if record_steps else None}


def run_chunk(tasks: list[Task], record_steps: bool) -> list[dict[str, Any]]:
    """Run ``tasks`` one after the other (the unit of work sent to a Dask worker)."""
    return [run_task(t, record_steps) for t in tasks]


#: Metric columns every runs.csv of a sweep has, in order.
METRIC_COLUMNS = tuple(UNITS)
