"""Parsing helpers shared by commands: ``--set NAME.KEY=VALUE`` controller options."""

from __future__ import annotations

import math
import tomllib
from typing import Any

from workbench.errors import InputError, Problem


def parse_value(text: str) -> Any:
    """A ``--set`` value as TOML would read it (number, bool, string, array), else the raw text.

    Examples
    --------
    >>> parse_value("2.5"), parse_value("true"), parse_value("[1, 2]"), parse_value("abc")
    (2.5, True, [1, 2], 'abc')
    """
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_sets(items: tuple[str, ...], controllers: list[str]) -> dict[str, dict[str, Any]]:
    """``("kanayama.kx=2", ...)`` → ``{"kanayama": {"kx": 2.0}}``; every problem reported at once."""
    out: dict[str, dict[str, Any]] = {}
    problems = []
    for item in items:
        key, sep, value = item.partition("=")
        name, dot, option = key.strip().partition(".")
        if not sep or not dot or not option:
            problems.append(Problem("argument --set", item, "expected CONTROLLER.KEY=VALUE, e.g. kanayama.kx=2"))
            continue
        if name not in controllers:
            problems.append(Problem("argument --set", item, f"controller '{name}' is not among --controller {', '.join(controllers)}"))
            continue
        parsed = parse_value(value.strip())
        if isinstance(parsed, float) and not math.isfinite(parsed):
            problems.append(Problem("argument --set", item, "value must be finite"))
            continue
        out.setdefault(name, {})[option.strip()] = parsed
    if problems:
        raise InputError(problems)
    return out
