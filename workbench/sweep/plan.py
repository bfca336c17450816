"""The points of a sweep: every check before anything runs, then one :class:`Task` per run.

:func:`plan` validates the whole spec against the base scenario and the controllers (unknown
locations, empty axes, random axes without bounds, values of the wrong type, options a
controller refuses), reporting every problem located in the spec file, then expands the grid
times the samples into tasks with deterministic run ids.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import workbench
from workbench.controllers import ControllerContext, available, factory
from workbench.disturbance import Disturbance
from workbench.errors import InputError, Problem, unknown_name
from workbench.files import sha256_text, validate
from workbench.scenario import Scenario, load_scenario
from workbench.sweep import locations as loc
from workbench.sweep.files import base_files, materialise, rulebase_variant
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


@dataclass
class Plan:
    """All tasks of a sweep, in order, with what the output folder records about them."""

    spec: LoadedSpec
    tasks: list[Task]
    columns: list[str]
    key: str
    controllers: list[str] = field(default_factory=list)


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
        self.files = {c: base_files(c, spec.spec.options.get(c, {}), spec.path.parent) for c in controllers}

    def check(self, location: str) -> str | None:
        """``None`` if ``location`` names something, else why not."""
        family = _family(location)
        if family == "start":
            return None
        if not family:
            return (f"unknown location '{location}': must start with scenario., controllers. or be one of "
                    f"{', '.join(loc.START)}")
        try:
            path = loc.parse_path(location.split(".", 1)[1]) if "." in location else []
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
            path = loc.parse_path(location.split(".", 1)[1])
            if family == "scenario":
                if path[0] == "disturbance" and data.get("disturbance") is None:
                    data = dict(data, disturbance=self.template["disturbance"])
                data = loc.set_path(data, path, value)
            elif len(path) > 2 and path[1] == "rulebase":
                edits[str(path[0])].append((path[2:], value))
            else:
                options[str(path[0])] = loc.set_path(options[str(path[0])], path[1:], value)
        if dist_seed is not None and data.get("disturbance") is not None:
            data = dict(data, disturbance=dict(data["disturbance"], seed=dist_seed))
        sc = validate(Scenario, data, self.source)
        if start:
            ref = sample(sc.trajectory, sc.simulation.ts, 1, lookahead=0)
            pose = loc.place_start(sc.initial.pose, (float(ref.x[0]), float(ref.y[0]), float(ref.theta[0])),
                                   start.get("distance"), start.get("bearing"), start.get("heading"))
            sc = sc.model_copy(update={"initial": sc.initial.model_copy(update={"pose": pose})})
        files = {}
        for c in self.controllers:
            files[c] = dict(self.files[c])
            if edits[c]:
                files[c]["rulebase"] = rulebase_variant(self.files[c]["rulebase"], edits[c], self.source)[0]
        return sc.model_dump(mode="json"), options, files


def _applies(location: str, controller: str) -> bool:
    """Whether an axis at ``location`` changes runs of ``controller``."""
    return not location.startswith("controllers.") or location.split(".")[1] == controller


def _grid_values(axis: Axis) -> list[Any]:
    if axis.values is not None:
        return list(axis.values)
    if axis.linspace is not None:
        start, stop, count = axis.linspace
        return [float(v) for v in np.linspace(start, stop, int(count))]
    return []


def _axis_problems(i: int, axis: Axis, source: str) -> list[Problem]:
    where = f"axes[{i}]"
    given = [k for k in ("values", "linspace", "random") if getattr(axis, k) is not None]
    if len(given) != 1:
        what = "none" if not given else " and ".join(given)
        return [Problem(source, where, f"give exactly one of values, linspace or random (got {what})")]
    if axis.values is not None and not axis.values:
        return [Problem(source, f"{where}.values", "empty axis: give at least one value")]
    if axis.linspace is not None:
        count = axis.linspace[2]
        if count != int(count) or count < 1:
            return [Problem(source, f"{where}.linspace", f"count (third item) must be a whole number >= 1, got {count:g}")]
    if axis.random is not None:
        out = [Problem(source, f"{where}.{b}", f"a random axis needs both bounds low and high; '{b}' is missing")
               for b in ("low", "high") if getattr(axis, b) is None]
        if not out and axis.low is not None and axis.high is not None and not axis.low < axis.high:
            out.append(Problem(source, f"{where}.high", f"must be > low ({axis.low:g}), got {axis.high:g}"))
        return out
    if axis.values is None and axis.random is None and (axis.low is not None or axis.high is not None):
        return [Problem(source, where, "low/high only apply to a random axis")]
    return []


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
    """Check ``spec`` completely and expand it into tasks (raises one :class:`InputError`)."""
    s, source = spec.spec, str(spec.path)
    names = list(dict.fromkeys(controllers or s.controllers))
    problems: list[Problem] = []
    valid = available()
    for i, n in enumerate(names):
        if n not in valid:
            where = f"controllers[{s.controllers.index(n)}]" if n in s.controllers else ""
            problems.append(Problem(source if where else "argument --controller", where, unknown_name("controller", n, valid)))
    if not spec.scenario_path.exists():
        problems.append(Problem(source, "scenario", f"file not found: {spec.scenario_path}"))
    for i, a in enumerate(s.axes):
        problems += _axis_problems(i, a, source)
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
    grid = [(i, a) for i, a in enumerate(s.axes) if not a.is_random]
    rand = [(i, a) for i, a in enumerate(s.axes) if a.is_random]
    # Each value alone: a wrong type or a refused option is located at its own item.
    for key, value in s.set.items():
        problems += _probe(app, [(key, value)], names, source, f'set."{key}"')
    if problems:
        raise InputError(list(dict.fromkeys(problems)))
    for i, a in enumerate(s.axes):
        probes = list(enumerate(_grid_values(a))) if not a.is_random else [("low", a.low), ("high", a.high - 1 if a.random == "integers" else a.high)]  # type: ignore[operator]
        for j, value in probes:
            where = f"axes[{i}].values[{j}]" if isinstance(j, int) and a.values is not None else \
                (f"axes[{i}].linspace" if isinstance(j, int) else f"axes[{i}].{j}")
            problems += _probe(app, fixed + [(a.location, value)], names, source, where)
    problems += _probe(app, fixed, names, source, "set", every=True) if not problems else []
    if problems:
        raise InputError(list(dict.fromkeys(problems)))
    tasks: list[Task] = []
    cells = list(itertools.product(*[_grid_values(a) for _, a in grid]))
    point = 0
    for cell in cells:
        for smp in range(s.samples):
            axes_seq, dist_seq = np.random.SeedSequence([s.seed, smp]).spawn(2)
            assign = fixed + [(a.location, v) for (_, a), v in zip(grid, cell)] + _draw(rand, np.random.default_rng(axes_seq))
            try:
                sc, options, files = app.apply(assign, int(dist_seq.generate_state(1)[0]))
            except InputError as exc:
                raise InputError(_relocate(exc, source, f"point {point} ({dict(assign)})")) from None
            swept = list(zip(grid + rand, assign[len(fixed):]))
            for c in names:
                values = {a.column: _column_value(v) for (_, a), (_, v) in swept if _applies(a.location, c)}
                rid = run_id(sc, c, options[c], files[c])
                tasks.append(Task(rid, point, smp, c, sc, options[c], files[c], values, str(loaded.path), loaded.sha256))
            point += 1
    what = s.model_dump(mode="json", exclude={"name", "description", "notes", "report"})  # presentation is not in the key
    key = sha256_text(json.dumps({"spec": what, "controllers": names, "scenario": loaded.sha256,
                                  "files": sha256_text(json.dumps(app.files, sort_keys=True))}, sort_keys=True))
    unique: dict[str, Task] = {}
    for t in tasks:  # a point that differs only in another controller's option is the same run
        unique.setdefault(t.run_id, t)
    tasks = list(unique.values())
    return Plan(spec, tasks, [a.column for a in s.axes], key, names)


def _probe(app: _Applier, assign: list[tuple[str, Any]], names: list[str], source: str, where: str,
           every: bool = False) -> list[Problem]:
    """Problems of one assignment: the scenario must validate and every controller must build."""
    try:
        sc_data, options, files = app.apply(assign, None)
    except InputError as exc:
        return _relocate(exc, source, where)
    sc = Scenario.model_validate(sc_data)
    ref = sc.reference()
    touched = {a[0].split(".")[1] for a in assign if a[0].startswith("controllers.")}
    out: list[Problem] = []
    for c in names:
        if not every and c not in touched:
            continue
        opts = dict(options[c], **{k: str(materialise(v)) for k, v in files[c].items()})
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
    ...        "options": {"kx": 1.0}, "scenario": {"a": 1}, "workbench": workbench.__version__}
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
           "files": {k: sha256_text(v) for k, v in files.items()}, "workbench": workbench.__version__}
    return sha256_text(json.dumps(key, sort_keys=True, default=str))[:16]

