"""Grading benchmark: wall time of ``workbench grade`` for a class of 30 submissions against the
``range_lag`` exercise (two scenarios each, path figures and feedback pages included) on a local
Dask cluster of 2 worker processes. Target: at most 60 s.

The class is made up: 27 variants of the starter with the range-error terms scaled by factors
from 0.4 to 3 (each a distinct rule base, so no run is shared), one empty, one binary and one
invalid file. The wall time includes loading the exercise, starting the cluster and writing
every output.

A second figure grades a class of the free ``tipping`` exercise (no runs: every submission is
evaluated at the rubric's points in this process, surface figure and pages included): variants
of the tutorial with the medium tip term moved, plus the starter. Target: at most 60 s for 30.
"""

from __future__ import annotations

import os
import re
import tempfile
import time
from pathlib import Path

from workbench.bench import Figure
from workbench.defaults import shipped

EXERCISE = shipped("exercises/range_lag")
TIPPING = shipped("exercises/tipping")


def make_class(folder: Path, n: int) -> None:
    """``n`` submissions in ``folder``: scaled starters plus an empty, a binary and an invalid file."""
    text = (EXERCISE / "starter.toml").read_text(encoding="utf-8")
    start, end = text.index("[inputs.range_error]"), text.index("[inputs.heading_error]")
    good = max(1, n - 3)
    for k in range(good):
        factor = 0.4 + 2.6 * k / max(1, good - 1)
        block = re.sub(r"params = \[([^\]]*)\]", lambda m: "params = [" + ", ".join(
            f"{min(1.0, float(p) / 3.0 * factor):.6g}" if float(p) < 1.0 else "1.0" for p in m.group(1).split(",")) + "]",
            text[start:end])
        (folder / f"student_{k:02d}.toml").write_text(text[:start] + block + text[end:], encoding="utf-8")
    extras = {"empty.toml": b"", "binary.toml": bytes(range(256)), "invalid.toml": b"name = 3\n"}
    for name, data in list(extras.items())[: n - good]:
        (folder / name).write_bytes(data)


def make_tipping_class(folder: Path, n: int) -> None:
    """``n`` submissions of the tipping exercise: the starter and tutorials with the medium tip's
    left foot moved from 0 to 6 % (each a distinct system)."""
    text = (TIPPING / "teacher" / "solution.toml").read_text(encoding="utf-8")
    (folder / "starter.toml").write_bytes((TIPPING / "starter.toml").read_bytes())
    for k in range(n - 1):
        foot = 6.0 * k / max(1, n - 2)
        (folder / f"student_{k:02d}.toml").write_text(
            text.replace("params = [0.0, 13.0, 25.0]", f"params = [{foot:.6g}, 13.0, 25.0]"), encoding="utf-8")


def tipping_figure(n: int) -> Figure:
    """Wall time of grading ``n`` tipping submissions (see the module docstring)."""
    from workbench.grading.grade import grade_class

    with tempfile.TemporaryDirectory(prefix="wb-bench-grade-tip-") as tmp:
        folder = Path(tmp) / "class"
        folder.mkdir()
        make_tipping_class(folder, n)
        t0 = time.perf_counter()
        result = grade_class(TIPPING, [folder], Path(tmp) / "out", workers=1)
        wall = time.perf_counter() - t0
    full = sum(g.score == g.max_score for g in result.graded)
    return Figure("grade_free_exercise_submissions", wall, "s", target="<= 60 s" if n == 30 else "",
                  target_met=(wall <= 60.0) if n == 30 else None,
                  note=f"{n} submissions of the free tipping exercise, graded at evaluation points in-process "
                       f"({result.runs} runs), {full} full marks; includes surface figures and feedback pages")


def suite(quick: bool) -> list[Figure]:
    """The grading figures (quick: 6 submissions instead of 30)."""
    from workbench.grading.grade import grade_class

    n = 6 if quick else 30
    with tempfile.TemporaryDirectory(prefix="wb-bench-grade-") as tmp:
        folder = Path(tmp) / "class"
        folder.mkdir()
        make_class(folder, n)
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        t0 = time.perf_counter()
        result = grade_class(EXERCISE, [folder], Path(tmp) / "out", workers=2)
        wall = time.perf_counter() - t0
    graded = sum(g.submission.valid for g in result.graded)
    full = sum(g.score == g.max_score for g in result.graded)
    return [Figure("grade_submissions_2_workers", wall, "s",
                   target="<= 60 s" if n == 30 else "", target_met=(wall <= 60.0) if n == 30 else None,
                   note=f"{n} submissions against range_lag (2 scenarios each), 2 local workers: {graded} graded ({result.runs} runs), {n - graded} refused, {full} full marks; includes "
                        f"cluster start-up, figures and feedback; 1-min load {load:.1f}"),
            tipping_figure(n)]
