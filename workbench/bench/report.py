"""Benchmark: cold ``workbench report`` of the default spec, and the rerun after editing one rule base.

Both are measured on a copy of the project's scenarios, rule bases and settings in a temporary
folder, so the user's ``reports/`` is never touched. The edit appends a comment line to the rule
base, which changes its hash: exactly the runs that use it (the fuzzy ones) are recomputed.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from workbench.bench import Figure
from workbench.defaults import folder as shipped_folder


def suite(quick: bool) -> list[Figure]:
    from workbench.report.build import build_report

    with tempfile.TemporaryDirectory(prefix="wb-bench-report-") as tmp:
        base = Path(tmp)
        for folder in ("scenarios", "rulebases", "settings", "reports"):
            shutil.copytree(shipped_folder(folder), base / folder, ignore=shutil.ignore_patterns("*/", "paper"))
        spec, out = base / "reports" / "paper.toml", base / "out"
        t0 = time.perf_counter()
        cold = build_report(spec, out)
        cold_s = time.perf_counter() - t0
        rb = base / "rulebases" / "paper.toml"
        rb.write_text(rb.read_text(encoding="utf-8") + "\n# benchmark edit\n", encoding="utf-8")
        t0 = time.perf_counter()
        warm = build_report(spec, out)
        warm_s = time.perf_counter() - t0
    only_affected = sorted(warm.computed) == sorted(c for c in cold.computed if c.startswith("fuzzy"))
    return [
        Figure("report_cold_default_spec", cold_s, "s", "<= 15 s", cold_s <= 15.0,
               f"{len(cold.computed)} runs computed"),
        Figure("report_rerun_after_rule_edit", warm_s, "s", "<= 5 s, only affected runs", warm_s <= 5.0 and only_affected,
               f"{len(warm.computed)} recomputed ({', '.join(warm.computed)}), {len(warm.reused)} reused"),
    ]


def live_suite(quick: bool) -> list[Figure]:
    """The live loop of ``workbench report --serve`` on the default spec, end to end: a one-term edit
    of ``rulebases/paper.toml`` (output v, term S, peak moved) → the page in headless Chromium
    reloaded with the edited term (the preview, then the complete report), and the warm process's
    own times for the same edits: preview published, complete page published (its figures drawn in
    the background and fetched as they are drawn), complete report on disk (figures drawn, page and
    manifest written, swapped into place). Medians over repeats (1 with ``quick``, else 3), each
    with its CPU seconds (the load-independent cost)."""
    import json
    import os
    import statistics
    import subprocess
    import sys
    import urllib.request

    repeats = 1 if quick else 3
    got: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="wb-bench-live-") as tmp:
        base = Path(tmp)
        for folder in ("scenarios", "rulebases", "settings", "reports"):
            shutil.copytree(shipped_folder(folder), base / folder, ignore=shutil.ignore_patterns("*/", "paper"))
        log = base / "serve.log"
        # a fresh lookup-table cache: each edit's table is built, as for a user's new edit (a cache shared with
        # earlier benches would hold the tables of these very edits)
        env = dict(os.environ, PYTHONWARNINGS="ignore", WORKBENCH_CACHE_DIR=str(base / "table-cache"))
        proc = subprocess.Popen([sys.executable, "-m", "workbench", "report", "reports/paper.toml", "--out", "out",
                                 "--serve", "--port", "0"], cwd=base, env=env, stdout=open(log, "w"),
                                stderr=subprocess.STDOUT, text=True)
        try:
            url = _wait_url(log, proc)
            status = lambda: json.loads(urllib.request.urlopen(url + "status", timeout=10).read())  # noqa: E731
            while not (status()["kind"] == "report" and status().get("on_disk_s") is not None):
                time.sleep(0.2)
            rb = base / "rulebases" / "paper.toml"
            pattern = re.compile(r'(terms\.S = \{ shape = "trimf", params = \[0\.05, )([0-9.]+)(, 0\.25\] \})')
            with _browser() as page:
                if page is None:
                    return [Figure("report_edit_to_reloaded_page", float("nan"), "s", "<= 1 s", None,
                                   "not measured: chromium or playwright missing")]
                page.goto(url)
                for i in range(repeats):
                    for name, value in _one_edit(page, rb, pattern, f"{0.151 + 0.003 * i:.3f}", status, log).items():
                        got.setdefault(name, []).append(value)
        finally:
            proc.terminate()
            proc.wait(timeout=60)
    note = (f"median of {repeats}; one-term edit of rulebases/paper.toml (v: S), default spec, fresh table cache, "
            f"this machine's load (uptime {_load()})")
    med = lambda name: statistics.median(got[name]) if got.get(name) else float("nan")  # noqa: E731
    out = []
    for name, target, what in LIVE_FIGURES:
        value = med(name)
        where = {"report_preview_cpu_after_term_edit": "preview", "report_rerun_cpu_after_term_edit": "report"}.get(name)
        stages = f"; stages of the last edit: {STAGES[where]}" if where and STAGES.get(where) else ""
        out.append(Figure(name, value, "s", "<= 1 s" if target else "", (value <= 1.0) if target else None,
                          f"{note}; {what}{stages}"))
    return out


#: (figure, has the issue's 1 s target, what it measures) of :func:`live_suite`.
LIVE_FIGURES = (
    ("report_file_watcher_latency", False, "from the save (the file's modification time) to the warm process seeing "
     "the change (watchfiles, inotify; its log line 'change seen X ms after the save')"),
    ("report_edit_to_reloaded_page", True, "the first page holding the edited term reloaded in Chromium: the preview "
     "(quick runs; the scikit-fuzzy runs, start-pose study and stability analysis still computing, as its banner "
     "says), or the complete page if it came first"),
    ("report_preview_after_term_edit", True, "warm process: from the change seen to the preview published"),
    ("report_preview_cpu_after_term_edit", False, "CPU seconds of the warm process for the preview"),
    ("report_edit_to_complete_page", True, "the complete page (every run, table and text; figures fetched as they are "
     "drawn) reloaded in Chromium"),
    ("report_rerun_after_term_edit", True, "warm process: from the change seen to the complete page published"),
    ("report_rerun_cpu_after_term_edit", False, "CPU seconds of the warm process (and figure workers reaped) until the "
     "complete page"),
    ("report_on_disk_after_term_edit", True, "warm process: from the change seen to the complete report on disk (every "
     "figure drawn, report.html with them embedded, manifest, swapped into place)"),
    ("report_on_disk_cpu_after_term_edit", False, "CPU seconds of the warm process and its figure workers until the "
     "report is on disk"),
)


def _one_edit(page: Any, rb: Path, pattern: "re.Pattern[str]", peak: str, status: Any, log: Path) -> dict[str, float]:
    """Edit the term, then time the reloads in ``page`` and read the warm process's own times."""
    v0 = page.evaluate("window.wbLive.version")
    n0 = len(_preview_lines(log))
    text = rb.read_text(encoding="utf-8")
    t0 = time.perf_counter()
    rb.write_text(pattern.sub(lambda m: m.group(1) + peak + m.group(3), text), encoding="utf-8")
    seen: dict[str, float] = {}
    while "report" not in seen and time.perf_counter() - t0 < 600:
        try:
            got = page.evaluate("document.readyState === 'complete' && window.wbLive && [window.wbLive.version,"
                                " window.wbLive.kind, document.querySelector('.wb-viewer').wbViewer.model"
                                ".D.outputs[0].terms[2].params[1]]")
        except Exception:  # noqa: BLE001  the page is reloading: try again
            got = None
        if got and got[0] > v0 and f"{got[2]:.3f}" == peak and got[1] not in seen:
            seen[got[1]] = time.perf_counter() - t0
        time.sleep(0.005)
    st = status()
    while st.get("on_disk_s") is None and time.perf_counter() - t0 < 900:
        time.sleep(0.05)
        st = status()
    out = {"report_edit_to_complete_page": seen.get("report", float("nan")),
           "report_rerun_after_term_edit": float(st["seconds"]),
           "report_rerun_cpu_after_term_edit": float(st.get("cpu_s", float("nan"))),
           "report_on_disk_after_term_edit": float(st["on_disk_s"]) if st.get("on_disk_s") is not None else float("nan"),
           "report_on_disk_cpu_after_term_edit": float(st.get("on_disk_cpu_s") or float("nan"))}
    if seen:       # the first page holding the edit: the preview, or the complete page when it came first
        out["report_edit_to_reloaded_page"] = min(seen.values())
    lines = _preview_lines(log)
    if len(lines) > n0:
        out["report_preview_after_term_edit"], out["report_preview_cpu_after_term_edit"] = lines[-1]
    STAGES["report"] = "; ".join(f"{n} {w:.2f} s ({c:.2f} CPU)" for n, w, c in st.get("stages", []) if w >= 0.005)
    logged = log.read_text().splitlines()
    for i in range(len(logged) - 1, 0, -1):
        if logged[i - 1].startswith("preview:") and logged[i].startswith("  stages: "):
            STAGES["preview"] = logged[i][len("  stages: "):]
            break
    latencies = [float(m.group(1)) for m in map(re.compile(r"change seen ([0-9.]+) ms").match, logged) if m]
    if latencies:
        out["report_file_watcher_latency"] = latencies[-1] / 1000.0
    return out


#: The per-stage times of the last edit's preview and complete page (warm process's log and /status).
STAGES: dict[str, str] = {}


def _load() -> str:
    import os

    return ", ".join(f"{x:.1f}" for x in os.getloadavg())


def _wait_url(log: Path, proc: "Any") -> str:
    t0 = time.time()
    while time.time() - t0 < 900:
        for line in (log.read_text() if log.exists() else "").splitlines():
            if line.startswith("serving http://"):
                return line.split()[1]
        if proc.poll() is not None:
            raise RuntimeError(log.read_text())
        time.sleep(0.1)
    raise RuntimeError("workbench report --serve did not start")


def _preview_lines(log: Path) -> list[tuple[float, float]]:
    """The warm process's preview (wall, CPU) times so far (its log lines 'preview: X s after the
    change (Y s CPU; ...')."""
    found = []
    for line in log.read_text().splitlines():
        m = re.match(r"preview: ([0-9.]+) s after the change \(([0-9.]+) s CPU", line)
        if m:
            found.append((float(m.group(1)), float(m.group(2))))
    return found


class _browser:
    """Headless Chromium (Debian's) page, or None when chromium or Playwright is missing."""

    def __enter__(self) -> "Any":
        import shutil as sh

        path = sh.which("chromium") or "/usr/bin/chromium"
        try:
            from playwright.sync_api import sync_playwright
        except ImportError:
            self.pw = None
            return None
        if not Path(path).exists():
            self.pw = None
            return None
        self.pw = sync_playwright().start()
        self.b = self.pw.chromium.launch(executable_path=path, args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run"])
        return self.b.new_page(viewport={"width": 1300, "height": 900})

    def __exit__(self, *exc: "Any") -> None:
        if self.pw is not None:
            self.b.close()
            self.pw.stop()
