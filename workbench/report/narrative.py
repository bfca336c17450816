"""The "paper versus workbench" section, generated from the data: who wins on each metric here,
whether that agrees with the paper, and the choices that can explain a difference."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from workbench.report.spec import PaperNumbers

LOWER_IS_BETTER = ("total_error", "iae", "ise", "rms_error", "max_error", "settling_time",
                   "mean_error_after_transient", "control_effort", "limited_share")


def winners(runs: "pd.DataFrame", metrics: list[str]) -> list[dict[str, Any]]:
    """For each scenario and metric, the controller with the lowest value."""
    out = []
    df = runs.copy()
    df["scenario"], df["controller"] = df["scenario"].astype(str), df["controller"].astype(str)
    for scenario, group in df.groupby("scenario", sort=False):
        for m in metrics:
            if m not in LOWER_IS_BETTER or m not in group:
                continue
            g = group.dropna(subset=[m])
            if g.empty:
                continue
            best = g.loc[g[m].idxmin()]
            out.append({"scenario": scenario, "metric": m, "winner": best["controller"], "value": float(best[m])})
    return out


def paper_versus_workbench(runs: "pd.DataFrame", paper: "PaperNumbers", scenario: str, metrics: list[str],
                           scenario_notes: dict[str, str]) -> str:
    """Markdown text comparing our results with the paper's claims."""
    df = runs.copy()
    df["scenario"], df["controller"] = df["scenario"].astype(str), df["controller"].astype(str)
    here = df[df["scenario"] == scenario].set_index("controller")
    lines = []
    labels = [k for k in paper.table4 if k in here.index]
    if len(labels) >= 2:
        paper_best = min(paper.table4, key=lambda k: paper.table4[k])
        ours_best = min(labels, key=lambda k: float(here.loc[k, "total_error"]))
        agree = "agrees" if paper_best == ours_best else "does NOT agree"
        vals = ", ".join(f"{k} {float(here.loc[k, 'total_error']):.2f} m (paper {paper.table4[k]:g})" for k in labels)
        lines.append(f"- **Tracking error (Table 4)** on `{scenario}`: {vals}. Lowest here: **{ours_best}**; "
                     f"in the paper: **{paper_best}**. This {agree} with the paper.")
    if len(paper.processing_time_s) >= 2:
        pk = sorted(paper.processing_time_s, key=lambda k: paper.processing_time_s[k])
        fast, slow = pk[0], pk[-1]
        ratio_paper = paper.processing_time_s[slow] / paper.processing_time_s[fast]
        for c in [c for c in here.index if c == fast or c.startswith(fast + "_")]:
            if slow in here.index:
                ratio = float(here.loc[slow, "compute_time_median_s"]) / float(here.loc[c, "compute_time_median_s"])
                word = "faster" if ratio > 1 else "slower"
                lines.append(f"- **Processing time** ({c} vs {slow}, per-step medians): {c} is {ratio if ratio > 1 else 1 / ratio:.3g}× "
                             f"{word} than {slow} here; the paper reports {fast} {ratio_paper:.3g}× faster "
                             f"({paper.processing_time_s[fast]:g} s vs {paper.processing_time_s[slow]:g} s, per step or per run is not stated).")
    for w in winners(df, metrics):
        lines.append(f"- `{w['scenario']}` · {w['metric']}: lowest is **{w['winner']}** ({w['value']:.4g}).")
    lines.append("")
    lines.append("Choices that can explain a difference from the paper (each is ours, not the paper's):")
    lines.append("")
    lines += [
        "- **Membership functions.** The paper's Figs. 5–8 are not available; our shapes are designed by trial and "
        "error and documented in the rule-base file. Different shapes give a different fuzzy error.",
        "- **Initial pose.** The paper gives none; we start at (1.1, 0.8, 0) (Klančar's start), at rest. "
        "Table 4's totals are of the size that needs a start roughly 1 m or more from the reference start; a different "
        "start changes every total.",
        "- **Reading of Eq. 30.** As printed (sin in x, cos in y) the path is a parabola traced back and forth with "
        "cusps at 7.5 s and 22.5 s; Klančar–Škrjanc's reference is a figure-eight (sin, sin). We report both.",
        "- **Through the cusps** the reference asks the robot to reverse (continuous heading, signed speed); the "
        "paper's fuzzy law only drives forward (v ≥ 0), so it must turn round at each cusp.",
        "- **Error metric.** Table 4's 'error quantity' is undefined in the paper; we read it as the sum over samples "
        "of the Euclidean position error (`total_error`).",
        "- **MPC tuning.** Klančar–Škrjanc's h = 4, Q = diag(1, 40, 0.1), R = 1e-3·I, A_r = 0.65·I come from code "
        "that samples at 0.033 s; at Ts = 0.1 s the same A_r decays about three times slower in seconds.",
        "- **Processing time.** Ours is the controller call alone on this machine; the paper's 0.015 s and 0.3 s "
        "may be per run or per step, on a 2018 machine, probably in MATLAB.",
    ]
    for name, note in scenario_notes.items():
        if note:
            lines.append(f"- Scenario `{name}`: {note}")
    return "\n".join(lines)
