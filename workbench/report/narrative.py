"""The "paper versus workbench" section, generated from the data: who wins on each metric here,
whether that agrees with the paper, and the choices that can explain a difference."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from workbench.report.spec import PaperNumbers

LOWER_IS_BETTER = ("total_error", "iae", "ise", "rms_error", "max_error", "settling_time",
                   "mean_error_after_transient", "control_effort", "limited_share")


def winners(runs: "pd.DataFrame", metrics: list[str], rel_tol: float = 1e-6) -> list[dict[str, Any]]:
    """For each scenario and metric, the controller(s) with the lowest value (ties within
    ``rel_tol`` are all listed)."""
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
            best = float(g[m].min())
            tied = g[g[m] <= best + rel_tol * max(abs(best), 1e-12)]["controller"].tolist()
            out.append({"scenario": scenario, "metric": m, "winner": " = ".join(tied), "value": best})
    return out


def _head_to_head(here: "pd.DataFrame", a: str, b: str, metrics: list[str]) -> list[str]:
    """Which of controllers ``a`` and ``b`` is lower on each metric."""
    lines = ["| metric | " + a + " | " + b + " | lower |", "|:---|---:|---:|:---|"]
    for m in metrics:
        if m not in LOWER_IS_BETTER or m not in here:
            continue
        va, vb = float(here.loc[a, m]), float(here.loc[b, m])
        if va != va or vb != vb:
            lower = "–"
        elif abs(va - vb) <= 1e-9 * max(abs(va), abs(vb), 1e-12):
            lower = "tie"
        else:
            lower = a if va < vb else b
        lines.append(f"| {m} | {va:.4g} | {vb:.4g} | {lower} |")
    return lines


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
    if len(labels) >= 2:
        a, b = labels[0], labels[1]
        for name in dict.fromkeys(df["scenario"]):
            there = df[df["scenario"] == name].set_index("controller")
            if a in there.index and b in there.index:
                te_a, te_b = float(there.loc[a, "total_error"]), float(there.loc[b, "total_error"])
                lines += ["", f"Head to head on `{name}` ({a} vs {b}; the paper finds {min(paper.table4, key=lambda k: paper.table4[k])} "
                          f"better on tracking error; here {a if te_a < te_b else b} has the lower total_error):", ""]
                lines += _head_to_head(there, a, b, metrics)
    lines += ["", "Lowest value of each metric among all controllers, per scenario:", "",
              "| scenario | metric | lowest | value |", "|:---|:---|:---|---:|"]
    lines += [f"| {w['scenario']} | {w['metric']} | {w['winner']} | {w['value']:.4g} |" for w in winners(df, metrics)]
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
