"""The points of a sweep: every check before anything runs, then one :class:`Task` per run.

:func:`plan` validates the whole spec against the base scenario and the controllers (its size
and form first, :mod:`workbench.sweep.checks`; then unknown locations, values of the wrong type,
options a controller refuses), reporting every problem located in the spec file. The grid times
the samples is then expanded lazily, one task with its deterministic run id at a time
(:meth:`Plan.iter_tasks`).
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator

import numpy as np

from workbench._version import __version__
from workbench.controllers import ControllerContext, factory
from workbench.controllers.registry import problem
from workbench.disturbance import Disturbance
from workbench.errors import InputError, Problem, unknown_name
from workbench.files import sha256_text, validate
from workbench.scenario import Scenario, load_scenario
from workbench.sweep import locations as loc
from workbench.sweep.checks import MAX_RUNS, axis_problems, axis_values, column_problems, count_runs, report_problems
from workbench.sweep.files import RunFiles, base_files, rulebase_variant
from workbench.sweep.spec import Axis, LoadedSpec
from workbench.trajectory import CsvTrajectory, sample


@dataclass(frozen=True)
class Task:
    """One run of a sweep: plain data a worker can rebuild everything from."""

    run_id: str
    point: int
    sample: int
    controller: str
    scenario: dict[str, Any]
    options: dict[str, Any]
    files: dict[str, str]
    values: dict[str, Any]
    scenario_path: str
    scenario_sha256: str
    error: str = ""   # a point the spec makes invalid: recorded as a failed run with this reason


@dataclass
class Plan:
    """A checked sweep: what the output folder records about it, and its tasks made on demand.

    ``count`` is the number of runs the spec asks for (an upper bound: runs that turn out
    identical are made once); :meth:`iter_tasks` yields the tasks in order without building the
    grid; :attr:`tasks` is the whole list (for small sweeps and tests)."""

    spec: LoadedSpec
    columns: list[str]
    key: str
    controllers: list[str]
    count: int
    expansion: Iterable[Task] = field(repr=False, default=())
    base_steps: int = 0   # steps of a run of the base scenario with [set] applied (axes may change ts or duration)
    _tasks: list[Task] | None = field(default=None, repr=False)

    def iter_tasks(self) -> Iterator[Task]:
        """Every task of the sweep in order, one at a time."""
        return iter(self.expansion)

    @property
    def tasks(self) -> list[Task]:
        """Every task of the sweep (built on first use and kept)."""
        if self._tasks is None:
            self._tasks = list(self.iter_tasks())
        return self._tasks


def _family(location: str) -> str:
    if location in loc.START:
        return "start"
    head = location.split(".", 1)[0]
    return head if head in ("scenario", "controllers") else ""


class _Applier:
    """Applies (location, value) assignments to the base scenario and controller options."""

    def __init__(self, spec: LoadedSpec, base: dict[str, Any], controllers: list[str]):
        self.spec, self.base, self.controllers = spec, base, controllers
        self.template = dict(base, disturbance=base["disturbance"] or Disturbance().model_dump(mode="json"))
        self.source = str(spec.path)
        self.files = {c: base_files(c, spec.spec.options.get(c, {}), spec.path.parent, self.source) for c in controllers}

    def path(self, location: str) -> list[str | int]:
        """The keys of ``location`` after its family; a controller's name is taken whole, so a
        plug-in named ``package.module:factory`` keeps its dots and colon."""
        rest = location.split(".", 1)[1]
        if _family(location) == "controllers":
            for name in sorted(self.controllers, key=len, reverse=True):
                if ":" in name and rest.startswith(name + "."):
                    return [name, *loc.parse_path(rest[len(name) + 1:])]
        return loc.parse_path(rest)

    def check(self, location: str) -> str | None:
        """``None`` if ``location`` names something, else why not."""
        family = _family(location)
        if family == "start":
            return None
        if not family:
            return (f"unknown location '{location}': must start with scenario., controllers. or be one of "
                    f"{', '.join(loc.START)}")
        try:
            path = self.path(location) if "." in location else []
        except ValueError as exc:
            return str(exc)
        if not path:
            return f"unknown location '{location}': name a key below it"
        if family == "scenario":
            return loc.check_path(self.template, path, "scenario")
        name = str(path[0])
        if name not in self.controllers:
            return f"unknown location '{location}': {unknown_name('controller', name, self.controllers)} (of this sweep)"
        if len(path) < 2:
            return f"unknown location '{location}': name an option of {name}"
        if path[1] == "rulebase" and len(path) > 2:
            if "rulebase" not in self.files[name]:
                return f"unknown location '{location}': controller {name} has no rule base"
            data = rulebase_variant(self.files[name]["rulebase"], [], self.source)[1]
            if path[-1] == "scale" and len(path) == 5 and path[2] in ("inputs", "outputs"):
                return loc.check_path(data, path[2:-1], "rulebase")
            return loc.check_path(data, path[2:], "rulebase")
        if any(isinstance(part, int) for part in path[1:]):   # an item of a list option: the list must be there
            base = self.spec.spec.options.get(name, {})
            key = _option_key(path[1:])
            if key not in base:
                return (f"unknown location '{location}': set the whole option '{key}' in [options.{name}] to sweep "
                        "one of its items")
            return loc.check_path({key: base[key]}, [key, *path[1 + key.count(".") + 1:]], f"options.{name}")
        return None

    def apply(self, assignments: list[tuple[str, Any]], dist_seed: int | None
              ) -> tuple[dict[str, Any], dict[str, dict[str, Any]], dict[str, dict[str, str]]]:
        """Scenario data, options and file texts per controller after ``assignments``.
        Raises :class:`InputError` (located in the spec) if the result is not a valid scenario."""
        ordered = sorted(assignments, key=lambda a: (_family(a[0]) != "scenario", a[0].count(".")))
        data = self.base
        start: dict[str, float] = {}
        options = {c: dict(self.spec.spec.options.get(c, {})) for c in self.controllers}
        edits: dict[str, list[tuple[list[str | int], Any]]] = {c: [] for c in self.controllers}
        for location, value in ordered:
            family = _family(location)
            if family == "start":
                start[location.split(".")[1]] = value
                continue
            path = self.path(location)
            if family == "scenario":
                if path[0] == "disturbance" and data.get("disturbance") is None:
                    data = dict(data, disturbance=self.template["disturbance"])
                data = loc.set_path(data, path, value)
            elif len(path) > 2 and path[1] == "rulebase":
                edits[str(path[0])].append((path[2:], value))
            else:
                rest = path[1:]
                key = _option_key(rest)   # controllers.mpc.qp.max_iter sets the option "qp.max_iter", as --set does
                tail = rest[key.count(".") + 1:]
                options[str(path[0])] = dict(options[str(path[0])], **{key: loc.set_path(options[str(path[0])][key], tail, value)
                                                                       if tail else value})
        if dist_seed is not None and data.get("disturbance") is not None:
            data = dict(data, disturbance=dict(data["disturbance"], seed=dist_seed))
        sc = validate(Scenario, data, self.source)
        if start:
            ref = sample(sc.trajectory, sc.simulation.ts, 1, lookahead=0)
            pose = loc.place_start(sc.initial.pose, (float(ref.x[0]), float(ref.y[0]), float(ref.theta[0])),
                                   start.get("distance"), start.get("bearing"), start.get("heading"))
            placed = sc.model_dump(mode="json")
            placed["initial"]["pose"] = pose
            sc = validate(Scenario, placed, self.source)      # the placed pose is checked like any other
        files = {}
        for c in self.controllers:
            files[c] = dict(self.files[c])
            if edits[c]:
                files[c]["rulebase"] = rulebase_variant(self.files[c]["rulebase"], edits[c], self.source)[0]
        return sc.model_dump(mode="json"), options, files


def _option_key(path: list[str | int]) -> str:
    """The option a location names below its controller: the dotted keys before any list index.

    Examples
    --------
    >>> _option_key(["qp", "max_iter"]), _option_key(["q", 1, 1]), _option_key(["kx"])
    ('qp.max_iter', 'q', 'kx')
    """
    keys = []
    for part in path:
        if isinstance(part, int):
            break
        keys.append(part)
    return ".".join(keys)


def _applies(location: str, controller: str) -> bool:
    """Whether an axis at ``location`` changes runs of ``controller``."""
    return not location.startswith("controllers.") or location.split(".")[1] == controller


def _relocate(exc: InputError, source: str, where: str) -> list[Problem]:
    return [Problem(source, where, f"{p.location}: {p.message}" if p.location else p.message) for p in exc.problems]


def _draw(axes: list[tuple[int, Axis]], rng: np.random.Generator) -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    for _, a in axes:
        low, high = float(a.low), float(a.high)  # type: ignore[arg-type]
        out.append((a.location, int(rng.integers(int(low), int(high))) if a.random == "integers" else float(rng.uniform(low, high))))
    return out


def _column_value(value: Any) -> Any:
    if isinstance(value, dict):
        return value.get("name", json.dumps(value, sort_keys=True))
    return json.dumps(value) if isinstance(value, list) else value


def plan(spec: LoadedSpec, controllers: list[str] | None = None) -> Plan:
    """Check ``spec`` completely and prepare its tasks (raises one :class:`InputError`).

    The size of the sweep is computed from the spec before anything is built and refused above
    :data:`MAX_RUNS`; every location, every fixed value and every axis value (alone) is checked by
    building a scenario and the controllers it touches. The tasks themselves are made lazily by
    :meth:`Plan.iter_tasks`, so ``--limit`` never materialises the whole grid."""
    s, source = spec.spec, str(spec.path)
    names = list(dict.fromkeys(controllers or s.controllers))
    problems: list[Problem] = []
    for n in names:
        where = f"controllers[{s.controllers.index(n)}]" if n in s.controllers else ""
        bad = problem(n, source if where else "argument --controller", where)
        if bad is not None:   # unknown, or a plug-in that cannot be loaded
            problems.append(bad)
    problems += column_problems(spec, source) + report_problems(spec, source)
    if not any(p.location.endswith(".linspace") for p in problems):
        total, product = count_runs(spec, names)
        if total > MAX_RUNS:
            problems.append(Problem(source, "axes" if s.axes else "samples",
                                    f"the sweep asks for {product} = {total:,} runs; at most {MAX_RUNS:,} runs per sweep "
                                    "(docs/sweeps.md): split it into several sweeps or use fewer values"))
    if problems:
        raise InputError(problems)
    loaded = load_scenario(spec.scenario_path)
    if isinstance(loaded.scenario.trajectory, CsvTrajectory):
        raise InputError(Problem(source, "scenario", "CSV trajectories are not supported in sweeps yet"))
    app = _Applier(spec, loaded.scenario.model_dump(mode="json"), names)
    seen: dict[str, str] = {}
    for key, where in [(k, f'set."{k}"') for k in s.set] + [(a.location, f"axes[{i}].location") for i, a in enumerate(s.axes)]:
        why = app.check(key)
        if why:
            problems.append(Problem(source, where, why))
        elif key in seen:
            problems.append(Problem(source, where, f"'{key}' is already set by {seen[key]}"))
        seen.setdefault(key, where)
    if problems:
        raise InputError(problems)
    fixed = list(s.set.items())
    with RunFiles() as files:
        # Each value alone: a wrong type or a refused option is located at its own item.
        for key, value in s.set.items():
            problems += _probe(app, [(key, value)], names, source, f'set."{key}"', files)
        if problems:
            raise InputError(list(dict.fromkeys(problems)))
        for i, a in enumerate(s.axes):
            probes = list(enumerate(axis_values(a))) if not a.is_random else [("low", a.low), ("high", a.high - 1 if a.random == "integers" else a.high)]  # type: ignore[operator]
            for j, value in probes:
                where = f"axes[{i}].values[{j}]" if isinstance(j, int) and a.values is not None else \
                    (f"axes[{i}].linspace" if isinstance(j, int) else f"axes[{i}].{j}")
                problems += _probe(app, fixed + [(a.location, value)], names, source, where, files)
        problems += _probe(app, fixed, names, source, "set", files, every=True) if not problems else []
    if problems:
        raise InputError(list(dict.fromkeys(problems)))
    # presentation, and which steps are recorded (sweep.json holds that), are not in the key
    what = s.model_dump(mode="json", exclude={"name", "description", "notes", "report", "steps", "record_steps"})
    key = sha256_text(json.dumps({"spec": what, "controllers": names, "scenario": loaded.sha256,
                                  "files": sha256_text(json.dumps(app.files, sort_keys=True))}, sort_keys=True))
    return Plan(spec, [a.column for a in s.axes], key, names, count_runs(spec, names)[0], _Expansion(app, loaded, names),
                _fixed_steps(app, loaded))


def _fixed_steps(app: _Applier, loaded: Any) -> int:
    """Steps of a run of the base scenario with the spec's ``[set]`` values (axes may still change
    the sampling time or duration)."""
    try:
        return Scenario.model_validate(app.apply(list(app.spec.spec.set.items()), None)[0]).n_steps
    except InputError:   # the probes above accepted [set]; a combination refused here counts as the base
        return int(loaded.scenario.n_steps)


class _Expansion:
    """The grid × samples × controllers of a checked spec, expanded one task at a time."""

    def __init__(self, app: _Applier, loaded: Any, names: list[str]):
        self.app, self.loaded, self.names = app, loaded, names

    def __iter__(self) -> Iterator[Task]:
        app, s, source = self.app, self.app.spec.spec, self.app.source
        fixed = list(s.set.items())
        grid = [(i, a) for i, a in enumerate(s.axes) if not a.is_random]
        rand = [(i, a) for i, a in enumerate(s.axes) if a.is_random]
        seen: set[str] = set()   # a point that differs only in another controller's option is the same run
        point = 0
        for cell in itertools.product(*[axis_values(a) for _, a in grid]):
            for smp in range(s.samples):
                axes_seq, dist_seq = np.random.SeedSequence([s.seed, smp]).spawn(2)
                assign = fixed + [(a.location, v) for (_, a), v in zip(grid, cell)] + _draw(rand, np.random.default_rng(axes_seq))
                swept = list(zip(grid + rand, assign[len(fixed):]))
                try:
                    sc, options, files = app.apply(assign, int(dist_seq.generate_state(1)[0]))
                    error = ""
                except InputError as exc:   # this combination of valid values is not: recorded, the rest go on
                    sc, options, files = app.base, {c: {} for c in self.names}, {c: {} for c in self.names}
                    error = "InputError: " + " | ".join(str(p) for p in _relocate(exc, source, f"point {point} ({dict(assign)})"))
                for c in self.names:
                    values = {a.column: _column_value(v) for (_, a), (_, v) in swept if _applies(a.location, c)}
                    rid = run_id(sc, c, options[c], files[c]) if not error else \
                        sha256_text(json.dumps(["invalid point", assign, c], sort_keys=True, default=str))[:16]
                    if rid not in seen:
                        seen.add(rid)
                        yield Task(rid, point, smp, c, sc, options[c], files[c], values, str(self.loaded.path),
                                   self.loaded.sha256, error)
                point += 1


def _probe(app: _Applier, assign: list[tuple[str, Any]], names: list[str], source: str, where: str,
           files: RunFiles, every: bool = False) -> list[Problem]:
    """Problems of one assignment: the scenario must validate and every controller must build."""
    try:
        sc_data, options, texts = app.apply(assign, None)
    except InputError as exc:
        return _relocate(exc, source, where)
    sc = Scenario.model_validate(sc_data)
    ref = sc.reference()
    touched = {a[0].split(".")[1] for a in assign if a[0].startswith("controllers.")}
    out: list[Problem] = []
    for c in names:
        if not every and c not in touched:
            continue
        opts = files.options(options[c], texts[c])
        try:
            factory(c)(ControllerContext.for_scenario(sc, ref, opts, source=f"options of controller '{c}'"))
        except InputError as exc:
            out += _relocate(exc, source, where)
    return out


def run_id(scenario: dict[str, Any], controller: str, options: dict[str, Any], files: dict[str, str]) -> str:
    """Deterministic id of a sweep run, computed before it runs: the scenario definition, the
    controller, its options, the hashes of the files it reads, and the workbench version.

    Examples
    --------
    The id is the first 16 hex digits of the SHA-256 of that key as canonical JSON (sorted keys),
    a file entering by its own SHA-256:

    >>> import hashlib
    >>> key = {"controller": "kanayama", "files": {"rulebase": hashlib.sha256(b"x = 1").hexdigest()},
    ...        "options": {"kx": 1.0}, "scenario": {"a": 1}, "workbench": __version__}
    >>> expected = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    >>> run_id({"a": 1}, "kanayama", {"kx": 1.0}, {"rulebase": "x = 1"}) == expected
    True

    so each part changes it, and the order of keys does not:

    >>> base = run_id({"a": 1, "b": 2}, "kanayama", {"kx": 1.0}, {"rulebase": "x = 1"})
    >>> base == run_id({"b": 2, "a": 1}, "kanayama", {"kx": 1.0}, {"rulebase": "x = 1"})
    True
    >>> base in {run_id({"a": 1, "b": 3}, "kanayama", {"kx": 1.0}, {"rulebase": "x = 1"}),
    ...          run_id({"a": 1, "b": 2}, "samson", {"kx": 1.0}, {"rulebase": "x = 1"}),
    ...          run_id({"a": 1, "b": 2}, "kanayama", {"kx": 2.0}, {"rulebase": "x = 1"}),
    ...          run_id({"a": 1, "b": 2}, "kanayama", {"kx": 1.0}, {"rulebase": "x = 2"})}
    False
    """
    key = {"scenario": scenario, "controller": controller, "options": options,
           "files": {k: sha256_text(v) for k, v in files.items()}, "workbench": __version__}
    return sha256_text(json.dumps(key, sort_keys=True, default=str))[:16]


def check_file(path: Path) -> list[Problem]:
    """``workbench check`` for sweep specs: the spec, then every point of it planned against its
    base scenario and controllers (nothing runs). Raises the errors; no warnings."""
    from workbench.sweep.spec import read_spec

    plan(read_spec(path))
    return []
