"""Tuning specs (``tuning/*.toml``): what to tune, on which runs, towards what, with what budget.

Layout::

    name = "paper_fuzzy"                   # defaults to the file name; names the Optuna study
    controller = "fuzzy"
    seed = 1                               # sampler, start poses and disturbance seeds derive from it

    [options]                              # base options of the controller (as --set would give)
    rulebase = "../rulebases/paper.toml"   # file options relative to this file

    [training]                             # the runs one evaluation makes: scenarios × starts × disturbances
    scenarios = ["../scenarios/paper.toml"]
    starts = 8                             # random start poses per scenario ...
    radius = 1.5                           # ... within this distance [m] of the reference start,
    heading = 3.141592653589793            # ... heading within ± this of the reference heading [rad]
    base_start = true                      # also the scenario's own start pose
    disturbances = [{}]                    # disturbance tables ({} = none)

    [heldout]                              # the same keys: runs never seen by the optimiser
    starts = 50

    [objective]
    metrics = { total_error = 1.0 }        # weighted sum of runs.csv metrics per run
    aggregate = "mean"                     # over the runs: "mean", "quantile" (with quantile) or "max"

    [budget]
    evaluations = 200                      # trials of this study in total (a resumed study counts its old ones)
    seconds = 0.0                          # wall-time limit of this call (0: none)

    [optimiser]
    sampler = "cmaes"                      # "cmaes" (CMA-ES via cmaes) or "tpe"
    batch = 0                              # trials evaluated together (0: 4 per worker)

    [[membership]]                         # membership parameters of one variable
    variable = "inputs.range_error"
    terms = ["Z", "VN"]                    # default: every term
    spread = 0.2                           # each parameter within ± spread × universe width (clipped)
    # bounds = { Z = [[0.0, 0.0], [0.0, 0.02], [0.005, 0.03]] }   # or explicit [low, high] per parameter

    [[weights]]                            # rule weights
    rules = [0, 1]                         # indices into [[rules]] (default: all)
    low = 0.2
    high = 1.0

    [[gains]]                              # a controller option (or one item of a list option)
    option = "kx"                          # e.g. "q[1]" (set the whole list in [options])
    low = 0.5
    high = 20.0
    log = true

See docs/tuning.md for the reparametrisation that keeps every membership shape's parameters
and the terms of a variable in order by construction.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

from pydantic import Field

from workbench.errors import Problem, unknown_name
from workbench.files import Definition, Name, SpecFile, read_spec_file

#: Largest number of runs one evaluation may make (scenarios × starts × disturbances).
MAX_CASES = 2000


def _no_disturbance() -> list[dict[str, Any]]:
    return [{}]


class RunSet(Definition):
    """A set of runs: scenarios × start poses × disturbances."""

    scenarios: list[str] = Field(default_factory=list, max_length=20,
                                 description="scenario files (relative to the spec); default: the training scenarios")
    starts: int = Field(0, ge=0, le=1000, description="random start poses per scenario")
    radius: float = Field(1.5, gt=0, le=100, description="largest distance of a random start from the reference start [m]")
    heading: float = Field(math.pi, ge=0, le=math.pi, description="random heading within ± this of the reference heading [rad]")
    base_start: bool = Field(True, description="also run from the scenario's own start pose")
    poses: list[list[float]] = Field(default_factory=list, max_length=1000, description="explicit start poses [x, y, theta]")
    disturbances: list[dict[str, Any]] = Field(default_factory=_no_disturbance, min_length=1, max_length=10,
                                               description="disturbance tables ({} = none)")
    seed: int | None = Field(None, ge=0, description="seed of the random starts (default: derived from the spec seed)")


class Objective(Definition):
    """What one evaluation scores (lower is better)."""

    metrics: dict[str, float] = Field(default_factory=lambda: {"total_error": 1.0}, min_length=1,
                                      description="runs.csv metric → weight")
    aggregate: Literal["mean", "quantile", "max"] = Field("mean", description="over the runs of an evaluation")
    quantile: float = Field(0.9, gt=0, lt=1, description="the quantile when aggregate = 'quantile'")


class Budget(Definition):
    """When a study stops."""

    evaluations: int = Field(100, ge=1, le=1_000_000, description="trials of the study in total")
    seconds: float = Field(0.0, ge=0, description="wall-time limit of one call [s] (0: none)")


class Optimiser(Definition):
    """The Optuna sampler."""

    sampler: Literal["cmaes", "tpe"] = Field("cmaes", description="cmaes: CMA-ES (cmaes package); tpe: Optuna's TPE")
    batch: int = Field(0, ge=0, le=1000, description="trials evaluated together (0: 4 per worker, stepped in one batch per worker)")


class Membership(Definition):
    """Membership parameters of one variable."""

    variable: str = Field(description="'inputs.<name>' or 'outputs.<name>'")
    terms: list[str] = Field(default_factory=list, description="terms to tune (default: all)")
    spread: float = Field(0.2, gt=0, le=1, description="± fraction of the universe width each parameter may move")
    bounds: dict[str, list[list[float]]] = Field(default_factory=dict,
                                                 description="term → [low, high] of each parameter (instead of spread)")


class Weights(Definition):
    """Rule weights."""

    rules: list[int] = Field(default_factory=list, description="indices into [[rules]] (default: all)")
    low: float = Field(0.0, ge=0, le=1)
    high: float = Field(1.0, ge=0, le=1)


class Gain(Definition):
    """A controller option, or one item of a list option (``q[1]``)."""

    option: str = Field(description="option name, e.g. kx, horizon, q[1], a_r[0]")
    low: float
    high: float
    log: bool = Field(False, description="sample on a log scale (low > 0)")
    integer: bool = Field(False, description="integer values (e.g. the MPC horizon)")


class TuneSpec(Definition):
    """A tuning spec; see the module docstring."""

    file_kind = "tuning"

    name: Name = ""
    description: str = ""
    controller: str
    seed: int = Field(0, ge=0)
    options: dict[str, Any] = Field(default_factory=dict)
    training: RunSet = Field(default_factory=RunSet)
    heldout: RunSet | None = None
    objective: Objective = Field(default_factory=Objective)
    budget: Budget = Field(default_factory=Budget)
    optimiser: Optimiser = Field(default_factory=Optimiser)
    membership: list[Membership] = Field(default_factory=list, max_length=50)
    weights: list[Weights] = Field(default_factory=list, max_length=10)
    gains: list[Gain] = Field(default_factory=list, max_length=50)

    @classmethod
    def checks(cls, parts: dict[str, Any], source: str, context: dict[str, Any]) -> list[Problem]:
        """The controller is registered, metrics exist, the scenarios exist, something is tuned,
        gain bounds are ordered; the checks that need the rule base are in :mod:`workbench.tune.space`."""
        from workbench.controllers import available
        from workbench.metrics import METRICS

        problems: list[Problem] = []
        name = parts.get("controller")
        if name is not None and name not in available():
            problems.append(Problem(source, "controller", unknown_name("controller", name, available())))
        objective = parts.get("objective")
        if objective is not None and objective.metrics is not None:
            for metric, weight in objective.metrics.items():
                if metric not in METRICS:
                    problems.append(Problem(source, f"objective.metrics.{metric}", unknown_name("metric", metric, METRICS)))
                elif not math.isfinite(weight) or weight <= 0:
                    problems.append(Problem(source, f"objective.metrics.{metric}", f"weight must be a number > 0, got {weight}"))
        base = context.get("base", Path("."))
        for table in ("training", "heldout"):
            runs = parts.get(table)
            if runs is None or runs.scenarios is None:
                continue
            if table == "training" and not runs.scenarios:
                problems.append(Problem(source, "training.scenarios", "name at least one scenario file"))
            for i, s in enumerate(runs.scenarios):
                path = Path(s) if Path(s).is_absolute() else base / s
                if not path.is_file():
                    problems.append(Problem(source, f"{table}.scenarios[{i}]", f"file not found: {path}"))
            for i, pose in enumerate(runs.poses or []):
                if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
                    problems.append(Problem(source, f"{table}.poses[{i}]", f"a pose is [x, y, theta] of finite numbers, got {pose}"))
            if runs.starts == 0 and not runs.poses and runs.base_start is False:
                problems.append(Problem(source, f"{table}", "no start pose: set starts > 0, poses, or base_start = true"))
        if not (parts.get("membership") or parts.get("weights") or parts.get("gains")) and \
                all(parts.get(k) is not None for k in ("membership", "weights", "gains")):
            problems.append(Problem(source, "", "nothing to tune: add [[membership]], [[weights]] or [[gains]]"))
        for i, g in enumerate(parts.get("gains") or []):
            if g is None or g.low is None or g.high is None:
                continue
            if not (math.isfinite(g.low) and math.isfinite(g.high)) or not g.low < g.high:
                problems.append(Problem(source, f"gains[{i}]", f"need finite low < high, got [{g.low}, {g.high}]"))
            elif g.log and g.low <= 0:
                problems.append(Problem(source, f"gains[{i}].low", f"a log-scale gain needs low > 0, got {g.low}"))
        for i, w in enumerate(parts.get("weights") or []):
            if w is not None and w.low is not None and w.high is not None and not w.low < w.high:
                problems.append(Problem(source, f"weights[{i}]", f"need low < high, got [{w.low}, {w.high}]"))
        return problems


class LoadedTuneSpec(SpecFile[TuneSpec]):
    """A spec with its file and hash."""

    @property
    def training_scenarios(self) -> list[Path]:
        return [self.resolve(s) for s in self.spec.training.scenarios]

    def heldout_scenarios(self) -> list[Path]:
        held = self.spec.heldout
        names = held.scenarios if held is not None and held.scenarios else self.spec.training.scenarios
        return [self.resolve(s) for s in names]


def read_spec(path: str | Path) -> LoadedTuneSpec:
    """Read and check a tuning spec, every problem at once."""
    path = Path(path)
    spec, sha = read_spec_file(path, "toml", TuneSpec)
    return LoadedTuneSpec(spec, path, sha)
