"""Report document: sections (tables written as CSV, figures as PNG and SVG), the Markdown text and
the self-contained HTML page (figures embedded as data URIs, opens from disk with no server)."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path
from typing import Any

from workbench.results import write_csv
from workbench.report import figures as F
from workbench.report import tables as T
from workbench.report.narrative import paper_versus_workbench
from workbench.report import extras
from workbench.report.artifacts import Artifacts
from workbench.report.spec import LoadedSpec

Section = tuple[str, str]


def _img(path: str, alt: str) -> str:
    return f"![{alt}]({path})"


def _pngs(files: list[str], alt: str) -> list[str]:
    return [_img(f, alt) for f in files if f.endswith(".png")]


def sections(folder: Path, spec: LoadedSpec, planned: list[Any], runs: Any, steps: Any, art: Artifacts) -> list[Section]:
    """Write tables and figures into ``folder`` (reusing unchanged figures through ``art``) and
    return the report's sections."""
    rep = spec.spec.report
    tabdir = folder / "tables"
    tabdir.mkdir(parents=True, exist_ok=True)
    out: list[Section] = []
    scenarios = list(dict.fromkeys(r.scenario.name for r in planned))
    paper_scn = spec.spec.paper.scenario or scenarios[0]
    by_name = {r.scenario.name: r.scenario for r in planned}

    if "paper_table4" in rep.tables and spec.spec.paper.table4:
        t4 = T.paper_table4(runs, spec.spec.paper, paper_scn)
        write_csv(t4, tabdir / "paper_table4.csv")
        out.append(("Table 4: the paper beside the workbench",
                    f"Scenario `{paper_scn}`. The paper's 'error quantity' is not defined in its text; ours is "
                    "`total_error` = Σ_k e(k), the sum over all samples of the Euclidean distance between robot and "
                    "reference point [m] (here 301 samples at Ts = 0.1 s).\n\n" + T.markdown(t4)))
    if "metrics" in rep.tables:
        mt = T.metric_table(runs, rep.metrics)
        write_csv(mt, tabdir / "metrics.csv")
        out.append(("All metrics", "Definitions: `docs/columns.md`. Lower is better for every metric shown.\n\n" + T.markdown(mt)))
    if "timing" in rep.tables:
        tt = T.timing_table(runs, spec.spec.paper)
        write_csv(tt, tabdir / "timing.csv")
        out.append(("Processing time", "Controller call alone, `perf_counter_ns`, on this machine; per-step median, "
                    "95th percentile and maximum, and the whole-run total. The paper's 0.015 s (fuzzy) and 0.3 s (MPC) "
                    "do not say per step or per run.\n\n" + T.markdown(tt, ".3g")))

    for name in scenarios:
        sc = by_name[name].scenario
        mine = [r for r in planned if r.scenario.name == name]
        part = steps[steps["scenario"].astype(str) == name]
        runs_of = {r.label: part[part["controller"].astype(str) == r.label] for r in mine}
        all_keys = [r.key for r in mine] + [r.label for r in mine]
        lines = [f"{sc.description or name}. Trajectory: {sc.trajectory.describe()} "
                 f"(direction `{sc.trajectory.direction}`); Ts = {sc.simulation.ts:g} s, {sc.simulation.duration:g} s; "
                 f"start pose {tuple(sc.initial.pose)}; S_max = {sc.robot.s_max:g} m/s, Ω_max = {sc.robot.omega_max:g} rad/s, "
                 f"β_max = {sc.robot.max_wheel_acceleration:g} m/s²."]
        if "errors" in rep.figures:
            files = art.make(f"errors_{name}", art.key("errors", all_keys),
                             lambda: F.save(F.figure_errors(part, name), folder, f"errors_{name}"))
            lines += _pngs(files, f"position error on {name}")
        if "compute_time" in rep.figures:
            files = art.make(f"compute_time_{name}", art.key("compute_time", all_keys),
                             lambda: F.save(F.figure_compute_time(part, name, sc.simulation.ts), folder, f"compute_time_{name}"))
            lines += _pngs(files, f"compute time on {name}")
        for r in mine:
            run = runs_of[r.label]
            if "paths" in rep.figures:
                files = art.make(f"path_{name}_{r.label}", art.key("path", r.key, r.label),
                                 lambda: F.save(F.figure_path(run, r.label, name), folder, f"path_{name}_{r.label}"))
                lines += _pngs(files, f"path of {r.label} on {name}")
            if "commands" in rep.figures:
                files = art.make(f"commands_{name}_{r.label}", art.key("commands", r.key, r.label),
                                 lambda: F.save(F.figure_commands(run, r.label, name, sc.robot.s_max, sc.robot.omega_max),
                                                folder, f"commands_{name}_{r.label}"))
                lines += _pngs(files, f"commands of {r.label} on {name}")
        out.append((f"Scenario `{name}`", "\n\n".join(lines)))

    out.extend(extras.fuzzy_sections(spec, planned, folder, rep.figures, art))
    if "stability" in rep.figures:
        out.extend(extras.stability_sections(spec, planned, folder, art, steps))

    notes = {n: by_name[n].scenario.notes for n in scenarios}
    out.append(("Paper versus workbench", paper_versus_workbench(runs, spec.spec.paper, paper_scn, rep.metrics, notes)))
    runs_lines = ["| controller | scenario | run key | status |", "|---|---|---|---|"]
    runs_lines += [f"| {r.label} | {r.scenario.name} | `{r.key}` | {'reused from the previous report' if r.reused else 'computed'} |"
                   for r in planned]
    out.append(("Runs", "Each run is keyed by the hash of everything that determines it; unchanged runs (and the "
                "figures drawn from them) are copied from the previous report instead of recomputed.\n\n" + "\n".join(runs_lines)))
    return out


def markdown_report(spec: LoadedSpec, planned: list[Any], sections: list[Section]) -> str:
    rep = spec.spec.report
    head = [f"# {rep.title}", "", rep.description, "",
            f"Spec: `{spec.path.name}` · seed {rep.seed} · data: `steps.csv`, `runs.csv`, `tables/*.csv` · "
            "provenance: `manifest.json`.", ""]
    toc = [f"- [{title}](#{_anchor(title)})" for title, _ in sections]
    body = []
    for title, text in sections:
        body += [f"## {title}", "", text, ""]
    return "\n".join(head + ["## Contents", "", *toc, ""] + body)


def _anchor(title: str) -> str:
    return re.sub(r"[^a-z0-9 -]", "", title.lower()).strip().replace(" ", "-")


_CSS = """body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;
line-height:1.45;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:.85em;display:block;overflow-x:auto;max-width:100%}th,td{border:1px solid #ccc;
padding:.3em .6em}th{background:#f3f3f3}
img{max-width:100%;height:auto;display:block;margin:.5em 0;border:1px solid #eee}
p:has(> img){display:inline-block;width:49%;margin:0 .5% 0 0;vertical-align:top}code{background:#f5f5f5;padding:0 .2em}
h2{border-bottom:1px solid #ddd;padding-bottom:.2em;margin-top:2em}"""


def html_report(md: str, folder: Path, title: str) -> str:
    """Render the Markdown with markdown-it and embed every figure as a PNG data URI."""
    from markdown_it import MarkdownIt

    renderer = MarkdownIt("commonmark", {"html": False}).enable("table")
    body = renderer.render(md)

    def embed(match: re.Match[str]) -> str:
        path = folder / html.unescape(match.group(1))
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        return f'src="data:image/png;base64,{data}"'

    body = re.sub(r'src="([^":]+\.png)"', embed, body)
    body = re.sub(r"<h2>([^<]+)</h2>", lambda m: f'<h2 id="{_anchor(html.unescape(m.group(1)))}">{m.group(1)}</h2>', body)
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{_CSS}</style></head><body>\n{body}\n</body></html>\n")
