"""Typed, located errors for everything a user supplies.

A :class:`Problem` is one readable line: where (file and key, or line) and what. Loading code
collects every problem of a file and raises one :class:`InputError` holding all of them; the
CLI prints one line per problem and exits with status 2.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Iterable, Sequence


@dataclass(frozen=True)
class Problem:
    """One located problem in a user's input.

    Parameters
    ----------
    source : str
        The file (or ``"argument --name"``) the problem is in.
    location : str
        Dotted key path (``trajectory.name``), ``line 3, column 5``, or ``""``.
    message : str
        What is wrong, in words the user can act on.
    severity : str
        ``"error"`` stops a run; ``"warning"`` is reported and the run goes on.

    Examples
    --------
    >>> str(Problem("scenarios/a.toml", "simulation.ts", "must be > 0, got -1"))
    'scenarios/a.toml: simulation.ts: must be > 0, got -1'
    """

    source: str
    location: str
    message: str
    severity: str = "error"

    def __str__(self) -> str:
        where = f"{self.source}: {self.location}: " if self.location else f"{self.source}: "
        prefix = "warning: " if self.severity == "warning" else ""
        return f"{where}{prefix}{self.message}"


class WorkbenchError(Exception):
    """Base class of the workbench's own exceptions."""


class InputError(WorkbenchError, ValueError):
    """One or more problems in user input; ``str()`` gives one line per problem."""

    def __init__(self, problems: Sequence[Problem] | Problem | str):
        if isinstance(problems, str):
            problems = [Problem("input", "", problems)]
        elif isinstance(problems, Problem):
            problems = [problems]
        self.problems: list[Problem] = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class SimulationError(WorkbenchError, RuntimeError):
    """A run that could not finish (NaN state, no fuzzy rule fired under policy "error")."""


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """A ``" (did you mean 'x'?)"`` suffix, or ``""`` when nothing is close.

    Examples
    --------
    >>> did_you_mean("tss", ["ts", "duration"])
    " (did you mean 'ts'?)"
    >>> did_you_mean("zzz", ["ts"])
    ''
    """
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> str:
    """Message for an unknown registry name, listing the valid ones.

    Examples
    --------
    >>> unknown_name("trajectory", "circel", ["circle", "line"])
    "unknown trajectory 'circel' (did you mean 'circle'?); valid: circle, line"
    """
    valid = sorted(valid)
    return f"unknown {kind} '{name}'{did_you_mean(name, valid)}; valid: {', '.join(valid)}"
