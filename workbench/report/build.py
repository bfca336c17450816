"""``workbench report``: runs (reused where unchanged), tables, figures, Markdown and a
self-contained HTML page, and a manifest — written into a temporary folder and swapped into
place only when complete, so a failure leaves the previous report intact."""

from __future__ import annotations

import json
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from workbench.files import check_writable_dir, sha256_file, write_text_atomic
from workbench.manifest import library_versions, platform_info
from workbench.report.spec import LoadedSpec, load_spec
from workbench.report.stages import stage
from workbench.report.widgets import plain


@dataclass
class ReportOutcome:
    """What a report run did."""

    out: Path
    computed: list[str] = field(default_factory=list)
    reused: list[str] = field(default_factory=list)
    seconds: float = 0.0
    files: list[str] = field(default_factory=list)


def default_out(spec: LoadedSpec) -> Path:
    """``reports/<spec name>/`` under the current working directory (:mod:`workbench.outputs`)."""
    from workbench.outputs import default_out as default

    return default("report", spec.name)


def build_report(spec_path: str | Path, out: str | Path | None = None,
                 progress: Callable[[str], None] | None = None) -> ReportOutcome:
    """Build the report of ``spec_path`` into ``out`` (see the module docstring)."""
    from workbench.report import runs as runs_mod

    t0 = time.perf_counter()
    spec = load_spec(spec_path)
    from workbench.outputs import checked_out

    out = checked_out("report", spec.name, out)
    check_writable_dir(out)
    the_plan = runs_mod.plan(spec, out)
    planned = the_plan.runs
    runs_df, steps_df = runs_mod.execute(the_plan, progress)
    from workbench.report.artifacts import staging

    tmp = staging(out)   # named after this process; stale ones of killed reports are removed
    try:
        files = write_report(tmp, spec, planned, runs_df, steps_df, progress, out if out.is_dir() else None)
        swap(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    outcome = ReportOutcome(out, [f"{r.label}@{r.scenario.name}" for r in planned if not r.reused],
                            [f"{r.label}@{r.scenario.name}" for r in planned if r.reused],
                            time.perf_counter() - t0, files)
    return outcome


def swap(tmp: Path, out: Path) -> None:
    """Replace ``out`` by the finished ``tmp`` folder (rename; the old one is removed after)."""
    old = None
    if out.exists():
        old = out.parent / f".{out.name}.old-{time.time_ns()}"
        out.rename(old)
    tmp.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_report(folder: Path, spec: LoadedSpec, planned: list[Any], runs_df: Any, steps_df: Any,
                 progress: Callable[[str], None] | None, previous: Path | None = None, mode: str = "defer",
                 banner: str = "", head: str = "", store: Any = None) -> list[str]:
    """Write every file of the report into ``folder`` (reusing unchanged figures of the report in
    ``previous`` or of a warm process's ``store``; the figures to draw are drawn in parallel, see
    :class:`~workbench.report.artifacts.Artifacts` for ``mode``); returns their names. ``banner``
    (HTML) opens the page, ``head`` goes into its head."""
    return draft_report(folder, spec, planned, runs_df, steps_df, progress, previous, mode, banner, head,
                        store).finish(progress)


@dataclass
class Draft:
    """A report whose data, tables and text are written and whose queued figures are not drawn
    yet: :meth:`page` is its page with figures fetched from URLs (the served page of ``--serve``),
    :meth:`finish` draws them and writes ``report.md``, ``report.html`` and ``manifest.json``."""

    folder: Path
    spec: LoadedSpec
    planned: list[Any]
    md: str
    widgets: list[Any]
    art: Any
    banner: str = ""
    head: str = ""
    data: tuple[Any, Any] | None = None      # (runs, steps) still to be written as runs.csv, steps.csv

    def write_data(self) -> None:
        """Write ``steps.csv`` and ``runs.csv`` (if not written yet) and record them."""
        from workbench.results import write_csv

        if self.data is not None:
            runs_df, steps_df = self.data
            write_csv(steps_df, self.folder / "steps.csv")
            write_csv(runs_df, self.folder / "runs.csv")
            self.art.record("results", ["steps.csv", "runs.csv"])   # the next report reuses runs only if unchanged
            self.data = None

    def page(self, src: Callable[[str], str | None] | None = None) -> str:
        from workbench.report import document

        with stage("page: Markdown to HTML, figures and widgets"):
            return document.html_report(self.md, self.folder, self.spec.spec.report.title, self.widgets, head=self.head,
                                        banner=self.banner, src=src)

    def finish(self, progress: Callable[[str], None] | None = None, renderer: Any = None) -> list[str]:
        """Draw the queued figures (or take those ``renderer`` drew, see
        :meth:`~workbench.report.artifacts.Artifacts.renderer`) and write the page and manifest."""
        art, folder = self.art, self.folder
        self.write_data()
        if renderer is not None:
            art.adopt(renderer)
        elif art.mode != "skip":
            art.finish(progress)
        write_text_atomic(folder / "report.md", plain(self.md, self.widgets))
        write_text_atomic(folder / "report.html", self.page())
        write_text_atomic(folder / "manifest.json",
                          json.dumps({**manifest(self.spec, self.planned), "artifacts": art.made,
                                      "artifacts_reused": sorted(art.reused),
                                      **({"artifacts_pending": sorted(n for n, _, _, _ in art.pending)} if art.pending else {})},
                                     indent=2, sort_keys=True, default=str) + "\n")
        return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def draft_report(folder: Path, spec: LoadedSpec, planned: list[Any], runs_df: Any, steps_df: Any,
                 progress: Callable[[str], None] | None, previous: Path | None = None, mode: str = "defer",
                 banner: str = "", head: str = "", store: Any = None, data: bool = True) -> Draft:
    """The data, tables and text of the report in ``folder``, its figures queued (see
    :func:`write_report` and :class:`Draft`); without ``data`` (a preview, never a report on
    disk) no ``steps.csv`` and ``runs.csv``."""
    from workbench.report import document
    from workbench.report.artifacts import Artifacts

    art = Artifacts(folder, previous, mode, store)
    if progress:
        progress("tables and figures")
    widgets: list[Any] = []
    with stage("tables and text"):
        sections = document.sections(folder, spec, planned, runs_df, steps_df, art, progress, widgets)
    draft = Draft(folder, spec, planned, document.markdown_report(spec, planned, sections), widgets, art, banner, head,
                  (runs_df, steps_df) if data and mode != "skip" else None)   # a preview's runs need no files
    if mode != "lazy":
        draft.write_data()      # written with the report at once; a served report's in the background
    return draft


def manifest(spec: LoadedSpec, planned: list[Any]) -> dict[str, Any]:
    """Command, spec, input hashes, library versions, platform, seed, and which runs were reused."""
    return {
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "spec": str(spec.path),
        "inputs": {str(p): sha256_file(p) for p in spec.input_files()},
        "versions": library_versions(),
        "platform": platform_info(),
        "seed": spec.spec.report.seed,
        "runs": [{"controller": r.label, "scenario": r.scenario.name, "key": r.key, "reused": r.reused} for r in planned],
    }
