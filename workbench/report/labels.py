"""What a report calls each run, and the command line that reproduces it.

A run's *label* (the ``controller`` column of the CSVs, unique in a spec) is an identifier; its
*display name* is what tables, legends and sentences show. A fuzzy run's display name always
names its inference engine — "fuzzy (lookup table)", "fuzzy (scikit-fuzzy)" — because the two
engines give the same law at very different cost, and a timing or a verdict must say which one
it rests on. Every run also carries the ``workbench run`` command that reproduces it, printed
beside it in the report.
"""

from __future__ import annotations

import os
import shlex
from pathlib import Path
from typing import Any, Iterable, Mapping

#: Fuzzy engine name → what it is, in words (an unknown engine is shown by its name).
ENGINE_TITLES: dict[str, str] = {"fast": "lookup table", "skfuzzy": "scikit-fuzzy", "exact": "exact evaluator"}

#: The engine of a fuzzy controller whose options name none (``FuzzyOptions.engine``'s default).
DEFAULT_ENGINE = "fast"


def engine_of(ctype: str, options: Mapping[str, Any]) -> str | None:
    """The inference engine of a fuzzy run (None for other controller types)."""
    if ctype != "fuzzy":
        return None
    return str(options.get("engine") or DEFAULT_ENGINE)


def display_name(label: str, ctype: str, options: Mapping[str, Any]) -> str:
    """The name a report shows for a run.

    Examples
    --------
    >>> display_name("fuzzy_fast", "fuzzy", {"engine": "fast"})
    'fuzzy (lookup table)'
    >>> display_name("fuzzy_skfuzzy", "fuzzy", {"engine": "skfuzzy"})
    'fuzzy (scikit-fuzzy)'
    >>> display_name("tuned", "fuzzy", {})
    'tuned (fuzzy, lookup table)'
    >>> display_name("mpc", "mpc", {})
    'mpc'
    """
    engine = engine_of(ctype, options)
    if engine is None:
        return label
    title = ENGINE_TITLES.get(engine, engine)
    if title in label:
        return label
    base = label[: -len(engine) - 1] if label.endswith(f"_{engine}") else label
    return f"{base} ({title})" if base == "fuzzy" else f"{base} (fuzzy, {title})"


def display_names(runs: Iterable[Any]) -> dict[str, str]:
    """Label → display name of planned runs (``label``, ``spec.type``, ``options``); two runs
    that would show the same name show their labels beside it."""
    first: dict[str, str] = {}
    for r in runs:
        first.setdefault(r.label, display_name(r.label, r.spec.type, r.options))
    shown = list(first.values())
    return {label: name if shown.count(name) == 1 else f"{name} [{label}]" for label, name in first.items()}


def _shown_path(path: str | Path) -> str:
    """A path as a user would type it from the current folder (relative when it lies below it)."""
    p = Path(path).resolve()
    try:
        return os.path.relpath(p) if p.is_relative_to(Path.cwd()) else str(p)
    except ValueError:
        return str(p)


def _toml_value(value: Any) -> str:
    """A ``--set`` value that :func:`workbench.cli.options.parse_value` reads back as ``value``.

    Examples
    --------
    >>> _toml_value(True), _toml_value(2.5), _toml_value("paper_eq19"), _toml_value([1, 40, 0.1])
    ('true', '2.5', 'paper_eq19', '[1, 40, 0.1]')
    """
    import json

    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        import tomllib

        try:
            tomllib.loads(f"v = {value}")
        except tomllib.TOMLDecodeError:
            return value          # read back as the raw text
        return json.dumps(value)  # would parse as something else: quote it
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return json.dumps(value)


def command(scenario: str | Path, ctype: str, options: Mapping[str, Any]) -> str:
    """The ``workbench run`` command that simulates this controller on this scenario.

    Examples
    --------
    >>> command("/nowhere/paper.toml", "mpc", {"feedforward": "paper_eq19"})
    'workbench run /nowhere/paper.toml --controller mpc --set mpc.feedforward=paper_eq19'
    """
    args = ["workbench", "run", _shown_path(scenario), "--controller", ctype]
    for key, value in sorted(options.items()):
        if key == "rulebase" and ctype == "fuzzy":
            args += ["--rulebase", _shown_path(value)]
        elif key == "engine" and ctype == "fuzzy":
            args += ["--engine", str(value)]
        elif key == "settings" and ctype.startswith("mpc"):
            args += ["--mpc", _shown_path(value)]
        elif isinstance(value, Mapping):
            for k, v in sorted(value.items()):
                args += ["--set", f"{ctype}.{key}.{k}={_toml_value(v)}"]
        else:
            args += ["--set", f"{ctype}.{key}={_toml_value(value)}"]
    return " ".join(shlex.quote(a) for a in args)


def seconds(value: float) -> str:
    """A duration in the unit that keeps three significant digits readable.

    Examples
    --------
    >>> seconds(6.76e-6), seconds(2.41e-4), seconds(7.09e-3), seconds(1.5)
    ('6.76 µs', '241 µs', '7.09 ms', '1.5 s')
    """
    if value < 1e-3:
        return f"{value * 1e6:.3g} µs"
    if value < 1.0:
        return f"{value * 1e3:.3g} ms"
    return f"{value:.3g} s"
