"""The point items of an exercise's rubric (``output_at``, ``matches_solution``, ``monotone``)
and their checks against the starter and the teacher solution (see :mod:`workbench.exercise`).

A point item evaluates a submission's fuzzy system at points the exercise fixes (a list, a grid
over the starter's universes, or a CSV of points) with the exact engine, so a free-standing
system (the tipping problem) is graded without a robot. Every point lies inside the starter's
universes and every value is finite (TOML has ``nan`` and ``inf``; a points file may too): what
is not is refused when the exercise loads, located, before any submission is read.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, field_validator

from workbench.errors import InputError, Problem, unknown_name
from workbench.files import Definition
from workbench.fuzzy.definition import RuleBase

#: most evaluation points one point item may ask for (grid ** inputs, or rows of its points file):
#: a class of 200 submissions stays within seconds.
MAX_ITEM_POINTS = 40_000
#: a finite number (TOML has nan and inf; an evaluation point or a bound is never one of them).
Finite = Annotated[float, Field(allow_inf_nan=False)]


class Item(Definition):
    """What every rubric item has."""

    points: float = Field(gt=0, le=1000, description="points when the item passes")
    text: str = Field("", description="what the student reads (default: generated from the item)")
    hint: str = Field("", description="shown when the item fails: what to try")


class OutputAt(Item):
    """An output's crisp value at each point of ``at`` within [min, max] (no rule fired: fails);
    every point must pass."""

    check: Literal["output_at"]
    at: list[dict[str, Finite]] = Field(min_length=1, description="input → value, or a list of such points")
    output: str
    min: Finite | None = None
    max: Finite | None = None

    @field_validator("at", mode="before")
    @classmethod
    def _one_point(cls, v: Any) -> Any:
        return [v] if isinstance(v, dict) else v

    def points_list(self) -> list[dict[str, float]]:
        return self.at


class MatchesSolution(Item):
    """max |submission − teacher solution| over a grid or the points of a CSV within ``tolerance``
    (output units); a point where one fires no rule and the other does fails."""

    check: Literal["matches_solution"]
    output: str | None = Field(None, description="output compared (default: every output of the solution)")
    grid: int | None = Field(None, ge=2, le=1000, description="points per input over the starter's universes")
    points_file: str | None = Field(None, description="CSV of points (one column per input), relative to the "
                                                      "exercise folder")
    tolerance: Finite = Field(gt=0, description="largest allowed |difference| [output unit]")


class Monotone(Item):
    """An output non-decreasing (or non-increasing) in one input over a grid, the other inputs
    fixed at ``at`` or, where not given, swept over the same grid."""

    check: Literal["monotone"]
    output: str
    input: str
    direction: Literal["increasing", "decreasing"] = "increasing"
    grid: int = Field(21, ge=2, le=1000, description="points per input")
    at: dict[str, Finite] = Field(default_factory=dict, description="other inputs held fixed (the rest are swept)")
    slack: Finite = Field(0.0, ge=0, description="largest step against the direction still allowed [output unit]")


#: rubric items scored by evaluating the submission at points.
POINT_ITEMS = ("output_at", "matches_solution", "monotone")
PointItem = OutputAt | MatchesSolution | Monotone


def _variable_names_problems(ex: Any, rb: RuleBase, source: str) -> list[Problem]:
    """Point items and name constraints against the starter: every input, output and point value
    they name exists (and lies in its universe)."""
    out: list[Problem] = []
    ins, outs = rb.inputs, rb.outputs

    def named(where: str, name: str, group: Any, kind: str) -> bool:
        if name not in group:
            out.append(Problem(source, where, unknown_name(f"{kind} of the starter", name, list(group))))
            return False
        return True

    def point(where: str, values: dict[str, float], complete: bool) -> None:
        for name, x in values.items():
            if named(f"{where}.{name}", name, ins, "input"):
                lo, hi = ins[name].universe
                if not lo <= x <= hi:
                    out.append(Problem(source, f"{where}.{name}", f"{x:g} is outside the universe [{lo:g}, {hi:g}] of {name}"))
        missing = [n for n in ins if n not in values]
        if complete and missing:
            out.append(Problem(source, where, f"gives no value for input(s) {', '.join(missing)}"))

    c = ex.constraints
    for key, group, kind in (("required_inputs", ins, "input"), ("required_outputs", outs, "output")):
        for j, name in enumerate(getattr(c, key)):
            named(f"constraints.{key}[{j}]", name, group, kind)
    if ex.exercise.system == "free":
        for name in c.terms:
            named(f"constraints.terms.{name}", name, {**ins, **outs}, "variable")
    for i, item in enumerate(ex.rubric):
        where = f"rubric[{i}]"
        if getattr(item, "output", None) is not None:
            named(f"{where}.output", item.output, outs, "output")
        if isinstance(item, OutputAt):
            if item.min is None and item.max is None:
                out.append(Problem(source, where, "needs max or min (or both)"))
            pts = item.points_list()
            for j, values in enumerate(pts):
                point(f"{where}.at" + (f"[{j}]" if len(pts) > 1 else ""), values, True)
            if len(pts) > MAX_ITEM_POINTS:
                out.append(Problem(source, f"{where}.at", f"{len(pts)} points; at most {MAX_ITEM_POINTS}"))
        elif isinstance(item, Monotone):
            if named(f"{where}.input", item.input, ins, "input") and item.input in item.at:
                out.append(Problem(source, f"{where}.at.{item.input}", "is the input swept; hold only the others"))
            point(f"{where}.at", {k: v for k, v in item.at.items() if k != item.input}, False)
            swept = 1 + sum(1 for n in ins if n != item.input and n not in item.at)
            if item.grid ** swept > MAX_ITEM_POINTS:
                out.append(Problem(source, f"{where}.grid", f"{item.grid}^{swept} = {item.grid ** swept} points; at most "
                                                            f"{MAX_ITEM_POINTS} (hold more inputs in 'at' or lower grid)"))
        elif isinstance(item, MatchesSolution):
            if (item.grid is None) == (item.points_file is None):
                out.append(Problem(source, where, "needs exactly one of grid (points per input) and points_file (a CSV)"))
            elif item.grid is not None and item.grid ** len(ins) > MAX_ITEM_POINTS:
                out.append(Problem(source, f"{where}.grid", f"{item.grid}^{len(ins)} = {item.grid ** len(ins)} points; at "
                                                            f"most {MAX_ITEM_POINTS}"))
    return out


def _points_file(ex: Any, i: int, item: MatchesSolution, rb: RuleBase) -> dict[str, Any]:
    """The points of a ``points_file`` (one finite value per input and row, inside the universes)."""
    from workbench.fuzzy.inspection import read_points

    where = f"rubric[{i}].points_file"
    path = ex.folder / item.points_file  # type: ignore[operator]
    try:
        _, columns = read_points(path, rb)
    except InputError as exc:
        raise InputError([Problem(ex.source, where, f"{item.points_file}: {p.location + ': ' if p.location else ''}"
                                                    f"{p.message}") for p in exc.problems]) from None
    n = len(next(iter(columns.values())))
    problems = []
    if n == 0:
        problems.append(Problem(ex.source, where, f"{item.points_file} has no points (only a header)"))
    elif n > MAX_ITEM_POINTS:
        problems.append(Problem(ex.source, where, f"{item.points_file} has {n} points; at most {MAX_ITEM_POINTS}"))
    for name, values in columns.items():
        lo, hi = rb.inputs[name].universe
        bad = [k for k, x in enumerate(values) if not lo <= x <= hi]
        if bad:
            problems.append(Problem(ex.source, where, f"{item.points_file}: line {bad[0] + 2}, column {name}: "
                                                      f"{values[bad[0]]:g} is outside the universe [{lo:g}, {hi:g}]"
                                                      + (f" (and {len(bad) - 1} more rows)" if len(bad) > 1 else "")))
    if problems:
        raise InputError(problems)
    return columns


def with_systems(loaded: Any) -> list[Problem]:
    """Check the point items and name constraints against the starter; load the teacher solution
    and the points files the items need."""
    from workbench.fuzzy.io import load as load_system

    ex, starter, source = loaded.definition, loaded.starter, loaded.source
    if starter is None:
        return []
    problems = _variable_names_problems(ex, starter, source)
    needs = [(i, it) for i, it in enumerate(ex.rubric) if isinstance(it, MatchesSolution)]
    if needs:
        if ex.exercise.solution is None:
            return problems + [Problem(source, f"rubric[{needs[0][0]}]", "matches_solution needs exercise.solution "
                                                                         "(the teacher solution it compares with)")]
        try:
            loaded.solution = load_system(loaded.path(ex.exercise.solution))
        except InputError as exc:
            return problems + [Problem(source, "exercise.solution", f"the solution does not load: {p}")
                               for p in exc.problems]
        sol = loaded.solution
        if set(sol.inputs) != set(starter.inputs):
            problems.append(Problem(source, "exercise.solution", f"the solution's inputs ({', '.join(sol.inputs)}) are not "
                                                                 f"the starter's ({', '.join(starter.inputs)})"))
        missing = [o for o in sol.outputs if o not in starter.outputs]
        if missing and any(it.output is None for _, it in needs):
            problems.append(Problem(source, "exercise.solution", f"the solution's output(s) {', '.join(missing)} are not "
                                                                 "the starter's: name the output compared (output = ...)"))
        for i, it in needs:
            if it.output is not None and it.output not in sol.outputs:
                problems.append(Problem(source, f"rubric[{i}].output", unknown_name("output of the solution", it.output,
                                                                                    list(sol.outputs))))
    for i, it in needs:
        if it.points_file is not None and not problems:
            try:
                loaded.points[i] = _points_file(loaded, i, it, starter)
            except InputError as exc:
                problems += exc.problems
    return problems


