"""Figures of a report drawn on worker processes, the most wanted first, while the caller goes on.

A :class:`Renderer` takes the queued draws of a report (:class:`~workbench.report.artifacts.Artifacts`
in ``"defer"`` or ``"lazy"`` mode: name, key, draw, files) and draws them on :func:`workers` forked
processes (Linux), else one after the other in a thread, in their page order. :meth:`Renderer.file`
asks for one file: its draw moves to the front of the queue and the call waits until it is drawn.
That is how the page of ``workbench report --serve`` shows a complete report at once and its
figures as they are drawn, those the reader looks at first (a browser requests an image when it
scrolls into view), while the report on disk is completed in the background. :meth:`Renderer.wait`
waits for all of them (``workbench report`` does so at once); :meth:`Renderer.cancel` stops the
workers (a newer edit makes their figures stale).

A draw runs in a forked copy of the writing process, so it may be any closure; it writes its files
into the report's staging folder and returns their names. A failing draw fails the report with its
own error (raised by :meth:`wait`), never a blank figure.
"""

from __future__ import annotations

import itertools
import sys
import threading
from functools import partial
from pathlib import Path
from typing import Any, Callable

Job = tuple[str, str, Callable[[], list[str]], list[str]]

#: Draws of the renderer being started, handed to its forked workers by index (a closure cannot be
#: pickled; a child forked after this is set has them).
_JOBS: list[Callable[[], list[str]]] = []
_FORK = threading.Lock()


def run_job(index: int) -> Any:
    """Run job ``index`` of the pool's :func:`forked_pool` (in the forked process)."""
    return _JOBS[index]()


def forked_pool(jobs: list[Callable[[], Any]], processes: int) -> Any:
    """A ``multiprocessing`` pool of ``processes`` forked copies of this process that know
    ``jobs``: ``pool.apply_async(run_job, (i,))`` runs ``jobs[i]()`` on one of them (the jobs
    may be any closures: they are inherited by the fork, not pickled; their results are)."""
    import multiprocessing

    global _JOBS
    with _FORK:
        _JOBS = list(jobs)
        try:
            return multiprocessing.get_context("fork").Pool(processes)
        finally:
            _JOBS = []



def workers() -> int:
    """Processes that draw figures at once: the machine's cores, at most 4 (figures are CPU-bound)."""
    import os

    return max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)))


class Renderer:
    """Draw ``jobs`` into ``folder`` in the background (see the module docstring)."""

    def __init__(self, folder: Path, jobs: list[Job], processes: int | None = None, eager: bool = True):
        self.folder = folder
        self.jobs = jobs
        self.eager = eager                             # False: draw only what is asked for (until join)
        self.processes = max(1, min(processes or workers(), len(jobs) or 1))
        self.state = ["queued"] * len(jobs)           # queued, drawing, done, failed
        self.made: list[list[str] | None] = [None] * len(jobs)
        self.rank = list(range(len(jobs)))             # lower is drawn sooner
        self.errors: dict[int, BaseException] = {}
        self.by_file = {f: i for i, (_, _, _, files) in enumerate(jobs) for f in files}
        self._front = itertools.count(-1, -1)
        self._cond = threading.Condition()
        self._pool: Any = None
        self._cancelled = False
        self._thread = threading.Thread(target=self._run, name="workbench-figures", daemon=True)

    def start(self) -> "Renderer":
        self._thread.start()
        return self

    # -- the queue -----------------------------------------------------------------------------
    def _next(self) -> int | None:
        queued = [i for i, s in enumerate(self.state) if s == "queued" and (self.eager or self.rank[i] < 0)]
        return min(queued, key=lambda i: self.rank[i]) if queued else None

    def _take(self) -> int | None:
        """The next draw to start (marked drawing), waiting for a free worker or, when not eager,
        for a request; None when there is nothing left or the renderer was cancelled."""
        with self._cond:
            while not self._cancelled and (self.state.count("drawing") >= self.processes or
                                           ("queued" in self.state and self._next() is None)):
                self._cond.wait()
            i = None if self._cancelled else self._next()
            if i is not None:
                self.state[i] = "drawing"
            return i

    def _finished(self, i: int, made: list[str] | None, error: BaseException | None = None) -> None:
        with self._cond:
            if error is None:
                self.state[i], self.made[i] = "done", list(made or [])
            else:
                self.state[i] = "failed"
                self.errors[i] = error
            self._cond.notify_all()

    def _done(self, i: int, made: list[str]) -> None:
        self._finished(i, made)

    def _failed(self, i: int, error: BaseException) -> None:
        self._finished(i, None, error)

    def _run(self) -> None:
        if self.processes > 1 and sys.platform.startswith("linux"):
            self._run_pool()
            return
        while (i := self._take()) is not None:
            try:
                made = self.jobs[i][2]()
            except Exception as exc:  # recorded against its figure and raised by wait()
                self._finished(i, None, exc)
            else:
                self._finished(i, made)

    def _run_pool(self) -> None:
        pool = forked_pool([draw for _, _, draw, _ in self.jobs], self.processes)
        with self._cond:
            self._pool = pool
        try:
            while (i := self._take()) is not None:
                pool.apply_async(run_job, (i,), callback=partial(self._done, i), error_callback=partial(self._failed, i))
            with self._cond:
                while not self._cancelled and "drawing" in self.state:
                    self._cond.wait()
        finally:
            pool.terminate() if self._cancelled else pool.close()
            pool.join()

    # -- asking for figures --------------------------------------------------------------------
    def want(self, name: str) -> bool:
        """Draw the job that makes file ``name`` next (if it is still queued); whether the
        renderer makes that file at all."""
        i = self.by_file.get(name)
        if i is None:
            return False
        with self._cond:
            if self.state[i] == "queued":
                self.rank[i] = next(self._front)
                self._cond.notify_all()
        return True

    def file(self, name: str, timeout: float = 120.0) -> bytes | None:
        """The bytes of file ``name`` once drawn (its draw moved to the front); None if this
        renderer does not make it, its draw failed, it was cancelled, or ``timeout`` [s] passed."""
        if not self.want(name):
            return None
        i = self.by_file[name]
        with self._cond:
            self._cond.wait_for(lambda: self.state[i] in ("done", "failed") or self._cancelled, timeout)
            if self.state[i] != "done":
                return None
        try:
            return (self.folder / name).read_bytes()
        except OSError:
            return None

    def done(self) -> bool:
        with self._cond:
            return all(s in ("done", "failed") for s in self.state)

    def join(self) -> None:
        """Wait until every draw is done or failed (started if it was not; drawing all of them)."""
        with self._cond:
            self.eager = True
            self._cond.notify_all()
        if self._thread.ident is None:
            self.start()
        self._thread.join()

    def wait(self) -> list[list[str]]:
        """Wait for every draw; their files, in job order. Raises the first draw's error, or
        RuntimeError when cancelled."""
        self.join()
        if self.errors:
            raise self.errors[min(self.errors)]
        if self._cancelled or any(m is None for m in self.made):
            raise RuntimeError("figure drawing was cancelled")
        return [list(m or []) for m in self.made]

    def cancel(self, wait: bool = True) -> None:
        """Stop drawing (workers terminated); draws already done keep their files. Without
        ``wait`` only ask (the workers are terminated in the renderer's thread meanwhile): several
        renderers asked first and waited for after stop together."""
        with self._cond:
            self._cancelled = True
            self._cond.notify_all()
        if wait and self._thread.ident is not None:
            self._thread.join()

    def finished_jobs(self) -> list[tuple[Job, list[str]]]:
        """The jobs drawn so far and their files."""
        with self._cond:
            return [(job, list(self.made[i] or [])) for i, job in enumerate(self.jobs) if self.state[i] == "done"]
