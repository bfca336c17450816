"""Report tables computed from ``runs.csv`` (pure pandas): the paper's Table 4 beside ours, the
full metric table, and the processing-time table beside the paper's section 6.2."""

from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, Sequence

from workbench.metrics import UNITS

if TYPE_CHECKING:
    import pandas as pd

    from workbench.report.spec import PaperNumbers


def _runs(runs: "pd.DataFrame") -> "pd.DataFrame":
    df = runs.copy()
    for c in ("controller", "scenario"):
        df[c] = df[c].astype(str)
    return df


def paper_table4(runs: "pd.DataFrame", paper: "PaperNumbers", scenario: str, names: Mapping[str, str] | None = None,
                 split: "pd.DataFrame | None" = None) -> "pd.DataFrame":
    """Paper's Table 4 'error quantity' beside our ``total_error`` on ``scenario`` (and, with
    ``split`` from :func:`workbench.report.verdict.split`, its approach and tracking parts)."""
    import pandas as pd

    names = names or {}
    df = _runs(runs)
    df = df[df["scenario"] == scenario].set_index("controller")
    parts = split[split["scenario"] == scenario].set_index("controller") if split is not None else None
    rows = []
    for label, value in paper.table4.items():
        ours = float(df.loc[label, "total_error"]) if label in df.index else float("nan")
        row = {"controller": names.get(label, label), "paper_error_quantity": value, "workbench_total_error_m": ours,
               "ratio_workbench_to_paper": ours / value if value else float("nan")}
        if parts is not None and names.get(label, label) in parts.index:
            for col in parts.columns:
                if col.startswith(("approach t", "tracking t")):
                    row[col] = float(parts.loc[names.get(label, label), col])
        rows.append(row)
    return pd.DataFrame(rows)


def metric_table(runs: "pd.DataFrame", metrics: Sequence[str], names: Mapping[str, str] | None = None) -> "pd.DataFrame":
    """One row per (scenario, controller) with the chosen metrics (units in the column names)."""
    df = _runs(runs)
    cols = ["scenario", "controller", *metrics]
    out = df[cols].copy()
    out["controller"] = out["controller"].map(lambda c: (names or {}).get(c, c))
    return out.rename(columns={m: f"{m} [{UNITS[m]}]" for m in metrics})


def timing_table(runs: "pd.DataFrame", paper: "PaperNumbers", names: Mapping[str, str] | None = None) -> "pd.DataFrame":
    """Per-step median / p95 / max and whole-run total compute time beside the paper's numbers
    (matched by exact controller label)."""
    df = _runs(runs)
    out = df[["scenario", "controller", "compute_time_median_s", "compute_time_p95_s", "compute_time_max_s",
              "compute_time_total_s", "deadline_misses"]].copy()
    out["paper_processing_time_s"] = out["controller"].map(lambda c: paper.processing_time_s.get(c, float("nan")))
    out["controller"] = out["controller"].map(lambda c: (names or {}).get(c, c))
    return out.rename(columns={c: c[:-2] + " [s]" for c in out.columns if c.endswith("_s")})


def markdown(df: "pd.DataFrame", floatfmt: str = ".4g") -> str:
    """A DataFrame as a GitHub-style Markdown table (no extra dependency)."""
    def fmt(v: object) -> str:
        if isinstance(v, float):
            return "–" if v != v else format(v, floatfmt)
        return str(v)

    import pandas as pd

    head = "| " + " | ".join(str(c) for c in df.columns) + " |"
    numeric = [pd.api.types.is_numeric_dtype(df[c]) and not pd.api.types.is_bool_dtype(df[c]) for c in df.columns]
    sep = "|" + "|".join("---:" if n else ":---" for n in numeric) + "|"
    body = ["| " + " | ".join(fmt(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, sep, *body])
