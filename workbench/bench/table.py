"""Lookup-table build benchmark: the fast engine's tables of ``rulebases/paper.toml`` (two one-input
systems, 201 samples, ``lookup_refinement`` 32: 6 401 table points each, and 19 200 error-bound points)
built as the engine builds them now against the build before, in the same call, medians over repeats
(process CPU time beside wall time: the machine is shared).

- **before**: every table point and every bound point evaluated exactly on the general path (the
  upsampled grid built per point, :data:`workbench.fuzzy.defuzzify.GENERAL`), as the eager build did;
- **now**: :func:`workbench.fuzzy.fast.build_table` (the fast path, the bound measured only when read);
- **now with the bound read**: the same plus :attr:`Table.error_bound` (what a published run pays).

The ratio of the exact evaluation alone (general / fast path on the same table points) is given too,
so the two causes of the speed-up (the evaluator, the lazy bound) are visible apart.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from workbench.bench import Figure

ROOT = Path(__file__).resolve().parents[2]
TARGET = 10.0


def _median(fn: Callable[[], Any], repeats: int) -> tuple[float, float]:
    """(median wall s, median process CPU s) of ``fn()`` over ``repeats`` calls after one warm-up."""
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def suite(quick: bool) -> list[Figure]:
    """The table-build figures (see the module docstring)."""
    from workbench.fuzzy.fast import bound_points, build_table, interpolate, plan_refinement
    from workbench.fuzzy.inference import compile_systems, values_and_activations
    from workbench.fuzzy.io import load

    rb = load(ROOT / "rulebases" / "paper.toml")
    systems = compile_systems(rb)
    refinement = rb.inference.lookup_refinement
    repeats = 3 if quick else 7
    plans = []
    for s in systems:
        r = plan_refinement(s, refinement)
        axes = [np.linspace(u[0], u[-1], (len(u) - 1) * r + 1) for u in s.in_universe]
        plans.append((s, [m.ravel() for m in np.meshgrid(*axes, indexing="ij")], bound_points(axes)))

    def before() -> None:
        for s, points, bound in plans:
            values_and_activations(s, points, general=True)
            values_and_activations(s, bound, general=True)

    def now() -> None:
        for s in systems:
            build_table(s, refinement)

    def now_bound() -> None:
        for s in systems:
            t = build_table(s, refinement)
            if t is not None:
                _ = t.error_bound, interpolate(t, [np.zeros(1)] * len(s.inputs))

    def general_points() -> None:
        for s, points, _ in plans:
            values_and_activations(s, points, general=True)

    def fast_points() -> None:
        for s, points, _ in plans:
            values_and_activations(s, points)

    (b_w, b_c), (n_w, n_c), (nb_w, nb_c) = _median(before, repeats), _median(now, repeats), _median(now_bound, repeats)
    (g_w, g_c), (f_w, f_c) = _median(general_points, repeats), _median(fast_points, repeats)
    points = sum(len(p[1][0]) for p in plans)
    extra = sum(len(p[2][0]) for p in plans)
    same = f"paper.toml: {len(systems)} tables, {points} table points, {extra} bound points; median of {repeats}"
    return [
        Figure("table build: before / now (paper.toml)", b_c / n_c, "x", f">= {TARGET:g}x", b_c / n_c >= TARGET,
               f"CPU {b_c * 1e3:.0f} ms -> {n_c * 1e3:.0f} ms (wall {b_w * 1e3:.0f} -> {n_w * 1e3:.0f} ms); {same}"),
        Figure("table build with the bound read: before / now", b_c / nb_c, "x", "", None,
               f"CPU {b_c * 1e3:.0f} ms -> {nb_c * 1e3:.0f} ms (wall {b_w * 1e3:.0f} -> {nb_w * 1e3:.0f} ms)"),
        Figure("exact Mamdani evaluation: general / fast path", g_c / f_c, "x", "", None,
               f"the {points} table points: CPU {g_c * 1e3:.0f} ms -> {f_c * 1e3:.0f} ms "
               f"(wall {g_w * 1e3:.0f} -> {f_w * 1e3:.0f} ms)"),
    ]
