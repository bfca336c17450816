"""The inference engines by name: ``exact``, ``fast`` and ``skfuzzy``, and how they are built.

=========== ===================================================================================
engine      what it is
=========== ===================================================================================
exact       NumPy inference on every call (:mod:`~workbench.fuzzy.exact`): scikit-fuzzy's
            Mamdani arithmetic replicated, and Sugeno; every combination of the file format
fast        lookup tables over one- and two-input systems (:mod:`~workbench.fuzzy.fast`), exact
            elsewhere; equal to ``exact`` within each table's measured bound
skfuzzy     scikit-fuzzy 0.5.0 itself (:mod:`~workbench.fuzzy.skfuzzy`), the reference; refuses,
            located, what the library cannot express (Sugeno, product implication, hedges)
=========== ===================================================================================

Every engine has ``name``, ``rulebase``, ``error_bounds`` (per output) and ``evaluate(values)`` /
``explain(values)`` taking input name → number or NumPy array. Built fast engines are shared in
this process and their tables kept on disk (:mod:`~workbench.fuzzy.cache`), both by rule-base
content, so the next command, report or sweep point reuses them.
"""

from __future__ import annotations

from typing import Any, Callable

from workbench.errors import InputError, Problem, unknown_name
from workbench.fuzzy.definition import RuleBase

#: engine name → one-line description (the builders are below).
ENGINES: dict[str, str] = {
    "exact": "NumPy inference on every call (scikit-fuzzy's arithmetic; Sugeno)",
    "fast": "lookup tables for one- and two-input systems, exact elsewhere",
    "skfuzzy": "scikit-fuzzy 0.5.0 itself (Mamdani without hedges or product implication)",
}
#: fast engines built in this process, by rule-base content (at most 64 kept).
_FAST: dict[str, Any] = {}
#: lookup tables built in this process, by the content of the one-output system they tabulate
#: (at most 256 kept): an edit of one output's term rebuilds that output's table only.
_TABLES: dict[str, Any] = {}
#: cache folder/key of the fast engines whose tables this process read from or wrote to the disk cache.
_ON_DISK: set[str] = set()


def _system_key(system: Any, refinement: int) -> str:
    """Digest of everything a table of ``system`` depends on (its arrays, names, rules, operators)."""
    import dataclasses
    import hashlib

    import numpy as np

    h = hashlib.sha256(str(refinement).encode())
    for f in dataclasses.fields(system):
        value = getattr(system, f.name)
        for part in (value if isinstance(value, tuple) else (value,)):
            if isinstance(part, np.ndarray):
                h.update(f"{part.dtype}{part.shape}".encode())
                h.update(np.ascontiguousarray(part).tobytes())
            else:
                h.update(repr(getattr(part, "__name__", part)).encode())
        h.update(b"|")
    return h.hexdigest()


def _exact(rb: RuleBase, source: str, disk_cache: bool) -> Any:
    from workbench.fuzzy.exact import ExactEngine

    return ExactEngine(rb)


def _skfuzzy(rb: RuleBase, source: str, disk_cache: bool) -> Any:
    from workbench.fuzzy.skfuzzy import SkfuzzyEngine

    return SkfuzzyEngine(rb, source)


def _fast(rb: RuleBase, source: str, disk_cache: bool) -> Any:
    import workbench.fuzzy.cache as cache
    from workbench.fuzzy.fast import FastEngine, build_table
    from workbench.fuzzy.inference import compile_systems

    key = cache.key(rb)
    if key not in _FAST:
        if len(_FAST) >= 64:
            _FAST.pop(next(iter(_FAST)))
        systems = compile_systems(rb)
        tables = cache.load(rb, systems) if disk_cache else None
        if tables is None:
            tables = []
            for s in systems:
                k = _system_key(s, rb.inference.lookup_refinement)
                if k not in _TABLES:
                    if len(_TABLES) >= 256:
                        _TABLES.pop(next(iter(_TABLES)))
                    _TABLES[k] = build_table(s, rb.inference.lookup_refinement)
                tables.append(_TABLES[k])
        else:
            _ON_DISK.add(f"{cache.folder()}/{key}")
        _FAST[key] = FastEngine(rb, tables)
    where = f"{cache.folder()}/{key}"
    if disk_cache and where not in _ON_DISK:    # built here (or first for a tuning candidate): kept now
        if len(_ON_DISK) >= 1024:
            _ON_DISK.clear()
        cache.store(rb, _FAST[key].tables)
        _ON_DISK.add(where)
    return _FAST[key]


_BUILDERS: dict[str, Callable[[RuleBase, str, bool], Any]] = {"exact": _exact, "fast": _fast, "skfuzzy": _skfuzzy}


def make_engine(rb: RuleBase, engine: str = "fast", source: str = "argument --engine", disk_cache: bool = True) -> Any:
    """The engine named ``engine`` for ``rb``; an unknown name lists the valid ones, and a rule
    base the engine cannot evaluate is refused with the located reasons. ``disk_cache=False``:
    the fast engine's tables are neither read from nor written to the disk cache (a tuning
    candidate's: thousands of one-off rule bases)."""
    if engine not in _BUILDERS:
        raise InputError(Problem(source, "", unknown_name("engine", engine, ENGINES)))
    return _BUILDERS[engine](rb, source, disk_cache)
