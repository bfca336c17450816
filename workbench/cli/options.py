"""Parsing helpers shared by commands: ``--set NAME.KEY=VALUE`` controller options, and
``--controller NAME...`` taking several names after one option.

No controller is named here: ``--rulebase`` and ``--mpc`` set the option of each named
controller that reads a file of that kind, ``--engine`` its engine option, as the controller
registry (:mod:`workbench.controllers.registry`) says."""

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


def split_key(key: str) -> tuple[str, str]:
    """``"kanayama.kx"`` → ``("kanayama", "kx")``; a plug-in named ``package.module:factory``
    keeps its dots: ``"pkg.laws:make.gain"`` → ``("pkg.laws:make", "gain")``.

    Examples
    --------
    >>> split_key("mpc.qp.max_iter"), split_key("pkg.laws:make.gain"), split_key("kanayama")
    (('mpc', 'qp.max_iter'), ('pkg.laws:make', 'gain'), ('kanayama', ''))
    """
    colon = key.find(":")
    dot = key.find(".", colon + 1 if colon >= 0 else 0)
    return (key, "") if dot < 0 else (key[:dot], key[dot + 1:])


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
        name, option = split_key(key.strip())
        if not sep or not option:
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


#: A controller name: a registry name, or a plug-in's ``package.module:factory``.
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*((\.[A-Za-z_][A-Za-z0-9_]*)*:[A-Za-z_][A-Za-z0-9_.]*)?$")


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
    >>> expand_names(["-c", "lqr", "my_pkg.laws:make"])
    ['-c', 'lqr', '-c', 'my_pkg.laws:make']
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

    from workbench.controllers.registry import CONTROLLERS

    def decorate(f: F) -> F:
        for option in reversed([
            click.option("--controller", "-c", "controllers", multiple=True, metavar="NAME...",
                         help=f"Controllers: {', '.join(CONTROLLERS)}, an installed plug-in's name, or "
                              f"package.module:factory; several after one option (--controller mpc kanayama) "
                              f"or the option repeated. Default: {default}."),
            click.option("--set", "sets", multiple=True, metavar="CONTROLLER.KEY=VALUE",
                         help="Controller option, e.g. kanayama.kx=2 (repeatable)."),
            click.option("--rulebase", type=click.Path(path_type=Path), default=None,
                         help="Rule base of every named controller that reads one (the fuzzy controller; "
                              "default rulebases/paper.toml)."),
            click.option("--engine", default=None, metavar="NAME",
                         help="Engine of every named controller that has one (fuzzy: fast = the verified lookup "
                              "tables (default), exact, skfuzzy = scikit-fuzzy itself)."),
            click.option("--mpc", "mpc_settings", type=click.Path(path_type=Path), default=None,
                         help="MPC settings TOML of every named controller that reads one (mpc, mpc_qp, lqr; "
                              "default: the documented defaults)."),
        ]):
            f = option(f)
        return f

    return decorate


#: The CLI's file options → the kind of file they name (:class:`~workbench.controllers.registry.FileOption`).
FILE_FLAGS = {"--rulebase": "rulebase", "--mpc": "mpc"}


def gather_options(controllers: tuple[str, ...], default: str, sets: tuple[str, ...], rulebase: Path | None,
                   engine: str | None, mpc_settings: Path | None) -> tuple[list[str], dict[str, dict[str, Any]]]:
    """Controller names (default ``default``) and their options from the shared CLI options
    (a :class:`~workbench.errors.Pending` carrying the ``--set`` items that could not be read,
    and a flag that none of the named controllers takes). Unknown names are left for the
    builder to report, with everything else."""
    from workbench.controllers.registry import get
    from workbench.errors import InputError

    names = list(dict.fromkeys(controllers or (default,)))
    options = parse_sets(sets, names)
    flags = {"--rulebase": rulebase, "--mpc": mpc_settings, "--engine": engine}
    used = {flag: False for flag, value in flags.items() if value is not None}
    for name in names:
        try:
            ctype = get(name)
        except InputError:
            used = dict.fromkeys(used, True)   # an unknown name is reported by the builder; say nothing more
            continue
        for flag, kind in FILE_FLAGS.items():
            key = ctype.file_option(kind)
            if flags[flag] is not None and key is not None:
                options.setdefault(name, {})[key] = str(flags[flag])
                used[flag] = True
        if engine is not None and ctype.engine is not None:
            options.setdefault(name, {})[ctype.engine] = engine
            used["--engine"] = True
    for flag, ok in used.items():
        if not ok:
            options.problems.append(Problem(f"argument {flag}", str(flags[flag]),
                                            f"none of the controllers ({', '.join(names)}) takes it"))
    return names, options
