"""Report specs (``reports/*.toml``): which scenarios, which controllers with which rule bases and
settings, which metrics, tables and figures — and the paper's numbers to set beside ours.

Paths in a spec are relative to the spec file. Example (``reports/paper.toml`` is the default)::

    [report]
    name = "paper"
    title = "..."
    seed = 0
    scenarios = ["../scenarios/paper.toml", "../scenarios/figure8.toml"]
    metrics = ["total_error", "rms_error", ...]
    tables = ["paper_table4", "metrics", "timing"]
    figures = ["membership", "paths", "compute_time", "commands", "errors", "control_surfaces", "stability"]

    [[controllers]]
    label = "fuzzy"            # name in tables and CSVs (unique)
    type = "fuzzy"             # registry name
    rulebase = "../rulebases/paper.toml"
    engine = "fast"
    [controllers.options]      # anything else the controller accepts (--set keys)

    [paper]                    # the paper's numbers, by controller label
    table4 = { fuzzy = 27.02, mpc = 37.50 }
    processing_time_s = { fuzzy = 0.015, mpc = 0.3 }
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, ClassVar

from pydantic import AfterValidator, Field

from workbench.errors import InputError, Problem, unknown_name
from workbench.files import Definition, Name, known, one_of, read_toml, validate
from workbench.metrics import METRICS
from workbench.report.verdict import VerdictSpec

TABLES = ("paper_table4", "metrics", "approach_tracking", "timing")
FIGURES = ("membership", "paths", "compute_time", "commands", "errors", "control_surfaces", "stability", "start_poses")


class ControllerSpec(Definition):
    """One controller of a report."""

    label: Name = Field("", description="name in tables and CSVs; defaults to type (+ engine)")
    type: str = Field(description="controller registry name (workbench.controllers.available(): the built-ins, "
                                  "installed plug-ins) or a plug-in's package.module:factory")
    rulebase: str | None = Field(None, description="rule base of a controller that reads one, relative to the spec")
    engine: str | None = Field(None, description="engine of a controller that has one (fuzzy: fast, exact, skfuzzy)")
    settings: str | None = Field(None, description="MPC settings file of a controller that reads one, relative to the spec")
    options: dict[str, Any] = Field(default_factory=dict, description="further controller options")

    @property
    def name(self) -> str:
        if self.label:
            return self.label
        return f"{self.type}_{self.engine}" if self.engine and self.engine != "fast" else self.type


class PaperNumbers(Definition):
    """The paper's reported results, keyed by controller label."""

    table4: dict[str, float] = Field(default_factory=dict, description="Table 4 'error quantity'")
    processing_time_s: dict[str, float] = Field(default_factory=dict, description="section 6.2 processing time [s]")
    scenario: str = Field("", description="scenario name Table 4 refers to (default: the first scenario)")
    notes: str = ""


#: Names from the metric, table and figure registries (each unknown item is its own problem).
MetricName = Annotated[str, AfterValidator(one_of("metric", METRICS))]
TableName = Annotated[str, AfterValidator(one_of("table", TABLES))]
FigureName = Annotated[str, AfterValidator(one_of("figure", FIGURES))]


class ReportSection(Definition):
    """The ``[report]`` table."""

    name: Name = ""
    title: str = "Controller comparison"
    description: str = ""
    seed: int = 0
    scenarios: list[str] = Field(min_length=1)
    metrics: list[MetricName] = Field(default_factory=lambda: [
        "total_error", "iae", "rms_error", "max_error", "settling_time", "mean_error_after_transient",
        "control_effort", "limited_share"])
    tables: list[TableName] = Field(default_factory=lambda: list(TABLES))
    figures: list[FigureName] = Field(default_factory=lambda: list(FIGURES))


class ReportSpec(Definition):
    """A whole report spec."""

    file_kind: ClassVar[str] = "report"

    report: ReportSection
    controllers: list[ControllerSpec] = Field(min_length=1)
    paper: PaperNumbers = PaperNumbers()
    verdict: VerdictSpec = VerdictSpec()

    @classmethod
    def checks(cls, parts: dict[str, Any], source: str, context: dict[str, Any]) -> list[Problem]:
        """Files exist, controller types are registered, labels are unique, the paper's numbers
        name controllers of the spec: each check runs on the tables that validated."""
        base: Path = context.get("base", Path("."))
        problems: list[Problem] = []
        report, controllers, paper = parts.get("report"), parts.get("controllers"), parts.get("paper")
        if known(report, "scenarios"):
            for i, s in enumerate(report.scenarios):
                if s is not None and not (base / s).is_file():
                    problems.append(Problem(source, f"report.scenarios[{i}]", f"scenario file not found: {s}"))
        if controllers is None:
            return problems
        from workbench.controllers.registry import get, problem

        labels: dict[str, int] = {}
        for i, c in enumerate(controllers):
            if c is None:
                continue
            bad = problem(c.type, source, f"controllers[{i}].type") if c.type is not None else None
            if bad is not None:
                problems.append(bad)
            ctype = get(c.type) if c.type is not None and bad is None else None
            for key, kind in (("rulebase", "rulebase"), ("settings", "mpc"), ("engine", None)):
                if getattr(c, key) is None or ctype is None:
                    continue
                if (ctype.file_option(kind) if kind else ctype.engine) is None:
                    problems.append(Problem(source, f"controllers[{i}].{key}", f"controller '{c.type}' takes no {key}"))
                elif kind and not (base / getattr(c, key)).is_file():
                    problems.append(Problem(source, f"controllers[{i}].{key}", f"file not found: {getattr(c, key)}"))
            if c.label is None or c.type is None:
                continue
            if c.name in labels:
                problems.append(Problem(source, f"controllers[{i}].label", f"duplicate label '{c.name}' "
                                                                           f"(controllers[{labels[c.name]}] has it)"))
            labels.setdefault(c.name, i)
        if paper is not None:
            for key in ("table4", "processing_time_s"):
                for label in getattr(paper, key) or {}:
                    if label not in labels:
                        problems.append(Problem(source, f"paper.{key}.{label}", unknown_name("controller label", label, labels)))
        verdict = parts.get("verdict")
        if verdict is not None:
            for key in ("controllers", "tuning"):
                for i, label in enumerate(getattr(verdict, key) or []):
                    if label not in labels:
                        where = f"verdict.{key}.{label}" if key == "tuning" else f"verdict.controllers[{i}]"
                        problems.append(Problem(source, where, unknown_name("controller label", label, labels)))
        return problems


class LoadedSpec:
    """A validated spec with resolved paths."""

    def __init__(self, spec: ReportSpec, path: Path):
        self.spec, self.path = spec, path
        self.name = spec.report.name or path.stem
        base = path.parent
        self.scenarios = [(base / s).resolve() for s in spec.report.scenarios]
        self.controllers = spec.controllers

    def resolve(self, rel: str | None) -> Path | None:
        return None if rel is None else (self.path.parent / rel).resolve()

    def options(self, c: ControllerSpec) -> dict[str, Any]:
        """Controller options with paths resolved: ``rulebase``/``settings``/``engine`` go to the
        option of that kind of the controller type (:mod:`workbench.controllers.registry`), and
        every file the type reads by default is named, so that its hash keys the run and --watch
        sees it."""
        from workbench.controllers.registry import get

        ctype = get(c.type, "report spec", "controllers.type")
        opts = dict(c.options)
        for key, kind in (("rulebase", "rulebase"), ("settings", "mpc")):
            option = ctype.file_option(kind)
            if getattr(c, key) is not None and option is not None:
                opts[option] = str(self.resolve(getattr(c, key)))
        if c.engine is not None and ctype.engine is not None:
            opts[ctype.engine] = c.engine
        for option, path in ctype.files_read(opts).items():
            opts[option] = str((self.path.parent / path).resolve() if option in opts else path.resolve())
        return opts

    def input_files(self) -> list[Path]:
        """Every file the report reads: spec, scenarios, rule bases, settings."""
        from workbench.controllers.registry import get

        files = [self.path, *self.scenarios]
        for c in self.controllers:
            files += get(c.type, "report spec", "controllers.type").files_read(self.options(c)).values()
        return list(dict.fromkeys(files))


def load_spec(path: str | Path) -> LoadedSpec:
    """Load and validate a report spec: names, files and labels are all checked before any run,
    every problem at once (see :mod:`workbench.validation`)."""
    path = Path(path)
    spec = validate(ReportSpec, read_toml(path, "report"), str(path), {"base": path.parent})
    return LoadedSpec(spec, path)


def check_file(path: Path) -> list[Problem]:
    """``workbench check`` for report specs."""
    load_spec(path)
    return []
