"""Sweep benchmark: wall time of 1000 closed-loop runs (301 steps each, half fuzzy, half MPC) through
the sweep engine on a local Dask cluster of 2 worker processes, and the speed-up of 2 workers over 1.

Each run is a different random start pose on the paper scenario; results go to ``runs.csv``
only (``record_steps = false``). The wall time includes planning, starting the cluster and
writing the CSV. If the fuzzy or MPC controller is not installed, the Kanayama and Samson laws
stand in and the note says so.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from workbench.bench import Figure
from workbench.defaults import shipped
from workbench.controllers import available

_SPEC = """
scenario = "{scenario}"
controllers = [{controllers}]
seed = 7
samples = {samples}
record_steps = false
[[axes]]
location = "start.distance"
random = "uniform"
low = 0.0
high = 1.0
[[axes]]
location = "start.bearing"
random = "uniform"
low = -3.14159
high = 3.14159
"""


def _wall(spec: Path, out: Path, workers: int) -> tuple[float, int]:
    from workbench.sweep.engine import run_sweep

    t0 = time.perf_counter()
    summary = run_sweep(spec, out, workers=workers, force=True)
    return time.perf_counter() - t0, summary.ok


def _spin(n: int) -> float:
    """A pure-Python CPU loop; its wall time [s]."""
    t0 = time.perf_counter()
    total = 0
    for i in range(n):
        total += i
    return time.perf_counter() - t0


def parallel_ceiling(n: int = 5_000_000) -> float:
    """Throughput of two CPU-bound processes at once over one alone on this machine [x] (about 2 on
    two free cores; less when the cores are shared or are hyperthreads)."""
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(2) as pool:
        list(pool.map(_spin, [1000, 1000]))           # start both processes first
        alone = pool.submit(_spin, n).result()
        t0 = time.perf_counter()
        list(pool.map(_spin, [n, n]))
        both = time.perf_counter() - t0
    return 2.0 * alone / both


def suite(quick: bool) -> list[Figure]:
    """The sweep figures (quick: 100 runs instead of 1000)."""
    names: list[str] = [n for n in ("fuzzy", "mpc") if n in available()]
    note = "fuzzy and MPC" if len(names) == 2 else "fuzzy/MPC not installed: kanayama and samson stand in"
    if len(names) < 2:
        names = ["kanayama", "samson"]
    runs = 100 if quick else 1000
    scenario = shipped("scenarios/paper.toml")
    with tempfile.TemporaryDirectory(prefix="wb-bench-sweep-") as tmp:
        spec = Path(tmp) / "bench.toml"
        spec.write_text(_SPEC.format(scenario=scenario.as_posix(), controllers=", ".join(f'"{n}"' for n in names),
                                     samples=runs // len(names)), encoding="utf-8")
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        one, ok1 = _wall(spec, Path(tmp) / "one", 1)
        two, ok2 = _wall(spec, Path(tmp) / "two", 2)
    label = f"{runs} closed-loop runs (301 steps, {note}), 2 local workers"
    return [
        Figure("sweep_runs_2_workers", two, "s", target="<= 30 s" if runs == 1000 else "",
               target_met=(two <= 30.0) if runs == 1000 else None, note=f"{label}: {ok2} ok; includes cluster start-up and runs.csv"),
        Figure("sweep_runs_in_process", one, "s", note=f"same {runs} runs, 1 worker: {ok1} ok"),
        Figure("sweep_speedup_2_workers", one / two, "x",
               note=f"{os.cpu_count()} cores, 1-min load average {load:.1f} at the start (shared machine)"),
        Figure("sweep_machine_ceiling_2_processes", parallel_ceiling(), "x",
               note="2 CPU-bound processes over 1, measured after the sweeps, a moment of the shared load: context, not a bound"),
    ]
