"""Classroom exercises (``exercises/<name>/exercise.toml``): scenarios, constraints and a rubric.

An exercise is plain data, validated once, every problem located::

    [exercise]            name, title, level, summary, starter ("starter.toml"), readme,
                          solution ("teacher/solution.toml", optional)
    [[scenarios]]         name, file (relative to the exercise folder), hidden, duration, seed
    [constraints]         what a submission must be: required signals and commands, term and
                          rule counts, allowed shapes, variables and rules locked to the starter,
                          compute caps (resolution, lookup refinement, file size)
    [[rubric]]            check = "validates" | "no_coverage_holes" | "coupled" | "metric" |
                          "corridor" | "beats", points, text, hint, and the check's keys

Hidden scenarios (``hidden = true``) are run like the others but a student only ever reads
"hidden scenario N: passed/failed": never their name, file, seed or parameters. See
``docs/teaching.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import AfterValidator, Field

from workbench.errors import InputError, Problem, unknown_name
from workbench.files import Definition, checked, known, one_of, read_toml, validate_parts
from workbench.fuzzy.definition import SIGNALS, RuleBase, Signal
from workbench.fuzzy.membership import SHAPES

Command = Literal["v", "omega"]
#: A membership shape name (each unknown one is its own problem).
ShapeName = Annotated[str, AfterValidator(one_of("membership shape", SHAPES))]
#: A signal or command name, as a key of ``constraints.terms``.
TermsKey = Annotated[str, AfterValidator(one_of("signal or command", (*SIGNALS, "v", "omega")))]


class ExerciseInfo(Definition):
    """The ``[exercise]`` table: what the exercise is called and where its files are."""

    name: str = Field(pattern=r"^[A-Za-z0-9_-]+$", description="short name (output folders)")
    title: str = Field(description="one line shown at the top of every feedback page")
    level: int = Field(1, ge=1, le=10, description="difficulty, 1 = easiest")
    summary: str = ""
    starter: str = Field("starter.toml", description="starter rule base handed out to students")
    readme: str = Field("README.md", description="the instructions handed out to students")
    solution: str | None = Field("teacher/solution.toml", description="reference solution (teacher only)")


class ScenarioEntry(Definition):
    """One scenario every submission runs on."""

    name: str = Field(pattern=r"^[A-Za-z0-9_-]+$", description="label used by rubric items")
    file: str = Field(description="scenario file, relative to the exercise folder")
    hidden: bool = Field(False, description="students see only 'hidden scenario N: passed/failed'")
    duration: float | None = Field(None, gt=0, description="override the scenario's duration [s]")
    seed: int | None = Field(None, ge=0, description="override the disturbance seed (hidden scenarios)")


class Constraints(Definition):
    """What a submission must be; a submission that breaks one scores 0 with the reason."""

    required_signals: list[Signal] = Field(default_factory=list, description="signals some input must read")
    required_commands: list[Command] = Field(default_factory=list, description="commands some output must drive")
    modes: dict[Command, Literal["command", "correction"]] = Field(
        default_factory=dict, description="command → the mode its output must use")
    terms: dict[TermsKey, int] = Field(default_factory=dict, description="signal or command → exact number of terms")
    max_terms: int = Field(9, ge=1, le=50, description="most terms of any variable")
    max_rules: int = Field(60, ge=1, le=1000, description="most rules")
    max_inputs: int = Field(3, ge=1, le=7, description="most inputs")
    allowed_shapes: list[ShapeName] = Field(default_factory=lambda: sorted(SHAPES), description="membership shapes allowed")
    locked_variables: list[str] = Field(default_factory=list,
                                        description="variables whose universe and terms must stay as in the starter")
    locked_rules: bool = Field(False, description="the rules must stay as in the starter")
    max_resolution: int = Field(401, ge=11, le=20001, description="largest inference.resolution")
    max_lookup_refinement: int = Field(32, ge=1, le=64, description="largest inference.lookup_refinement")
    max_bytes: int = Field(262_144, ge=1024, le=16_777_216, description="largest submission file [bytes]")


class _Item(Definition):
    points: float = Field(gt=0, le=1000, description="points when the item passes")
    text: str = Field("", description="what the student reads (default: generated from the item)")
    hint: str = Field("", description="shown when the item fails: what to try")


class _OnScenarios(_Item):
    scenarios: list[str] = Field(default_factory=list, description="scenario names (default: all of them)")
    after: float = Field(0.0, ge=0, description="measure from this time on [s] (skip the approach)")


class Validates(_Item):
    """The file validates and meets the constraints."""

    check: Literal["validates"]


class NoCoverageHoles(_Item):
    """Every input value inside the universes fires a rule of every output."""

    check: Literal["no_coverage_holes"]


class Coupled(_Item):
    """The output driving ``command`` has a rule whose if reads two or more inputs at once."""

    check: Literal["coupled"]
    command: Command = "v"


class MetricItem(_OnScenarios):
    """A metric of the run (``workbench.grading.measures``) within bounds on every listed scenario."""

    check: Literal["metric"]
    metric: str
    max: float | None = None
    min: float | None = None


class Corridor(_OnScenarios):
    """The robot stays within ``half_width`` [m] of the reference path."""

    check: Literal["corridor"]
    half_width: float = Field(gt=0)


class Beats(_OnScenarios):
    """A metric at most ``factor`` times that of another controller on the same scenario."""

    check: Literal["beats"]
    controller: str
    metric: str = "total_error"
    factor: float = Field(1.0, gt=0)


RubricItem = Annotated[Union[Validates, NoCoverageHoles, Coupled, MetricItem, Corridor, Beats],
                       Field(discriminator="check")]


class Exercise(Definition):
    """A whole ``exercise.toml``."""

    file_kind: ClassVar[str] = "exercise"

    exercise: ExerciseInfo
    scenarios: list[ScenarioEntry] = Field(min_length=1)
    constraints: Constraints = Field(default_factory=Constraints)
    rubric: list[RubricItem] = Field(min_length=1)

    @classmethod
    def checks(cls, parts: dict[str, Any], source: str, context: dict[str, Any]) -> list[Problem]:
        """Scenario names are unique; rubric items name existing scenarios, metrics and controllers."""
        return _rubric_problems(parts.get("scenarios") or [], parts.get("rubric") or [], source)


@dataclass
class LoadedExercise:
    """An exercise with its folder, loaded scenarios (as data) and starter rule base."""

    definition: Exercise
    folder: Path
    source: str
    scenarios: dict[str, Any] = field(default_factory=dict)   # name → LoadedScenario
    starter: RuleBase | None = None

    @property
    def name(self) -> str:
        return self.definition.exercise.name

    def alias(self, scenario: str) -> str:
        """What a student reads for ``scenario``: its name, or "hidden scenario N".

        Examples
        --------
        >>> ex = LoadedExercise(Exercise.model_validate({"exercise": {"name": "a", "title": "A"},
        ...     "scenarios": [{"name": "p", "file": "p.toml"}, {"name": "h", "file": "h.toml", "hidden": True}],
        ...     "rubric": [{"check": "validates", "points": 1.0}]}), Path("."), "x")
        >>> ex.alias("p"), ex.alias("h")
        ('p', 'hidden scenario 1')
        """
        hidden = [s.name for s in self.definition.scenarios if s.hidden]
        return f"hidden scenario {hidden.index(scenario) + 1}" if scenario in hidden else scenario

    def is_hidden(self, scenario: str) -> bool:
        return any(s.name == scenario and s.hidden for s in self.definition.scenarios)

    def path(self, relative: str) -> Path:
        return self.folder / relative


def _scenario(entry: ScenarioEntry, folder: Path, where: str, source: str) -> Any:
    from workbench.scenario import LoadedScenario, load_scenario

    path = folder / entry.file
    try:
        loaded = load_scenario(path)
    except InputError as exc:
        if [(p.source, p.message) for p in exc.problems] == [(str(path), "file not found")]:
            raise InputError(Problem(source, f"{where}.file", f"scenario file not found: {path}")) from None
        raise InputError([Problem(source, f"{where}.file", f"{entry.file} does not load: {p}") for p in exc.problems]) from None
    sc = loaded.scenario
    if sc.trajectory.name == "csv":
        raise InputError(Problem(source, f"{where}.file", f"{entry.file}: CSV trajectories cannot be graded yet "
                                                          "(the sweep engine does not carry them)"))
    update: dict[str, Any] = {"name": entry.name}
    if entry.duration is not None:
        update["simulation"] = sc.simulation.model_copy(update={"duration": entry.duration})
    if entry.seed is not None:
        if sc.disturbance is None:
            raise InputError(Problem(source, f"{where}.seed", f"{entry.file} has no [disturbance] table to seed"))
        update["disturbance"] = sc.disturbance.model_copy(update={"seed": entry.seed})
    return LoadedScenario(sc.model_copy(update=update), path, loaded.sha256)


def _rubric_problems(scenarios: list[ScenarioEntry | None], rubric: list[Any], source: str) -> list[Problem]:
    from workbench.controllers import available
    from workbench.grading.measures import MEASURES

    names = [s.name if known(s, "name") else None for s in scenarios]
    problems = [Problem(source, f"scenarios[{i}].name", f"'{n}' is already used by scenarios[{names.index(n)}]")
                for i, n in enumerate(names) if n is not None and names.index(n) != i]
    valid_names = list(dict.fromkeys(n for n in names if n is not None))
    for i, item in enumerate(rubric):
        if item is None:
            continue
        where = f"rubric[{i}]"
        for j, n in enumerate(getattr(item, "scenarios", None) or []):
            if n is not None and n not in valid_names and None not in names:
                problems.append(Problem(source, f"{where}.scenarios[{j}]", unknown_name("scenario", n, valid_names)))
        metric = getattr(item, "metric", None)
        if metric is not None and metric not in MEASURES:
            problems.append(Problem(source, f"{where}.metric", unknown_name("metric", metric, MEASURES)))
        if isinstance(item, MetricItem) and item.max is None and item.min is None:
            problems.append(Problem(source, where, "needs max or min (or both)"))
        controller = getattr(item, "controller", None)
        if isinstance(item, Beats) and controller is not None and controller not in available():
            problems.append(Problem(source, f"{where}.controller", unknown_name("controller", controller, available())))
    return problems


def load_exercise(path: str | Path) -> LoadedExercise:
    """Load ``exercise.toml`` (or its folder): definition, scenarios and starter, all checked,
    every problem at once (a scenario or starter is loaded whenever its own entry validated)."""
    from workbench.fuzzy.definition import load as load_rulebase

    path = Path(path)
    if path.is_dir():
        path = path / "exercise.toml"
    if not path.exists():
        raise InputError(Problem(str(path), "", "not found: name an exercise.toml or the folder holding it"))
    source = str(path)
    ex, parts, problems = validate_parts(Exercise, read_toml(path, "exercise"), source)
    problems += checked(Exercise, parts, problems, source)
    loaded = LoadedExercise(ex, path.parent, source) if ex is not None else None
    scenarios: dict[str, Any] = {}
    for i, entry in enumerate(parts.get("scenarios") or []):
        if not known(entry, "name", "file"):
            continue
        try:
            scenarios[entry.name] = _scenario(entry, path.parent, f"scenarios[{i}]", source)
        except InputError as exc:
            problems += exc.problems
    info = parts.get("exercise")
    starter = None
    if known(info, "starter"):
        try:
            starter = load_rulebase(path.parent / info.starter)
        except InputError as exc:
            problems += [Problem(source, "exercise.starter", f"the starter does not load: {p}") for p in exc.problems]
    if problems or loaded is None:
        raise InputError(problems)
    loaded.scenarios, loaded.starter = scenarios, starter
    return loaded


def check_file(path: Path) -> list[Problem]:
    """``workbench check`` for exercises: raise errors, return warnings (missing README or solution,
    a hidden scenario outside ``teacher/``)."""
    loaded = load_exercise(path)
    info = loaded.definition.exercise
    warnings = []
    if not loaded.path(info.readme).is_file():
        warnings.append(Problem(str(path), "exercise.readme", f"{info.readme} not found", "warning"))
    if info.solution is not None and not loaded.path(info.solution).is_file():
        warnings.append(Problem(str(path), "exercise.solution", f"{info.solution} not found", "warning"))
    for i, s in enumerate(loaded.definition.scenarios):
        if s.hidden and not s.file.startswith("teacher/"):
            warnings.append(Problem(str(path), f"scenarios[{i}].file", "a hidden scenario outside teacher/ may be "
                                                                      "handed out with the exercise", "warning"))
    return warnings
