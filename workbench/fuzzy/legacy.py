"""The first rule-base form, where each variable carried its robot binding, read into today's.

Until version 0.1 a rule file named the controller signal of every input (``signal``) and the
command of every output (``command``, ``mode``, ``default``) inside the variables, and the
no-rule-fired policy inside ``[inference]``. Today a fuzzy system is free-standing and the
binding is its own optional ``[binding]`` table (see :mod:`workbench.controllers.binding`). This
module recognises the old form, checks the keys it moves against the old form's fixed
vocabulary (so old files keep their old located messages), and moves them::

    inputs.X.signal = S                ->  binding.inputs.X = S
    outputs.Y.command/mode/default     ->  binding.outputs.Y = { command, mode, default }
    inference.no_rule_fired = P        ->  binding.no_rule_fired = P

It works on plain data only (no models), so the file format can use it without importing
anything above it. ``workbench migrate FILE`` rewrites a file the same way, keeping its
comments (:func:`workbench.fuzzy.io.migrate`).
"""

from __future__ import annotations

import copy
from typing import Any, Literal

from pydantic import Field

from workbench.errors import InputError, Problem
from workbench.files import Definition, validate

#: The old form's signals: fixed forever (new signals go into the binding, not the old form).
LEGACY_SIGNALS = ("range_error", "heading_error", "e1", "e2", "e3", "v_ref", "omega_ref")
LegacySignal = Literal["range_error", "heading_error", "e1", "e2", "e3", "v_ref", "omega_ref"]
#: keys of a variable that belong to the binding in the old form.
INPUT_KEYS = ("signal",)
OUTPUT_KEYS = ("command", "mode", "default")


class LegacyFormWarning(FutureWarning):
    """A file in the old rule-base form was read (it still works; ``workbench migrate`` updates it)."""


class _OldInput(Definition):
    signal: LegacySignal = Field(description="controller signal read by this input")


class _OldOutput(Definition):
    command: Literal["v", "omega"]
    mode: Literal["command", "correction"] = "command"
    default: float | None = None


class _OldInference(Definition):
    no_rule_fired: Literal["error", "hold", "default"] = "hold"


def is_legacy(data: Any) -> bool:
    """Whether rule-base data is in the old form (a binding key inside a variable or ``[inference]``).

    Examples
    --------
    >>> is_legacy({"inputs": {"e": {"signal": "e1"}}}), is_legacy({"inputs": {"e": {}}, "binding": {}})
    (True, False)
    """
    if not isinstance(data, dict):
        return False

    def tables(key: str) -> list[dict[str, Any]]:
        group = data.get(key)
        return [v for v in group.values() if isinstance(v, dict)] if isinstance(group, dict) else []

    inference = data.get("inference")
    return (any(k in v for v in tables("inputs") for k in INPUT_KEYS)
            or any(k in v for v in tables("outputs") for k in OUTPUT_KEYS)
            or (isinstance(inference, dict) and "no_rule_fired" in inference))


def _checked(model: type[Definition], data: dict[str, Any], where: str, source: str) -> list[Problem]:
    try:
        validate(model, data, source)
    except InputError as exc:
        return [Problem(p.source, f"{where}.{p.location}" if p.location else where, p.message) for p in exc.problems]
    return []


def convert(data: dict[str, Any], source: str) -> tuple[dict[str, Any], list[Problem]]:
    """Old-form ``data`` as new-form data with a ``binding`` table, and the problems of the keys it
    moved (located where they are in the old file). ``data`` is not changed."""
    new = copy.deepcopy(data)
    problems: list[Problem] = []
    if "binding" in new:
        problems.append(Problem(source, "binding", "this file mixes the old form (signal/command inside the "
                                                   "variables) with a [binding] table; keep one (workbench migrate "
                                                   "FILE moves the old keys)"))
    binding: dict[str, Any] = {"inputs": {}, "outputs": {}}
    for group, keys, model in (("inputs", INPUT_KEYS, _OldInput), ("outputs", OUTPUT_KEYS, _OldOutput)):
        variables = new.get(group)
        if not isinstance(variables, dict):
            continue
        for name, var in variables.items():
            if not isinstance(var, dict):
                continue
            moved = {k: var.pop(k) for k in keys if k in var}
            problems += _checked(model, moved, f"{group}.{name}", source)
            if group == "inputs":
                binding["inputs"][name] = moved.get("signal")
            else:
                binding["outputs"][name] = moved
    inference = new.get("inference")
    if isinstance(inference, dict) and "no_rule_fired" in inference:
        policy = inference.pop("no_rule_fired")
        problems += _checked(_OldInference, {"no_rule_fired": policy}, "inference", source)
        binding["no_rule_fired"] = policy
    new["binding"] = binding
    return new, problems


def note(source: str) -> str:
    """The one-line deprecation note for an old-form file."""
    return (f"{source}: old rule-base form (signal/command inside the variables); it still loads, but "
            f"`workbench migrate {source}` moves them into a [binding] table, keeping your comments")


#: the first ``.fis`` convention: variables named like a signal or command bind by their name.
BY_NAME_OUTPUTS = {"v": ("v", "command"), "omega": ("omega", "command"), "dv": ("v", "correction"),
                   "domega": ("omega", "correction")}


def by_name(inputs: list[str], outputs: list[str]) -> dict[str, Any] | None:
    """The binding by names (inputs named like signals, outputs v, omega, dv, domega) when every
    variable's name allows it, else None: how ``.fis`` files were bound before ``[binding]``.

    Examples
    --------
    >>> by_name(["e3"], ["domega"])
    {'inputs': {'e3': 'e3'}, 'outputs': {'domega': {'command': 'omega', 'mode': 'correction'}}}
    >>> by_name(["service"], ["tip"]) is None
    True
    """
    if not all(n in LEGACY_SIGNALS for n in inputs) or not all(n in BY_NAME_OUTPUTS for n in outputs):
        return None
    return {"inputs": {n: n for n in inputs},
            "outputs": {n: {"command": BY_NAME_OUTPUTS[n][0], "mode": BY_NAME_OUTPUTS[n][1]} for n in outputs}}
