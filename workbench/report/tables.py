"""Report tables computed from ``runs.csv`` (pure pandas): the paper's Table 4 beside ours, the
full metric table, and the processing-time table beside the paper's section 6.2."""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

from workbench.metrics import UNITS

if TYPE_CHECKING:
    import pandas as pd

    from workbench.report.spec import PaperNumbers


def _runs(runs: "pd.DataFrame") -> "pd.DataFrame":
    df = runs.copy()
    for c in ("controller", "scenario"):
        df[c] = df[c].astype(str)
    return df


def paper_table4(runs: "pd.DataFrame", paper: "PaperNumbers", scenario: str) -> "pd.DataFrame":
    """Paper's Table 4 'error quantity' beside our ``total_error`` on ``scenario``."""
    import pandas as pd

    df = _runs(runs)
    df = df[df["scenario"] == scenario].set_index("controller")
    rows = []
    for label, value in paper.table4.items():
        ours = float(df.loc[label, "total_error"]) if label in df.index else float("nan")
        rows.append({"controller": label, "paper_error_quantity": value, "workbench_total_error_m": ours,
                     "ratio_workbench_to_paper": ours / value if value else float("nan")})
    return pd.DataFrame(rows)


def metric_table(runs: "pd.DataFrame", metrics: Sequence[str]) -> "pd.DataFrame":
    """One row per (scenario, controller) with the chosen metrics (units in the column names)."""
    df = _runs(runs)
    cols = ["scenario", "controller", *metrics]
    out = df[cols].copy()
    return out.rename(columns={m: f"{m} [{UNITS[m]}]" for m in metrics})


def timing_table(runs: "pd.DataFrame", paper: "PaperNumbers") -> "pd.DataFrame":
    """Per-step median / p95 / max and whole-run total compute time beside the paper's numbers."""
    df = _runs(runs)
    out = df[["scenario", "controller", "compute_time_median_s", "compute_time_p95_s", "compute_time_max_s",
              "compute_time_total_s", "deadline_misses"]].copy()
    base = out["controller"].map(lambda c: next((k for k in paper.processing_time_s if c == k or c.startswith(k + "_")), None))
    out["paper_processing_time_s"] = base.map(lambda k: paper.processing_time_s.get(k, float("nan")) if k else float("nan"))
    return out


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
