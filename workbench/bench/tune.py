"""Tuning benchmark: a study of N evaluations on the paper scenario (fuzzy controller, the
heading-error and omega terms of rulebases/paper.toml, 8 random start poses per evaluation,
301 steps per run), on the sweep engine's local Dask cluster of one worker per core.

Figures: the wall time of the whole call (checks, cluster start, every evaluation, no report)
against the target of ≤ 120 s for 2000 evaluations, and evaluations per second. ``--quick``
runs 40 evaluations and extrapolates linearly to 2000 (the note says so). The runs go through
:func:`workbench.tune.evaluate.evaluate`, one chunk of 8 runs per candidate; until a lockstep
simulator of the fuzzy controller exists they are simulated one after the other.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from workbench.bench import Figure

ROOT = Path(__file__).resolve().parents[2]
FULL = 2000
TARGET_S = 120.0


def suite(quick: bool) -> list[Figure]:
    """The tuning figures (see the module docstring)."""
    from workbench.tune.run import tune

    n = 40 if quick else FULL
    spec = ROOT / "tuning" / "paper_fuzzy.toml"
    if not spec.is_file():
        return []
    with tempfile.TemporaryDirectory(prefix="wb-bench-tune-") as tmp:
        t0 = time.perf_counter()
        outcome, _ = tune(spec, Path(tmp) / "study", evaluations=n, write=False, fresh=True)
        wall = time.perf_counter() - t0
    rate = outcome.trials_run / wall if wall > 0 else float("nan")
    projected = wall if not quick else FULL / rate
    workers = os.cpu_count() or 1
    note = (f"{outcome.trials_run} evaluations × 8 runs in {wall:.1f} s on {outcome.mode}"
            + (f"; 2000 projected linearly: {projected:.0f} s" if quick else "")
            + "; per-run loop (no lockstep fuzzy simulator yet)")
    return [
        Figure("tune: 2000 evaluations × 8 starts (fuzzy, paper)", projected, "s", f"<= {TARGET_S:g} s",
               projected <= TARGET_S, note),
        Figure("tune: evaluations per second", rate, "1/s", f">= {FULL / TARGET_S:.1f} 1/s",
               rate >= FULL / TARGET_S, f"{workers} cores; each evaluation is 8 closed-loop runs of 301 steps"),
    ]
