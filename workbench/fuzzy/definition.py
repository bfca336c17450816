"""The rule-base file format: pydantic models of the TOML, loading, writing and ``check_file``.

A rule base is immutable plain data (no scikit-fuzzy objects). Structure (see ``docs/rulebases.md``)::

    name, description, author, notes
    [inference]           and, or, implication, aggregation, defuzzification, resolution,
                          no_rule_fired, lookup_refinement
    [inputs.NAME]         signal, universe = [lo, hi], unit, terms.TERM = {shape, params}
    [outputs.NAME]        command ("v" | "omega"), mode ("command" | "correction"),
                          universe, unit, default, terms
    [[rules]]             if = {INPUT = "TERM" | "not TERM", ...}, join ("and" | "or"),
                          then = {OUTPUT = "TERM", ...}, weight, label
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, field_validator, model_validator

from workbench.errors import InputError, Problem
from workbench.files import Definition, one_of, parse_toml, read_toml, validate
from workbench.fuzzy.membership import SHAPES, param_problem

#: Controller signals a fuzzy input can read (see :mod:`workbench.tracking`).
SIGNALS = ("range_error", "heading_error", "e1", "e2", "e3", "v_ref", "omega_ref")
Signal = Literal["range_error", "heading_error", "e1", "e2", "e3", "v_ref", "omega_ref"]


class Term(Definition):
    """One linguistic term: a membership shape and its parameters (:mod:`~workbench.fuzzy.membership`)."""

    shape: Annotated[str, AfterValidator(one_of("membership shape", SHAPES))] = Field(
        description="membership shape: " + ", ".join(SHAPES))
    params: list[float] = Field(description="shape parameters in scikit-fuzzy's order, universe units")

    @model_validator(mode="after")
    def _params_fit(self) -> "Term":
        msg = param_problem(self.shape, self.params)
        if msg:
            raise ValueError(msg)
        return self


class Variable(Definition):
    """A fuzzy variable: universe [lo, hi] in ``unit``, and its ordered terms."""

    universe: list[float] = Field(min_length=2, max_length=2, description="[min, max] in unit")
    unit: str = Field("", description="SI unit of the variable, e.g. m, rad, m/s, rad/s")
    description: str = ""
    terms: dict[str, Term] = Field(min_length=1, description="term name → membership shape")

    @field_validator("universe")
    @classmethod
    def _increasing(cls, v: list[float]) -> list[float]:
        if not v[0] < v[1]:
            raise ValueError(f"universe min must be < max, got [{v[0]:g}, {v[1]:g}]")
        return v


class Input(Variable):
    """A fuzzy input bound to one controller signal."""

    signal: Signal = Field(description="controller signal read by this input")


class Output(Variable):
    """A fuzzy output bound to a command: the command itself or a correction of the feedforward."""

    command: Literal["v", "omega"] = Field(description="command driven by this output: v [m/s] or omega [rad/s]")
    mode: Literal["command", "correction"] = Field(
        "command", description="command: the output is the command; correction: added to the feedforward "
                               "(v_ref·cos e3 for v, omega_ref for omega)")
    default: float | None = Field(None, description="value used when no rule fires and no_rule_fired = 'default'")


class Inference(Definition):
    """Mamdani inference settings (one documented default each)."""

    and_: Literal["min", "product"] = Field("min", alias="and", description="AND operator")
    or_: Literal["max", "probabilistic_sum"] = Field("max", alias="or", description="OR operator")
    implication: Literal["min", "product"] = Field("min", description="how a firing strength shapes its consequent")
    aggregation: Literal["max", "sum", "probabilistic_sum"] = Field(
        "max", description="how firings of one output term accumulate (scikit-fuzzy's accumulation)")
    defuzzification: Literal["centroid", "bisector", "mom", "som", "lom"] = Field(
        "centroid", description="centroid, bisector, mean/smallest/largest of maximum")
    resolution: int = Field(201, ge=11, le=20001, description="points of every sampled universe")
    no_rule_fired: Literal["error", "hold", "default"] = Field(
        "hold", description="when no rule fires for an output: stop the run, hold the previous command, "
                            "or use the output's default")
    lookup_refinement: int = Field(4, ge=1, le=64, description="lookup-table cells per universe sample step")


class Rule(Definition):
    """IF clauses (input → term, optionally "not TERM") joined by ``join``, THEN output → term."""

    if_: dict[str, str] = Field(alias="if", min_length=1, description="input name → term name (or 'not TERM')")
    join: Literal["and", "or"] = Field("and", description="connective between the if clauses")
    then: dict[str, str] = Field(min_length=1, description="output name → term name")
    weight: float = Field(1.0, gt=0, le=1, description="rule weight in (0, 1]")
    label: str | None = Field(None, description="rule label (default rule_<number>)")


class RuleBase(Definition):
    """A complete rule base (what a rule file holds)."""

    name: str
    description: str = ""
    author: str = ""
    notes: str = ""
    inference: Inference = Field(default_factory=Inference)
    inputs: dict[str, Input] = Field(min_length=1)
    outputs: dict[str, Output] = Field(min_length=1)
    rules: list[Rule] = Field(min_length=1, description="the rules, in order")

    def label(self, index: int) -> str:
        """Deterministic label of rule ``index`` (0-based): its own or ``rule_<index+1>``."""
        return self.rules[index].label or f"rule_{index + 1}"


def parse_clause(text: str) -> tuple[bool, str]:
    """``"not Z"`` → (True, "Z"); ``"Z"`` → (False, "Z").

    Examples
    --------
    >>> parse_clause("not  BP"), parse_clause("Z")
    ((True, 'BP'), (False, 'Z'))
    """
    words = text.split()
    if len(words) == 2 and words[0] == "not":
        return True, words[1]
    return False, text.strip()


def loads(text: str, source: str = "rulebase") -> RuleBase:
    """Validate TOML text as a rule base; every problem reported at once, each located."""
    return _validated(parse_toml(text, source), source)


def load(path: str | Path) -> RuleBase:
    """Load a rule base from ``.toml`` or MATLAB ``.fis`` (errors located, nothing else done)."""
    path = Path(path)
    if path.suffix.lower() == ".fis":
        from workbench.fuzzy.fis import load_fis

        return load_fis(path)
    return _validated(read_toml(path), str(path))


def _validated(data: dict[str, Any], source: str) -> RuleBase:
    from workbench.fuzzy.checks import semantic_problems

    rb = validate(RuleBase, data, source)
    errors = [p for p in semantic_problems(rb, source) if p.severity == "error"]
    if errors:
        raise InputError(errors)
    return rb


def to_data(rb: RuleBase) -> dict[str, Any]:
    """The rule base as TOML-ready plain data (``None`` fields dropped, aliases used)."""
    return rb.model_dump(by_alias=True, exclude_none=True)


def dumps(rb: RuleBase) -> str:
    """The rule base as TOML text; ``loads(dumps(rb)) == rb``."""
    import tomli_w

    return tomli_w.dumps(to_data(rb))


def dump(rb: RuleBase, path: str | Path) -> None:
    """Write the rule base as TOML (atomically); ``load(path) == rb``."""
    from workbench.files import write_text_atomic

    write_text_atomic(path, dumps(rb))


def check_file(path: Path) -> list[Problem]:
    """``workbench check`` for rule bases (``.toml`` or ``.fis``): raise errors, return warnings."""
    from workbench.fuzzy.checks import semantic_problems

    rb = load(path)
    return [p for p in semantic_problems(rb, str(path)) if p.severity == "warning"]


SCHEMA_PATH = Path(__file__).resolve().parents[1] / "schemas" / "rulebase.schema.json"


def json_schema() -> dict[str, Any]:
    """The JSON Schema of rule files (for Taplo / Even Better TOML), generated from :class:`RuleBase`."""
    schema = RuleBase.model_json_schema(by_alias=True, mode="validation")
    schema = {"$schema": "https://json-schema.org/draft/2020-12/schema",
              "$id": "https://wmr-workbench.example/schemas/rulebase.schema.json",
              "title": "WMR workbench fuzzy rule base",
              "description": "Mamdani rule base of the WMR control workbench; see docs/rulebases.md", **schema}
    return schema


def json_schema_text() -> str:
    """:func:`json_schema` as the exact text of ``workbench/schemas/rulebase.schema.json``."""
    import json

    return json.dumps(json_schema(), indent=2, sort_keys=True, ensure_ascii=False) + "\n"
