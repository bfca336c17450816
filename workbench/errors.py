"""Typed, located errors for everything a user supplies.

A :class:`Problem` is one readable line: where (file and key, or line) and what. Loading code
collects every problem of a file and raises one :class:`InputError` holding all of them; the
CLI prints one line per problem and exits with status 2.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

#: Longest piece of user text echoed in a message [characters]; longer text is cut with "…".
ECHO = 60
#: Longest message line printed for one problem [characters].
MAX_LINE = 2000


def printable(text: str) -> str:
    r"""``text`` with every character that is not printable (NUL, newlines, terminal escapes,
    other control and format characters) written as a Python escape, so a problem is always one
    safe line on a terminal.

    Examples
    --------
    >>> print(printable("pa\x00per\n\x1b[31m"))
    pa\x00per\n\x1b[31m
    >>> printable("range error ☃")
    'range error ☃'
    """
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def shorten(text: str, limit: int = ECHO) -> str:
    """``text`` cut to at most ``limit`` characters (plus "…"), control characters escaped.

    Examples
    --------
    >>> shorten("x" * 100, 10)
    'xxxxxxxxxx… (100 characters)'
    """
    cut = text if len(text) <= limit else f"{text[:limit]}… ({len(text)} characters)"
    return printable(cut)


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
        source, location = printable(self.source), printable(self.location)
        where = f"{source}: {location}: " if location else f"{source}: "
        prefix = "warning: " if self.severity == "warning" else ""
        message = printable(self.message)
        if len(message) > MAX_LINE:
            message = f"{message[:MAX_LINE]}… (message cut at {MAX_LINE} characters)"
        return f"{where}{prefix}{message}"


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


class FileRefused(InputError):
    """A user file that :func:`workbench.files.read_user_file` did not read, and why
    (``reason``: ``missing``, ``folder``, ``not_regular``, ``too_large`` or ``unreadable``;
    ``size`` in bytes if known)."""

    def __init__(self, problem: Problem, reason: str, size: int | None = None):
        super().__init__(problem)
        self.reason, self.size = reason, size


class Pending(dict[str, Any]):
    """A mapping read from user input together with the problems of the parts that could not be
    read (``--set`` items without ``=``, say). Whoever uses it reports those problems with the
    ones it finds itself (the values that were read), so one problem never hides another. It is
    true while it holds anything, problems included.

    Examples
    --------
    >>> opts = Pending({"kanayama": {"kx": -1.0}}, [Problem("argument --set", "kx", "expected KEY=VALUE")])
    >>> bool(Pending({}, opts.problems)), [str(p) for p in pending(opts)]
    (True, ['argument --set: kx: expected KEY=VALUE'])
    """

    def __init__(self, data: dict[str, Any] | None = None, problems: Sequence[Problem] = ()):
        super().__init__(data or {})
        self.problems: list[Problem] = list(problems)

    def __bool__(self) -> bool:
        return bool(len(self)) or bool(self.problems)


def pending(value: Any) -> list[Problem]:
    """The problems a :class:`Pending` value carries ([] for anything else)."""
    return list(value.problems) if isinstance(value, Pending) else []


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
    if len(word) > 2 * ECHO:   # no name that long exists; difflib would take quadratic time
        return ""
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
    return f"unknown {kind} '{shorten(str(name))}'{did_you_mean(str(name), valid)}; valid: {', '.join(valid)}"
