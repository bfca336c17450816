"""Scoring one submission: each rubric item, on each of its scenarios, passed or failed with the
measured value and the threshold. Hidden scenarios keep only passed/failed."""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping

from workbench.exercise import Beats, Corridor, Coupled, LoadedExercise, MetricItem, NoCoverageHoles, Validates
from workbench.grading.lines import ItemResult, Line, bound_text, fmt
from workbench.grading.measures import UNITS, WORDS, measure
from workbench.grading.points import POINT_CHECKS
from workbench.grading.submission import Submission

__all__ = ["CHECKS", "ItemResult", "Line", "Run", "bound_text", "describe", "fmt", "score", "score_item"]


Run = Mapping[str, Any]   # {"ok": bool, "error": str, "columns": dict, "ts": float, "band": float}


def _value(run: Run, metric: str, after: float) -> float:
    cols = dict(run["columns"])
    cols["path_x"], cols["path_y"] = cols["x_ref"], cols["y_ref"]
    return measure(metric, cols, run["ts"], run["band"], after)


def _words(metric: str) -> str:
    return WORDS.get(metric, metric).capitalize()


def _after(item: Any) -> str:
    return f" from t = {item.after:g} s on" if getattr(item, "after", 0.0) else ""


# -- checks on the file alone: item, submission -> (lines, passed) ------------------------------

def _validates(item: Validates, sub: Submission) -> tuple[list[Line], bool]:
    return [], sub.valid


def _holes(item: NoCoverageHoles, sub: Submission) -> tuple[list[Line], bool]:
    holes = [w for w in sub.warnings if w.message.startswith("coverage hole")]
    return [Line("", False, str(w), "no hole") for w in holes], not holes


def _coupled(item: Coupled, sub: Submission) -> tuple[list[Line], bool]:
    from workbench.controllers.binding import bind
    from workbench.errors import InputError

    rb = sub.rulebase
    if rb is None:
        return [], False
    try:
        outs = [n for n, ob in bind(rb, sub.id).outputs.items() if ob.command == item.command]
    except InputError as exc:   # a robot exercise refuses unbound submissions first; said, never swallowed
        return [Line("", False, f"not bound to the robot: {exc.problems[0].message}", "at least 1")], False
    found = [rb.label(i) for i, r in enumerate(rb.rules) if len(r.if_) >= 2 and any(o in r.then for o in outs)]
    text = f"{len(found)} coupled rule(s)" + (f": {', '.join(found[:5])}" if found else "")
    return [Line("", bool(found), text, "at least 1")], bool(found)


# -- checks on each run: item, run, baseline runs, scenario -> (value, passed, required, unit) -----

def _metric(item: MetricItem, run: Run, baseline: Mapping[tuple[str, str], Run], scenario: str
            ) -> tuple[float, bool, str, str]:
    unit = UNITS.get(item.metric, "")
    value = _value(run, item.metric, item.after)
    ok = math.isfinite(value) and (item.max is None or value <= item.max) and (item.min is None or value >= item.min)
    return value, ok, bound_text(item.min, item.max, unit), unit


def _corridor(item: Corridor, run: Run, baseline: Mapping[tuple[str, str], Run], scenario: str
              ) -> tuple[float, bool, str, str]:
    value = _value(run, "path_deviation", item.after)
    return value, math.isfinite(value) and value <= item.half_width, f"≤ {fmt(item.half_width, 'm')}", "m"


def _beats(item: Beats, run: Run, baseline: Mapping[tuple[str, str], Run], scenario: str
           ) -> tuple[float, bool, str, str]:
    unit = UNITS.get(item.metric, "")
    value = _value(run, item.metric, item.after)
    base = baseline.get((item.controller, scenario))
    limit = _value(base, item.metric, item.after) * item.factor if base is not None and base["ok"] else math.nan
    ok = math.isfinite(value) and math.isfinite(limit) and value <= limit
    return value, ok, f"≤ {fmt(limit, unit)} ({item.controller}{'' if item.factor == 1.0 else f' × {item.factor:g}'})", unit


#: check → (default text, scorer on the file or None, scorer per run or None).
CHECKS: dict[str, tuple[Callable[[Any], str], Callable[..., tuple[list[Line], bool]] | None,
                        Callable[..., tuple[float, bool, str, str]] | None]] = {
    "validates": (lambda i: "The file validates and meets the exercise's constraints", _validates, None),
    "no_coverage_holes": (lambda i: "No coverage holes: every input value inside the universes fires a rule of every "
                                    "output", _holes, None),
    "coupled": (lambda i: f"A rule for {i.command} reads two inputs at once (a coupled rule)", _coupled, None),
    "metric": (lambda i: f"{_words(i.metric)}{_after(i)}", None, _metric),
    "corridor": (lambda i: f"The robot stays within {i.half_width:g} m of the reference path{_after(i)}", None, _corridor),
    "beats": (lambda i: f"{_words(i.metric)}{_after(i)} at most {'' if i.factor == 1.0 else f'{i.factor:g} × '}that of "
                        f"the {i.controller} controller", None, _beats),
}


def describe(item: Any) -> str:
    """The item's text, or one generated from its keys."""
    if item.text:
        return str(item.text)
    return (POINT_CHECKS[item.check][0] if item.check in POINT_CHECKS else CHECKS[item.check][0])(item)


def _line(ex: LoadedExercise, scenario: str, passed: bool, measured: str, required: str, value: float) -> Line:
    if ex.is_hidden(scenario):
        return Line(ex.alias(scenario), passed, value=value, name=scenario, threshold=required)
    return Line(ex.alias(scenario), passed, measured, required, value, scenario, required)


def score_item(item: Any, ex: LoadedExercise, sub: Submission, runs: Mapping[str, Run],
               baseline: Mapping[tuple[str, str], Run]) -> ItemResult:
    """Score ``item`` for ``sub`` from its runs (scenario → run) and the baseline runs
    ((controller, scenario) → run)."""
    res = ItemResult(describe(item), item.points, 0.0, item.hint)
    if item.check in POINT_CHECKS:
        if sub.valid:
            try:
                res.lines, passed = POINT_CHECKS[item.check][1](item, ex, sub)
            except (ArithmeticError, ValueError, MemoryError) as exc:   # recorded in the row, the batch goes on
                res.lines, passed = [Line("", False, f"could not be evaluated: {type(exc).__name__}: {exc}", "")], False
            res.earned = item.points if passed else 0.0
        return res
    _, on_file, on_run = CHECKS[item.check]
    if on_file is not None:
        res.lines, passed = on_file(item, sub)
        res.earned = item.points if sub.valid and passed else 0.0
        return res
    for name in item.scenarios or list(ex.scenarios):
        run = runs.get(name)
        if run is None or not run["ok"]:
            why = "the run stopped with an error" if ex.is_hidden(name) or run is None else f"the run failed: {run['error']}"
            res.lines.append(_line(ex, name, False, why, "", math.nan))
            continue
        value, ok, required, unit = on_run(item, run, baseline, name)  # type: ignore[misc]
        res.lines.append(_line(ex, name, ok, fmt(value, unit), required, value))
    res.earned = item.points if sub.valid and res.lines and all(line.passed for line in res.lines) else 0.0
    return res


def score(ex: LoadedExercise, sub: Submission, runs: Mapping[str, Run],
          baseline: Mapping[tuple[str, str], Run]) -> list[ItemResult]:
    """Every rubric item of ``sub``; an invalid submission earns nothing (its items are listed unscored)."""
    if not sub.valid:
        return [ItemResult(describe(item), item.points, 0.0, item.hint) for item in ex.definition.rubric]
    return [score_item(item, ex, sub, runs, baseline) for item in ex.definition.rubric]
