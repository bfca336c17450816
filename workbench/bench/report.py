"""Benchmark: cold ``workbench report`` of the default spec, and the rerun after editing one rule base.

Both are measured on a copy of the project's scenarios, rule bases and settings in a temporary
folder, so the user's ``reports/`` is never touched. The edit appends a comment line to the rule
base, which changes its hash: exactly the runs that use it (the fuzzy ones) are recomputed.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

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
