"""Results: the :class:`Result` of one run, and the tidy CSVs ``steps.csv`` (one row per step per
run) and ``runs.csv`` (one row per run), written atomically, with loaders that return DataFrames
with the right dtypes.

The column dictionary (:data:`STEP_COLUMNS`, :data:`RUN_ID_COLUMNS`) is the single source for
the CSV schema and for ``docs/columns.md``. :mod:`workbench.simulate` produces results; this
module only holds and writes them, so it imports nothing of the simulation.
"""

from __future__ import annotations

import json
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


def load_steps(path: str | Path) -> "pd.DataFrame":
    """Load a ``steps.csv`` (file or folder) with categoricals for ids and names."""
    import pandas as pd

    path = Path(path)
    if path.is_dir():
        path = path / "steps.csv"
    df = pd.read_csv(path, dtype={c: "category" for c in CATEGORICAL})
    return apply_dtypes(df)


def load_runs(path: str | Path) -> "pd.DataFrame":
    """Load a ``runs.csv`` (file or folder) with categoricals for ids and names."""
    import pandas as pd

    path = Path(path)
    if path.is_dir():
        path = path / "runs.csv"
    df = pd.read_csv(path, dtype={c: "category" for c in CATEGORICAL} | {"error": "string"}, keep_default_na=True)
    return apply_dtypes(df)


def load(path: str | Path) -> tuple["pd.DataFrame", "pd.DataFrame"]:
    """``(steps, runs)`` of a result folder."""
    return load_steps(path), load_runs(path)


def column_dictionary_markdown() -> str:
    """The column dictionary as Markdown tables (used for ``docs/columns.md``)."""
    lines = ["| column | unit | meaning |", "|---|---|---|"]
    lines += [f"| `{k}` | {u or '–'} | {m} |" for k, (u, m) in STEP_COLUMNS.items()]
    lines += ["| `diag_<name>` | – | controller diagnostics (see each controller) |"]
    return "\n".join(lines)


