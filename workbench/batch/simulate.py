"""The lockstep loop: B runs of one batched controller law advanced together, sample by sample.

Per sample k, as in :func:`workbench.simulate.simulate` for one run: read each run's reference,
let its controller see its (optionally noisy) pose, apply its (optionally delayed) command
through its limits, record, integrate Eq. 6 with what its wheels produce. The kernel
(:mod:`workbench.batch.kernel`) does the law, :class:`~workbench.batch.plant.Plant` the robot.
A run whose command is non-finite, or whose law fails, stops with the error the one-run loop
raises; the other runs go on. The compute time recorded per step is the kernel's time divided by
the batch size [s].
"""

from __future__ import annotations

import time
from typing import Any, Sequence

import numpy as np

from workbench.batch.kernel import Kernel, RefArrays
from workbench.batch.plant import Plant
from workbench.errors import SimulationError
from workbench.scenario import LoadedScenario
from workbench.simulate import LOOP_COLUMNS, Result, make_result
from workbench.trajectory import Reference


def simulate_batch(runs: Sequence[LoadedScenario], controllers: Sequence[Any], references: Sequence[Reference],
                   kernel: Kernel) -> list[Result | SimulationError]:
    """Simulate ``runs`` (same number of samples and integrator) with their own controllers and
    references through ``kernel``; one Result, or the run's error, per run."""
    b, n = len(runs), runs[0].scenario.n_steps
    plant = Plant(runs)
    ref = np.stack([np.stack([r.t[:n], r.x[:n], r.y[:n], r.theta[:n], r.v[:n], r.omega[:n]], axis=1)
                    for r in references], axis=2)   # (sample, signal, run)
    rec = np.empty((n, len(LOOP_COLUMNS), b))
    diag = {name: np.full((n, b), np.nan) for name in kernel.diagnostic_names}
    ctime = np.empty(n, dtype=np.int64)
    failed: dict[int, SimulationError] = {}
    alive = np.ones(b, dtype=bool)
    clock = time.perf_counter_ns
    for k in range(n):
        r = RefArrays(k, *ref[k])
        mx, my, mth = plant.measured(k)
        t0 = clock()
        v_cmd, w_cmd, d = kernel.step(k, r, mx, my, mth)
        ctime[k] = (clock() - t0) // b
        bad = alive & ~(np.isfinite(v_cmd) & np.isfinite(w_cmd))
        for i in [*kernel.failures, *np.flatnonzero(bad)]:
            if alive[i]:
                failed[i] = kernel.failures.get(i) or SimulationError(
                    f"{runs[i].scenario.name}/{controllers[i].name}: non-finite command ({float(v_cmd[i])}, "
                    f"{float(w_cmd[i])}) at step {k} (t = {float(r.t[i]):g} s)")
                alive[i] = False
        kernel.failures.clear()
        v_cmd, w_cmd = np.where(alive, v_cmd, 0.0), np.where(alive, w_cmd, 0.0)
        lim = plant.limit(*plant.delayed(k, v_cmd, w_cmd))
        rec[k] = (plant.x, plant.y, plant.th, v_cmd, w_cmd, lim.v, lim.omega, lim.s_right, lim.s_left,
                  lim.saturated, lim.accel_limited)
        for name, values in d.items():
            diag[name][k] = values
        plant.step(k, lim)
    return [failed[i] if i in failed else
            make_result(runs[i], controllers[i], references[i], rec[:, :, i].copy(), ctime.copy(),
                        {name: values[:, i].copy() for name, values in diag.items()})
            for i in range(b)]
