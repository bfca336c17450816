"""Run controllers on a scenario and write the tidy results: the library side of ``workbench run``.

Everything a user supplied is validated and every controller is built before the first step
runs, so a bad input never leaves a half-finished output folder.
"""

from __future__ import annotations

import platform
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

from workbench.controllers import Controller, ControllerContext, factory
from workbench.errors import InputError, pending
from workbench.files import check_writable_dir
from workbench.manifest import library_versions, platform_info
from workbench.results import write_results
from workbench.scenario import LoadedScenario, load_scenario
from workbench.simulate import Result, simulate


def build_controllers(loaded: LoadedScenario, names: Sequence[str], options: dict[str, dict[str, Any]]) -> list[Controller]:
    """Build every named controller for ``loaded`` (fails before any simulation runs, with the
    problems of every controller and of the options that could not be read, all at once)."""
    sc = loaded.scenario
    reference = loaded.reference()
    problems = pending(options)
    built = []
    for n in names:
        try:
            built.append(factory(n)(ControllerContext.for_scenario(sc, reference, options.get(n, {}),
                                                                   source=f"options of controller '{n}'")))
        except InputError as exc:
            problems += exc.problems
    if problems:
        raise InputError(problems)
    return built


def load_checked(scenario: str | Path, options: Any = None) -> LoadedScenario:
    """Load a scenario; its problems are raised with those of the command's options."""
    try:
        return load_scenario(scenario)
    except InputError as exc:
        raise InputError(exc.problems + pending(options)) from None


def run_scenario(scenario: str | Path, controllers: Sequence[str], options: dict[str, dict[str, Any]] | None = None,
                 out: str | Path | None = None, progress: Callable[[str], None] | None = None) -> list[Result]:
    """Simulate each controller on the scenario file; write ``steps.csv``/``runs.csv`` to ``out``."""
    options = options if options is not None else {}
    loaded = load_checked(scenario, options)
    for warning in loaded.warnings:
        if progress:
            progress(str(warning))
    built = build_controllers(loaded, controllers, options)
    if out is not None:
        check_writable_dir(out)
    reference = loaded.reference()
    results = []
    for c in built:
        if progress:
            progress(f"running {c.name} on {loaded.name}")
        results.append(simulate(loaded, c, reference))
    if out is not None:
        write_results(out, results, manifest=manifest(loaded, results))
    return results


def manifest(loaded: LoadedScenario, results: Sequence[Result], seed: int | None = None) -> dict[str, Any]:
    """What an output folder records about how it was made."""
    return {
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "scenario": str(loaded.path), "scenario_sha256": loaded.sha256,
        "runs": [{"run_id": r.run_id, "controller": r.controller, "params": {k: v for k, v in r.meta.items() if k.startswith("param_") or k.endswith("_sha256")}} for r in results],
        "versions": library_versions(), "platform": platform_info(), "seed": seed,
        "python": platform.python_version(),
    }
