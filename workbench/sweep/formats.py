"""Which format a sweep writes its results in: ``--format auto`` (the default) picks CSV for
small sweeps and Parquet parts for large ones (docs/sweeps.md, "Result formats"); a resumed
folder keeps the format it has."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

from workbench.sweep.plan import Plan
from workbench.sweep.steps import recorded
from workbench.sweep.store import MANIFEST

#: ``--format auto`` (the default) writes Parquet when a sweep would record more step rows than
#: this (runs × recorded steps per run of the base scenario): about 250 MB of ``steps.csv``, where
#: CSV stops being quick to write and to read back (see docs/sweeps.md, "Result formats").
PARQUET_ABOVE_STEP_ROWS = 1_000_000


def choose_format(requested: str, plan: Plan, every: int, out: Path) -> tuple[str, str]:
    """The format of a sweep's results and why: ``requested`` if csv or parquet; for ``auto``, the
    format of results already in ``out`` (resume), else Parquet above
    :data:`PARQUET_ABOVE_STEP_ROWS` step rows when pyarrow is installed, else CSV."""
    if requested != "auto":
        return requested, ""
    if (out / MANIFEST).is_file():
        try:
            old = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            old = None   # Store.guard reports it, located
        if isinstance(old, dict) and old.get("format") in ("csv", "parquet"):
            return str(old["format"]), ""
    rows = plan.count * recorded(plan.base_steps, every)
    if rows <= PARQUET_ABOVE_STEP_ROWS:
        return "csv", ""
    if importlib.util.find_spec("pyarrow") is None:
        return "csv", (f"note: {rows:,} step rows would be written as Parquet (above {PARQUET_ABOVE_STEP_ROWS:,}), "
                       "but pyarrow is not installed: writing CSV")
    return "parquet", f"note: {rows:,} step rows (above {PARQUET_ABOVE_STEP_ROWS:,}): writing Parquet parts (--format csv to keep CSV)"
