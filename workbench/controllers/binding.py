"""How a free-standing fuzzy system drives the robot: the ``[binding]`` table of a rule file.

The fuzzy layer (:mod:`workbench.fuzzy`) knows nothing of the robot; a rule file that should
drive it says how, in its own optional table::

    [binding]
    no_rule_fired = "hold"                    # error | hold | default
    inputs = { range_error = "range_error", heading_error = "heading_error" }   # input → signal
    [binding.outputs]
    v = { command = "v", mode = "command", default = 0.0 }                      # output → command
    omega = { command = "omega", mode = "command", default = 0.0 }

Signals (paper symbols in brackets): ``range_error`` (ε_b, Eq. 13) [m], ``heading_error`` (ε_ϑ,
Eq. 14) [rad], ``e1``, ``e2`` (position error in the robot frame) [m], ``e3`` (θ_r − θ) [rad],
``v_ref`` (S_r) [m/s], ``omega_ref`` (Ω_r) [rad/s]. ``heading_error`` and ``e3`` are angles
(:data:`ANGLES`): ``workbench eval`` wraps them to (−π, π] as the controller sees them. Each
output drives ``v`` [m/s] or ``omega`` [rad/s], as the command itself (``mode = "command"``) or as
a correction added to the feedforward (``"correction"``: v = v_ref·cos e3 + Δv, ω = ω_ref + Δω);
a command no output drives is the feedforward alone. ``default`` is the value used when no rule
of that output fires under ``no_rule_fired = "default"``.

A system without ``[binding]`` whose inputs are all named like signals and whose outputs are all
``v``, ``omega``, ``dv`` or ``domega`` binds by those names (how ``.fis`` files written for the
workbench have always bound). Any other unbound system is refused by ``run --controller fuzzy``
with a message saying which binding is missing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field

from workbench.errors import InputError, Problem, did_you_mean
from workbench.files import Definition, validate
from workbench.fuzzy.legacy import LEGACY_SIGNALS, LegacySignal, by_name

#: signals a fuzzy input can read (the first rule-file form's list, see workbench.fuzzy.legacy).
SIGNALS = LEGACY_SIGNALS
#: signals that are angles [rad], wrapped to (−π, π].
ANGLES = ("heading_error", "e3")
COMMANDS = ("v", "omega")


class OutputBinding(Definition):
    """Which command an output drives, how, and its no-rule-fired default."""

    command: Literal["v", "omega"] = Field(description="command driven by this output: v [m/s] or omega [rad/s]")
    mode: Literal["command", "correction"] = Field(
        "command", description="command: the output is the command; correction: added to the feedforward "
                               "(v_ref·cos e3 for v, omega_ref for omega)")
    default: float | None = Field(None, description="value used when no rule fires and no_rule_fired = 'default'")


class Binding(Definition):
    """The robot binding of a fuzzy system (every input and every output bound)."""

    inputs: dict[str, LegacySignal] = Field(description="input name → controller signal")
    outputs: dict[str, OutputBinding] = Field(description="output name → command it drives")
    no_rule_fired: Literal["error", "hold", "default"] = Field(
        "hold", description="when no rule fires for an output: stop the run, hold the previous command, "
                            "or use the output's default")


def _unbound(rb: Any, source: str) -> InputError:
    ins, outs = ", ".join(rb.inputs), ", ".join(rb.outputs)
    return InputError(Problem(source, "binding", (
        f"this fuzzy system is not bound to the robot: add a [binding] table with binding.inputs (each of {ins} → a "
        f"signal: {', '.join(SIGNALS)}) and binding.outputs (each of {outs} → {{ command = \"v\" | \"omega\", mode = "
        "\"command\" | \"correction\" }}); see docs/rulebases.md")))


def binding_problems(rb: Any, binding: Binding, source: str, policy: str | None = None) -> list[Problem]:
    """Errors and warnings of a binding against its rule base (every input and output bound once,
    one output per command, defaults where the policy needs them)."""
    out = []
    for group, bound, kind in (("inputs", binding.inputs, "input"), ("outputs", binding.outputs, "output")):
        names = getattr(rb, group)
        for name in bound:
            if name not in names:
                out.append(Problem(source, f"binding.{group}.{name}", f"unknown {kind} '{name}'{did_you_mean(name, names)}; "
                                                                      f"{kind}s: {', '.join(names)}"))
        for name in names:
            if name not in bound:
                out.append(Problem(source, f"binding.{group}.{name}", f"{kind} '{name}' is not bound: add binding.{group}."
                                   + (f"{name} = one of {', '.join(SIGNALS)}" if kind == "input" else
                                      f"{name} = {{ command = \"v\" | \"omega\" }}")))
    driven: dict[str, str] = {}
    policy = policy or binding.no_rule_fired
    for name, ob in binding.outputs.items():
        if ob.command in driven:
            out.append(Problem(source, f"binding.outputs.{name}.command", f"command '{ob.command}' is already driven by "
                                                                          f"output '{driven[ob.command]}'"))
        driven.setdefault(ob.command, name)
        if policy == "default" and ob.default is None:
            out.append(Problem(source, f"binding.outputs.{name}.default", "required when no_rule_fired = 'default'"))
        var = rb.outputs.get(name)
        if var is not None and ob.default is not None and not var.universe[0] <= ob.default <= var.universe[1]:
            out.append(Problem(source, f"binding.outputs.{name}.default", f"{ob.default:g} is outside the universe "
                                                                          f"[{var.universe[0]:g}, {var.universe[1]:g}]",
                               "warning"))
    return out


def bind(rb: Any, source: str, policy: str | None = None) -> Binding:
    """The validated binding of rule base ``rb``: its ``[binding]`` table, else the binding by
    names; a located error says what is missing or wrong (all problems at once)."""
    data = rb.binding if rb.binding is not None else by_name(list(rb.inputs), list(rb.outputs))
    if data is None:
        raise _unbound(rb, source)
    try:
        binding = validate(Binding, data, source)
    except InputError as exc:
        raise InputError([Problem(p.source, f"binding.{p.location}" if p.location else "binding", p.message)
                          for p in exc.problems]) from None
    errors = [p for p in binding_problems(rb, binding, source, policy) if p.severity == "error"]
    if errors:
        raise InputError(errors)
    return binding


def angle_inputs(rb: Any, source: str = "rulebase") -> list[str]:
    """Inputs of ``rb`` bound to an angle signal (empty when the system is not bound)."""
    try:
        binding = bind(rb, source)
    except InputError:
        return []
    return [n for n, s in binding.inputs.items() if s in ANGLES]


def _schema_problems(data: Any, source: str) -> list[Problem]:
    try:
        validate(Binding, data, source)
    except InputError as exc:
        return [Problem(p.source, f"binding.{p.location}" if p.location else "binding", p.message) for p in exc.problems]
    return []


def check_file(path: Path) -> list[Problem]:
    """``workbench check`` for rule bases: the fuzzy system's errors and warnings, and its
    binding's when it has a ``[binding]`` table (the errors of both at once)."""
    import warnings

    from workbench.fuzzy.io import check_file as check_system, load, read_bytes
    from workbench.fuzzy.legacy import is_legacy

    try:
        found = check_system(path)
    except InputError as exc:
        problems = list(exc.problems)
        if path.suffix.lower() == ".toml":
            from workbench.files import parse_toml

            try:
                data = parse_toml(read_bytes(path), str(path))
            except (InputError, OSError):
                data = None
            if isinstance(data, dict) and isinstance(data.get("binding"), dict) and not is_legacy(data):
                problems += _schema_problems(data["binding"], str(path))
        raise InputError(problems) from None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rb = load(path)
    if rb.binding is None:
        return found
    binding = bind(rb, str(path))
    return found + [p for p in binding_problems(rb, binding, str(path)) if p.severity == "warning"]


SCHEMA_PATH = Path(__file__).resolve().parents[1] / "schemas" / "rulebase.schema.json"


def json_schema() -> dict[str, Any]:
    """The JSON Schema of rule files (for Taplo / Even Better TOML): the fuzzy system's model
    (:class:`workbench.fuzzy.definition.RuleBase`) with its ``binding`` typed as :class:`Binding`."""
    from workbench.fuzzy.definition import RuleBase

    schema = RuleBase.model_json_schema(by_alias=True, mode="validation")
    binding = Binding.model_json_schema(by_alias=True, mode="validation")
    schema.setdefault("$defs", {}).update(binding.pop("$defs", {}))
    schema["$defs"]["Binding"] = binding
    schema["properties"]["binding"] = {"$ref": "#/$defs/Binding", "description": "optional: how the robot's "
                                       "tracking controller reads and drives this system (docs/rulebases.md)"}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://wmr-workbench.example/schemas/rulebase.schema.json",
            "title": "WMR workbench fuzzy system",
            "description": "A Mamdani or Sugeno fuzzy system, optionally bound to the robot; see docs/rulebases.md",
            **schema}


def json_schema_text() -> str:
    """:func:`json_schema` as the exact text of ``workbench/schemas/rulebase.schema.json``."""
    import json

    return json.dumps(json_schema(), indent=2, sort_keys=True, ensure_ascii=False) + "\n"
