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
from typing import Annotated, Any, ClassVar, Literal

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
    type: str = Field(description="controller registry name: kanayama, samson, fuzzy, mpc, mpc_qp")
    rulebase: str | None = Field(None, description="fuzzy rule base, relative to the spec")
    engine: Literal["fast", "skfuzzy"] | None = None
    settings: str | None = Field(None, description="MPC settings file, relative to the spec")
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
        from workbench.controllers import available

        valid = available()
        labels: dict[str, int] = {}
        for i, c in enumerate(controllers):
            if c is None:
                continue
            if c.type is not None and c.type not in valid:
                problems.append(Problem(source, f"controllers[{i}].type", unknown_name("controller", c.type, valid)))
            for key in ("rulebase", "settings"):
                rel = getattr(c, key)
                if rel is not None and not (base / rel).is_file():
                    problems.append(Problem(source, f"controllers[{i}].{key}", f"file not found: {rel}"))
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
        """Controller options with paths resolved."""
        opts = dict(c.options)
        if c.rulebase is not None:
            opts["rulebase"] = str(self.resolve(c.rulebase))
        elif c.type == "fuzzy" and "rulebase" not in opts:
            # the controller's own default, resolved here so that its hash keys the run and --watch sees it
            from workbench.controllers.fuzzy import default_rulebase

            opts["rulebase"] = str(default_rulebase().resolve())
        if c.engine is not None:
            opts["engine"] = c.engine
        if c.settings is not None:
            opts["settings"] = str(self.resolve(c.settings))
        return opts

    def input_files(self) -> list[Path]:
        """Every file the report reads: spec, scenarios, rule bases, settings."""
        files = [self.path, *self.scenarios]
        for c in self.controllers:
            opts = self.options(c)
            for key in ("rulebase", "settings"):
                if isinstance(opts.get(key), str):
                    files.append(Path(opts[key]))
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
