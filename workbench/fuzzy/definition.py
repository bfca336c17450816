"""The fuzzy-system file format: pydantic models of the TOML and their validation.

A rule base is a complete, free-standing fuzzy system held as immutable plain data (no
scikit-fuzzy objects, nothing of the robot)::

    name, type ("mamdani" | "sugeno"), description, author, notes
    [inference]        and, or, implication, aggregation, defuzzification, resolution, lookup_refinement
    [inputs.NAME]      universe = [lo, hi], unit, description, resolution, terms.TERM = {shape, params}
    [outputs.NAME]     the same; Sugeno outputs hold constant or linear terms
    [[rules]]          if = {INPUT = "[hedge ...] TERM", ...}, join ("and" | "or"),
                       then = {OUTPUT = "TERM", ...}, weight, label
    [binding]          optional, opaque here: how an application (the robot's tracking controller,
                       :mod:`workbench.controllers.binding`) connects the system

Names of the system, variables, terms and rules are any text without control characters (so
MATLAB's quoted names with spaces fit). Validation reports every problem of a file at once:
:func:`from_data` validates the schema and, on what did validate, the cross-references
(:func:`cross_problems`), so an unknown key never hides an unknown rule term. Loading files
(TOML and ``.fis``), the old form and writing live in :mod:`workbench.fuzzy.io`; the warnings
(coverage holes, unused terms) in :mod:`workbench.fuzzy.checks`.
"""

from __future__ import annotations

import unicodedata
from typing import Annotated, Any, ClassVar, Iterable, Literal, Mapping

import numpy as np
from pydantic import AfterValidator, Field, PrivateAttr, ValidationError, ValidationInfo, field_validator, model_validator

from workbench.errors import InputError, Problem, did_you_mean
from workbench.files import Definition, one_of, parse_toml, validate
import workbench.fuzzy.legacy as legacy
from workbench.fuzzy.hedges import HEDGES, Clause, parse_clause
from workbench.fuzzy.membership import SHAPES, param_problem, sample, universe
from workbench.fuzzy.operators import (AGGREGATIONS, AND_OPS, IMPLICATIONS, MAMDANI_DEFUZZIFIERS, OR_OPS,
                                       SUGENO_METHODS)

#: limits every accepted file stays within (docs/limits.md); each keeps ``check`` and ``eval`` in seconds.
MAX_NAME = 128
MAX_RULES = 20_000
MAX_TERMS = 200
MAX_INPUTS = 32
MIN_RESOLUTION, MAX_RESOLUTION = 11, 20_001
#: Sugeno consequents (MATLAB's ``constant`` and ``linear`` output functions).
CONSEQUENTS = ("constant", "linear")
#: Deprecated re-exports for modules written against the first form (exercise.py); the robot's
#: vocabulary now lives in :mod:`workbench.controllers.binding`.
SIGNALS = legacy.LEGACY_SIGNALS
Signal = legacy.LegacySignal


def name_problem(text: str) -> str:
    """Why ``text`` cannot name a system, variable, term or rule ("" when it can).

    Examples
    --------
    >>> name_problem("too hot"), name_problem("pa\\x00per"), name_problem(" x")
    ('', 'must not contain control characters (found U+0000)', 'must not start or end with a space')
    """
    if not text:
        return "must not be empty"
    if len(text) > MAX_NAME:
        return f"must be at most {MAX_NAME} characters, got {len(text)}"
    bad = [c for c in text if unicodedata.category(c) in ("Cc", "Cf", "Cs", "Zl", "Zp")]
    if bad:
        return f"must not contain control characters (found U+{ord(bad[0]):04X})"
    if text != text.strip():
        return "must not start or end with a space"
    return ""


def _name(text: str) -> str:
    msg = name_problem(text)
    if msg:
        raise ValueError(f"name {text!r} {msg}")
    return text


def _free_text(text: str) -> str:
    if "\x00" in text:
        raise ValueError("must not contain NUL characters")
    return text


Name = Annotated[str, AfterValidator(_name)]
Text = Annotated[str, AfterValidator(_free_text)]


class Term(Definition):
    """One linguistic term: a membership shape (:mod:`~workbench.fuzzy.membership`) or, on a
    Sugeno output, a ``constant`` [z] or ``linear`` [p1 … pn, c] consequent."""

    shape: Annotated[str, AfterValidator(one_of("membership shape", (*SHAPES, *CONSEQUENTS)))] = Field(
        description="membership shape: " + ", ".join(SHAPES) + "; Sugeno outputs: constant, linear")
    params: list[float] = Field(max_length=MAX_INPUTS + 1,
                                description="shape parameters in scikit-fuzzy's order, universe units")

    @model_validator(mode="after")
    def _params_fit(self) -> "Term":
        if self.shape == "constant" and len(self.params) != 1:
            raise ValueError(f"constant takes 1 parameter [z], got {len(self.params)}")
        if self.shape == "linear" and not self.params:
            raise ValueError("linear takes one coefficient per input and a constant [p1, ..., pn, c]")
        msg = param_problem(self.shape, self.params) if self.shape in SHAPES else ""
        if msg:
            raise ValueError(msg)
        return self


class Variable(Definition):
    """A fuzzy variable: universe [lo, hi] in ``unit``, sampled at ``resolution`` points, and its
    ordered terms."""

    universe: list[float] = Field(min_length=2, max_length=2, description="[min, max] in unit")
    unit: Text = Field("", description="unit of the variable, e.g. m, rad, m/s, or a word like 'points'")
    description: Text = ""
    resolution: int | None = Field(None, ge=MIN_RESOLUTION, le=MAX_RESOLUTION,
                                   description="points of this variable's sampled universe "
                                               "(default: inference.resolution)")
    terms: dict[Name, Term] = Field(min_length=1, max_length=MAX_TERMS, description="term name → shape")
    _bound: dict[str, Any] = PrivateAttr(default_factory=dict)

    @field_validator("universe")
    @classmethod
    def _increasing(cls, v: list[float]) -> list[float]:
        if not v[0] < v[1]:
            raise ValueError(f"universe min must be < max, got [{v[0]:g}, {v[1]:g}]")
        return v

    # -- deprecated: the first form's binding keys, read from the rule base's [binding] --------
    @property
    def signal(self) -> str | None:
        """Deprecated (use :mod:`workbench.controllers.binding`): the controller signal bound to this input."""
        return self._bound.get("signal")

    @property
    def command(self) -> str | None:
        """Deprecated: the command bound to this output."""
        return self._bound.get("command")

    @property
    def mode(self) -> str | None:
        """Deprecated: the mode of this output's binding."""
        return self._bound.get("mode")

    @property
    def default(self) -> float | None:
        """Deprecated: the no-rule-fired default of this output's binding."""
        return self._bound.get("default")


class Input(Variable):
    """An input variable (membership terms only)."""


class Output(Variable):
    """An output variable: membership terms (Mamdani) or constant / linear consequents (Sugeno)."""


class Inference(Definition):
    """Inference settings (one documented default each)."""

    and_: Annotated[str, AfterValidator(one_of("AND operator", AND_OPS))] = Field(
        "min", alias="and", description="AND of the if clauses: " + ", ".join(AND_OPS))
    or_: Annotated[str, AfterValidator(one_of("OR operator", OR_OPS))] = Field(
        "max", alias="or", description="OR of the if clauses: " + ", ".join(OR_OPS))
    implication: Annotated[str, AfterValidator(one_of("implication", IMPLICATIONS))] = Field(
        "min", description="Mamdani: clip (min) or scale (product) each consequent by its activation")
    aggregation: Annotated[str, AfterValidator(one_of("aggregation", AGGREGATIONS))] = Field(
        "max", description="Mamdani: how the activations of one output term accumulate over the rules")
    defuzzification: Annotated[str, AfterValidator(one_of("defuzzification", (*MAMDANI_DEFUZZIFIERS, *SUGENO_METHODS)))] | None = Field(
        None, description="Mamdani: centroid (default), bisector, mom, som, lom; Sugeno: wtaver (default), wtsum")
    resolution: int = Field(201, ge=MIN_RESOLUTION, le=MAX_RESOLUTION,
                            description="points of every sampled universe without its own resolution")
    lookup_refinement: int = Field(4, ge=1, le=64, description="fast engine: lookup-table cells per universe sample step")


class Rule(Definition):
    """IF clauses (input → "[hedge ...] TERM") joined by ``join``, THEN output → term."""

    if_: dict[str, str] = Field(alias="if", min_length=1, description="input name → term, e.g. 'good', 'not very good'")
    join: Literal["and", "or"] = Field("and", description="connective between the if clauses")
    then: dict[str, str] = Field(min_length=1, description="output name → term name")
    weight: float = Field(1.0, ge=0, le=1, description="rule weight in [0, 1] (multiplies the firing strength)")
    label: Name | None = Field(None, description="rule label (default rule_<number>)")


class RuleBase(Definition):
    """A complete fuzzy system (what a rule file holds)."""

    file_kind: ClassVar[str] = "rulebase"

    name: Name
    type: Literal["mamdani", "sugeno"] = Field("mamdani", description="Mamdani (fuzzy consequents) or Sugeno "
                                                                      "(constant / linear consequents)")
    description: Text = ""
    author: Text = ""
    notes: Text = ""
    inference: Inference = Field(default_factory=Inference)
    inputs: dict[Name, Input] = Field(min_length=1, max_length=MAX_INPUTS)
    outputs: dict[Name, Output] = Field(min_length=1, max_length=MAX_INPUTS)
    rules: list[Rule] = Field(min_length=1, max_length=MAX_RULES, description="the rules, in order")
    binding: dict[str, Any] | None = Field(None, description="how an application connects this system (the "
                                                             "robot: workbench.controllers.binding)")

    @model_validator(mode="after")
    def _cross_checked(self, info: ValidationInfo) -> "RuleBase":
        if not (info.context or {}).get("skip_cross"):
            problems = cross_problems(self.type, self.inference, self.inputs, self.outputs, list(self.rules))
            if problems:
                raise ValueError("; ".join(f"{where}: {msg}" for where, msg in problems))
        return self

    def model_post_init(self, __context: Any) -> None:
        # deprecated binding keys of the first form, readable on the variables (see Variable.signal)
        if not isinstance(self.inputs, dict) or not isinstance(self.outputs, dict):
            return   # a partial system (only the parts that validated, workbench.validation): nothing to bind
        bound = legacy.variable_binding(self.binding, list(self.inputs), list(self.outputs))
        for name, var in list(self.inputs.items()):
            if bound.get(name):
                self.inputs[name] = copy = var.model_copy()
                copy._bound = bound[name]
        for name, out in list(self.outputs.items()):
            if bound.get(name):
                self.outputs[name] = ocopy = out.model_copy()
                ocopy._bound = bound[name]

    def label(self, index: int) -> str:
        """Deterministic label of rule ``index`` (0-based): its own or ``rule_<index+1>``."""
        return self.rules[index].label or f"rule_{index + 1}"

    @property
    def defuzzification(self) -> str:
        """The output method in force: the file's, else centroid (Mamdani) or wtaver (Sugeno)."""
        return self.inference.defuzzification or ("wtaver" if self.type == "sugeno" else "centroid")

    def resolution(self, name: str) -> int:
        """Points of the sampled universe of variable ``name``."""
        var = self.inputs.get(name) or self.outputs[name]
        return var.resolution or self.inference.resolution

    def sampled(self, name: str) -> np.ndarray:
        """The sampled universe of variable ``name``."""
        var = self.inputs.get(name) or self.outputs[name]
        return universe(var.universe[0], var.universe[1], self.resolution(name))

    def clause(self, input_name: str, text: str) -> Clause:
        """The parsed clause ``text`` of an if on ``input_name``."""
        return parse_clause(text, self.inputs[input_name].terms)


def _term_problems(kind: str, name: str, var: Variable, system: str, res: int) -> Iterable[tuple[str, str]]:
    lo, hi = var.universe
    u = universe(lo, hi, res)
    for tname, term in var.terms.items():
        loc = f"{kind}.{name}.terms.{tname}"
        if term.shape in CONSEQUENTS:
            if kind == "inputs" or system == "mamdani":
                yield loc, (f"{term.shape} is a Sugeno consequent; " + ("an input needs a membership shape" if kind == "inputs"
                            else "set type = \"sugeno\" or give the output membership shapes"))
            continue
        if kind == "outputs" and system == "sugeno":
            yield loc, f"a Sugeno output takes constant [z] or linear [p1, ..., pn, c] terms, not {term.shape}"
            continue
        mf = sample(term.shape, term.params, u)
        if not np.any(mf > 0):
            yield loc, (f"{term.shape} {term.params} is empty (zero everywhere) on the sampled universe "
                        f"[{lo:g}, {hi:g}] ({res} points)")
        elif mf.min() < -1e-12 or mf.max() > 1.0 + 1e-12:
            yield loc, f"{term.shape} {term.params} leaves [0, 1] on the universe (min {mf.min():.3g}, max {mf.max():.3g})"


def _clause_problem(name: str, text: str, own: Mapping[str, Variable], other: Mapping[str, Variable], kind: str) -> str:
    """What is wrong with one clause on ``name`` (an input for an if, an output for a then)."""
    if name in other:
        what = "a rule's if clauses can only read inputs" if kind == "input" else "a rule can only conclude on outputs"
        return f"'{name}' is an {'output' if kind == 'input' else 'input'}; {what} ({', '.join(own)})"
    if name not in own:
        return f"unknown {kind} '{name}'{did_you_mean(name, own)}; {kind}s: {', '.join(own)}"
    terms = own[name].terms
    clause = parse_clause(text, terms)
    if clause.term not in terms:
        hint = f" (hedges: {', '.join(HEDGES)})" if len(text.split()) > 1 else ""
        return (f"unknown term '{clause.term}' of {kind} '{name}'{did_you_mean(clause.term, terms)}; "
                f"terms: {', '.join(terms)}{hint}")
    if kind == "output" and clause.hedges:
        return f"a consequent takes no hedge ('{text}'); write the term name alone"
    return ""


def cross_problems(system: str, inference: Inference | None, inputs: Mapping[str, Variable], outputs: Mapping[str, Variable],
                   rules: list[Rule | None], skip: frozenset[str] = frozenset()) -> list[tuple[str, str]]:
    """Every error between the parts of a rule base, as (location, message): terms empty on their
    sampled universe, consequent kinds that do not fit the system type, clauses naming unknown
    variables or terms, contradictory rules, repeated labels. Parts that failed their own
    validation are left out (``None`` rules; variable names in ``skip``)."""
    out: list[tuple[str, str]] = []
    default_res = inference.resolution if inference else 201
    for kind, group in (("inputs", inputs), ("outputs", outputs)):
        for name, var in group.items():
            out += _term_problems(kind, name, var, system, var.resolution or default_res)
    for name in sorted(set(inputs) & set(outputs)):
        out.append((f"outputs.{name}", f"'{name}' is both an input and an output"))
    if inference is not None and inference.defuzzification is not None:
        valid = SUGENO_METHODS if system == "sugeno" else MAMDANI_DEFUZZIFIERS
        if inference.defuzzification not in valid:
            out.append(("inference.defuzzification", f"'{inference.defuzzification}' is not a {system} method; "
                                                      f"valid: {', '.join(valid)}"))
    if system == "sugeno":
        for name, var in outputs.items():
            for tname, term in var.terms.items():
                if term.shape == "linear" and len(term.params) != len(inputs) + 1:
                    out.append((f"outputs.{name}.terms.{tname}.params",
                                f"linear takes {len(inputs) + 1} parameters (one per input: {', '.join(inputs)}; "
                                f"then the constant), got {len(term.params)}"))
    seen: dict[tuple[object, ...], int] = {}
    labels: dict[str, int] = {}
    for i, rule in enumerate(rules):
        if rule is None:
            continue
        loc = f"rules[{i}]"
        bad = False
        for name, text in rule.if_.items():
            msg = "" if name in skip else _clause_problem(name, text, inputs, outputs, "input")
            if msg:
                out.append((f"{loc}.if.{name}", msg))
                bad = True
        for name, then_term in rule.then.items():
            msg = "" if name in skip else _clause_problem(name, then_term, outputs, inputs, "output")
            if msg:
                out.append((f"{loc}.then.{name}", msg))
                bad = True
        label = rule.label or f"rule_{i + 1}"
        if label in labels:
            out.append((f"{loc}.label", f"label '{label}' is already used by rules[{labels[label]}]"))
        labels.setdefault(label, i)
        if bad or skip:
            continue
        cond = tuple(sorted((k, parse_clause(v, inputs[k].terms).text()) for k, v in rule.if_.items()))
        for name, then_term in rule.then.items():
            key = (cond, rule.join if len(rule.if_) > 1 else "", name)
            j = seen.setdefault(key, i)
            other = rules[j]
            if j != i and other is not None and other.then[name] != then_term:
                out.append((loc, f"contradicts rules[{j}]: same if clauses but {name} is {then_term} here and "
                                 f"{other.then[name]} there"))
    return out


def _salvage(data: dict[str, Any], source: str) -> list[Problem]:
    """Cross-reference problems of the parts of ``data`` that validate on their own (used when
    the whole file did not validate, so schema errors never hide them)."""
    def part(model: type[Definition], value: Any) -> Any:
        try:
            return model.model_validate(value)
        except ValidationError:   # the schema errors of this part are already reported
            return None

    groups: dict[str, dict[str, Variable]] = {}
    skip: set[str] = set()
    for kind, model in (("inputs", Input), ("outputs", Output)):
        raw = data.get(kind)
        groups[kind] = {}
        for name, value in (raw.items() if isinstance(raw, dict) else ()):
            var = part(model, value)
            if var is None or name_problem(str(name)):
                skip.add(str(name))
            else:
                groups[kind][str(name)] = var
    raw_rules = data.get("rules")
    rules = [part(Rule, r) for r in raw_rules] if isinstance(raw_rules, list) else []
    inference = part(Inference, data.get("inference", {}))
    system = str(data["type"]) if data.get("type") in ("mamdani", "sugeno") else "mamdani"
    return [Problem(source, where, msg) for where, msg in
            cross_problems(system, inference, groups["inputs"], groups["outputs"], rules, frozenset(skip))]


def from_data(data: Any, source: str, cls: type[RuleBase] = RuleBase) -> RuleBase:
    """Validate plain data (a parsed TOML file, in today's form) as ``cls``: every problem of the
    file at once, each located in ``source``."""
    try:
        rb = validate(cls, data, source, context={"skip_cross": True})
    except InputError as exc:
        problems = list(exc.problems)
        if isinstance(data, dict):
            reported = {p.location for p in problems}
            problems += [p for p in _salvage(data, source) if p.location not in reported]
        raise InputError(problems) from None
    found = cross_problems(rb.type, rb.inference, dict(rb.inputs), dict(rb.outputs), list(rb.rules))
    if found:
        raise InputError([Problem(source, where, msg) for where, msg in found])
    return rb


def to_data(rb: RuleBase) -> dict[str, Any]:
    """The rule base as TOML-ready plain data (``None`` fields dropped, aliases used)."""
    return rb.model_dump(by_alias=True, exclude_none=True)


# -- deprecated entry points of the first form, for modules not yet moved to workbench.fuzzy.io --

def from_any_form(data: Any, source: str, cls: type[RuleBase] = RuleBase) -> tuple[RuleBase, bool]:
    """:func:`from_data` for data in either form: the rule base, and whether it was the old form
    (see :mod:`~workbench.fuzzy.legacy`). Problems of the moved keys come with all the others."""
    if not legacy.is_legacy(data):
        return from_data(data, source, cls), False
    data, problems = legacy.convert(data, source)
    try:
        rb = from_data(data, source, cls)
    except InputError as exc:
        problems += exc.problems
    if problems:
        raise InputError(problems)
    return rb, True


def loads(text: str, source: str = "rulebase") -> RuleBase:
    """Deprecated: use :func:`workbench.fuzzy.io.loads`. TOML text (either form) as a rule base."""
    return from_any_form(parse_toml(text, source), source)[0]


def load(path: Any) -> RuleBase:
    """Deprecated: use :func:`workbench.fuzzy.io.load`. A TOML rule-base file (either form)."""
    from workbench.files import read_toml

    return from_any_form(read_toml(path), str(path))[0]


def dumps(rb: RuleBase) -> str:
    """Deprecated: use :func:`workbench.fuzzy.io.dumps`. The rule base as TOML text (today's form)."""
    import tomli_w

    return tomli_w.dumps(to_data(rb))


__all__ = ["CONSEQUENTS", "Inference", "Input", "MAX_RESOLUTION", "MAX_RULES", "Output", "Rule", "RuleBase", "Term",
           "Variable", "cross_problems", "from_data", "name_problem", "to_data"]
