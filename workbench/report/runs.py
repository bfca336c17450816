"""The runs of a report: build every controller first (so bad rule bases fail before any run),
then reuse each run whose key is unchanged from the previous output and compute the others.

A run's key is the SHA-256 of everything that determines it: the scenario file's bytes (and a
CSV trajectory's), the controller type and options with every referenced file replaced by the
hash of its bytes, the versions of the numeric libraries, and the fingerprint of the workbench
code a run executes (:func:`workbench.report.keys.run_code`: the simulation loop, scenarios and
controllers with all they import; an edit of the report layer or the CLI recomputes no run).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping

from workbench.controllers import Controller, ControllerContext, factory
from workbench.files import sha256_file, sha256_text
from workbench.manifest import library_versions
from workbench.scenario import LoadedScenario, load_scenario
from workbench.simulate import Result, simulate
from workbench.trajectory import CsvTrajectory

if TYPE_CHECKING:
    import pandas as pd

    from workbench.report.spec import ControllerSpec, LoadedSpec


@dataclass
class PlannedRun:
    """One (scenario, controller) pair of a report."""

    scenario: LoadedScenario
    spec: "ControllerSpec"
    label: str
    options: dict[str, Any]
    key: str
    controller: Controller | None = None
    result: Result | None = None
    reused: bool = False


def run_key(loaded: LoadedScenario, ctype: str, options: dict[str, Any]) -> str:
    """Cache key of a run (see the module docstring)."""
    from workbench.controllers.registry import get

    kind = get(ctype, "report spec", "controllers.type")
    files = {}
    opts = {}
    for k, v in sorted(options.items()):
        if isinstance(v, str) and k in kind.files and Path(v).is_file():
            files[k] = sha256_file(v)
        else:
            opts[k] = v
    if kind.plugin:
        files["plugin_source"] = kind.fingerprint()
    traj = loaded.scenario.trajectory
    extra = ""
    if isinstance(traj, CsvTrajectory) and loaded.path is not None:
        csv = (loaded.path.parent / traj.path)
        extra = sha256_file(csv) if csv.is_file() else ""
    from workbench.report.keys import run_code

    versions = {**library_versions(), "workbench_code": run_code()}
    payload = {"scenario": loaded.sha256, "csv": extra, "type": ctype, "options": opts, "files": files, "versions": versions}
    return sha256_text(json.dumps(payload, sort_keys=True, default=str))[:20]


@dataclass
class Plan:
    """The runs of a report and the previous report's frames they may be reused from."""

    runs: list[PlannedRun]
    old_runs: "pd.DataFrame | None"
    old_steps: "pd.DataFrame | None"


def plan(spec: "LoadedSpec", out: Path, known: "Mapping[str, Any] | None" = None,
         defer: "Callable[[PlannedRun], bool] | None" = None) -> Plan:
    """Load every scenario, key every run, mark the runs the previous report in ``out`` already
    holds (or, given ``known``, the runs whose keys it holds: a warm process's own results; the
    previous report is then not read), and build the controllers of all others — so every input
    problem surfaces before any run starts (except the runs ``defer`` names: they are built when
    they run). Reused runs need no controller: their key proves their inputs are unchanged."""
    from workbench.errors import InputError, Problem, unknown_name

    problems: list[Problem] = []
    scenarios = []
    for p in spec.scenarios:
        try:
            scenarios.append(load_scenario(p))
        except InputError as exc:
            problems.extend(exc.problems)
    names = [s.name for s in scenarios]
    wanted = spec.spec.paper.scenario
    if wanted and wanted not in names:
        problems.append(Problem(str(spec.path), "paper.scenario", unknown_name("scenario", wanted, names)))
    for i, name in enumerate(spec.spec.verdict.scenarios):
        if name not in names:
            problems.append(Problem(str(spec.path), f"verdict.scenarios[{i}]", unknown_name("scenario", name, names)))
    if problems:
        raise InputError(problems)
    old_runs, old_steps = previous_runs(out) if known is None else (None, None)
    reusable: dict[str, Any] = dict(known or {})
    if old_runs is not None and old_steps is not None and "cache_key" in old_runs.columns:
        ok = old_runs[old_runs["status"].astype(str) == "ok"]
        reusable = dict(zip(ok["cache_key"].astype(str), ok["run_id"].astype(str)))
    runs = []
    for loaded in scenarios:
        for c in spec.controllers:
            options = spec.options(c)
            r = PlannedRun(loaded, c, c.name, options, run_key(loaded, c.type, options))
            r.reused = r.key in reusable
            if not r.reused and not (defer is not None and defer(r)):
                try:
                    build(r, spec)
                except InputError as exc:
                    problems.extend(exc.problems)
            runs.append(r)
    if problems:
        raise InputError(list(dict.fromkeys(problems)))
    return Plan(runs, old_runs, old_steps)


def build(r: PlannedRun, spec: "LoadedSpec | None" = None) -> Controller:
    """The controller of a planned run (built once, on first use)."""
    if r.controller is None:
        from workbench.report.stages import stage

        sc = r.scenario.scenario
        where = f"{spec.path}: controllers '{r.label}'" if spec is not None else f"controller '{r.label}'"
        make = factory(r.spec.type, where)
        with stage("controllers built (lookup tables)"):
            r.controller = make(ControllerContext.for_scenario(sc, r.scenario.reference(), r.options, source=where))
    return r.controller


def previous_runs(out: Path) -> tuple["pd.DataFrame | None", "pd.DataFrame | None"]:
    """The previous report's runs and steps, if any (unreadable files, or files that are no longer
    what that report wrote by their recorded hashes, count as none)."""
    from workbench.report.artifacts import unchanged
    from workbench.results import load_runs, load_steps

    if not (out / "runs.csv").is_file() or not (out / "steps.csv").is_file() or not unchanged(out, "results"):
        return None, None
    try:
        return load_runs(out), load_steps(out)
    except (OSError, ValueError, KeyError):
        return None, None


def execute(p: Plan, progress: Callable[[str], None] | None = None,
            cache: "dict[str, tuple[pd.DataFrame, pd.DataFrame]] | None" = None,
            skip: "Callable[[PlannedRun], bool] | None" = None) -> tuple["pd.DataFrame", "pd.DataFrame"]:
    """Copy reused runs from the previous report (or from ``cache``: run key → its rows of runs and
    steps, which every computed run is added to) and simulate the rest, except the runs ``skip``
    says to leave out (they are left out of the result); returns (runs, steps)."""
    run_frames, step_frames = [], []
    ids = {}
    if p.old_runs is not None:
        ids = dict(zip(p.old_runs["cache_key"].astype(str), p.old_runs["run_id"].astype(str)))
    done = []
    for i, r in enumerate(p.runs, 1):
        if cache is not None and r.key in cache:
            run_frames.append(cache[r.key][0].assign(controller=r.label))
            step_frames.append(cache[r.key][1].assign(controller=r.label))
            done.append(r)
            continue
        if skip is not None and skip(r):
            continue
        done.append(r)
        if r.reused and p.old_runs is not None and p.old_steps is not None:
            old_id = ids[r.key]
            run_frames.append(p.old_runs[p.old_runs["run_id"].astype(str) == old_id].assign(controller=r.label))
            step_frames.append(p.old_steps[p.old_steps["run_id"].astype(str) == old_id].assign(controller=r.label))
            if progress:
                progress(f"[{i}/{len(p.runs)}] reused   {r.label} on {r.scenario.name}")
            continue
        if progress:
            progress(f"[{i}/{len(p.runs)}] running  {r.label} on {r.scenario.name}")
        frames = simulate_run(r)
        run_frames.append(frames[0])
        step_frames.append(frames[1])
        if cache is not None:
            cache[r.key] = frames
    runs_df = _concat(run_frames)
    steps_df = _concat(step_frames)
    runs_df["reused"] = [r.reused for r in done]
    return runs_df, steps_df


def simulate_run(r: PlannedRun, spec: "LoadedSpec | None" = None) -> tuple["pd.DataFrame", "pd.DataFrame"]:
    """Simulate one planned run (its controller built first if it is not): its rows of
    ``runs.csv`` and ``steps.csv``, with its key and the code fingerprint in its metadata."""
    from workbench.report.keys import run_code
    from workbench.report.stages import stage
    from workbench.results import runs_frame, steps_frame

    ctl = build(r, spec)
    with stage("runs simulated"):
        res = simulate(r.scenario, ctl, r.scenario.reference())
    res = dataclasses.replace(res, controller=r.label, meta={**res.meta, "cache_key": r.key, "controller_type": r.spec.type,
                                                             "version_workbench_code": run_code()})
    r.result = res
    return runs_frame([res]), steps_frame([res])


def _concat(frames: list["pd.DataFrame"]) -> "pd.DataFrame":
    import pandas as pd

    from workbench.results import apply_dtypes

    whole = pd.concat(frames, ignore_index=True)       # one cast after the concat: a copy per frame costs more
    return apply_dtypes(whole.astype({c: str for c in ("run_id", "controller", "scenario") if c in whole.columns}))
