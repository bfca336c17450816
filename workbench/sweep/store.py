"""A sweep's output folder: ``sweep.json`` (what made it), ``runs.csv`` and ``steps.csv`` appended
as results arrive, and resume by run id.

Every append is one complete block of lines, flushed and synced; a sweep killed mid-write leaves
at most a partial last line, which the next start cuts off. ``runs.csv`` has a fixed header known
before the first run (ids, status, point, axes, metrics, scenario facts, disturbance, versions);
what varies between controllers (gains, file hashes) goes into its ``params`` JSON column.
``steps.csv`` has the :data:`~workbench.results.STEP_COLUMNS` (no per-controller diagnostics).
"""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import shutil
from pathlib import Path
from typing import Any, Iterable

from workbench.disturbance import Disturbance
from workbench.errors import InputError, Problem
from workbench.files import check_writable_dir, write_text_atomic
from workbench.manifest import library_versions, platform_info
from workbench.results import RUN_ID_COLUMNS, STEP_COLUMNS
from workbench.sweep.plan import Plan
from workbench.sweep.worker import METRIC_COLUMNS

SCENARIO_COLUMNS = ("scenario_file", "scenario_sha256", "trajectory", "direction", "ts", "duration", "integrator",
                    "x0", "y0", "theta0", "s_max", "omega_max", "beta_max")
MANIFEST = "sweep.json"
OWNED = ("runs.csv", "steps.csv", MANIFEST, "runs", "steps")


def run_columns(plan: Plan) -> list[str]:
    """The fixed ``runs.csv`` header of ``plan``."""
    cols = [*RUN_ID_COLUMNS, "point", "sample", "wall_time_s", *plan.columns, *METRIC_COLUMNS, *SCENARIO_COLUMNS,
            *Disturbance().meta(), "params", *(f"version_{k}" for k in library_versions())]
    return list(dict.fromkeys(cols))


def _cut_partial_line(path: Path) -> None:
    """Drop an incomplete last line left by an interrupted append."""
    with open(path, "rb+") as fh:
        data = fh.read()
        if data and not data.endswith(b"\n"):
            fh.truncate(data.rfind(b"\n") + 1)


class Store:
    """The output folder of one sweep (see the module docstring)."""

    def __init__(self, out: str | Path, plan: Plan, fmt: str = "csv"):
        self.out, self.plan, self.fmt = Path(out), plan, fmt
        self.columns = run_columns(plan)
        self.steps_columns = list(STEP_COLUMNS)
        self._parts = 0

    def guard(self, force: bool) -> None:
        """Refuse (nothing written) a folder holding another spec's results unless ``force``."""
        check_writable_dir(self.out)
        if self.fmt == "parquet" and not any(importlib.util.find_spec(m) for m in ("pyarrow", "fastparquet")):
            raise InputError(Problem("argument --format", "", "Parquet needs pyarrow or fastparquet, neither is "
                                     "installed; use --format csv (the default) or install pyarrow"))
        present = [n for n in OWNED if (self.out / n).exists()]
        if not present or force:
            return
        manifest = self.out / MANIFEST
        if not manifest.exists():
            raise InputError(Problem("argument --out", "", f"'{self.out}' holds results ({', '.join(present)}) not made "
                                     "by a sweep; choose another folder or pass --force to replace them"))
        old = json.loads(manifest.read_text(encoding="utf-8"))
        if old.get("spec_key") != self.plan.key or old.get("format", "csv") != self.fmt:
            raise InputError(Problem("argument --out", "", f"'{self.out}' holds results of a different spec "
                                     f"({old.get('spec', '?')}, key {str(old.get('spec_key'))[:12]}); choose another "
                                     "folder or pass --force to replace them"))

    def open(self, force: bool, command: str, retry_failed: bool = False) -> set[str]:
        """Prepare the folder (replacing owned files if ``force``); the run ids already finished.
        With ``retry_failed`` the rows of failed runs are removed first, so those runs run again."""
        if force:
            for name in OWNED:
                p = self.out / name
                if p.is_dir():
                    shutil.rmtree(p)
                elif p.exists():
                    p.unlink()
        self.out.mkdir(parents=True, exist_ok=True)
        spec = self.plan.spec
        write_text_atomic(self.out / MANIFEST, json.dumps({
            "spec": str(spec.path), "spec_sha256": spec.sha256, "spec_key": self.plan.key, "format": self.fmt,
            "name": spec.spec.name, "controllers": self.plan.controllers, "tasks": len(self.plan.tasks),
            "seed": spec.spec.seed, "command": command, "versions": library_versions(), "platform": platform_info(),
            "columns": self.columns, "description": spec.spec.description, "notes": spec.spec.notes,
            "axes": [{"column": a.column, "location": a.location, "random": a.random} for a in spec.spec.axes],
            "samples": spec.spec.samples, "report": spec.spec.report.model_dump(mode="json")},
            indent=2, sort_keys=True) + "\n")
        if retry_failed and self.fmt == "csv" and (self.out / "runs.csv").exists():
            self._drop_failed(self.out / "runs.csv")
        return self._done() if self.fmt == "csv" else self._done_parquet()

    @staticmethod
    def _drop_failed(runs: Path) -> None:
        _cut_partial_line(runs)
        with open(runs, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        if not rows or "status" not in rows[0]:
            return
        col = rows[0].index("status")
        kept = [rows[0]] + [r for r in rows[1:] if r and r[col] != "failed"]
        if len(kept) < len(rows):
            from workbench.files import write_atomic

            write_atomic(runs, lambda fh: csv.writer(fh, lineterminator="\n").writerows(kept))

    def _done(self) -> set[str]:
        runs, steps = self.out / "runs.csv", self.out / "steps.csv"
        done: set[str] = set()
        if runs.exists():
            _cut_partial_line(runs)
            with open(runs, newline="", encoding="utf-8") as fh:
                reader = csv.reader(fh)
                header = next(reader, None)
                if header is not None and header != self.columns:
                    raise InputError(Problem(str(runs), "line 1", "header differs from this sweep's columns; "
                                             "pass --force to start again"))
                done = {row[0] for row in reader if row}
        else:
            self._write_header(runs, self.columns)
        if self.plan.spec.spec.record_steps:
            if steps.exists():
                _cut_partial_line(steps)
                self._drop_orphans(steps, done)
            else:
                self._write_header(steps, self.steps_columns)
        return done

    @staticmethod
    def _write_header(path: Path, columns: list[str]) -> None:
        write_text_atomic(path, ",".join(columns) + "\n")

    def _drop_orphans(self, steps: Path, done: set[str]) -> None:
        """Steps of runs whose runs.csv row never arrived (interrupted) are removed."""
        import pandas as pd

        ids = pd.read_csv(steps, usecols=["run_id"], dtype=str)["run_id"]
        keep = ids.isin(done)
        if keep.all():
            return
        df = pd.read_csv(steps, dtype={"run_id": str})[keep.to_numpy()]
        from workbench.files import write_atomic

        write_atomic(steps, lambda fh: df.to_csv(fh, index=False, float_format="%.10g"))

    def append(self, outcomes: Iterable[dict[str, Any]]) -> None:
        """Append finished runs (steps first, then their runs.csv rows)."""
        import pandas as pd

        rows, steps = [], []
        for o in outcomes:
            row = dict(o["row"])
            extra = {k: row.pop(k) for k in list(row) if k not in self.columns}
            row["params"] = json.dumps(extra, sort_keys=True, default=str)
            rows.append(row)
            if o.get("steps") is not None and self.plan.spec.spec.record_steps:
                cols = o["steps"]
                data = {"run_id": row["run_id"], "controller": row["controller"], "scenario": row["scenario"]}
                steps.append(pd.DataFrame({c: data[c] if c in data else cols[c] for c in self.steps_columns}))
        if not rows:
            return
        runs_df = pd.DataFrame(rows).reindex(columns=self.columns)
        steps_df = pd.concat(steps, ignore_index=True) if steps else None
        if self.fmt == "parquet":
            self._parts += 1
            for name, df in (("steps", steps_df), ("runs", runs_df)):
                if df is not None:
                    (self.out / name).mkdir(exist_ok=True)
                    df.to_parquet(self.out / name / f"part-{os.getpid()}-{self._parts:06d}.parquet", index=False)
            return
        if steps_df is not None:
            self._append_csv(self.out / "steps.csv", steps_df)
        self._append_csv(self.out / "runs.csv", runs_df)

    @staticmethod
    def _append_csv(path: Path, df: Any) -> None:
        with open(path, "a", newline="", encoding="utf-8") as fh:
            df.to_csv(fh, header=False, index=False, float_format="%.10g")
            fh.flush()
            os.fsync(fh.fileno())

    def _done_parquet(self) -> set[str]:
        import pandas as pd

        parts = sorted((self.out / "runs").glob("*.parquet")) if (self.out / "runs").exists() else []
        return set(pd.concat([pd.read_parquet(p, columns=["run_id"]) for p in parts])["run_id"]) if parts else set()
