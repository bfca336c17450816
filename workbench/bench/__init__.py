"""Benchmark harness behind ``workbench bench``: named figures with value, unit and target.

Each suite is a function ``suite(quick: bool) -> list[Figure]`` registered in :data:`SUITES`
(``"module:function"``). Speed figures are medians over repeats and, where a reference
implementation exists, ratios against it measured in the same run (the machines are shared and
noisy). Nothing here asserts; the JSON output is tracked over time.
"""

from __future__ import annotations

import importlib
import statistics
import time
from dataclasses import asdict, dataclass
from typing import Any, Callable


@dataclass
class Figure:
    """One benchmark figure; ``target_met`` is None when there is no target."""

    name: str
    value: float
    unit: str
    target: str = ""
    target_met: bool | None = None
    note: str = ""

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


#: Suites run by ``workbench bench``, in order.
SUITES: dict[str, str] = {
    "simulation": "workbench.bench.simulation:suite",
    "fuzzy": "workbench.bench.fuzzy:suite",
    "table": "workbench.bench.table:suite",
    "mpc": "workbench.bench.mpc:suite",
    "report": "workbench.bench.report:suite",
    "live": "workbench.bench.report:live_suite",
    "sweep": "workbench.bench.sweep:suite",
    "batch": "workbench.bench.batch:suite",
    "grade": "workbench.bench.grade:suite",
    "inputs": "workbench.bench.inputs:suite",
    "tune": "workbench.bench.tune:suite",
}


def median_time(fn: Callable[[], Any], repeats: int, warmup: int = 1) -> float:
    """Median wall time [s] of ``fn()`` over ``repeats`` calls after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def run_suites(names: list[str] | None = None, quick: bool = False,
               progress: Callable[[str], None] | None = None) -> list[Figure]:
    """Run the named suites (all available ones by default); ``progress`` hears each suite start."""
    figures: list[Figure] = []
    chosen = [n for n in SUITES if not names or n in names]
    for i, name in enumerate(chosen, 1):
        target = SUITES[name]
        module, func = target.split(":")
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name == module:
                continue
            raise
        t0 = time.perf_counter()
        if progress:
            progress(f"[{i}/{len(chosen)}] {name} ...")
        found = getattr(mod, func)(quick)
        figures.extend(found)
        if progress:
            progress(f"[{i}/{len(chosen)}] {name}: {len(found)} figure(s) in {time.perf_counter() - t0:.1f} s")
    return figures
