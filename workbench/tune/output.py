"""What a finished study writes into its output folder (every file atomically):

- ``<rule base>.tuned.toml`` — the tuned rule base, written from the original text with its
  comments, order and layout kept (:func:`workbench.fuzzy.io.rewrite`) under a provenance header
  (spec and its hash, budget, objective before and after on the training and held-out runs,
  seed, sampler, library versions);
- ``<settings>.tuned.toml`` (MPC and LQR with a settings file: that file rewritten the same
  way) or ``options.tuned.toml`` (the tuned options as an ``[options]`` table);
- ``trials.csv`` (one row per trial: number, state, objective, best so far, parameters, error),
  ``heldout.csv`` (per-run scores of the untuned and tuned controller), ``summary.json``;
- ``convergence.png``, ``diff/`` (``workbench diff`` of the two rule bases with membership
  overlays) and ``report.md``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from workbench._version import __version__
from workbench.files import write_atomic, write_text_atomic
from workbench.manifest import library_versions
from workbench.tune.evaluate import Pool, describe_case
from workbench.tune.study import Outcome, objective_of


def _fmt(v: float) -> str:
    return f"{v:.6g}" if math.isfinite(v) else "n/a"


def header(outcome: Outcome, objectives: dict[str, float]) -> list[str]:
    """The provenance lines (comments) of a tuned file."""
    s = outcome.setup.spec.spec
    versions = library_versions()
    obj = s.objective
    what = " + ".join(f"{w:g}·{m}" for m, w in obj.metrics.items())
    agg = f"{obj.aggregate}" + (f" q={obj.quantile:g}" if obj.aggregate == "quantile" else "")
    n_trials = len(outcome.study.trials)
    lines = [
        f"Tuned by workbench tune {outcome.setup.spec.path} (sha256 {outcome.setup.spec.sha256[:16]}), "
        f"study '{s.name}', {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
        f"Objective: {agg} over {len(outcome.setup.training)} training runs of {what} (lower is better).",
        f"Budget: {s.budget.evaluations} evaluations ({n_trials} trials stored), sampler {s.optimiser.sampler}, seed {s.seed}.",
        f"Training objective: untuned {_fmt(objectives['train_before'])}, tuned {_fmt(objectives['train_after'])}.",
    ]
    if outcome.setup.heldout:
        lines.append(f"Held-out objective ({len(outcome.setup.heldout)} runs): untuned {_fmt(objectives['heldout_before'])}, "
                     f"tuned {_fmt(objectives['heldout_after'])}.")
    lines.append(f"Versions: workbench {__version__}, optuna {versions.get('optuna', _version('optuna'))}, "
                 f"cmaes {_version('cmaes')}, numpy {versions.get('numpy', '?')}, scikit-fuzzy {versions.get('scikit-fuzzy', '?')}.")
    return lines


def _version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return "missing"


def with_header(text: str, lines: list[str]) -> str:
    """``text`` with ``lines`` as comments on top (after a ``#:schema`` line if it has one).

    Examples
    --------
    >>> with_header("#:schema x.json\\nname = 'a'\\n", ["tuned"])
    "#:schema x.json\\n# tuned\\n#\\nname = 'a'\\n"
    """
    block = "".join(f"# {line}\n" for line in lines) + "#\n"
    first, sep, rest = text.partition("\n")
    if first.startswith("#:schema"):
        return first + sep + block + rest
    return block + text


def _trials_csv(study: Any) -> str:
    buf = io.StringIO()
    trials = study.get_trials(deepcopy=False)
    names = list(dict.fromkeys(k for t in trials for k in t.params))
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["trial", "state", "objective", "best_so_far", *names, "error"])
    best = math.inf
    for t in trials:
        value = t.value if t.value is not None else math.nan
        if math.isfinite(value):
            best = min(best, value)
        w.writerow([t.number, t.state.name, repr(value), repr(best) if math.isfinite(best) else "nan",
                    *[repr(t.params.get(n, math.nan)) for n in names], t.user_attrs.get("error", "")])
    return buf.getvalue()


def _tuned_options(outcome: Outcome, options: dict[str, Any], lines: list[str]) -> tuple[str, str]:
    """(file name, text) of the tuned options: the settings file rewritten, or an [options] table."""
    import tomlkit

    setup = outcome.setup
    tuned = {name.split("[")[0]: options[name.split("[")[0]] for name, _ in setup.space.gains}
    if "settings" in setup.files:
        doc = tomlkit.parse(setup.files["settings"])
        table = doc.setdefault("mpc", tomlkit.table())
        for key, value in tuned.items():
            table[key] = value
        name = Path(str(setup.space.base_options.get("settings", "settings.toml"))).stem + ".tuned.toml"
        return name, with_header(tomlkit.dumps(doc), lines)
    doc = tomlkit.document()
    table = tomlkit.table()
    for key, value in options.items():
        if key not in ("rulebase", "settings"):
            table[key] = value
    doc["options"] = table
    return "options.tuned.toml", with_header(tomlkit.dumps(doc), lines + [f"Controller {setup.spec.spec.controller}: "
                                                                           "use these as its options (--set NAME=VALUE)."])


def write_outputs(outcome: Outcome, out: Path, pool: Pool) -> list[Path]:
    """Write every output of a finished study into ``out`` (see the module docstring)."""
    from workbench.fuzzy.io import loads
    from workbench.fuzzy.io import rewrite
    from workbench.report.grade_plots import png_bytes
    from workbench.report.tuning import figure_convergence

    setup, s = outcome.setup, outcome.setup.spec.spec
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    best = setup.candidate(outcome.best_point) if outcome.best_point is not None else setup.candidate(None)
    base = setup.candidate(None)
    objectives = {"train_before": outcome.baseline, "train_after": outcome.best}
    per_run = None
    if setup.heldout:
        values, reasons, per_run = objective_of(setup, [base, best], setup.heldout, pool)
        objectives.update(heldout_before=values[0], heldout_after=values[1])
    lines = header(outcome, objectives)
    if "rulebase" in setup.files and outcome.best_point is not None:
        tuned_rb = loads(best.files["rulebase"], "tuned rule base")
        text = with_header(rewrite(setup.files["rulebase"], tuned_rb, "rulebase"), lines)
        loads(text, "tuned rule base")   # what is written validates
        stem = Path(str(setup.space.base_options.get("rulebase") or "rulebase.toml")).stem
        written.append(out / f"{stem}.tuned.toml")
        write_text_atomic(written[-1], text)
        from workbench.grading.diff import diff_rulebases, write_diff

        d = diff_rulebases(loads(setup.files["rulebase"], "untuned"), tuned_rb, ("untuned", "tuned"))
        written += write_diff(d, out / "diff")[1]
    if setup.space.gains and outcome.best_point is not None:
        name, text = _tuned_options(outcome, best.options, lines)
        written.append(out / name)
        write_text_atomic(written[-1], text)
    written.append(out / "trials.csv")
    write_text_atomic(written[-1], _trials_csv(outcome.study))
    if per_run is not None:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        cols = list(describe_case(setup.heldout[0]))
        w.writerow([*cols, "untuned", "tuned"])
        for k, case in enumerate(setup.heldout):
            row = describe_case(case)
            w.writerow([row[c] for c in cols] + [repr(float(per_run[0, k])), repr(float(per_run[1, k]))])
        written.append(out / "heldout.csv")
        write_text_atomic(written[-1], buf.getvalue())
    trials = outcome.study.get_trials(deepcopy=False)
    fig = figure_convergence([t.number for t in trials], [t.value if t.value is not None else math.nan for t in trials],
                             outcome.baseline, f"{s.name}: {s.controller}, {len(setup.training)} runs per evaluation",
                             f"{s.objective.aggregate} of " + " + ".join(s.objective.metrics))
    written.append(out / "convergence.png")
    png = png_bytes(fig)
    write_atomic(written[-1], lambda fh: fh.write(png), mode="wb")
    summary = {"spec": str(setup.spec.path), "spec_sha256": setup.spec.sha256, "study": s.name, "key": setup.key,
               "controller": s.controller, "seed": s.seed, "sampler": s.optimiser.sampler,
               "budget": s.budget.model_dump(), "trials": len(trials),
               "failed_trials": sum(t.state.name == "FAIL" for t in trials), "objective": objectives,
               "best_params": outcome.best_point, "training_runs": len(setup.training), "heldout_runs": len(setup.heldout),
               "wall_s_this_call": outcome.wall_s, "mode": outcome.mode, "versions": library_versions(),
               "workbench": __version__}
    written.append(out / "summary.json")
    write_text_atomic(written[-1], json.dumps(summary, indent=2, default=float, allow_nan=True) + "\n")
    written.append(out / "report.md")
    write_text_atomic(written[-1], report_md(outcome, objectives, [p.relative_to(out).as_posix() for p in written], per_run))
    return written


def best_table(outcome: Outcome) -> list[tuple[str, str, str]]:
    """(parameter, untuned, tuned) of the best trial in the units of the files: whole terms'
    parameter lists for membership functions, values for rule weights and gains."""
    space = outcome.setup.space
    options, edits = space.decode(outcome.best_point or {})
    rows: list[tuple[str, str, str]] = []
    terms: dict[tuple[str, str, str], dict[int, float]] = {}
    for path, value in edits:
        if path[0] == "rules":
            before = space.rulebase["rules"][int(path[1])].get("weight", 1.0)  # type: ignore[index]
            rows.append((f"rules[{path[1]}].weight", f"{before:.4g}", f"{value:.4g}"))
        else:
            terms.setdefault((str(path[0]), str(path[1]), str(path[3])), {})[int(path[5])] = float(value)
    for (group, var, term), values in terms.items():
        old = space.rulebase[group][var]["terms"][term]["params"]  # type: ignore[index]
        new = [values.get(i, float(p)) for i, p in enumerate(old)]
        rows.append((f"{group}.{var}.{term}", "[" + ", ".join(f"{float(p):.4g}" for p in old) + "]",
                     "[" + ", ".join(f"{p:.4g}" for p in new) + "]"))
    for name, g in space.gains:
        key = name.split("[")[0]
        before = space.base_options.get(key, "default")
        rows.append((name, str(before), str(options[key])))
    return rows


def report_md(outcome: Outcome, objectives: dict[str, float], files: list[str], per_run: np.ndarray | None) -> str:
    """The study's small report (Markdown)."""
    setup, s = outcome.setup, outcome.setup.spec.spec
    lines = [f"# Tuning study {s.name}", "", s.description, ""] if s.description else [f"# Tuning study {s.name}", ""]
    lines += [f"Controller **{s.controller}**; objective: {s.objective.aggregate} of "
              + " + ".join(f"{w:g}·{m}" for m, w in s.objective.metrics.items())
              + f" over {len(setup.training)} training runs; {len(outcome.study.trials)} trials "
              f"({s.optimiser.sampler}, seed {s.seed}).", "",
              "| run set | untuned | tuned | change |", "|---|---|---|---|"]
    for name, before, after in (("training", "train_before", "train_after"), ("held-out", "heldout_before", "heldout_after")):
        if before in objectives:
            b, a = objectives[before], objectives[after]
            change = f"{(a - b) / b * 100:+.1f} %" if math.isfinite(a) and math.isfinite(b) and b else "n/a"
            lines.append(f"| {name} | {_fmt(b)} | {_fmt(a)} | {change} |")
    lines.append("")
    if per_run is not None:
        better = int(np.sum(per_run[1] < per_run[0]))
        lines += [f"On the held-out runs the tuned controller is better on {better} of {per_run.shape[1]} "
                  f"(median per-run score {np.median(per_run[0]):.4g} → {np.median(per_run[1]):.4g}).", ""]
    lines += ["![convergence](convergence.png)", ""]
    if outcome.best_point:
        lines += ["## Best parameters", "", "| parameter | untuned | tuned |", "|---|---|---|"]
        lines += [f"| {name} | {before} | {after} |" for name, before, after in best_table(outcome)] + [""]
    if "diff/diff.md" in files:
        lines += ["## Rule base: untuned → tuned", "", "See [diff/diff.md](diff/diff.md) (membership overlays).", ""]
        lines += [f"![{Path(f).stem}]({f})" for f in files if f.startswith("diff/") and f.endswith(".png")] + [""]
    lines += ["## Files", ""] + [f"- [{f}]({f})" for f in files if not f.startswith("diff/")] + [""]
    return "\n".join(lines)
