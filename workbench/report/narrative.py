"""The report's sentences, generated from the data of this build: who wins on each metric here,
whether that agrees with the paper, under which conditions, and the choices that can explain a
difference.

Every number in a sentence comes from the runs, the start-pose study or the spec of this build
(the paper's own numbers come from the spec's ``[paper]`` table), and every sentence of a
verdict ends with its conditions: start pose, fuzzy engine, and how each side was tuned.
"""

from __future__ import annotations

import ast
import math
from typing import TYPE_CHECKING, Any, Mapping

from workbench.report.labels import seconds

if TYPE_CHECKING:
    import pandas as pd

    from workbench.report.spec import PaperNumbers

LOWER_IS_BETTER = ("total_error", "iae", "ise", "rms_error", "max_error", "settling_time",
                   "mean_error_after_transient", "control_effort", "limited_share")

#: Sample time of Klančar–Škrjanc's textbook code, for which its MPC weights were chosen [s]
#: (REFERENCE.md); a fact of the literature, not a result of this build.
TEXTBOOK_TS = 0.033


def winners(runs: "pd.DataFrame", metrics: list[str], rel_tol: float = 1e-6,
            names: Mapping[str, str] | None = None) -> list[dict[str, Any]]:
    """For each scenario and metric, the controller(s) with the lowest value (ties within
    ``rel_tol`` are all listed, by display name)."""
    names = names or {}
    out: list[dict[str, Any]] = []
    shown = [m for m in metrics if m in LOWER_IS_BETTER and m in runs]
    df = runs[["scenario", "controller", *dict.fromkeys(shown)]].copy()     # only what is compared: a cheap copy
    df["scenario"], df["controller"] = df["scenario"].astype(str), df["controller"].astype(str)
    for scenario, group in df.groupby("scenario", sort=False):
        for m in metrics:
            if m not in shown:
                continue
            values = group[m]
            ok = values.notna().to_numpy()
            if not ok.any():
                continue
            best = float(values[ok].min())
            tied = group["controller"][ok & (values <= best + rel_tol * max(abs(best), 1e-12)).to_numpy()].tolist()
            out.append({"scenario": scenario, "metric": m, "winner": " = ".join(names.get(t, t) for t in tied), "value": best})
    return out


def head_to_head(here: "pd.DataFrame", a: str, b: str, metrics: list[str], names: Mapping[str, str]) -> list[str]:
    """Which of controllers ``a`` and ``b`` is lower on each metric (a Markdown table)."""
    na, nb = names.get(a, a), names.get(b, b)
    lines = ["| metric | " + na + " | " + nb + " | lower |", "|:---|---:|---:|:---|"]
    for m in metrics:
        if m not in LOWER_IS_BETTER or m not in here:
            continue
        va, vb = float(here.loc[a, m]), float(here.loc[b, m])
        if va != va or vb != vb:
            lower = "–"
        elif abs(va - vb) <= 1e-9 * max(abs(va), abs(vb), 1e-12):
            lower = "tie"
        else:
            lower = na if va < vb else nb
        lines.append(f"| {m} | {va:.4g} | {vb:.4g} | {lower} |")
    return lines


def _param(row: Any, key: str) -> Any:
    """A ``param_*`` value of a runs.csv row, parsed back from its text form (None if absent)."""
    v = row.get(f"param_{key}") if hasattr(row, "get") else None
    if v is None or (isinstance(v, float) and v != v):
        return None
    if isinstance(v, str):
        try:
            return ast.literal_eval(v)
        except (ValueError, SyntaxError):
            return v
    return v


def _diag(m: Any) -> str:
    """A matrix as diag(...) when it is diagonal, else as its rows."""
    try:
        rows = [list(map(float, r)) for r in m]
    except TypeError:
        return str(m)
    if all(rows[i][j] == 0 for i in range(len(rows)) for j in range(len(rows[i])) if i != j):
        return "diag(" + ", ".join(f"{rows[i][i]:g}" for i in range(len(rows))) + ")"
    return str(rows)


def start_of(row: Any) -> str:
    """'(x0, y0, θ0) = (1.1, 0.8, 0)' of a runs.csv row."""
    return f"(x, y, θ) = ({float(row['x0']):g} m, {float(row['y0']):g} m, {float(row['theta0']):g} rad), at rest"


class Context:
    """What every verdict sentence needs: the runs frame by (scenario, label), display names,
    the runs' types and options, and the spec's tuning statements."""

    def __init__(self, runs: "pd.DataFrame", planned: list[Any], names: Mapping[str, str], tuning: Mapping[str, str]):
        df = runs.copy()
        df["scenario"], df["controller"] = df["scenario"].astype(str), df["controller"].astype(str)
        self.df = df
        self.rows = {(r["scenario"], r["controller"]): r for _, r in df.iterrows()}
        self.names = dict(names)
        self.types = {r.label: r.spec.type for r in planned}
        self.options = {r.label: dict(r.options) for r in planned}
        self.tuning = dict(tuning)

    def name(self, label: str) -> str:
        return self.names.get(label, label)

    def value(self, scenario: str, label: str, metric: str = "total_error") -> float:
        row = self.rows.get((scenario, label))
        return float(row[metric]) if row is not None else float("nan")

    def engines(self, labels: list[str]) -> str:
        from workbench.report.labels import ENGINE_TITLES, engine_of

        found = [(lbl, engine_of(self.types.get(lbl, ""), self.options.get(lbl, {}))) for lbl in labels]
        fuzzy = [f"{ENGINE_TITLES.get(e, e)}" for _, e in found if e is not None]
        return "fuzzy engine " + " and ".join(dict.fromkeys(fuzzy)) if fuzzy else "no fuzzy engine involved"

    def tuned(self, labels: list[str]) -> str:
        return "; ".join(f"{self.name(lbl)}: {self.tuning.get(lbl, 'tuning not stated in the spec')}" for lbl in labels)

    def conditions(self, scenario: str, labels: list[str], start: str | None = None) -> str:
        """The conditions suffix of a verdict sentence."""
        row = self.rows.get((scenario, labels[0]))
        where = start or (start_of(row) if row is not None else "start pose unknown")
        return f" *Conditions:* scenario `{scenario}`, start {where}; {self.engines(labels)}; tuning — {self.tuned(labels)}."


def _lower(ctx: Context, scenario: str, a: str, b: str, metric: str = "total_error") -> str:
    va, vb = ctx.value(scenario, a, metric), ctx.value(scenario, b, metric)
    return ctx.name(a) if va < vb else ctx.name(b)


def summary(ctx: Context, paper: "PaperNumbers", pair: list[str], scenarios: list[str]) -> list[str]:
    """The summary's bullets (Markdown), each with its conditions."""
    lines: list[str] = []
    if len(pair) < 2:
        return lines
    a, b = pair[0], pair[1]
    paper_low = min(paper.table4, key=lambda k: paper.table4[k]) if paper.table4 else None
    for scn in scenarios:
        va, vb = ctx.value(scn, a), ctx.value(scn, b)
        if va != va or vb != vb:
            continue
        low = a if va < vb else b
        tag = ""
        if paper_low is not None:
            agree = low == paper_low
            tag = (" The paper (Table 4: " + ", ".join(f"{ctx.types.get(k, k)} {v:g}" for k, v in paper.table4.items()) +
                   f") has {ctx.types.get(paper_low, paper_low)} lower: its ordering is "
                   f"**{'reproduced' if agree else 'NOT reproduced'}** here.")
        lines.append(f"- **Total error** (`total_error`, Σ e(k) [m]) on `{scn}`: {ctx.name(a)} {va:.4g}, {ctx.name(b)} {vb:.4g}; "
                     f"lower: **{ctx.name(low)}**.{tag}{ctx.conditions(scn, pair)}")
    return lines


def split_sentences(ctx: Context, table: "pd.DataFrame", pair: list[str], approach_s: float, scenarios: list[str]) -> list[str]:
    """Per scenario: how much of each total is the approach, and who is lower over the tracking part."""
    out: list[str] = []
    if len(pair) < 2:
        return out
    a, b = pair
    cols = {c.split(" [")[0]: c for c in table.columns}
    app, trk, mean = cols[f"approach t < {approach_s:g} s"], cols[f"tracking t ≥ {approach_s:g} s"], cols[f"mean error t ≥ {approach_s:g} s"]
    for scn in scenarios:
        t = table[table["scenario"] == scn].set_index("controller")
        na, nb = ctx.name(a), ctx.name(b)
        if na not in t.index or nb not in t.index:
            continue
        low = na if t.loc[na, trk] < t.loc[nb, trk] else nb
        out.append(f"- **Approach and tracking** on `{scn}` (split at t = {approach_s:g} s): {na} {t.loc[na, app]:.4g} + "
                   f"{t.loc[na, trk]:.4g}, {nb} {t.loc[nb, app]:.4g} + {t.loc[nb, trk]:.4g} (approach + tracking = total). "
                   f"Over the tracking part alone **{low}** is lower; mean error after {approach_s:g} s: {na} {t.loc[na, mean]:.3g} m, "
                   f"{nb} {t.loc[nb, mean]:.3g} m.{ctx.conditions(scn, pair)}")
    return out


def start_sentences(ctx: Context, studies: Mapping[str, "pd.DataFrame"], pair: list[str], approach_s: float,
                    grid: str) -> list[str]:
    """Per scenario of the start-pose study: at how many start poses each side is lower."""
    from workbench.report.verdict import by_distance, wins

    out: list[str] = []
    if len(pair) < 2:
        return out
    a, b = pair
    for scn, table in studies.items():
        if table.empty or not {a, b} <= set(table["controller"]):
            continue
        w = wins(table, a, b, "total_error")
        wt = wins(table, a, b, "tracking_error")
        n, k, kt = len(w), int(w["a_lower"].sum()), int(wt["a_lower"].sum())
        out.append(f"- **Over {n} start poses** on `{scn}` ({grid}): {ctx.name(a)} has the lower total at {k} of {n} "
                   f"({by_distance(w)}), {ctx.name(b)} at {n - k}; over the tracking part (t ≥ {approach_s:g} s) "
                   f"{ctx.name(a)} is lower at {kt} of {n}.{ctx.conditions(scn, pair, 'from each pose of the grid, at rest')}")
    return out


def reproduced_conditions(ctx: Context, paper: "PaperNumbers", pair: list[str], studies: Mapping[str, "pd.DataFrame"],
                          scenarios: list[str], approach_s: float) -> str:
    """One sentence: exactly where the paper's ordering (its lower controller lower here) holds."""
    from workbench.report.verdict import wins

    if len(pair) < 2 or not paper.table4:
        return ""
    a, b = pair
    paper_low = min(paper.table4, key=lambda k: paper.table4[k])
    if paper_low not in pair:
        return ""
    parts = []
    for scn in scenarios:
        own = ctx.value(scn, a) < ctx.value(scn, b)
        own = own if paper_low == a else not own
        text = f"`{scn}` from its own start: {'yes' if own else 'no'}"
        table = studies.get(scn)
        if table is not None and not table.empty and {a, b} <= set(table["controller"]):
            w = wins(table, a, b, "total_error")
            k = int(w["a_lower"].sum()) if paper_low == a else int((~w["a_lower"]).sum())
            wt = wins(table, a, b, "tracking_error")
            kt = int(wt["a_lower"].sum()) if paper_low == a else int((~wt["a_lower"]).sum())
            text += f"; at {k} of {len(w)} start poses of the grid; over the tracking part at {kt} of {len(wt)}"
        parts.append(text)
    return (f"- **Where the paper's ordering ({ctx.name(paper_low)} lower in total error) is reproduced:** " + "; ".join(parts) +
            f".{ctx.conditions(scenarios[0], pair)}")


def timing_sentences(ctx: Context, paper: "PaperNumbers", scenario: str) -> list[str]:
    """Per-step median compute time of every fuzzy run against the MPC run, with the paper's numbers."""
    out: list[str] = []
    mpcs = [lbl for lbl, t in ctx.types.items() if t == "mpc" and not ctx.options.get(lbl)]
    fuzzies = [lbl for lbl, t in ctx.types.items() if t == "fuzzy"]
    if not mpcs or not fuzzies:
        return out
    m = mpcs[0]
    tm = ctx.value(scenario, m, "compute_time_median_s")
    paper_note = ""
    pf = next((paper.processing_time_s[k] for k in paper.processing_time_s if ctx.types.get(k) == "fuzzy"), None)
    pm = paper.processing_time_s.get(m)
    if pf and pm:
        paper_note = (f" The paper reports {pf:g} s (fuzzy) against {pm:g} s (MPC), {pm / pf:.3g}× in favour of fuzzy, "
                      "without saying per step or per run.")
    parts = []
    for f in fuzzies:
        tf = ctx.value(scenario, f, "compute_time_median_s")
        if tf != tf or tm != tm:
            continue
        ratio = tm / tf
        parts.append(f"{ctx.name(f)} {seconds(tf)}, {ratio:.3g}× faster than {ctx.name(m)}"
                     if ratio > 1 else f"{ctx.name(f)} {seconds(tf)}, {1 / ratio:.3g}× slower than {ctx.name(m)}")
    if parts:
        out.append(f"- **Processing time** (per-step median of the controller call on this machine, `{scenario}`): "
                   f"{ctx.name(m)} {seconds(tm)}; " + "; ".join(parts) + ". Which fuzzy engine is timed decides "
                   f"the sign of the comparison.{paper_note}{ctx.conditions(scenario, [*fuzzies, m])}")
    return out


def tuning_sentence(ctx: Context, pair: list[str]) -> str:
    """The tuning effort of the two sides, as the spec states it, and whether it is equal."""
    if len(pair) < 2:
        return ""
    a, b = pair
    ta, tb = ctx.tuning.get(a), ctx.tuning.get(b)
    if ta is None or tb is None:
        return (f"- **Tuning effort** is not stated in the spec for {' and '.join(ctx.name(x) for x in pair if x not in ctx.tuning)}: "
                "the comparison cannot say whether both sides had the same.")
    same = ta == tb
    return (f"- **Tuning effort is {'the same' if same else 'NOT the same'} on both sides**: {ctx.name(a)} — {ta}; "
            f"{ctx.name(b)} — {tb}. " + ("" if same else "A verdict between them is a verdict between these tunings, "
                                         "not between the laws, and holds for every sentence above."))


def variant_sentences(ctx: Context, scenarios: list[str]) -> list[str]:
    """Runs of the same controller type that differ only in options: each variant's total beside
    its base run's, per scenario (e.g. the MPC with the paper's Eq. 19 feedforward)."""
    out: list[str] = []
    by_type: dict[str, list[str]] = {}
    for lbl, t in ctx.types.items():
        by_type.setdefault(t, []).append(lbl)
    for t, labels in by_type.items():
        base = next((lbl for lbl in labels if not {k for k in ctx.options[lbl] if k not in ("rulebase", "engine")}), labels[0])
        for v in labels:
            diff = {k: val for k, val in ctx.options[v].items() if ctx.options[base].get(k) != val and k != "engine"}
            if v == base or not diff:
                continue
            what = ", ".join(f"`{k} = {val}`" for k, val in diff.items())
            vals = "; ".join(f"`{s}`: {ctx.value(s, v):.4g} against {ctx.value(s, base):.4g}" for s in scenarios)
            out.append(f"- **Variant {ctx.name(v)}** ({what}, otherwise as {ctx.name(base)}): total error {vals}."
                       f"{ctx.conditions(scenarios[0], [v, base])}")
    return out


def choices(ctx: Context, paper_scn: str, scenario_notes: Mapping[str, str], cusps: Mapping[str, list[float]],
            paper: "PaperNumbers") -> list[str]:
    """The choices that can explain a difference from the paper, with this build's values."""
    row = next((r for (s, _), r in ctx.rows.items() if s == paper_scn), None)
    mpc = next((r for (s, lbl), r in ctx.rows.items() if s == paper_scn and ctx.types.get(lbl) == "mpc"
                and not ctx.options.get(lbl)), None)
    kan = [lbl for lbl, t in ctx.types.items() if t == "kanayama"]
    lines = ["- **Membership functions.** The paper's Figs. 5–8 are not available; our shapes are designed by trial "
             "and error and documented in the rule-base file. Different shapes give a different fuzzy error."]
    if row is not None:
        lines.append(f"- **Initial pose.** The paper gives none; `{paper_scn}` starts at {start_of(row)}. The start-pose "
                     "study above shows how much every total and the ordering depend on it.")
    for scn, times in cusps.items():
        if times:
            lines.append(f"- **Reading of Eq. 30** (`{scn}`): as printed (sin in x, cos in y) the path is a parabola traced "
                         f"back and forth, with cusps (reference speed 0) at t = {', '.join(f'{t:g}' for t in times)} s; "
                         "Klančar–Škrjanc's reference is a figure-eight (sin, sin). Through the cusps the reference asks "
                         "the robot to reverse; the paper's fuzzy law only drives forward (v ≥ 0), so it must turn round.")
    lines.append("- **Error metric.** Table 4's 'error quantity' is undefined in the paper; we read it as the sum over "
                 "samples of the Euclidean position error (`total_error`).")
    if mpc is not None:
        q, r, ar, h = _param(mpc, "q"), _param(mpc, "r"), _param(mpc, "a_r"), _param(mpc, "horizon")
        ts = float(mpc["ts"])
        ar0 = float(ar[0][0]) if isinstance(ar, list) and isinstance(ar[0], list) else None
        slower = (f"; at Ts = {ts:g} s the same A_r decays {ts / TEXTBOOK_TS:.3g}× slower in seconds "
                  f"(time constant {-ts / math.log(ar0):.3g} s against {-TEXTBOOK_TS / math.log(ar0):.3g} s)") if ar0 and 0 < ar0 < 1 else ""
        lines.append(f"- **MPC tuning.** h = {h:g}, Q = {_diag(q)}, R = {_diag(r)}, A_r = {_diag(ar)}: Klančar–Škrjanc's "
                     f"values, chosen for their code's Ts = {TEXTBOOK_TS:g} s and not tuned here{slower}.")
    for lbl in kan:
        damped = _param(ctx.rows.get((paper_scn, lbl), {}), "signed_damping")
        if damped is False:
            lit = [x for x in kan if _param(ctx.rows.get((paper_scn, x), {}), "signed_damping") is True]
            number = (f" The literal law ({ctx.name(lit[0])}, `signed_damping = true`) gives total error "
                      f"{ctx.value(paper_scn, lit[0]):.4g} on `{paper_scn}` against {ctx.value(paper_scn, lbl):.4g}.") if lit else ""
            lines.append(f"- **Kanayama's damping.** {ctx.name(lbl)} damps the heading with |v_r|·K_θ·sin e3 instead of "
                         "the 1990 paper's v_r·K_θ·sin e3: the literal law is unstable while the reference drives backwards "
                         f"(v_r < 0, Eq. 30 between its cusps).{number}")
            break
    lines.append("- **Processing time.** Ours is the controller call alone on this machine; the paper's numbers may be "
                 "per run or per step, on a 2018 machine, probably in MATLAB.")
    for name, note in scenario_notes.items():
        if note:
            lines.append(f"- Scenario `{name}`: {note}")
    return lines
