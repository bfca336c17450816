"""Results: the :class:`Result` of one run, and the tidy CSVs ``steps.csv`` (one row per step per
run) and ``runs.csv`` (one row per run), written atomically, with loaders that return DataFrames
with the right dtypes.

The column dictionary (:data:`STEP_COLUMNS`, :data:`RUN_ID_COLUMNS`) is the single source for
the CSV schema and for ``docs/columns.md``. :mod:`workbench.simulate` produces results; this
module only holds and writes them, so it imports nothing of the simulation.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Sequence

import numpy as np

from workbench.files import write_atomic, write_text_atomic
from workbench.metrics import UNITS

if TYPE_CHECKING:
    import pandas as pd

#: steps.csv columns: name → (unit, meaning).
STEP_COLUMNS: dict[str, tuple[str, str]] = {
    "run_id": ("", "hash of everything that determines the run"),
    "controller": ("", "controller name"),
    "scenario": ("", "scenario name"),
    "step": ("", "sample index k = 0, 1, …"),
    "t": ("s", "time t = k·Ts"),
    "x": ("m", "robot position x at t (before the command is applied)"),
    "y": ("m", "robot position y"),
    "theta": ("rad", "robot heading θ (continuous, not wrapped)"),
    "x_ref": ("m", "reference position x_r"),
    "y_ref": ("m", "reference position y_r"),
    "theta_ref": ("rad", "reference heading θ_r (Eq. 17, continuous in reverse mode)"),
    "v_ref": ("m/s", "reference speed S_r (Eq. 16, signed)"),
    "omega_ref": ("rad/s", "reference turn rate Ω_r (Eq. 18)"),
    "e1": ("m", "along-track error in the robot frame (Eq. 11)"),
    "e2": ("m", "cross-track error in the robot frame (Eq. 11)"),
    "e3": ("rad", "heading error θ_r − θ wrapped to (−π, π]"),
    "range_error": ("m", "ε_b = √(e1² + e2²), the position error (Eq. 13)"),
    "heading_error": ("rad", "ε_ϑ = atan2(e2, e1), bearing of the reference point (Eq. 14)"),
    "v_cmd": ("m/s", "speed commanded by the controller"),
    "omega_cmd": ("rad/s", "turn rate commanded by the controller"),
    "v": ("m/s", "speed applied after Eqs. 9–10"),
    "omega": ("rad/s", "turn rate applied after Eqs. 9–10"),
    "wheel_speed_right": ("rad/s", "applied right wheel angular speed Ω_R"),
    "wheel_speed_left": ("rad/s", "applied left wheel angular speed Ω_L"),
    "saturated": ("", "Eq. 9 scaled the command this step"),
    "accel_limited": ("", "Eq. 10 limited a wheel's change this step"),
    "limited": ("", "saturated or accel_limited"),
    "compute_time_s": ("s", "time of the controller call alone (perf_counter_ns)"),
}

#: runs.csv leading columns; then the metrics, then parameters, hashes and versions.
RUN_ID_COLUMNS = ("run_id", "controller", "scenario", "status", "error")

CATEGORICAL = ("run_id", "controller", "scenario")


@dataclass
class Result:
    """One run: labelled arrays (SI units) plus what determined it.

    ``columns`` holds one array per ``steps.csv`` column (:data:`STEP_COLUMNS` less the three
    id columns); ``diagnostics`` the controller's own per-step values; ``meta`` the controller
    parameters, input hashes and library versions; ``metrics`` the ``runs.csv`` metrics.
    """

    run_id: str
    controller: str
    scenario: str
    columns: dict[str, np.ndarray]
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    ts: float = 0.1

    @property
    def n(self) -> int:
        """Number of recorded steps."""
        return len(self.columns["t"])

    def to_pandas(self) -> "pd.DataFrame":
        """The run as a tidy DataFrame, one row per step (the ``steps.csv`` schema)."""
        return steps_frame([self])

    def plot(self, ax: Any = None) -> Any:
        """The run's path against the reference, its errors and commands, as a matplotlib
        figure (or the path alone on ``ax``); matplotlib is imported here, from the report layer."""
        from workbench.report.result_plot import plot_result

        return plot_result(self, ax)


def steps_frame(results: Sequence[Result]) -> "pd.DataFrame":
    """One tidy DataFrame of all steps of ``results`` (diagnostics as ``diag_<name>``)."""
    import pandas as pd

    frames = []
    for r in results:
        data: dict[str, Any] = {"run_id": r.run_id, "controller": r.controller, "scenario": r.scenario}
        for name in STEP_COLUMNS:
            if name not in data:
                data[name] = r.columns[name]
        for name, values in r.diagnostics.items():
            data[f"diag_{name}"] = values
        frames.append(pd.DataFrame(data))
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(STEP_COLUMNS))
    return apply_dtypes(df)


def runs_frame(results: Sequence[Result], failures: Iterable[dict[str, Any]] = ()) -> "pd.DataFrame":
    """One row per run: ids, status, metrics, parameters, input hashes and library versions.
    ``failures`` are rows of runs that did not finish (``status = "failed"`` with ``error``)."""
    import pandas as pd

    rows = []
    for r in results:
        row: dict[str, Any] = {"run_id": r.run_id, "controller": r.controller, "scenario": r.scenario,
                               "status": "ok", "error": ""}
        row.update(r.metrics)
        row.update(r.meta)
        rows.append(row)
    rows.extend({"status": "failed", **f} for f in failures)
    df = pd.DataFrame(rows)
    front = [c for c in RUN_ID_COLUMNS if c in df.columns] + [m for m in UNITS if m in df.columns]
    df = df[front + [c for c in df.columns if c not in front]]
    return apply_dtypes(df)


def apply_dtypes(df: "pd.DataFrame") -> "pd.DataFrame":
    """Categoricals for ids and names, booleans for flags, int64 steps (in place; returns ``df``)."""
    for name in CATEGORICAL:
        if name in df.columns:
            df[name] = df[name].astype("category")
    for name in ("saturated", "accel_limited", "limited"):
        if name in df.columns:
            df[name] = df[name].astype(bool)
    if "step" in df.columns:
        df["step"] = df["step"].astype("int64")
    return df


def write_csv(df: "pd.DataFrame", path: Path) -> None:
    """Write a frame as CSV atomically (10 significant digits)."""
    write_atomic(path, lambda fh: df.to_csv(fh, index=False, float_format="%.10g"))


def write_results(out: str | Path, results: Sequence[Result], failures: Iterable[dict[str, Any]] = (),
                  manifest: dict[str, Any] | None = None) -> dict[str, Path]:
    """Write ``steps.csv``, ``runs.csv`` and ``manifest.json`` into ``out``, each atomically."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    steps, runs = steps_frame(results), runs_frame(results, failures)
    paths = {"steps": out / "steps.csv", "runs": out / "runs.csv", "manifest": out / "manifest.json"}
    write_csv(steps, paths["steps"])
    write_csv(runs, paths["runs"])
    if manifest is not None:
        write_text_atomic(paths["manifest"], json.dumps(manifest, indent=2, sort_keys=True, default=str) + "\n")
    else:
        del paths["manifest"]
    return paths


#: A Parquet part of a result folder's ``runs/`` or ``steps/`` (written whole, then renamed).
PART = re.compile(r"part-[0-9]+-[0-9]+\.parquet")

#: CSV rows read at a time when only some runs are asked for (bounded memory).
CSV_CHUNK_ROWS = 200_000


def parquet_parts(folder: Path) -> list[Path]:
    """The complete Parquet parts in ``folder`` (temporary files of a write in progress excluded)."""
    return sorted(p for p in folder.glob("*.parquet") if PART.fullmatch(p.name)) if folder.is_dir() else []


def table_source(folder: str | Path, table: str) -> tuple[str, Path]:
    """Where the ``table`` (``"steps"`` or ``"runs"``) of a result folder is: ``("csv", file)`` or
    ``("parquet", parts folder)``; a CSV file passed directly is taken as it is."""
    path = Path(folder)
    if path.is_file():
        return "csv", path
    if (path / f"{table}.csv").exists():
        return "csv", path / f"{table}.csv"
    if parquet_parts(path / table) or (path / table).is_dir():
        return "parquet", path / table
    raise FileNotFoundError(2, f"no {table}.csv and no Parquet parts under {table}/ (not a result folder?)", str(path))


def read_table(folder: str | Path, table: str, columns: Sequence[str] | None = None,
               runs: Iterable[str] | None = None, dtype: dict[str, Any] | None = None) -> "pd.DataFrame":
    """Read the ``table`` of a result folder (CSV or Parquet parts) as one DataFrame, reading only
    ``columns`` (default all) and, if ``runs`` is given, only the rows of those run ids.

    Parquet reads just the asked column chunks and skips row groups whose run id range holds none
    of ``runs`` (the sweep writes each part sorted by run id). CSV reads just the asked columns
    (``usecols``) and, for ``runs``, :data:`CSV_CHUNK_ROWS` rows at a time, keeping only the
    matching ones, so memory stays bounded by the answer. A column that the table does not have is
    an :class:`~workbench.errors.InputError` naming it and the file."""
    import pandas as pd

    from workbench.errors import InputError, Problem

    kind, where = table_source(folder, table)
    wanted = None if runs is None else sorted({str(r) for r in runs})
    have = _table_columns(kind, where)
    if columns is not None:
        missing = [c for c in columns if c not in have]
        if missing:
            raise InputError(Problem(str(where), "columns", f"no column {', '.join(repr(c) for c in missing)} "
                                     f"(it has {', '.join(have)})"))
    cols = list(dict.fromkeys(columns)) if columns is not None else list(have)
    read = cols if wanted is None or "run_id" in cols else ["run_id", *cols]
    if kind == "parquet":
        import pyarrow.dataset as ds

        parts = parquet_parts(where)
        if not parts:
            return pd.DataFrame({c: pd.Series(dtype=object) for c in cols})
        import pyarrow as pa

        def scan(paths: list[str]) -> "pd.DataFrame":
            data = ds.dataset(paths, format="parquet")
            flt = None if wanted is None else ds.field("run_id").isin(pa.array(wanted, data.schema.field("run_id").type))
            return data.to_table(columns=read, filter=flt).to_pandas()

        try:
            df = scan([str(p) for p in parts])
        except (TypeError, ValueError):   # parts whose column types differ (pyarrow's ArrowInvalid is a ValueError)
            df = pd.concat([scan([str(p)]) for p in parts], ignore_index=True)
    else:
        kw: dict[str, Any] = {"usecols": read, "dtype": {c: t for c, t in (dtype or {}).items() if c in read}}
        if wanted is None:
            df = pd.read_csv(where, **kw)
        else:
            keep = set(wanted)
            found = [c[c["run_id"].astype(str).isin(keep)] for c in pd.read_csv(where, chunksize=CSV_CHUNK_ROWS, **kw)]
            df = pd.concat(found, ignore_index=True) if found else pd.read_csv(where, nrows=0, **kw)
        df = df[read]
    if dtype:
        for c, t in dtype.items():
            if c in df.columns and t == "string":
                df[c] = df[c].astype("string")
    return df[cols].reset_index(drop=True)


def _table_columns(kind: str, where: Path) -> list[str]:
    if kind == "parquet":
        import pyarrow.parquet as pq

        parts = parquet_parts(where)
        return list(pq.read_schema(parts[0]).names) if parts else []
    import csv

    with open(where, newline="", encoding="utf-8", errors="replace") as fh:
        return next(csv.reader(fh), [])


def load_steps(path: str | Path, columns: Sequence[str] | None = None,
               runs: Iterable[str] | None = None) -> "pd.DataFrame":
    """Load the steps of a result or sweep folder (``steps.csv`` or Parquet parts; a CSV file also
    works) with categoricals for ids and names: only ``columns`` if given, only the run ids
    ``runs`` if given (see :func:`read_table`)."""
    df = read_table(path, "steps", columns, runs, {c: "category" for c in CATEGORICAL})
    return apply_dtypes(df)


def load_runs(path: str | Path, columns: Sequence[str] | None = None,
              runs: Iterable[str] | None = None) -> "pd.DataFrame":
    """Load the runs of a result or sweep folder (``runs.csv`` or Parquet parts; a CSV file also
    works) with categoricals for ids and names; ``columns`` and ``runs`` as for :func:`load_steps`."""
    df = read_table(path, "runs", columns, runs, {c: "category" for c in CATEGORICAL} | {"error": "string"})
    return apply_dtypes(df)


def load(path: str | Path, *, columns: Sequence[str] | None = None, run_columns: Sequence[str] | None = None,
         runs: Iterable[str] | None = None) -> tuple["pd.DataFrame", "pd.DataFrame"]:
    """``(steps, runs)`` of a result or sweep folder: ``columns`` of the steps and ``run_columns``
    of the runs (default all), only the run ids ``runs`` if given.

    Examples
    --------
    ``steps, runs = load("runs/sweeps/monte_carlo", columns=["run_id", "t", "e2"], run_columns=["run_id", "iae"],
    runs=["3f2a9c0d1e4b5a67"])`` reads three step columns and two run columns of one run.
    """
    wanted = None if runs is None else list(runs)
    return load_steps(path, columns, wanted), load_runs(path, run_columns, wanted)


def column_dictionary_markdown() -> str:
    """The column dictionary as Markdown tables (used for ``docs/columns.md``)."""
    lines = ["| column | unit | meaning |", "|---|---|---|"]
    lines += [f"| `{k}` | {u or '–'} | {m} |" for k, (u, m) in STEP_COLUMNS.items()]
    lines += ["| `diag_<name>` | – | controller diagnostics (see each controller) |"]
    return "\n".join(lines)


