"""The controller registry: every controller type the workbench can build, built in or plugged in.

A controller type is a :class:`ControllerType`: its name, its factory (``ControllerContext →
Controller``), its typed options (a pydantic model: what the options mean, their defaults and
units), which options name files (:class:`FileOption`: a rule base, MPC settings) and which option
chooses the engine. Nothing outside ``workbench/controllers/`` names a controller: the CLI, report
specs, sweeps, stability and grading ask this registry.

Where a name comes from, in this order:

1. the built-ins (:data:`CONTROLLERS`: kanayama, samson, fuzzy, mpc, mpc_qp, lqr);
2. the ``workbench.controllers`` entry-point group of an installed distribution: an entry point
   ``my_law = "my_package.module:factory"`` makes ``--controller my_law`` (or ``type = "my_law"``
   in a report spec) build it;
3. ``package.module:attribute`` written in place of a name (``--controller my_package.laws:make``):
   the module is imported by that name (it must be importable: installed, or on ``PYTHONPATH``).

An entry point or ``module:attribute`` names either a :class:`ControllerType` or a plain factory
function ``factory(ctx) -> controller``. A plug-in is checked where it is named: a module that
cannot be imported, a missing attribute, a factory that raises or returns something without
``step``/``reset``/``name``/``params``/``diagnostic_names``/``diagnostics``, and an exception inside
its ``step`` are each one located message (exit status 2 for the first four; the run fails with
its reason for the last), never a traceback. Importing names costs nothing until one is used.

Examples
--------
>>> get("kanayama").files, get("fuzzy").files["rulebase"].kind, get("fuzzy").engine
({}, 'rulebase', 'engine')
>>> get("kanayam")
Traceback (most recent call last):
...
workbench.errors.InputError: argument --controller: unknown controller 'kanayam' (did you mean 'kanayama'?); valid: fuzzy, kanayama, lqr, mpc, mpc_qp, samson (or a plug-in: package.module:factory)
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping

from workbench.controllers.base import Controller, ControllerContext, Factory
from workbench.errors import InputError, Problem, SimulationError, WorkbenchError, shorten, unknown_name

if TYPE_CHECKING:
    import importlib.metadata

    from workbench.robot import Pose
    from workbench.trajectory import RefPoint

#: The entry-point group a distribution registers its controllers in.
GROUP = "workbench.controllers"

#: Built-in name → ``"module:attribute"`` of its :class:`ControllerType` (or of a plain factory).
CONTROLLERS: dict[str, str] = {
    "kanayama": "workbench.controllers.classical:KANAYAMA",
    "samson": "workbench.controllers.classical:SAMSON",
    "fuzzy": "workbench.controllers.fuzzy:FUZZY",
    "mpc": "workbench.controllers.mpc:MPC_TYPE",
    "mpc_qp": "workbench.controllers.mpc:MPC_QP_TYPE",
    "lqr": "workbench.controllers.lqr:LQR_TYPE",
}

#: ``package.module:attribute`` (dotted names on both sides).
TARGET = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")

#: What every built controller must have (the :class:`~workbench.controllers.base.Controller` protocol).
REQUIRED = ("name", "params", "diagnostic_names", "diagnostics", "reset", "step")


@dataclass(frozen=True)
class FileOption:
    """An option whose value names a file the controller reads (or holds the object itself).

    ``kind`` is the kind of file (``"rulebase"``: a fuzzy system, ``.toml`` or ``.fis``;
    ``"mpc"``: an ``[mpc]`` settings file): the CLI's ``--rulebase`` and ``--mpc`` set the option of
    that kind, report specs resolve it relative to the spec, sweeps and grading ship its text to
    the workers, and the file's hash keys cached runs. ``default`` gives the file read when the
    option is not set (its hash must key the run too)."""

    kind: str
    default: Callable[[], Path] | None = None


@dataclass(frozen=True)
class ControllerType:
    """One controller family.

    Parameters
    ----------
    name : str
        The registry name (``--controller NAME``, ``type = "NAME"``).
    build : callable
        The factory: :class:`~workbench.controllers.base.ControllerContext` → controller.
    options : type of pydantic.BaseModel, optional
        The typed options (``--set NAME.KEY=VALUE``, ``[controllers.options]``): names, types,
        one documented default each. The factory validates ``ctx.options`` against it.
    files : mapping of str to FileOption
        The options that name files, by option name.
    engine : str, optional
        The option that chooses how the law is computed (the CLI's ``--engine``), not what it
        computes: runs differing only there are the same law (analysed once for stability).
    summary : str
        One line for listings.
    origin : str
        ``"built in"``, or where the plug-in came from.
    """

    name: str
    build: Factory
    options: type | None = None
    files: Mapping[str, FileOption] = field(default_factory=dict)
    engine: str | None = None
    summary: str = ""
    origin: str = "built in"

    @property
    def plugin(self) -> bool:
        """Whether this type came from outside the workbench."""
        return self.origin != "built in"

    def file_option(self, kind: str) -> str | None:
        """The option naming a file of ``kind`` (``"rulebase"``, ``"mpc"``), if the type has one."""
        return next((k for k, f in self.files.items() if f.kind == kind), None)

    def files_read(self, options: Mapping[str, Any]) -> dict[str, Path]:
        """Option → file this type reads with ``options`` (a set path, else the option's default;
        options holding an object in memory read no file)."""
        out: dict[str, Path] = {}
        for key, fo in self.files.items():
            value = options.get(key)
            if isinstance(value, (str, Path)):
                out[key] = Path(value)
            elif value is None and fo.default is not None:
                out[key] = fo.default()
        return out

    def law_options(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """``options`` without the engine option: what determines the law itself."""
        return {k: v for k, v in options.items() if k != self.engine}

    def fingerprint(self) -> str:
        """What identifies a plug-in's code, for cache keys (a report reruns a plug-in whose source
        changed): the sha256 of the file its factory is defined in, with its distribution's
        version when it has one; ``""`` for a built-in (the workbench's version covers those)."""
        if not self.plugin:
            return ""
        import inspect

        from workbench.files import sha256_file

        build = getattr(self.build, "__wrapped__", self.build)
        try:
            source = inspect.getsourcefile(build)
        except TypeError:
            source = None
        return sha256_file(source) if source and Path(source).is_file() else self.origin

    def option_names(self) -> list[str]:
        """Every option the type documents (typed options and file options)."""
        names = list(getattr(self.options, "model_fields", {}) or {})
        return list(dict.fromkeys([*self.files, *names]))


@functools.lru_cache(maxsize=1)
def entry_points() -> "dict[str, importlib.metadata.EntryPoint]":
    """The ``workbench.controllers`` entry points of the installed distributions, by name (read
    once per process; a built-in name cannot be taken, see :func:`conflicts`)."""
    from importlib.metadata import entry_points as installed

    out: dict[str, importlib.metadata.EntryPoint] = {}
    for ep in installed(group=GROUP):
        out.setdefault(ep.name, ep)
    return out


def conflicts() -> list[str]:
    """Entry points that would shadow a built-in name (ignored), as readable lines."""
    return [f"entry point '{n}' ({ep.value}) of {_dist(ep)} is ignored: '{n}' is a built-in controller"
            for n, ep in entry_points().items() if n in CONTROLLERS]


def _dist(ep: "importlib.metadata.EntryPoint") -> str:
    dist = getattr(ep, "dist", None)
    return f"distribution '{dist.name}'" if dist is not None else "an installed distribution"


def available() -> list[str]:
    """Names that can be given as ``--controller``: the built-ins whose module is installed and the
    installed entry points (a ``package.module:factory`` name is valid too, without being listed)."""
    out = [n for n, target in CONTROLLERS.items() if importlib.util.find_spec(target.split(":")[0]) is not None]
    return out + [n for n in entry_points() if n not in CONTROLLERS]


def get(name: str, source: str = "argument --controller", location: str = "") -> ControllerType:
    """The :class:`ControllerType` registered under ``name`` (built-in, entry point, or
    ``package.module:attribute``). Unknown names list the valid ones; a broken plug-in is one
    located problem (:class:`~workbench.errors.InputError`)."""
    if not isinstance(name, str):
        raise InputError(Problem(source, location, f"a controller name is text, got {type(name).__name__}"))
    if name in CONTROLLERS:
        return _load(name, CONTROLLERS[name], "built in", source, location)
    eps = entry_points()
    if name in eps:
        ep = eps[name]
        return _load(name, ep.value, f"entry point '{name}' = '{ep.value}' of {_dist(ep)}", source, location)
    if TARGET.match(name):
        return _load(name, name, f"plug-in {name}", source, location)
    hint = "; a plug-in is named package.module:factory" if ":" in name else " (or a plug-in: package.module:factory)"
    raise InputError(Problem(source, location, unknown_name("controller", name, available()) + hint))


def problem(name: Any, source: str, location: str) -> Problem | None:
    """The problem with controller name ``name`` (unknown, or a broken plug-in), else None: for
    the checks of specs and exercises, which report it with their other problems."""
    try:
        get(name, source, location)
    except InputError as exc:
        return exc.problems[0]
    return None


def factory(name: str, source: str = "argument --controller") -> Factory:
    """The factory of controller ``name`` (see :func:`get`); a plug-in's is guarded."""
    return get(name, source).build


def build(name: str, ctx: ControllerContext) -> Controller:
    """Build controller ``name`` for one run."""
    return factory(name)(ctx)


@functools.lru_cache(maxsize=256)
def _resolve(target: str) -> Any:
    """The object ``module:attribute`` names (cached: a plug-in module is imported once)."""
    module, _, attr = target.partition(":")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def _load(name: str, target: str, origin: str, source: str, location: str) -> ControllerType:
    builtin = origin == "built in"
    where = f"controller '{shorten(name)}'" + ("" if builtin or origin.startswith("plug-in") else f" ({origin})")
    try:
        obj = _resolve(target)
    except ModuleNotFoundError as exc:
        missing = exc.name or target.partition(":")[0]
        raise InputError(Problem(source, location, f"{where}: no module named '{missing}' (a plug-in's module must be "
                                                   "importable: install its package, or put its folder on PYTHONPATH)")) from None
    except AttributeError as exc:
        raise InputError(Problem(source, location, f"{where}: {exc}")) from None
    except Exception as exc:  # a plug-in module that fails on import: its error, located
        raise InputError(Problem(source, location, f"{where}: importing {target.partition(':')[0]} failed: "
                                                   f"{type(exc).__name__}: {shorten(str(exc), 300)}")) from None
    if isinstance(obj, ControllerType):
        ctype = replace(obj, name=name, origin=origin)
    elif callable(obj):
        ctype = ControllerType(name, obj, summary=(getattr(obj, "__doc__", None) or "").strip().split("\n")[0], origin=origin)
    else:
        raise InputError(Problem(source, location, f"{where}: {target} is a {type(obj).__name__}, neither a "
                                                   "ControllerType nor a factory function factory(ctx) -> controller"))
    return ctype if builtin else replace(ctype, build=_guarded(ctype, where))


def _guarded(ctype: ControllerType, where: str) -> Factory:
    """A plug-in's factory whose failures are located problems and whose controller is checked
    and wrapped in :class:`PluginController`."""
    inner = ctype.build

    def build(ctx: ControllerContext) -> Controller:
        try:
            built = inner(ctx)
        except WorkbenchError:
            raise
        except Exception as exc:
            raise InputError(Problem(ctx.source, "", f"{where}: its factory failed: {type(exc).__name__}: "
                                                     f"{shorten(str(exc), 300)}")) from None
        missing = [a for a in REQUIRED if not hasattr(built, a)]
        if missing:
            raise InputError(Problem(ctx.source, "", f"{where}: its factory returned a {type(built).__name__} without "
                                                     f"{', '.join(missing)} (see workbench.controllers.Controller)"))
        return PluginController(built, ctype.name)  # type: ignore[return-value]

    build.__wrapped__ = inner  # type: ignore[attr-defined]
    return build


class PluginController:
    """A plug-in's controller, seen by the workbench under its registry name, whose exceptions in
    ``reset``/``step`` become :class:`~workbench.errors.SimulationError` naming the plug-in (the
    run fails with that reason). Every other attribute is the plug-in's own."""

    def __init__(self, inner: Any, name: str):
        self._inner = inner
        self.name = name

    def __getattr__(self, attr: str) -> Any:
        return getattr(self.__dict__["_inner"], attr)

    def reset(self) -> None:
        """The plug-in's reset."""
        try:
            self._inner.reset()
        except WorkbenchError:
            raise
        except Exception as exc:
            raise SimulationError(f"controller '{self.name}': reset() failed: {type(exc).__name__}: {exc}") from exc

    def step(self, t: float, state: Pose, reference: RefPoint) -> tuple[float, float]:
        """The plug-in's step, its command checked to be two numbers."""
        try:
            v, w = self._inner.step(t, state, reference)
            return float(v), float(w)
        except WorkbenchError:
            raise
        except Exception as exc:
            raise SimulationError(f"controller '{self.name}' failed at t = {t:g} s: {type(exc).__name__}: {exc}") from exc
