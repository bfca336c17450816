"""The sweep report: tables and figures computed from a sweep folder's ``runs.csv`` and
``sweep.json`` only, so any sweep folder can be re-reported without simulating again.

``[report] kind`` in the spec chooses the figure: ``line`` (each metric against the swept value
``x``, median and interquartile band over the samples, one line per group; optionally each
controller's median compute time marked on a Ts axis, and labelled reference values such as
the paper's) or ``box`` (distributions per group). Writes ``report.md``, ``summary.csv`` and
PNG figures into the folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from workbench.errors import InputError, Problem
from workbench.files import slug, validate, write_atomic, write_text_atomic
from workbench.sweep.spec import ReportSpec
from workbench.sweep.store import MANIFEST, load_runs, read_manifest

#: Keys of ``sweep.json`` the report reads, with their JSON types.
_NEEDED = {"name": str, "spec": str, "spec_sha256": str, "seed": int, "tasks": int, "axes": list, "report": dict}


def _load_checked(folder: Path, fmt: str, man: dict[str, Any]) -> Any:
    """The runs of ``folder``, refused (located) if the results do not parse or lack the columns
    ``sweep.json`` records (a runs.csv replaced or damaged by hand)."""
    import pandas as pd

    where = folder / ("runs.csv" if fmt == "csv" else "runs")
    try:
        runs = load_runs(folder, fmt)
    except (ValueError, OSError, pd.errors.ParserError) as exc:
        raise InputError(Problem(str(where), "", f"cannot be read as this sweep's results ({str(exc).splitlines()[0][:200]}); "
                                 "run the sweep again (--force)")) from None
    recorded = man.get("columns")
    needed: list[Any] = recorded if isinstance(recorded, list) else ["run_id", "status"]
    missing = [c for c in needed if isinstance(c, str) and c not in runs.columns] if len(runs.columns) else []
    if missing:
        raise InputError(Problem(str(where), "line 1" if fmt == "csv" else "", f"lacks the columns {', '.join(missing[:5])}"
                                 f"{' …' if len(missing) > 5 else ''} that sweep.json records; run the sweep again (--force)"))
    return runs


def _markdown(df: Any, floatfmt: str = ".4g") -> str:
    """A DataFrame as a Markdown table (no extra dependency)."""
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(format(v, floatfmt) if isinstance(v, float) else str(v) for v in row) + " |")
    return "\n".join(lines)


def _summary(runs: Any, by: list[str], metrics: list[str]) -> Any:
    import pandas as pd

    rows = []
    for key, g in runs.groupby(by, observed=True, sort=True, dropna=False) if by else [("all", runs)]:
        key = key if isinstance(key, tuple) else (key,)
        row: dict[str, Any] = dict(zip(by or ["group"], key))
        ok = g[g["status"] == "ok"]
        row["runs"], row["failed"] = len(g), int((g["status"] != "ok").sum())
        for m in metrics:
            v = ok[m].dropna()
            row[f"{m} median"] = float(v.median()) if len(v) else float("nan")
            row[f"{m} q25"] = float(v.quantile(0.25)) if len(v) else float("nan")
            row[f"{m} q75"] = float(v.quantile(0.75)) if len(v) else float("nan")
            if len(v) < len(ok):
                row[f"{m} NaN"] = len(ok) - len(v)
        rows.append(row)
    return pd.DataFrame(rows)


def write_report(folder: str | Path, spec: Any = None) -> list[Path]:
    """Write the report of the sweep in ``folder``; returns the files written. The presentation
    (``[report]``, description, notes) comes from ``spec`` (a LoadedSpec) if given, else from
    the folder's ``sweep.json``."""
    import pandas as pd

    from workbench.report.sweep_plots import figure_boxes, figure_lines

    folder = Path(folder)
    if not (folder / MANIFEST).is_file():
        raise InputError(Problem(str(folder), "", f"not a sweep folder (no {MANIFEST}); run the sweep first"))
    man = read_manifest(folder)
    fmt = man.get("format", "csv")
    results = folder / ("runs.csv" if fmt == "csv" else "runs")
    if fmt not in ("csv", "parquet") or not results.exists():
        raise InputError(Problem(str(folder), "", f"not a sweep folder ({MANIFEST} says format '{fmt}', "
                                 f"but {results.name} is missing); run the sweep first"))
    wrong = [k for k, kind in _NEEDED.items() if not isinstance(man.get(k), kind)]
    if wrong:
        raise InputError([Problem(str(folder / MANIFEST), k, f"missing or not a JSON {_NEEDED[k].__name__}; "
                                  "run the sweep again (--force) to rewrite it") for k in wrong])
    if spec is not None:
        man.update(report=spec.spec.report.model_dump(mode="json"), description=spec.spec.description,
                   notes=spec.spec.notes, name=spec.spec.name)
    rep = validate(ReportSpec, man["report"], f"{folder / MANIFEST}: report").model_dump(mode="json")
    if not all(isinstance(a, dict) and isinstance(a.get("column"), str) for a in man["axes"]):
        raise InputError(Problem(str(folder / MANIFEST), "axes", "each axis needs a 'column'; run the sweep again (--force)"))
    runs = _load_checked(folder, fmt, man)
    if runs.empty:
        runs = pd.DataFrame(columns=["run_id", "controller", "status", "error"])
    ok = runs[runs["status"] == "ok"]
    grid = [a["column"] for a in man["axes"] if not a.get("random")]
    group = [g for g in rep["group"] if g in runs.columns]
    metrics = [m for m in rep["metrics"] if m in runs.columns]
    title = rep["title"] or man["name"]
    written: list[Path] = []
    lines = [f"# Sweep report: {man['name']}", "", man.get("description", ""), "",
             f"Spec `{man['spec']}` (sha256 {man['spec_sha256'][:12]}), seed {man['seed']}, "
             f"{len(runs)} of {man['tasks']} runs present ({len(ok)} ok, {len(runs) - len(ok)} failed).", ""]
    if man.get("notes"):
        lines += [man["notes"], ""]
    kind = rep["kind"]
    if kind == "line" and not rep["x"] and not grid:   # nothing to draw lines against: distributions instead
        kind = "box"
        lines += ["This sweep has no grid axis and the report names no `x`: distributions are shown instead of lines.", ""]
    if kind == "line" and len(ok):
        x = rep["x"] or grid[0]
        if x not in runs.columns:
            raise InputError(Problem(man["spec"], "report.x", f"'{x}' is not a column of runs.csv"))
        by = group + [g for g in grid if g != x and g not in group]
        marks = {}
        if rep["mark_compute_time"]:
            ct = ok.groupby("controller", observed=True)["compute_time_median_s"].median()
            marks = {f"{c}: measured median compute time {v * 1e6:.3g} µs": float(v) for c, v in ct.items()}
        marks.update(rep.get("x_marks", {}))
        fig = figure_lines(ok, x, metrics, by, title, marks, rep["reference_values"], rep["log_x"])
        table = _summary(runs, by + [x], metrics)
    elif kind == "box" and len(ok):
        by = group + grid
        fig = figure_boxes(ok, metrics, by, title)
        table = _summary(runs, by, metrics)
    else:
        fig, table = None, _summary(runs, group, metrics)
    if fig is not None:
        png = folder / f"{slug(str(man['name']))}.png"
        write_atomic(png, lambda fh: fig.savefig(fh, format="png", dpi=120), mode="wb")
        written.append(png)
        lines += [f"![{title}]({png.name})", ""]
    csv = folder / "summary.csv"
    write_atomic(csv, lambda fh: table.to_csv(fh, index=False, float_format="%.6g"))
    written.append(csv)
    lines += ["## Summary", "", _markdown(table), ""]
    failed = runs[runs["status"] != "ok"]
    if len(failed):
        first = failed.groupby("controller", observed=True)["error"].first().reset_index()
        lines += ["## Failed runs (first error per controller)", "", _markdown(first), ""]
    md = folder / "report.md"
    write_text_atomic(md, "\n".join(lines))
    return [md, *written]
