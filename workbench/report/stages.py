"""Per-stage times of a report rebuild: where the wall and CPU seconds of a live edit go.

A :class:`Stages` is made per rebuild (:class:`~workbench.report.live.LiveReport`) and set as
the current one; code anywhere in the report layer marks its stages with ``with stage("name"):``
(a no-op when no rebuild is timed, so ``workbench report`` pays nothing). Times are *exclusive*:
a stage inside another is subtracted from the outer one, so the stages of a page add up to its
time. The CPU seconds are the calling thread's (``time.thread_time``), so the server's and the
figure renderer's threads do not count against a stage. The live loop's log line and ``/status``
show them (``stages``), and ``workbench bench --only live`` records them beside its figures.

Examples
--------
>>> s = Stages()
>>> with s.current():
...     with stage("outer"):
...         with stage("inner"):
...             pass
>>> [name for name, _, _ in s.items()]
['outer', 'inner']
>>> with stage("not timed"):   # no current Stages: nothing recorded, nothing raised
...     pass
"""

from __future__ import annotations

import contextvars
import threading
import time
from contextlib import contextmanager
from typing import Iterator

_CURRENT: contextvars.ContextVar["Stages | None"] = contextvars.ContextVar("workbench_report_stages", default=None)


class Stages:
    """Exclusive wall and CPU seconds by stage name, in the order the stages first started."""

    def __init__(self) -> None:
        self._totals: dict[str, list[float]] = {}
        self._stack: list[list[float]] = []        # per open stage: [child wall, child cpu]
        self._lock = threading.Lock()

    @contextmanager
    def current(self) -> Iterator["Stages"]:
        """Make this the current :class:`Stages` of the calling context while the block runs."""
        token = _CURRENT.set(self)
        try:
            yield self
        finally:
            _CURRENT.reset(token)

    @contextmanager
    def timed(self, name: str) -> Iterator[None]:
        """Time the block as stage ``name`` (added to earlier blocks of the same name)."""
        with self._lock:
            self._totals.setdefault(name, [0.0, 0.0])
        w0, c0 = time.perf_counter(), time.thread_time()
        self._stack.append([0.0, 0.0])
        try:
            yield
        finally:
            child = self._stack.pop()
            wall, cpu = time.perf_counter() - w0, time.thread_time() - c0
            with self._lock:
                total = self._totals[name]
                total[0] += wall - child[0]
                total[1] += cpu - child[1]
            if self._stack:
                self._stack[-1][0] += wall
                self._stack[-1][1] += cpu

    def items(self) -> list[tuple[str, float, float]]:
        """(stage, wall [s], CPU [s]) so far."""
        with self._lock:
            return [(name, w, c) for name, (w, c) in self._totals.items()]

    def text(self) -> str:
        """One line: ``name wall s (cpu s CPU), …`` of every stage over 5 ms."""
        return ", ".join(f"{n} {w:.2f} s ({c:.2f} CPU)" for n, w, c in self.items() if w >= 0.005 or c >= 0.005)


@contextmanager
def stage(name: str) -> Iterator[None]:
    """Time the block as stage ``name`` of the current :class:`Stages` (nothing when there is none)."""
    s = _CURRENT.get()
    if s is None:
        yield
        return
    with s.timed(name):
        yield
