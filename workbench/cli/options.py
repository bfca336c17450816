"""Parsing helpers shared by commands: ``--set NAME.KEY=VALUE`` controller options, and
``--controller NAME...`` taking several names after one option."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any, Callable, TypeVar

from workbench.errors import Pending, Problem

F = TypeVar("F", bound=Callable[..., Any])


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


def parse_sets(items: tuple[str, ...], controllers: list[str]) -> Pending:
    """``("kanayama.kx=2", ...)`` → ``{"kanayama": {"kx": 2.0}}``. An item that cannot be read is
    a problem the result carries (:class:`~workbench.errors.Pending`): the controllers validate
    the items that could be read, and both are reported together.

    Examples
    --------
    >>> opts = parse_sets(("kanayama.kx=2", "kanayama", "samson.g=1"), ["kanayama"])
    >>> dict(opts), [p.location for p in opts.problems]
    ({'kanayama': {'kx': 2}}, ['kanayama', 'samson.g=1'])
    """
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
    return Pending(out, problems)


_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def expand_names(args: list[str], options: tuple[str, ...] = ("--controller", "-c")) -> list[str]:
    """``--controller a b c`` → ``--controller a --controller b --controller c``: after one of
    ``options``, every following argument that looks like a name (letters, digits, ``_``; not
    an existing file or folder) is one more value. ``--`` ends it, as does anything else.

    Examples
    --------
    >>> expand_names(["s.toml", "--controller", "mpc", "kanayama", "--out", "x"])
    ['s.toml', '--controller', 'mpc', '--controller', 'kanayama', '--out', 'x']
    >>> expand_names(["-c", "mpc", "scenarios/paper.toml"])
    ['-c', 'mpc', 'scenarios/paper.toml']
    """
    out: list[str] = []
    i = 0
    while i < len(args):
        a = args[i]
        out.append(a)
        i += 1
        if a == "--":
            out.extend(args[i:])
            break
        if a in options and i < len(args):
            out.append(args[i])
            i += 1
            while i < len(args) and _NAME.match(args[i]) and not Path(args[i]).exists():
                out += [a, args[i]]
                i += 1
    return out


def names_command() -> type:
    """A click command class whose ``--controller`` takes several names (see :func:`expand_names`)."""
    import click

    class NamesCommand(click.Command):
        def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
            return super().parse_args(ctx, expand_names(list(args)))

    return NamesCommand


def controller_options(default: str) -> Callable[[F], F]:
    """Click options shared by the commands that build controllers: ``--controller`` (repeatable),
    ``--set``, ``--rulebase``, ``--engine`` and ``--mpc``."""
    import click

    def decorate(f: F) -> F:
        for option in reversed([
            click.option("--controller", "-c", "controllers", multiple=True, metavar="NAME...",
                         help=f"Controllers: kanayama, samson, fuzzy, mpc, mpc_qp; several after one option "
                              f"(--controller mpc kanayama) or the option repeated. Default: {default}."),
            click.option("--set", "sets", multiple=True, metavar="CONTROLLER.KEY=VALUE",
                         help="Controller option, e.g. kanayama.kx=2 (repeatable)."),
            click.option("--rulebase", type=click.Path(path_type=Path), default=None,
                         help="Rule base of the fuzzy controller (default rulebases/paper.toml)."),
            click.option("--engine", type=click.Choice(["fast", "skfuzzy"]), default=None,
                         help="Fuzzy inference engine: the verified fast evaluator (default) or scikit-fuzzy itself."),
            click.option("--mpc", "mpc_settings", type=click.Path(path_type=Path), default=None,
                         help="MPC settings TOML (default: the documented defaults)."),
        ]):
            f = option(f)
        return f

    return decorate


def gather_options(controllers: tuple[str, ...], default: str, sets: tuple[str, ...], rulebase: Path | None,
                   engine: str | None, mpc_settings: Path | None) -> tuple[list[str], dict[str, dict[str, Any]]]:
    """Controller names (default ``default``) and their options from the shared CLI options
    (a :class:`~workbench.errors.Pending` carrying the ``--set`` items that could not be read)."""
    names = list(dict.fromkeys(controllers or (default,)))
    options = parse_sets(sets, names)
    for name in names:
        if name == "fuzzy":
            if rulebase is not None:
                options.setdefault(name, {})["rulebase"] = str(rulebase)
            if engine is not None:
                options.setdefault(name, {})["engine"] = engine
        if name.startswith("mpc") and mpc_settings is not None:
            options.setdefault(name, {})["settings"] = str(mpc_settings)
    return names, options
