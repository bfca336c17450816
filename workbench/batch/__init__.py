"""Lockstep batched simulation: many closed-loop runs advanced together over NumPy arrays.

:func:`simulate_many` takes runs (scenario, controller, reference), each with its own scenario
values (start pose, disturbance and its seed, limits, sample time, gains), and returns one
outcome per run in order: the :class:`~workbench.results.Result` (or the error the run raised)
and the path it took, ``"batch"`` or ``"loop"``. Runs whose controller class names a batched
kernel (``batch_kernel``; :mod:`workbench.batch.kernel`) and that share the number of samples
and the integrator are stepped together by :func:`~workbench.batch.simulate.simulate_batch`,
in batches sized by :mod:`workbench.batch.sizing`; every other run, and every run with
``batch=False``, goes through the one-run loop :func:`workbench.simulate.simulate`. Both paths
give the same result to 1e-12 per step (tests/test_batch_*.py); the compute time per step of a
batched run is its batch's kernel time divided by the batch size.

Batched laws: Kanayama, Samson, the fuzzy controller on the fast (lookup tables) and exact
engines, the paper's closed-form MPC, LQR. Not batched (the loop): the OSQP MPC ``mpc_qp``, the
scikit-fuzzy engine, ``firing_diagnostics``, and user plug-ins (unless their class names a kernel).
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from workbench.batch.kernel import kernel_class, make_kernel, why_not
from workbench.batch.simulate import simulate_batch
from workbench.batch.sizing import SIZES
from workbench.scenario import LoadedScenario
from workbench.simulate import Result, simulate
from workbench.trajectory import Reference

__all__ = ["Outcome", "batch_reason", "simulate_batch", "simulate_many"]

Run = tuple[LoadedScenario, Any, Reference]
#: (the run's Result or the exception it raised, "batch" or "loop").
Outcome = tuple["Result | Exception", str]


def batch_reason(controller: Any) -> str:
    """Why runs of ``controller`` take the one-run loop ("" when they can be batched)."""
    return why_not([controller])


def _loop(run: Run) -> Outcome:
    try:
        return simulate(*run), "loop"
    except Exception as exc:  # the run's own failure, returned for its record; the others go on
        return exc, "loop"


def simulate_many(runs: Sequence[Run], batch: bool = True) -> list[Outcome]:
    """Simulate ``runs``; batched where possible unless ``batch`` is False (see the module docstring)."""
    out: list[Outcome | None] = [None] * len(runs)
    groups: dict[tuple[Any, int, str], list[int]] = {}
    reasons: dict[int, str] = {}
    for i, (loaded, ctl, _) in enumerate(runs):
        if batch and reasons.setdefault(id(ctl), batch_reason(ctl)) == "":
            sc = loaded.scenario
            groups.setdefault((kernel_class(ctl), sc.n_steps, sc.simulation.integrator), []).append(i)
        else:
            out[i] = _loop(runs[i])
    for (cls, n, _), members in groups.items():
        if len(members) == 1:
            out[members[0]] = _loop(runs[members[0]])
            continue
        start = 0
        while start < len(members):
            part = members[start:start + SIZES.size(cls.__name__, n, len(cls.diagnostic_names))]
            start += len(part)
            t0 = time.perf_counter()
            for i, outcome in zip(part, _batch([runs[i] for i in part])):
                out[i] = outcome
            SIZES.measured(cls.__name__, n, len(part), time.perf_counter() - t0)
    return [o for o in out if o is not None]


def _batch(part: list[Run]) -> list[Outcome]:
    """One lockstep batch; if the kernel itself raises, each run is repeated alone so that its
    own error is recorded against it."""
    ctls = [c for _, c, _ in part]
    try:
        results = simulate_batch([r for r, _, _ in part], ctls, [ref for _, _, ref in part], make_kernel(ctls))
    except Exception:  # not swallowed: every run of the batch runs again alone and keeps its own error
        return [_loop(run) for run in part]
    return [(res, "batch") for res in results]
