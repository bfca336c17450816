"""Batch benchmark: 10 000 closed-loop runs of the paper scenario (301 steps each, half fuzzy on
the fast engine, half the paper's MPC), each from its own random start pose, through the
lockstep batch (:func:`workbench.batch.simulate_many`, in this process, one core), against the
same kind of runs through the one-run loop :func:`workbench.simulate.simulate`, measured on a
sample of the runs and scaled to the whole count (stated in the figure's note), and the
throughput (runs/s) against the batch size.

Timed: the simulation and each run's Result (tracking errors, metrics, metadata), as a sweep
worker computes them. Not timed: building the two controllers (once, shared by all runs, as in
a sweep) and making the 10 000 scenario variants.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from workbench.bench import Figure

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "paper.toml"


def _runs(count: int, seed: int = 7) -> list[tuple[Any, Any, Any]]:
    """``count`` runs, alternately fuzzy and MPC, each from its own random start pose."""
    from workbench.controllers import ControllerContext, build
    from workbench.scenario import LoadedScenario, load_scenario

    loaded = load_scenario(SCENARIO)
    sc = loaded.scenario
    ref = sc.reference()
    ctls = [build(name, ControllerContext.for_scenario(sc, ref)) for name in ("fuzzy", "mpc")]
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        d, b, th = rng.uniform(0.0, 1.0), rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi)
        pose = [float(ref.x[0] + d * np.cos(b)), float(ref.y[0] + d * np.sin(b)), float(th)]
        run = LoadedScenario(sc.model_copy(update={"initial": sc.initial.model_copy(update={"pose": pose})}),
                             loaded.path, loaded.sha256)
        out.append((run, ctls[i % 2], ref))
    return out


def _seconds(fn: Any) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def throughput(runs: list[tuple[Any, Any, Any]], size: int, repeats: int) -> float:
    """Runs per second of lockstep batches of exactly ``size`` runs (fuzzy and MPC alternating),
    median over ``repeats``."""
    from workbench.batch import simulate_batch
    from workbench.batch.kernel import make_kernel

    def once() -> None:
        for law in (0, 1):
            part = runs[law::2][:size]
            ctls = [c for _, c, _ in part]
            simulate_batch([r for r, _, _ in part], ctls, [x for _, _, x in part], make_kernel(ctls))

    return 2 * size / float(np.median([_seconds(once) for _ in range(repeats)]))


def suite(quick: bool) -> list[Figure]:
    """The batch figures (quick: 1000 runs and a 20-run loop sample instead of 10 000 and 200)."""
    from workbench.batch import simulate_many
    from workbench.batch.sizing import SIZES
    from workbench.simulate import simulate

    count, sample = (1000, 20) if quick else (10_000, 200)
    runs = _runs(count)
    simulate_many(runs[:64])                      # warm-up: imports, tables, first calibration
    batched = _seconds(lambda: [simulate_many(runs)])
    paths = {p for _, p in simulate_many(runs[:4])}
    loop = _seconds(lambda: [simulate(*run) for run in runs[:sample]]) * (count / sample)
    sizes = [1, 16, 64, 256] if quick else [1, 16, 64, 256, 1024]
    rates = {b: throughput(runs, b, 1 if quick else 3) for b in sizes}
    chosen = {law: s.size for (law, _), s in SIZES.states.items()}
    out = [
        Figure("batch_fuzzy_mpc_runs_wall", batched, "s", "<= 20 s" if count == 10_000 else "",
               batched <= 20.0 if count == 10_000 else None,
               f"{count} paper runs (301 steps, half fuzzy fast engine, half MPC), own start poses, batched in one "
               f"process (paths {sorted(paths)}); batch sizes calibrated: {chosen}"),
        Figure("batch_fuzzy_mpc_loop_wall_scaled", loop, "s", "",
               None, f"the one-run loop on a sample of {sample} of the same runs, scaled by {count // sample} "
               "(not run whole)"),
        Figure("batch_speedup_over_loop", loop / batched, "x", ">= 10x", loop / batched >= 10.0,
               "scaled loop time over batched time, measured in the same run"),
    ]
    for b, rate in rates.items():
        out.append(Figure(f"batch_throughput_size_{b}", rate, "runs/s", "", None,
                          f"lockstep batches of {b} fuzzy + {b} MPC runs, median of {1 if quick else 3}"))
    return out
