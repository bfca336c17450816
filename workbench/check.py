"""``workbench check``: validate any user file by its kind, reporting every problem at once.

Kinds are recognised by their top-level keys (or extension, for MATLAB ``.fis``); each kind names
the function that checks it. A checker raises :class:`~workbench.errors.InputError` for errors
and returns a list of warnings.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Callable

from workbench.errors import InputError, Problem
from workbench.files import read_toml

#: kind → (top-level keys that identify it, "module:function" that checks it).
KINDS: dict[str, tuple[tuple[str, ...], str]] = {
    "scenario": (("trajectory",), "workbench.check:check_scenario"),
    "rulebase": (("inputs", "outputs", "rules"), "workbench.controllers.binding:check_file"),
    "mpc": (("horizon", "mpc"), "workbench.mpc.settings:check_file"),
    "report": (("report",), "workbench.report.spec:check_file"),
    "sweep": (("sweep",), "workbench.sweep.spec:check_file"),
    "exercise": (("exercise",), "workbench.exercise:check_file"),
}


def check_scenario(path: Path) -> list[Problem]:
    """Check a scenario file (see :mod:`workbench.scenario`)."""
    from workbench.scenario import load_scenario

    load_scenario(path)
    return []


def kind_of(path: Path) -> str:
    """The kind of a user file, from its extension or its top-level keys."""
    if path.suffix.lower() == ".fis":
        return "rulebase"
    data = read_toml(path)
    for kind, (keys, _) in KINDS.items():
        if any(k in data for k in keys):
            return kind
    raise InputError(Problem(str(path), "", "cannot tell what this file is: expected a scenario ([trajectory]), "
                                            "a rule base ([inputs], [outputs], [[rules]]) or an MPC settings file"))


def checker(kind: str) -> Callable[[Path], list[Problem]]:
    """The check function for ``kind``."""
    module, func = KINDS[kind][1].split(":")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError:
        raise InputError(Problem("workbench", "", f"checking {kind} files is not available in this version")) from None
    return getattr(mod, func)  # type: ignore[no-any-return]


def check_files(paths: list[Path]) -> tuple[list[tuple[Path, str, list[Problem]]], list[Problem]]:
    """Check every file; returns (per file: path, kind, warnings) and all errors of all files."""
    checked: list[tuple[Path, str, list[Problem]]] = []
    errors: list[Problem] = []
    for path in paths:
        try:
            kind = kind_of(path)
            checked.append((path, kind, checker(kind)(path)))
        except InputError as exc:
            errors.extend(p for p in exc.problems)
    return checked, errors
