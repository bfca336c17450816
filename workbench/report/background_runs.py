"""The slow runs of a live rebuild simulated on forked worker processes from the moment the edit
is seen, while the warm process builds the quick runs' controllers (the edited output's lookup
table), publishes the preview and makes the start-pose study and the stability tables.

Which runs are slow is the warm process's call (:meth:`~workbench.report.live.LiveReport._slow`:
by their last cost; a scikit-fuzzy run not timed yet counts as slow). The workers are forked
copies of the warm process (:func:`~workbench.report.render.forked_pool`: every library already
imported, the same code the run keys name), one fewer than the cores the figures may use and at
least one, so that on this 2-core machine the worker and the warm process each have a core and
the runs' per-step controller times (the report's "Processing time") are not measured while two
processes share one core. A worker builds its run's controller and simulates it exactly as
:func:`workbench.report.runs.simulate_run` does in the warm process; its rows come back by value.
A run whose worker failed (its controller could not be built, it raised, its process died) is
repeated in the warm process, so its own error is raised and shown as it would be without
workers: nothing is swallowed.
"""

from __future__ import annotations

import sys
from functools import partial
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from workbench.report.runs import PlannedRun
    from workbench.report.spec import LoadedSpec

Frames = tuple["pd.DataFrame", "pd.DataFrame"]


def _simulated(r: "PlannedRun", spec: "LoadedSpec") -> tuple[Frames, int]:
    import os

    from workbench.report.runs import simulate_run

    return simulate_run(r, spec), os.getpid()


def processes(runs: int) -> int:
    """Worker processes for ``runs`` slow runs: one fewer than :func:`~workbench.report.render.workers`
    (at least one), never more than the runs."""
    from workbench.report.render import workers

    return max(1, min(runs, workers() - 1))


class BackgroundRuns:
    """``runs`` simulated on forked workers, started at once (see the module docstring)."""

    def __init__(self, runs: list["PlannedRun"], spec: "LoadedSpec"):
        from workbench.report.render import forked_pool, run_job

        self.runs = list(runs)
        self.pool = forked_pool([partial(_simulated, r, spec) for r in self.runs], processes(len(self.runs)))
        self.results = [self.pool.apply_async(run_job, (i,)) for i in range(len(self.runs))]
        self.where: dict[str, int] = {}          # run key → the process id that simulated it

    @staticmethod
    def usable() -> bool:
        """Whether this platform forks (Linux): elsewhere the slow runs are simulated in the warm process."""
        return sys.platform.startswith("linux")

    def collect(self, cache: dict[str, Frames]) -> list["PlannedRun"]:
        """Wait for every run; put each one simulated into ``cache`` (by run key) and return the
        runs whose worker failed (to be repeated by the caller, which raises their own errors)."""
        failed = []
        try:
            for r, result in zip(self.runs, self.results):
                try:
                    cache[r.key], self.where[r.key] = result.get()
                except Exception:  # noqa: BLE001  repeated in the warm process, which raises its own error
                    failed.append(r)
        finally:
            self.close()
        return failed

    def close(self) -> None:
        """Stop the workers (a run still computing is abandoned: a newer edit made it stale)."""
        self.pool.terminate()
        self.pool.join()


def start(runs: list["PlannedRun"], spec: "LoadedSpec") -> Any:
    """:class:`BackgroundRuns` of ``runs``, or None when there are none or the platform does not fork."""
    return BackgroundRuns(runs, spec) if runs and BackgroundRuns.usable() else None
