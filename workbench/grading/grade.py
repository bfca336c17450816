"""Grade a class: read every submission, run the valid ones on every scenario of the exercise in
parallel through the sweep engine, score the rubric, write the feedback and the class summary.

Order: load the exercise (a bad exercise stops everything, exit 2) → find the submissions (a
missing argument stops everything) → check the output folder → read and validate each
submission (a broken one scores 0 with its reason, the batch goes on) → one task per valid
submission and scenario, plus the baseline controllers of ``beats`` items → run → score →
write. Workers receive our own re-serialised TOML of each validated rule base, never the
student's file.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from workbench.errors import InputError, Problem
from workbench.exercise import Beats, LoadedExercise, load_exercise
from workbench.files import check_writable_dir
from workbench.grading.rubric import ItemResult, Run, score
from workbench.grading.submission import Submission, collect, read_submission


@dataclass
class Graded:
    """One graded submission."""

    submission: Submission
    items: list[ItemResult]
    runs: dict[str, Run] = field(default_factory=dict)

    @property
    def score(self) -> float:
        return sum(i.earned for i in self.items)

    @property
    def max_score(self) -> float:
        return sum(i.points for i in self.items)


@dataclass
class ClassResult:
    """A graded class: every submission, where the outputs went, how long it took [s]."""

    exercise: LoadedExercise
    graded: list[Graded]
    out: Path
    wall_s: float = 0.0
    runs: int = 0
    written: list[Path] = field(default_factory=list)


def _task(ex: LoadedExercise, scenario: str, controller: str, files: dict[str, str], point: int) -> Any:
    from workbench.sweep.plan import Task, run_id

    loaded = ex.scenarios[scenario]
    data = loaded.scenario.model_dump(mode="json")
    hidden = ex.is_hidden(scenario)
    # hidden scenarios travel under their alias: nothing a worker reports can name them
    data["name"] = ex.alias(scenario).replace(" ", "_") if hidden else scenario
    data["description"] = data["notes"] = ""
    return Task(run_id(data, controller, {}, files), point, 0, controller, data, {}, files, {},
                "" if hidden else str(loaded.path), loaded.sha256)


def _run(outcome: dict[str, Any] | None, ex: LoadedExercise, scenario: str) -> Run:
    sc = ex.scenarios[scenario].scenario
    if outcome is None:
        return {"ok": False, "error": "not run", "columns": {}, "ts": sc.simulation.ts, "band": sc.metrics.settling_band}
    row = outcome["row"]
    return {"ok": row["status"] == "ok" and outcome["steps"] is not None, "error": str(row.get("error", "")),
            "columns": outcome["steps"] or {}, "ts": sc.simulation.ts, "band": sc.metrics.settling_band}


def grade_class(exercise: str | Path, paths: list[Path], out: str | Path | None = None, *, workers: int | None = None,
                scheduler: str | None = None, progress: Callable[[Any], None] | None = None,
                figures: bool = True, teacher: bool = False) -> ClassResult:
    """Grade every submission under ``paths`` against ``exercise``; write feedback and the summary to
    ``out`` (default ``runs/grade/<exercise>``). See the module docstring."""
    from workbench.grading.feedback import write_all
    from workbench.sweep.engine import run_tasks

    t0 = time.perf_counter()
    ex = load_exercise(exercise)
    found, problems = collect(paths)
    if problems:
        raise InputError(problems)
    if not found:
        raise InputError(Problem("argument SUBMISSION", "", "no .toml or .fis files found in "
                                 + ", ".join(f"'{p}'" for p in paths)))
    folder = check_writable_dir(Path(out) if out is not None else Path("runs") / "grade" / ex.name)
    subs = [read_submission(sid, p, ex) for sid, p in found]
    scenarios = list(ex.scenarios)
    tasks, keys = [], []
    for k, sub in enumerate(subs):
        if sub.valid:
            for name in scenarios:
                tasks.append(_task(ex, name, "fuzzy", {"rulebase": sub.text}, k))
                keys.append((k, name))
    base = sorted({(item.controller, name) for item in ex.definition.rubric if isinstance(item, Beats)
                   for name in (item.scenarios or scenarios)})
    base_tasks = [_task(ex, name, ctl, {}, -1) for ctl, name in base]
    outcomes = run_tasks(tasks + base_tasks, workers=workers, scheduler=scheduler, record_steps=True, progress=progress)
    baseline = {key: _run(outcomes.get(t.run_id), ex, key[1]) for key, t in zip(base, base_tasks)}
    runs: dict[int, dict[str, Run]] = {}
    for (k, name), t in zip(keys, tasks):
        runs.setdefault(k, {})[name] = _run(outcomes.get(t.run_id), ex, name)
    graded = [Graded(sub, score(ex, sub, runs.get(k, {}), baseline), runs.get(k, {})) for k, sub in enumerate(subs)]
    result = ClassResult(ex, graded, folder, runs=len(outcomes))
    result.written = write_all(result, figures=figures, teacher=teacher)
    result.wall_s = time.perf_counter() - t0
    return result
