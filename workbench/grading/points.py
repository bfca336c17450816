"""Scoring the point items of a rubric: a submission's fuzzy system evaluated at points the
exercise fixes (exact engine), no robot and no run.

- ``output_at``: one line per point, the output there against [min, max]; the item passes when
  every point passes (a point where no rule of the output fires fails: "no rule fired");
- ``matches_solution``: the largest |submission − teacher solution| over a grid on the starter's
  universes or the rows of a points file, against ``tolerance``; a point where exactly one of the
  two fires no rule is a mismatch of its own (counted and shown), where both fire none agrees;
- ``monotone``: the largest step against ``direction`` along the swept input, over the grid of the
  other inputs (held at ``at`` or swept), against ``slack``; no rule fired anywhere on it fails.

Every number a line shows names its point, so a student can re-evaluate it with
``workbench eval FILE quality=6.5 service=9.8``. The teacher solution is evaluated once per
exercise (:func:`reference`).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping

import numpy as np

from workbench.exercise_points import MatchesSolution, Monotone, OutputAt
from workbench.grading.lines import Line, bound_text, fmt

#: points evaluated at once (bounded memory: points × rules × universe samples).
CHUNK = 2048


def evaluate(rb: Any, columns: Mapping[str, np.ndarray], output: str) -> np.ndarray:
    """``output`` of ``rb`` at the points ``columns`` (input → values), exact engine, NaN where
    no rule of it fired."""
    from workbench.fuzzy.engines import make_engine

    engine = make_engine(rb, "exact", "submission")
    n = len(next(iter(columns.values())))
    out = np.empty(n)
    for start in range(0, n, CHUNK):
        part = {k: np.asarray(v[start:start + CHUNK], dtype=float) for k, v in columns.items() if k in rb.inputs}
        out[start:start + CHUNK] = np.asarray(engine.evaluate(part)[output], dtype=float)
    return out


def grid(rb: Any, per_input: int, fixed: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
    """Every point of a grid of ``per_input`` points per input over ``rb``'s universes (inputs in
    ``fixed`` held at their value), flattened in C order of the inputs.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> rb = NS(inputs={"a": NS(universe=[0.0, 1.0]), "b": NS(universe=[0.0, 10.0])})
    >>> {k: v.tolist() for k, v in grid(rb, 2, {"b": 5.0}).items()}
    {'a': [0.0, 1.0], 'b': [5.0, 5.0]}
    """
    fixed = fixed or {}
    axes = [np.array([fixed[n]]) if n in fixed else np.linspace(v.universe[0], v.universe[1], per_input)
            for n, v in rb.inputs.items()]
    mesh = np.meshgrid(*axes, indexing="ij")
    return {n: m.ravel() for n, m in zip(rb.inputs, mesh)}


def where(columns: Mapping[str, np.ndarray], k: int, names: Any = None) -> str:
    """Point ``k`` of ``columns`` in words.

    Examples
    --------
    >>> where({"quality": np.array([6.5]), "service": np.array([9.8])}, 0)
    'quality = 6.5, service = 9.8'
    """
    return ", ".join(f"{n} = {float(columns[n][k]):.4g}" for n in (names or columns))


def _unit(ex: Any, output: str) -> str:
    var = ex.starter.outputs.get(output) if ex.starter is not None else None
    return var.unit if var is not None else ""


def _output_at(item: OutputAt, ex: Any, sub: Any) -> tuple[list[Line], bool]:
    pts = item.points_list()
    columns = {n: np.array([p[n] for p in pts], dtype=float) for n in pts[0]}
    ys = evaluate(sub.rulebase, columns, item.output)
    unit = _unit(ex, item.output)
    required = bound_text(item.min, item.max, unit)
    lines = []
    for k, y in enumerate(ys):
        ok = bool(math.isfinite(y) and (item.min is None or y >= item.min) and (item.max is None or y <= item.max))
        shown = fmt(y, unit) if math.isfinite(y) else "no rule fired"
        lines.append(Line(f"point {k + 1}" if len(pts) > 1 else "", ok, f"{item.output} = {shown} at {where(columns, k)}",
                          required, float(y), f"point {k + 1}", required))
    return lines, all(ln.passed for ln in lines)


def reference(ex: Any, index: int, item: MatchesSolution) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The points of item ``index`` and the teacher solution's outputs there (computed once per exercise)."""
    cache = ex.references
    if index not in cache:
        columns = ex.points[index] if item.grid is None else grid(ex.starter, item.grid)
        outputs = [item.output] if item.output is not None else list(ex.solution.outputs)
        cache[index] = (columns, {o: evaluate(ex.solution, columns, o) for o in outputs})
    return cache[index]  # type: ignore[no-any-return]


def _matches(item: MatchesSolution, ex: Any, sub: Any) -> tuple[list[Line], bool]:
    index = next(i for i, it in enumerate(ex.definition.rubric) if it is item)
    columns, expected = reference(ex, index, item)
    n = len(next(iter(columns.values())))
    over = f"over {n} points of " + (f"a {item.grid}-per-input grid" if item.grid is not None else "the exercise's points file")
    lines = []
    for output, want in expected.items():
        unit = _unit(ex, output)
        got = evaluate(sub.rulebase, columns, output)
        one_fires = np.isfinite(got) != np.isfinite(want)
        both = np.isfinite(got) & np.isfinite(want)
        delta = np.where(both, np.abs(got - want), 0.0)
        k = int(np.argmax(delta))
        worst = float(delta[k])
        ok = worst <= item.tolerance and not one_fires.any()
        text = f"{output}: largest |yours − solution| = {fmt(worst, unit)} at {where(columns, k)} ({over})"
        if one_fires.any():
            j = int(np.argmax(one_fires))
            who = "yours" if not np.isfinite(got[j]) else "the solution's"
            text += (f"; {int(one_fires.sum())} point(s) where only one system fires a rule (first: {who} fires "
                     f"none at {where(columns, j)})")
        required = f"≤ {fmt(item.tolerance, unit)} everywhere"
        lines.append(Line(output if len(expected) > 1 else "", ok, text, required, worst, output, required))
    return lines, all(ln.passed for ln in lines)


def _monotone(item: Monotone, ex: Any, sub: Any) -> tuple[list[Line], bool]:
    rb = ex.starter
    columns = grid(rb, item.grid, item.at)
    names = list(rb.inputs)
    shape = tuple(1 if n in item.at else item.grid for n in names)
    y = evaluate(sub.rulebase, columns, item.output).reshape(shape)
    axis = names.index(item.input)
    step = np.diff(y, axis=axis) * (1.0 if item.direction == "increasing" else -1.0)
    unit = _unit(ex, item.output)
    word = "non-decreasing" if item.direction == "increasing" else "non-increasing"
    required = f"{word} in {item.input}" + (f" (steps against it ≤ {fmt(item.slack, unit)})" if item.slack else "")
    held = f" ({', '.join(f'{k} = {v:g}' for k, v in item.at.items())})" if item.at else ""
    if not np.isfinite(y).all():
        k = int(np.argmax(~np.isfinite(y).ravel()))
        return [Line("", False, f"no rule of {item.output} fires at {where(columns, k)}", required, math.nan,
                     "worst_step", required)], False
    flat = step.ravel()
    k = int(np.argmin(flat))
    worst = max(0.0, -float(flat[k]))
    idx = np.unravel_index(k, step.shape)
    start = int(np.ravel_multi_index(idx, shape))
    nxt = list(idx)
    nxt[axis] += 1
    end = int(np.ravel_multi_index(tuple(nxt), shape))
    if worst > 0:
        text = (f"{item.output} {'falls' if item.direction == 'increasing' else 'rises'} by {fmt(worst, unit)} from "
                f"{where(columns, start)} to {item.input} = {float(columns[item.input][end]):.4g}")
    else:
        text = f"{item.output} is {word} in {item.input} over the {item.grid}-point grid{held}"
    return [Line("", worst <= item.slack, text, required, worst, "worst_step", required)], worst <= item.slack


#: check → (default text, scorer (item, exercise, submission) -> (lines, passed)).
POINT_CHECKS: dict[str, tuple[Callable[[Any], str], Callable[..., tuple[list[Line], bool]]]] = {
    "output_at": (lambda i: f"{i.output} at " + ("; ".join(where({k: np.array([v]) for k, v in p.items()}, 0) for p in i.points_list()))
                  + f": {bound_text(i.min, i.max, '')}", _output_at),
    "matches_solution": (lambda i: f"{i.output or 'Every output'} matches the teacher's solution within {i.tolerance:g} "
                                   + (f"on a {i.grid}-per-input grid" if i.grid is not None else "at the exercise's points"),
                         _matches),
    "monotone": (lambda i: f"{i.output} {'never falls' if i.direction == 'increasing' else 'never rises'} as "
                           f"{i.input} grows", _monotone),
}
