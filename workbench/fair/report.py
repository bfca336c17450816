"""Write the fair experiment's report folder: ``report.md`` (the verdict on its first screen),
the tables as CSV, the figures as PNG, the per-run held-out summaries (``heldout_runs.csv``),
the tuned parameters and the tuned rule base, and ``manifest.json`` (inputs' hashes, choices,
versions). Every file is written atomically."""

from __future__ import annotations

import io
import json
import math
import shlex
from pathlib import Path
from typing import TYPE_CHECKING, Any

from workbench.fair.spec import LoadedFairSpec
from workbench.fair.tables import gain_table, pair_table, summary_table
from workbench.fair.verdict import Context, answer, gain_sentences, pair_sentence, split_sentence
from workbench.files import sha256_text, write_text_atomic

if TYPE_CHECKING:
    import pandas as pd

    from workbench.fair.tuned import Tuned

ENGINE_WORDS = {"fast": "lookup table", "exact": "exact", "skfuzzy": "scikit-fuzzy"}


def display_names(tuned: list["Tuned"]) -> dict[str, str]:
    """label → name with its engine (fuzzy: lookup table / exact; MPC: closed form)."""
    out = {}
    for t in tuned:
        kind = t.setup.spec.spec.controller
        if kind == "fuzzy":
            out[t.label] = f"{t.label} ({ENGINE_WORDS.get(str(t.untuned.options.get('engine', 'fast')), 'engine?')})"
        elif kind == "mpc":
            out[t.label] = f"{t.label} (closed form)"
        else:
            out[t.label] = t.label
    return out


def disturbance_words(fair: LoadedFairSpec) -> list[str]:
    out = []
    for d in fair.spec.heldout.disturbances:
        out.append("without disturbances" if not d else
                   "with " + ", ".join(f"{k} = {v}" for k, v in sorted(d.items())))
    return out


def _csv(df: "pd.DataFrame", path: Path) -> Path:
    buf = io.StringIO()
    df.to_csv(buf, index=False, float_format="%.6g", lineterminator="\n")
    write_text_atomic(path, buf.getvalue())
    return path


def _md_table(df: "pd.DataFrame") -> str:
    cols = list(df.columns)
    fmt = [lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)] * len(cols)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(f(r[c]) for f, c in zip(fmt, cols)) + " |")
    return "\n".join(lines)


def _params(t: "Tuned") -> list[dict[str, Any]]:
    rows = []
    for d in t.setup.space.dimensions:
        v = (t.best_point or {}).get(d.name, math.nan)
        rows.append({"controller": t.label, "parameter": d.name, "low": d.low, "high": d.high, "log": d.log, "tuned": v})
    return rows


def write_report(fair: LoadedFairSpec, out: Path, tuned: list["Tuned"], cases: list[Any], rows: list[dict[str, Any]],
                 timing: list[dict[str, Any]], wall_s: float, mode: str) -> list[Path]:
    """Every output of the experiment into ``out``; the files written."""
    import pandas as pd

    from workbench.manifest import library_versions
    from workbench.report import fair_plots as P
    from workbench.report.audit import save_figure

    s, stats = fair.spec, fair.spec.statistics
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    runs = pd.DataFrame(rows)
    labels = [t.label for t in tuned]
    names = display_names(tuned)
    words = disturbance_words(fair)
    conditions = list(dict.fromkeys((str(a), int(b)) for a, b in zip(runs["scenario"], runs["disturbance"])))
    summary = summary_table(runs, stats.resamples, s.seed, stats.level)
    pairs = pair_table(runs, s.pair[0], s.pair[1], stats.resamples, s.seed, stats.level)
    gains = gain_table(runs, stats.resamples, s.seed, stats.level)
    tuning = pd.DataFrame([{"controller": t.label, "kind": t.setup.spec.spec.controller,
                            "parameters": len(t.setup.space.dimensions), "trials": t.trials, "failed_trials": t.failed,
                            "training_runs": len(t.setup.training), "training_untuned": t.baseline,
                            "training_tuned": t.best, "wall_s": t.wall_s} for t in tuned])
    params = pd.DataFrame([r for t in tuned for r in _params(t)])
    for df, name in ((summary, "summary"), (pairs, "pairs"), (gains, "tuning_gain"), (tuning, "tuning"),
                     (params, "tuned_parameters"), (pd.DataFrame(timing), "timing"), (runs, "heldout_runs")):
        written.append(_csv(df, out / f"{name}.csv"))
    for t in tuned:
        if "rulebase" in t.tuned.files and t.best_point is not None:
            written.append(out / f"{t.label}.tuned.toml")
            write_text_atomic(written[-1], t.tuned.files["rulebase"])
    figures = {
        "total_error.png": P.figure_distributions(runs, labels, names, conditions, words),
        "paired.png": P.figure_paired(runs, s.pair[0], s.pair[1], names, conditions, words),
        "approach_tracking.png": P.figure_split(summary, labels, names, conditions, words, s.approach_s),
        "constraints.png": P.figure_constraints(summary, labels, names, conditions, words),
        "convergence.png": P.figure_convergence(
            {t.label: (t.values, t.baseline) for t in tuned}, names)}
    for name, fig in figures.items():
        save_figure(fig, out / name, svg=False)
        written.append(out / name)
    held = s.heldout
    per_scenario = len(cases) // max(1, len(conditions))
    random_starts = per_scenario - int(held.base_start) - len(held.poses)
    evaluations = max((t.trials + t.failed for t in tuned), default=0)
    ctx = Context(names, words,
                  f"{per_scenario} held-out start poses per trajectory ({random_starts} random within {held.radius:g} m of "
                  f"the reference start, headings uniform within ± {held.heading:.3g} rad of the reference heading"
                  + (", plus the scenario's own start" if held.base_start else "") + ")",
                  f"each tuned by {evaluations} {s.optimiser.sampler} evaluations (seed {s.seed}) on the same "
                  f"{len(tuned[0].setup.training)} training runs", stats.level, stats.resamples)
    text = _markdown(fair, out, tuned, ctx, summary, pairs, gains, tuning, params, pd.DataFrame(timing), wall_s, mode)
    manifest = {"spec": str(fair.path), "spec_sha256": fair.sha256, "seed": s.seed, "mode": mode, "wall_s": wall_s,
                "heldout_runs": len(rows), "studies": {t.label: t.setup.key for t in tuned},
                "scenarios": {str(p): c for p, c in {cc.scenario_path: cc.scenario_sha256 for cc in cases}.items()},
                "files": {t.label: {k: sha256_text(v) for k, v in t.untuned.files.items()}
                          for t in tuned},
                "versions": library_versions()}
    written.append(out / "manifest.json")
    write_text_atomic(written[-1], json.dumps(manifest, indent=2, default=str) + "\n")
    written.append(out / "report.md")
    write_text_atomic(written[-1], text)
    return written


def command(fair: LoadedFairSpec, out: Path) -> str:
    return "workbench fair " + shlex.quote(str(fair.path)) + " --out " + shlex.quote(str(out))


def _markdown(fair: LoadedFairSpec, out: Path, tuned: list["Tuned"], ctx: Context, summary: "pd.DataFrame",
              pairs: "pd.DataFrame", gains: "pd.DataFrame", tuning: "pd.DataFrame", params: "pd.DataFrame",
              timing: "pd.DataFrame", wall_s: float, mode: str) -> str:
    s = fair.spec
    a, b = ctx.names[s.pair[0]], ctx.names[s.pair[1]]
    pct = int(round(ctx.level * 100))
    lines = [f"# Fair experiment: {s.name}", "",
             f"Regenerate: `nice -n 19 {command(fair, out)}` (spec `{fair.path.name}`, sha256 {fair.sha256[:12]}; "
             f"{wall_s:.0f} s on {mode}).", "", "## Verdict", ""]
    for form in ("tuned", "untuned"):
        lines += [f"- {answer(ctx, pairs, form)}"]
    lines += [f"- {split_sentence(ctx, pairs, 'tuned')}"]
    lines += [f"- {x}" for x in gain_sentences(ctx, gains, summary)]
    lines += ["", f"Each sentence holds for {ctx.poses}, the engines named ({a}, {b}), and the tuning named; "
                  f"'lower' means the exact two-sided sign test over the paired poses gives p < 0.05. "
                  f"Intervals: {pct} % percentile bootstrap of the median, {ctx.resamples} resamples, seed {s.seed}.", ""]
    lines += ["## Per condition", ""]
    for form in ("tuned", "untuned"):
        rows = pairs[(pairs["metric"] == "total_error") & (pairs["tuning"] == form)]
        lines += [f"- {pair_sentence(ctx, r)}" for _, r in rows.iterrows()]
    lines += ["", "![distributions](total_error.png)", "", "![paired differences](paired.png)", ""]
    show = summary[["controller", "tuning", "scenario", "disturbance", "runs", "failed", "total_error_median", "ci_low",
                    "ci_high", "approach_median", "tracking_median", "limited_share"]]
    lines += ["## Medians per controller and condition", "",
              f"Disturbance 0 = {fair_words(ctx, 0)}, 1 = {fair_words(ctx, 1)}. total_error = Σ_k e(k) [m] over the "
              f"run, e the position error (Eq. 13); approach = Σ over t < {s.approach_s:g} s, tracking = the rest. "
              "Full table: `summary.csv`.", "", _md_table(show), ""]
    lines += ["## Approach and tracking", "", "![approach and tracking](approach_tracking.png)", ""]
    lines += ["## Constraint activity", "",
              "Mean share of samples where Eq. 9 scaled the command (saturated) or Eq. 10 limited a wheel's change "
              "(acceleration-limited), and the mean |commanded − applied| speed and turn rate (`summary.csv` "
              "columns v_gap_mean, omega_gap_mean; largest gaps v_gap_max, omega_gap_max).", "",
              "![constraint activity](constraints.png)", "",
              _md_table(summary[summary["tuning"] == "tuned"][["controller", "scenario", "disturbance", "saturated_share",
                                                               "accel_limited_share", "v_gap_mean", "omega_gap_mean"]]), ""]
    lines += ["## Compute time per step", "",
              "The controller call alone (`compute_time_s`), median over every step of "
              f"{s.timing.sample_runs} held-out runs in the one-run loop per engine, and for the batched held-out runs "
              "the kernel's time per step divided by the batch's runs (median over runs); a run that failed in the loop "
              "(`loop_failed`, its error in `timing.csv`) is left out of the steps. On this shared machine: "
              "compare engines within this table, not with other machines.", "",
              _md_table(timing.drop(columns=["loop_failure"], errors="ignore")), ""]
    lines += ["## Tuning: the same budget for every controller", "",
              f"Budget: {int(tuning['trials'].max() + tuning['failed_trials'].max())} evaluations per controller ({s.optimiser.sampler}, batch "
              f"{s.optimiser.batch or '4 per worker'}, seed {s.seed}); the first trial is the untuned "
              f"point where it lies inside the space, and the tuned form is the best on the training runs among the "
              f"untuned point and every trial (tuned ≤ untuned there; where no trial beat it, the tuned form is the "
              f"untuned one and `tuned_parameters.csv` leaves its values empty). Objective: "
              f"{s.objective.aggregate} of " + " + ".join(f"{w:g}·{m}" for m, w in s.objective.metrics.items()) +
              f" over the training runs ({s.training.starts} random starts per trajectory within {s.training.radius:g} m, "
              f"headings within ± {s.training.heading:.3g} rad, seeded from seed {s.seed}; "
              + ("no disturbance" if s.training.disturbances == [{}] else "disturbances as listed") +
              "). The training poses are drawn from another seed than the held-out ones.", "",
              "![convergence](convergence.png)", "", _md_table(tuning), "",
              "Tuned parameters: `tuned_parameters.csv`" +
              "".join(f"; tuned rule base `{t.label}.tuned.toml`" for t in tuned if "rulebase" in t.tuned.files) + ".", ""]
    lines += ["## Choices", "", "Every choice is in the spec's comments; in short:", "",
              f"- scenarios: {', '.join(s.scenarios)}; held-out {ctx.poses}; disturbances: "
              + "; ".join(ctx.disturbances) + ".",
              "- pairing: every controller, untuned and tuned, runs from the same held-out start poses with the same "
              "noise streams (seeds per scenario, disturbance and pose), so differences are paired per pose.",
              "- files: `heldout_runs.csv` (one row per run), `summary.csv`, `pairs.csv`, `tuning_gain.csv`, "
              "`tuning.csv`, `tuned_parameters.csv`, `timing.csv`, `manifest.json`.", ""]
    return "\n".join(lines) + "\n"


def fair_words(ctx: Context, i: int) -> str:
    return ctx.disturbances[i] if i < len(ctx.disturbances) else "(none)"
