"""Report document: sections (tables written as CSV, figures as PNG and SVG), the Markdown text and
the self-contained HTML page (figures embedded as data URIs, opens from disk with no server)."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

from workbench.files import FileNames
from workbench.results import write_csv
from workbench.report import figures as F
from workbench.report import tables as T
from workbench.report import extras
from workbench.report.artifacts import Artifacts
from workbench.report.player import player
from workbench.report.spec import LoadedSpec
from workbench.report.stages import stage
from workbench.report.page import anchor, html_report  # noqa: F401  (html_report: the page of every report)
from workbench.report.widgets import Widget

Section = tuple[str, str]


def _img(path: str, alt: str) -> str:
    return f"![{alt}]({path})"


def _pngs(files: list[str], alt: str) -> list[str]:
    return [_img(f, alt) for f in files if f.endswith(".png")]


def cusp_times(loaded: Any, below: float = 0.01) -> list[float]:
    """Times [s] within the scenario's duration where the reference speed has a local minimum of
    |v_r| below ``below`` [m/s] (Eq. 30's cusps; none on the figure-eight)."""
    import numpy as np

    ref = loaded.reference()
    n = loaded.scenario.n_steps
    return cusps(np.asarray(ref.t, dtype=float)[:n], np.asarray(ref.v, dtype=float)[:n], below)


def cusps(t: Any, v: Any, below: float = 0.01) -> list[float]:
    """Times [s] of the local minima of |v| below ``below`` [m/s] in the samples ``t``, ``v``.

    Examples
    --------
    >>> cusps([0.0, 1.0, 2.0, 3.0], [0.5, 0.001, 0.4, 0.5])
    [1.0]
    """
    import numpy as np

    v = np.abs(np.asarray(v, dtype=float))
    k = [i for i in range(1, len(v) - 1) if v[i] < below and v[i] <= v[i - 1] and v[i] <= v[i + 1]]
    return [float(t[i]) for i in k]


def _pair(spec: LoadedSpec, planned: list[Any]) -> list[str]:
    """The two labels a verdict compares: ``[verdict] controllers``, else paper.table4's first two."""
    labels = [r.label for r in planned]
    wanted = list(spec.spec.verdict.controllers) or list(spec.spec.paper.table4)
    return [w for w in wanted if w in labels][:2]


def _drawn(make: Any, args: tuple[Any, ...], folder: Path, name: str) -> list[str]:
    """Draw ``make(*args)`` and save it as the report's figure ``name`` (a queued artifact's draw)."""
    return F.save(make(*args), folder, name)


def _study_part(art: Artifacts, folder: Path, spec: LoadedSpec, planned: list[Any], r: Any, scenario: str, ver: Any,
                progress: Any, stems: Any) -> tuple[str, str]:
    """(key, table) of one controller's start-pose study, ``tables/start_poses_<scenario>_<label>.csv``:
    keyed by its own run key and the grid, so editing one controller's rule base recomputes only its
    half of the study."""
    from workbench.report import verdict as V
    from workbench.report.keys import fingerprint
    from workbench.report.runs import build

    stem = stems("start_poses", scenario, r.label)
    rel = f"tables/{stem}.csv"
    grid = ver.model_dump(include={"approach_s", "distances", "bearings_deg", "headings_deg"})
    key = art.key("start_pose_study", r.key, grid, code=fingerprint(("workbench.report.verdict",)))

    def draw() -> list[str]:
        V.write(folder, stem, V.study(planned, scenario, [r.label], ver, lambda q: build(q, spec), progress))
        return [rel]

    art.make(stem, key, draw)
    return key, rel


def _grid_text(v: Any) -> str:
    from workbench.report.verdict import poses

    n = len(poses(v))
    return (f"{n} poses: distances {', '.join(f'{d:g}' for d in v.distances)} m from the reference start, bearings "
            f"{', '.join(f'{b:g}' for b in v.bearings_deg)}°, heading {', '.join(f'{h:g}' for h in v.headings_deg)}° "
            "relative to the reference heading")


def _studies(art: Artifacts, folder: Path, spec: LoadedSpec, planned: list[Any], pair: list[str], names: Any,
             scenarios: list[str], paper_scn: str, by_name: dict[str, Any], progress: Any, stems: Any,
             studies: dict[str, Any]) -> list[str]:
    """The start-pose study of the compared ``pair`` per scenario (tables written, figures queued):
    each scenario's table is put in ``studies``; returns the figure lines of the section."""
    import pandas as pd

    from workbench.report import verdict as V

    ver = spec.spec.verdict
    study_lines: list[str] = []
    for name in [s for s in (ver.scenarios or scenarios) if s in by_name]:
        stem = stems("start_poses", name)
        csv = f"tables/{stem}.csv"
        parts = [_study_part(art, folder, spec, planned, r, name, ver, progress, stems)
                 for lab in pair for r in planned if r.scenario.name == name and r.label == lab]

        def joined(stem: str = stem, parts: list[tuple[str, str]] = parts) -> list[str]:
            return [V.write(folder, stem, pd.concat([pd.read_csv(folder / f) for _, f in parts], ignore_index=True))]

        key = art.key("start_poses", [k for k, _ in parts], pair, names, ver.model_dump())
        art.make(stem, key, joined)
        studies[name] = pd.read_csv(folder / csv)
        figure = (studies[name], names, name, ver.approach_s, spec.spec.paper.table4 if name == paper_scn else {},
                  V.own_start(by_name[name]))
        files = art.make(f"{stem}_figure", key, partial(_drawn, V.figure, figure, folder, stem), F.saved(stem))
        study_lines += _pngs(files, f"verdict over start poses on {name}")
    return study_lines


def precompute(folder: Path, spec: LoadedSpec, planned: list[Any], runs: Any, steps: Any, art: Artifacts,
               progress: Any = None) -> None:
    """Make the start-pose study and the stability tables of the runs ``planned`` into ``folder``
    through ``art`` (its store keeps them by artifact key; the figures are not drawn): the part of
    :func:`sections` a warm process can do while other runs compute elsewhere."""
    from workbench.report.labels import display_names

    rep = spec.spec.report
    stems = FileNames()
    (folder / "tables").mkdir(parents=True, exist_ok=True)
    scenarios = list(dict.fromkeys(r.scenario.name for r in planned))
    names, pair = display_names(planned), _pair(spec, planned)
    if "start_poses" in rep.figures and len(pair) == 2 and scenarios:
        with stage("start-pose study"):
            _studies(art, folder, spec, planned, pair, names, scenarios, spec.spec.paper.scenario or scenarios[0],
                     {r.scenario.name: r.scenario for r in planned}, progress, stems, {})
    if "stability" in rep.figures:
        with stage("stability analysis"):
            extras.stability_sections(spec, planned, folder, art, steps, names, stems)


def sections(folder: Path, spec: LoadedSpec, planned: list[Any], runs: Any, steps: Any, art: Artifacts,
             progress: Any = None, widgets: list[Widget] | None = None) -> list[Section]:
    """Write tables and figures into ``folder`` (reusing unchanged figures through ``art``) and
    return the report's sections; the interactive parts (run players, rule viewers) are appended
    to ``widgets`` and stand as markers in the sections' text."""
    from workbench.report import verdict as V
    from workbench.report import narrative as N
    from workbench.report.labels import command, display_names

    rep = spec.spec.report
    ver = spec.spec.verdict
    widgets = widgets if widgets is not None else []
    stems = FileNames()     # scenario names and labels become parts of file names: safe, distinct
    tabdir = folder / "tables"
    tabdir.mkdir(parents=True, exist_ok=True)
    out: list[Section] = []
    scenarios = list(dict.fromkeys(r.scenario.name for r in planned))
    paper_scn = spec.spec.paper.scenario or scenarios[0]
    by_name = {r.scenario.name: r.scenario for r in planned}
    names = display_names(planned)
    pair = _pair(spec, planned)
    ctx = N.Context(runs, planned, names, ver.tuning)

    split = V.split(steps, runs, ver.approach_s, names)
    studies: dict[str, Any] = {}
    study_lines: list[str] = []
    if "start_poses" in rep.figures and len(pair) == 2:
        with stage("start-pose study"):
            study_lines = _studies(art, folder, spec, planned, pair, names, scenarios, paper_scn, by_name, progress,
                                   stems, studies)

    bullets = N.summary(ctx, spec.spec.paper, pair, [paper_scn] + [s for s in scenarios if s != paper_scn])
    bullets += N.split_sentences(ctx, split, pair, ver.approach_s, [paper_scn] + [s for s in scenarios if s != paper_scn])
    bullets += N.start_sentences(ctx, studies, pair, ver.approach_s, _grid_text(ver))
    bullets.append(N.reproduced_conditions(ctx, spec.spec.paper, pair, studies,
                                           [paper_scn] + [s for s in scenarios if s != paper_scn], ver.approach_s))
    bullets += N.timing_sentences(ctx, spec.spec.paper, paper_scn)
    bullets.append(N.tuning_sentence(ctx, pair))
    bullets += N.variant_sentences(ctx, scenarios)
    out.append(("Summary: what the data supports",
                "Every number below comes from the runs of this build; each verdict ends with its conditions.\n\n" +
                "\n".join(b for b in bullets if b)))

    if "paper_table4" in rep.tables and spec.spec.paper.table4:
        t4 = T.paper_table4(runs, spec.spec.paper, paper_scn, names, split)
        write_csv(t4, tabdir / "paper_table4.csv")
        n_steps = by_name[paper_scn].scenario.n_steps
        out.append(("Table 4: the paper beside the workbench",
                    f"Scenario `{paper_scn}`. The paper's 'error quantity' is not defined in its text; ours is "
                    "`total_error` = Σ_k e(k), the sum over all samples of the Euclidean distance between robot and "
                    f"reference point [m] (here {n_steps} samples at Ts = {by_name[paper_scn].scenario.simulation.ts:g} s), "
                    f"split at t = {ver.approach_s:g} s into the approach and the tracking part.\n\n" + T.markdown(t4)))
    if "approach_tracking" in rep.tables:
        write_csv(split, tabdir / "approach_tracking.csv")
        out.append(("Approach and tracking",
                    f"Every total split at one time for all runs, T_a = {ver.approach_s:g} s (spec `[verdict] approach_s`): "
                    f"approach = Σ e(k) over t < T_a, tracking = Σ e(k) over t ≥ T_a; the two add up to the total. "
                    "`settled by` says whether the run's settling time (error within the scenario's settling band to the "
                    "end) is at most T_a, i.e. whether its approach is over at the split.\n\n" + T.markdown(split)))
    if study_lines:
        text = [f"The compared pair, {' and '.join(names[p] for p in pair)}, simulated from every start pose of the grid "
                f"({_grid_text(ver)}; at rest; spec `[verdict]`), with everything else as in the scenario. Left: whole-run "
                f"total; right: the tracking part only. Data: `tables/start_poses_<scenario>.csv`."]
        text += N.start_sentences(ctx, studies, pair, ver.approach_s, _grid_text(ver))
        out.append(("Verdict over start poses", "\n\n".join(text + study_lines)))
    if "metrics" in rep.tables:
        mt = T.metric_table(runs, rep.metrics, names)
        write_csv(mt, tabdir / "metrics.csv")
        out.append(("All metrics", "Definitions: `docs/columns.md`. Lower is better for every metric shown.\n\n" + T.markdown(mt)))
    if "timing" in rep.tables:
        tt = T.timing_table(runs, spec.spec.paper, names)
        write_csv(tt, tabdir / "timing.csv")
        out.append(("Processing time", "Controller call alone, `perf_counter_ns`, on this machine; per-step median, "
                    "95th percentile and maximum, and the whole-run total. The two fuzzy engines evaluate the same rule "
                    "base: the lookup table interpolates a table of the exact evaluator, scikit-fuzzy runs its own "
                    "inference at every step. The paper's numbers do not say per step or per run.\n\n" + T.markdown(tt, ".3g")))

    for name in scenarios:
        sc = by_name[name].scenario
        mine = [r for r in planned if r.scenario.name == name]
        part = steps[steps["scenario"].astype(str) == name]
        of = part["controller"].astype(str)
        runs_of = {r.label: part[(of == r.label).to_numpy()] for r in mine}
        all_keys = [r.key for r in mine] + [r.label for r in mine]
        lines = [f"{sc.description or name}. Trajectory: {sc.trajectory.describe()} "
                 f"(direction `{sc.trajectory.direction}`); Ts = {sc.simulation.ts:g} s, {sc.simulation.duration:g} s; "
                 f"start pose {tuple(sc.initial.pose)}; S_max = {sc.robot.s_max:g} m/s, Ω_max = {sc.robot.omega_max:g} rad/s, "
                 f"β_max = {sc.robot.max_wheel_acceleration:g} m/s²."]
        if len(part):
            with stage("players"):
                w = player(f"player-{len(widgets)}", name, part, names, sc.robot, cusp_times(by_name[name]))
            widgets.append(w)
            lines.append(w.marker)
        if "errors" in rep.figures:
            stem = stems("errors", name)
            files = art.make(stem, art.key("errors", all_keys, names),
                             partial(_drawn, F.figure_errors, (part, name, names), folder, stem), F.saved(stem))
            lines += _pngs(files, f"position error on {name}")
        if "compute_time" in rep.figures:
            stem = stems("compute_time", name)
            files = art.make(stem, art.key("compute_time", all_keys, names),
                             partial(_drawn, F.figure_compute_time, (part, name, sc.simulation.ts, names), folder, stem),
                             F.saved(stem))
            lines += _pngs(files, f"compute time on {name}")
        for r in mine:
            run = runs_of[r.label]
            shown = names[r.label]
            if "paths" in rep.figures:
                stem = stems("path", name, r.label)
                files = art.make(stem, art.key("path", r.key, shown),
                                 partial(_drawn, F.figure_path, (run, shown, name), folder, stem), F.saved(stem))
                lines += _pngs(files, f"path of {shown} on {name}")
            if "commands" in rep.figures:
                stem = stems("commands", name, r.label)
                files = art.make(stem, art.key("commands", r.key, shown),
                                 partial(_drawn, F.figure_commands, (run, shown, name, sc.robot.s_max, sc.robot.omega_max),
                                         folder, stem),
                                 F.saved(stem))
                lines += _pngs(files, f"commands of {shown} on {name}")
        out.append((f"Scenario `{name}`", "\n\n".join(lines)))

    with stage("rule viewers and fuzzy figures"):
        out.extend(extras.fuzzy_sections(spec, planned, folder, rep.figures, art, stems, widgets))
    if "stability" in rep.figures:
        with stage("stability analysis"):
            out.extend(extras.stability_sections(spec, planned, folder, art, steps, names, stems))

    notes = {n: by_name[n].scenario.notes for n in scenarios}
    out.append(("Paper versus workbench", paper_versus_workbench(ctx, spec.spec.paper, paper_scn, rep.metrics, notes,
                                                                 {n: cusp_times(by_name[n]) for n in scenarios}, pair)))
    runs_lines = ["| label (CSV) | shown as | scenario | run key | status | reproduce with |", "|---|---|---|---|---|---|"]
    runs_lines += [f"| `{r.label}` | {names[r.label]} | {r.scenario.name} | `{r.key}` | "
                   f"{'reused from the previous report' if r.reused else 'computed'} | "
                   f"`{command(r.scenario.path, r.spec.type, r.options)}` |" for r in planned]
    out.append(("Runs", "Each run is keyed by the hash of everything that determines it; unchanged runs (and the "
                "figures drawn from them) are copied from the previous report instead of recomputed. The last column is "
                "the `workbench run` command that reproduces the run by itself (paths relative to the folder the "
                "report was built from).\n\n" + "\n".join(runs_lines)))
    return out


def paper_versus_workbench(ctx: Any, paper: Any, scenario: str, metrics: list[str], notes: dict[str, str],
                           cusps: dict[str, list[float]], pair: list[str]) -> str:
    """Head-to-head tables of the compared pair per scenario, the lowest value of every metric,
    and the choices that can explain a difference from the paper."""
    from workbench.report import narrative as N

    lines: list[str] = []
    if len(pair) == 2:
        a, b = pair
        for name in dict.fromkeys(ctx.df["scenario"]):
            there = ctx.df[ctx.df["scenario"] == name].set_index("controller")
            if a in there.index and b in there.index:
                lines += ["", f"Head to head on `{name}` ({ctx.name(a)} vs {ctx.name(b)}):", ""]
                lines += N.head_to_head(there, a, b, metrics, ctx.names)
    lines += ["", "Lowest value of each metric among all controllers, per scenario:", "",
              "| scenario | metric | lowest | value |", "|:---|:---|:---|---:|"]
    lines += [f"| {w['scenario']} | {w['metric']} | {w['winner']} | {w['value']:.4g} |"
              for w in N.winners(ctx.df, metrics, names=ctx.names)]
    lines += ["", "Choices that can explain a difference from the paper (each is ours, not the paper's):", ""]
    lines += N.choices(ctx, scenario, notes, cusps, paper)
    return "\n".join(lines).strip()


def markdown_report(spec: LoadedSpec, planned: list[Any], sections: list[Section]) -> str:
    rep = spec.spec.report
    head = [f"# {rep.title}", "", rep.description, "",
            f"Spec: `{spec.path.name}` · seed {rep.seed} · data: `steps.csv`, `runs.csv`, `tables/*.csv` · "
            "provenance: `manifest.json`.", ""]
    toc = [f"- [{title}](#{anchor(title)})" for title, _ in sections]
    body = []
    for title, text in sections:
        body += [f"## {title}", "", text, ""]
    return "\n".join(head + ["## Contents", "", *toc, ""] + body)
