"""A warm report builder for ``workbench report --watch`` and ``--serve``: one process that keeps
what it computed between edits and rebuilds only what an edit changed.

What it keeps: every run it has simulated or read (its rows of ``runs.csv`` and ``steps.csv``, by
run key; seeded from the report on disk), the files of every figure and table it made or copied
(by artifact name and key, :class:`~workbench.report.artifacts.Store`), the built fuzzy engines
and their per-output tables (by rule-base content, :mod:`workbench.fuzzy.engines`), the encoded
figures of its pages, the imported libraries, and how long each run took.

On each edit (:meth:`LiveReport.rebuild`):

1. the spec and its files are loaded and every run keyed (:func:`workbench.report.runs.plan`); an
   input error is published as an error page naming each problem as the terminal does, and
   nothing on disk changes;
2. with ``preview`` (``--serve``), when some run must be recomputed, the runs that are quick by
   their last cost (under :data:`SLOW_S`; a scikit-fuzzy run not timed yet counts as slow) are
   simulated and a *preview* page is published at once: the report of the runs that are ready, the start-pose
   study and stability analysis left for the complete build, and a banner saying what is still to
   come. Its figures are fetched by the page from the server and drawn in the background on
   request, the ones the reader looks at first (:mod:`workbench.report.render`). The preview
   exists only in memory (served, never written as the report);
3. the remaining runs are simulated and the complete report is made. Without ``preview`` it is
   written as ``workbench report`` writes it (staging folder, figures drawn on several processes,
   swapped into place) and published. With ``preview`` its page is published as soon as its runs,
   tables and text are there, with its figures drawn in the background as in the preview (the
   page says which are still being drawn only by their not being there yet: every number and
   table in it is complete); the report on disk is finished in the background (the figures, then
   ``report.html`` with them embedded, ``manifest.json``, the swap) and the log says when
   (``report on disk: X s after the change``). A newer edit stops that background work; the
   figures it had drawn are kept. The report on disk equals the report a cold build makes (tested).

The process refuses to build once the workbench's own code changed under it (an edit of the
package while it runs): its modules in memory would no longer be the ones the keys name.
"""

from __future__ import annotations

import html
import shutil
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:
    import pandas as pd

#: A run whose last computation took longer than this [s] waits for the complete build.
SLOW_S = 0.25


@dataclass
class Published:
    """One page: a preview, a complete report, or an error."""

    version: int
    kind: str                       # "preview", "report" or "error"
    html: str
    seconds: float                  # from the start of the rebuild to this page
    pending: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    cpu_s: float = 0.0              # CPU time of this process and its reaped children (figure workers) meanwhile
    figures: Callable[[str, str], bytes | None] | None = None   # (artifact key, file) → bytes, for a lazy page
    stages: list[tuple[str, float, float]] = field(default_factory=list)   # (stage, wall s, CPU s) until this page
    on_disk: float | None = None    # a served report: seconds from the start of the rebuild to its files on disk
    disk_cpu_s: float | None = None  # CPU seconds (process and figure workers) until then


class LiveReport:
    """The warm builder of one report spec (see the module docstring)."""

    def __init__(self, spec_path: str | Path, out: str | Path | None = None, preview: bool = False,
                 progress: Callable[[str], None] | None = None,
                 publish: Callable[[Published], None] | None = None):
        from workbench.report.keys import report_code, run_code
        from workbench.report.stages import Stages

        self.spec_path = Path(spec_path)
        self.out_arg = Path(out) if out is not None else None
        self.out: Path | None = None
        self.preview = preview
        self.progress = progress
        self.publish = publish
        self.cache: dict[str, tuple[pd.DataFrame, pd.DataFrame]] = {}
        self.cost: dict[tuple[str, str], float] = {}
        self.version = 0
        self.last: Published | None = None
        self.store: dict[tuple[str, str], dict[str, bytes]] = {}
        self._drawing: list[Any] = []          # renderers of the pages served last (preview, report)
        self._finishing: Any = None            # the thread completing the report on disk
        self._scratch: list[Path] = []         # the previews' folders (removed once their figures are kept)
        self._stop = False
        self._cpu0 = _cpu()
        self.stages = Stages()
        self.elsewhere: dict[str, int] = {}     # run key → worker process id, of the last rebuild's runs on workers
        self._code = (run_code(), report_code())

    # -- what the process keeps ----------------------------------------------------------------
    def _remember(self, runs: "pd.DataFrame", steps: "pd.DataFrame") -> None:
        """Add the runs of a report (frames) to the cache, by key, and their costs."""
        if "cache_key" not in runs.columns:
            return
        for (scenario, label), part in steps.groupby([steps["scenario"].astype(str), steps["controller"].astype(str)],
                                                     sort=False, observed=True):
            row = runs[(runs["scenario"].astype(str) == scenario) & (runs["controller"].astype(str) == label)]
            if len(row) != 1 or str(row["status"].iloc[0]) != "ok":
                continue
            self.cache[str(row["cache_key"].iloc[0])] = (row.drop(columns=["reused"], errors="ignore"), part)
            self.cost[(label, scenario)] = float(part["compute_time_s"].sum()) if "compute_time_s" in part else 0.0

    def _seed(self, out: Path) -> None:
        """Start from the report already on disk (its runs, if its files are what it wrote)."""
        from workbench.report.runs import previous_runs

        runs, steps = previous_runs(out)
        if runs is not None and steps is not None:
            self._remember(runs, steps)

    def _slow(self, r: Any) -> bool:
        """Whether run ``r`` waits for the complete build: it is not known and its last cost was over
        :data:`SLOW_S`, or it has no cost yet and runs on scikit-fuzzy (the reference engine, slow
        by nature: milliseconds a step against the lookup table's tens of microseconds)."""
        if r.key in self.cache:
            return False
        cost = self.cost.get((r.label, r.scenario.name))
        return cost > SLOW_S if cost is not None else r.options.get("engine") == "skfuzzy"

    # -- one edit ------------------------------------------------------------------------------
    def rebuild(self) -> Published:
        """Rebuild after an edit (see the module docstring); returns the last page published."""
        from workbench.errors import InputError, SimulationError
        from workbench.report.keys import report_code, run_code

        from workbench.report.stages import Stages

        t0 = time.perf_counter()
        self._cpu0 = _cpu()
        self.stages = Stages()
        with self.stages.current():
            if (run_code(), report_code()) != self._code:
                return self._error(t0, ["the workbench's own code changed since this process started; restart "
                                        "`workbench report --serve` (or --watch) to build with it"])
            try:
                return self._build(t0)
            except InputError as exc:
                return self._error(t0, [str(p) for p in exc.problems])
            except SimulationError as exc:
                return self._error(t0, [f"run failed: {exc}"])

    def _build(self, t0: float) -> Published:
        from workbench.outputs import checked_out
        from workbench.report import runs as R
        from workbench.report.spec import load_spec

        from workbench.report.stages import stage

        with stage("spec loaded, runs keyed"):
            spec = load_spec(self.spec_path)
            out = checked_out("report", spec.name, self.out_arg)
            with stage("earlier background work stopped"):
                self.settle()
            if self.out != out:
                self.out = out
                self._seed(out)
            p = R.plan(spec, out, known=self.cache, defer=lambda r: True)    # keyed; controllers built below
        fresh = [r for r in p.runs if r.key not in self.cache]
        from workbench.report import background_runs

        self.elsewhere = {}
        away = background_runs.start([r for r in fresh if self._slow(r)], spec)   # on other cores from now on
        try:
            away_keys = {r.key for r in away.runs} if away is not None else set()
            self._build_controllers([r for r in fresh if r.key not in away_keys], spec)
            if self.preview and fresh:
                self._preview(t0, spec, p, out)
            if away is not None:
                self._precompute(spec, p, out, away_keys)
                with stage("waiting for the runs on workers"):
                    failed = away.collect(self.cache)
                self.elsewhere = dict(away.where)
                self._build_controllers(failed, spec)
        finally:
            if away is not None:
                away.close()
        runs_df, steps_df = R.execute(p, self.progress, self.cache)
        self._costs(p)
        for r in self._drawing:   # the preview's figures drawn so far (the report shows most of them too); its
            self._keep(r)          # renderer stays, idle, for the preview page's requests until the next edit
        from workbench.report.artifacts import staging
        from workbench.report.build import draft_report, swap

        tmp = staging(out)
        try:
            draft = draft_report(tmp, spec, p.runs, runs_df, steps_df, self.progress, out if out.is_dir() else None,
                                 mode="lazy" if self.preview else "defer", store=self.store)
            if not self.preview:
                draft.finish(self.progress)
                swap(tmp, out)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        if not self.preview:
            written = (out / "report.html").read_text(encoding="utf-8")
            return self._publish(Published(self.version + 1, "report", written, time.perf_counter() - t0))
        served = self._lazy(draft)
        page = self._publish(Published(self.version + 1, "report", served, time.perf_counter() - t0,
                                       figures=self.figure))
        self._finishing = threading.Thread(target=self._complete, args=(t0, draft, out, page, self._drawing[-1]),
                                           daemon=True, name="workbench-report-on-disk")
        self._finishing.start()
        return page

    @staticmethod
    def _build_controllers(runs: list[Any], spec: Any) -> None:
        """Build the controllers of ``runs``; every input problem of all of them raised at once."""
        from workbench.errors import InputError
        from workbench.report import runs as R

        problems = []
        for r in runs:
            try:
                R.build(r, spec)
            except InputError as exc:
                problems.extend(exc.problems)
        if problems:
            raise InputError(list(dict.fromkeys(problems)))

    def _precompute(self, spec: Any, p: Any, out: Path, away: set[str]) -> None:
        """While the runs keyed ``away`` compute on workers: the other runs, then the start-pose study and
        the stability tables of those runs, kept in the store by artifact key for the complete
        report (which takes them from there where its keys are the same and makes the others)."""
        from workbench.report import runs as R
        from workbench.report.artifacts import Artifacts, staging
        from workbench.report.document import precompute

        runs_df, steps_df = R.execute(p, self.progress, self.cache, skip=lambda r: r.key in away)
        tmp = staging(out)
        self._scratch.append(tmp)
        precompute(tmp, spec, [r for r in p.runs if r.key in self.cache], runs_df, steps_df,
                   Artifacts(tmp, None, "skip", self.store), self.progress)

    def _costs(self, p: Any) -> None:
        for r in p.runs:
            got = self.cache.get(r.key)
            if got is not None and "compute_time_s" in got[1]:
                self.cost[(r.label, r.scenario.name)] = float(got[1]["compute_time_s"].sum())

    def _preview(self, t0: float, spec: Any, p: Any, out: Path) -> None:
        """Publish the page of the runs that are quick to get, before the complete build; its
        figures are drawn when the page asks for them (kept for the complete report where they are
        the same: the others are not drawn in vain)."""
        from workbench.report import runs as R
        from workbench.report.artifacts import staging
        from workbench.report.build import draft_report

        runs_df, steps_df = R.execute(p, self.progress, self.cache, skip=self._slow)
        ready = [r for r in p.runs if r.key in self.cache]
        waiting = [f"{r.label} on {r.scenario.name}" for r in p.runs if r.key not in self.cache]
        later = [f for f in ("start_poses", "stability") if f in spec.spec.report.figures]
        shown = _with_figures(spec, [f for f in spec.spec.report.figures if f not in later])
        tmp = staging(out)
        self._scratch.append(tmp)
        draft = draft_report(tmp, shown, ready, runs_df, steps_df, None, out if out.is_dir() else None,
                             mode="lazy", banner=_banner(waiting, later), store=self.store, data=False)
        page = self._lazy(draft, eager=False)
        self._publish(Published(self.version + 1, "preview", page, time.perf_counter() - t0, waiting + later,
                                figures=self.figure))

    # -- figures drawn in the background -------------------------------------------------------
    def _lazy(self, draft: Any, eager: bool = True) -> str:
        """The served page of ``draft``: its figures fetched from ``/fig/<key>/<file>``, the queued
        ones drawn in the background by a renderer (started here), wanted ones first; not
        ``eager`` (a preview): only those the browser asks for."""
        keys = draft.art.files()
        renderer = draft.art.renderer(eager).start()
        self._drawing.append(renderer)
        return draft.page(src=lambda rel: f"/fig/{keys[rel]}/{rel}" if rel in keys else None)

    def figure(self, key: str, rel: str, timeout: float = 120.0) -> bytes | None:
        """The bytes of file ``rel`` of the artifact with ``key`` (waiting while it is drawn), or None."""
        for attempt in range(2):
            for (_, k), files in list(self.store.items()):
                if k == key and rel in files:
                    return files[rel]
            for r in list(self._drawing):
                if attempt == 0 and any(job[1] == key and rel in job[3] for job in r.jobs):
                    got = r.file(rel, timeout)
                    if got is not None:
                        return got
        return None

    def _keep(self, r: Any) -> None:
        """Keep the figures renderer ``r`` drew so far (by artifact name and key)."""
        for (name, key, _, _), files in r.finished_jobs():
            if (name, key) not in self.store:
                try:
                    self.store[(name, key)] = {f: (r.folder / f).read_bytes() for f in files}
                except OSError:
                    continue      # its folder is gone (swapped into place and replaced)

    def _harvest(self, wait: bool = False) -> None:
        """Keep the figures the renderers drew (all of a complete report's with ``wait``, else those
        done so far, stopping the others) and forget the renderers."""
        for r in self._drawing:
            if not (wait and r.eager):
                r.cancel(wait=False)      # all asked at once: their pools terminate together
        for r in self._drawing:
            if wait and r.eager:
                r.join()          # a failed draw is not kept: the next report draws it again (and says why)
            else:
                r.cancel()
            self._keep(r)
        self._drawing = []
        for folder in self._scratch:
            shutil.rmtree(folder, ignore_errors=True)
        self._scratch = []

    def settle(self, wait: bool = False) -> None:
        """Stop (or with ``wait``, let finish) the background completion of the last report."""
        t = self._finishing
        if t is not None:
            self._stop = not wait
            if not wait:
                for r in self._drawing:
                    r.cancel(wait=False)      # all asked at once: their pools terminate together
            t.join()
            self._finishing, self._stop = None, False
        self._harvest(wait)

    def _complete(self, t0: float, draft: Any, out: Path, page: Published, renderer: Any) -> None:
        """The background half of a served rebuild: the figures, the page on disk, the swap."""
        from workbench.report.build import swap

        try:
            draft.finish(None, renderer)
            if self._stop:
                raise RuntimeError("stopped by a newer edit")
            swap(draft.folder, out)
        except Exception as exc:  # noqa: BLE001  reported; the previous report stays on disk
            if self._stop:
                self._scratch.append(draft.folder)     # its figures drawn so far are kept, then it is removed
            else:
                shutil.rmtree(draft.folder, ignore_errors=True)
                if self.progress:
                    self.progress(f"error: the report could not be written to disk: {exc}")
            return
        self._drawing.remove(renderer)
        page.on_disk, page.disk_cpu_s = time.perf_counter() - t0, _cpu() - self._cpu0
        if self.progress:
            self.progress(f"report on disk: {page.on_disk:.2f} s after the change ({page.disk_cpu_s:.2f} s CPU)")

    def _error(self, t0: float, problems: list[str]) -> Published:
        for line in problems:
            if self.progress:
                self.progress(f"error: {line}")
        return self._publish(Published(self.version + 1, "error", error_page(self.spec_path, problems),
                                       time.perf_counter() - t0, problems=problems))

    def _publish(self, page: Published) -> Published:
        page.cpu_s = _cpu() - self._cpu0
        page.stages = self.stages.items()
        self.version = page.version
        self.last = page
        if self.publish is not None:
            self.publish(page)
        return page


def _cpu() -> float:
    """CPU seconds used so far by this process and its reaped children (a load-independent cost)."""
    import os

    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _with_figures(spec: Any, figures: list[str]) -> Any:
    """A copy of the loaded spec asking for only ``figures``."""
    import copy

    shown = copy.copy(spec)
    report = spec.spec.report.model_copy(update={"figures": figures})
    shown.spec = spec.spec.model_copy(update={"report": report})
    return shown


def _banner(waiting: list[str], later: list[str]) -> str:
    parts = []
    if waiting:
        parts.append("runs still computing: " + ", ".join(html.escape(w) for w in waiting) + " (left out of the tables below)")
    if later:
        parts.append("still computing: " + ", ".join({"start_poses": "the start-pose study",
                                                      "stability": "the stability analysis"}[f] for f in later))
    parts.append("figures appear as they are drawn")
    return ('<div class="wb-banner" id="wb-preview"><b>Updating after your edit</b>: this is a preview of the runs '
            "that are ready; " + "; ".join(parts) + ". The page reloads by itself when the report is complete.</div>\n")


def error_page(spec_path: Path, problems: list[str]) -> str:
    """The page shown instead of the report while an edited file has errors: each problem located
    (file: key: message), as ``workbench report`` prints it."""
    lines = "\n".join(html.escape(f"error: {p}") for p in problems)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>report: error</title>"
            "<style>body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
            ".wb-error{border:2px solid #b00;background:#fff4f4;padding:.6em 1em;white-space:pre-wrap;font-family:monospace}"
            "</style></head><body>\n"
            f"<h1>The report of <code>{html.escape(str(spec_path))}</code> could not be rebuilt</h1>\n"
            f'<pre class="wb-error" id="wb-error">{lines}</pre>\n'
            "<p>Fix the file and save it: this page reloads by itself. The report on disk is the last one that "
            "was built without errors.</p>\n</body></html>\n")
