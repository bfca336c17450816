"""The paper's conditions as an inverse problem: which reading of the paper's setup, if any, gives
its Table 4 numbers (fuzzy 27.02, MPC 37.50) to within 10 %?

The controllers stay as they are (rulebases/paper.toml, settings/mpc.toml); what is searched is
the setup the paper leaves open:

- the start pose: distance [0, ``radius``] m and bearing from the reference start (x_r0, y_r0),
  heading relative to θ_r0, anywhere in (−π, π];
- the sample time Ts of the run (both controllers; the paper says Ts = 0.1 s for its runs, the
  authors' MPC code samples at 0.033 s): one of :data:`TS_CHOICES`;
- the MPC feedforward: the authors' code (``klancar``) or Eq. 19 as printed (``paper_eq19``);
- the error definition of Table 4's "error quantity": one of :data:`DEFINITIONS`
  (docs/columns.md).

The objective of a trial is the larger relative miss, max(|F − 27.02| / 27.02, |M − 37.50| / 37.50);
a setup "matches" when it is ≤ 0.10. Optuna's TPE sampler searches the mixed space (categorical
Ts, feedforward and definition; continuous pose). Every trial's two runs go through
:func:`workbench.tune.evaluate.evaluate` on the sweep engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from workbench.scenario import load_scenario
from workbench.sweep import locations as loc
from workbench.sweep.files import base_files
from workbench.trajectory import sample
from workbench.tune.evaluate import Candidate, Case, Pool, evaluate

#: Table 4 of the paper: fuzzy, MPC.
PAPER = (27.02, 37.50)
TS_CHOICES = (0.033, 0.05, 0.1)
FEEDFORWARDS = ("klancar", "paper_eq19")
DEFINITIONS = ("total_error", "iae", "ise", "rms_error", "max_error")


@dataclass
class SetupTrial:
    """One setup and what it gives."""

    number: int
    distance: float
    bearing: float
    heading: float
    ts: float
    feedforward: str
    definition: str
    pose: list[float]
    fuzzy: float
    mpc: float
    miss: float


def miss(fuzzy: float, mpc: float) -> float:
    """The larger relative miss of the paper's two numbers.

    Examples
    --------
    >>> round(miss(27.02, 37.50), 12), round(miss(29.722, 37.50), 6)
    (0.0, 0.1)
    """
    if not (math.isfinite(fuzzy) and math.isfinite(mpc)):
        return math.inf
    return max(abs(fuzzy - PAPER[0]) / PAPER[0], abs(mpc - PAPER[1]) / PAPER[1])


def search(scenario: Path, rulebase: Path, settings: Path, evaluations: int, seed: int, pool: Pool,
           radius: float = 2.0, batch: int = 8, progress: Callable[[int, float], None] | None = None) -> list[SetupTrial]:
    """Search the setup space (see the module docstring); returns every trial, in order."""
    import optuna

    loaded = load_scenario(scenario)
    base = loaded.scenario.model_dump(mode="json")
    ref = sample(loaded.scenario.trajectory, loaded.scenario.simulation.ts, 1, lookahead=0)
    ref_start = (float(ref.x[0]), float(ref.y[0]), float(ref.theta[0]))
    fuzzy = Candidate({"rulebase": str(rulebase), "engine": "fast"},
                      base_files("fuzzy", {"rulebase": str(rulebase)}, Path(".")))
    mpcs = {ff: Candidate({"settings": str(settings), "feedforward": ff},
                          base_files("mpc", {"settings": str(settings)}, Path("."))) for ff in FEEDFORWARDS}
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed, multivariate=True))
    dists = {"distance": optuna.distributions.FloatDistribution(0.0, radius),
             "bearing": optuna.distributions.FloatDistribution(-math.pi, math.pi),
             "heading": optuna.distributions.FloatDistribution(-math.pi, math.pi),
             "ts": optuna.distributions.CategoricalDistribution(TS_CHOICES),
             "feedforward": optuna.distributions.CategoricalDistribution(FEEDFORWARDS),
             "definition": optuna.distributions.CategoricalDistribution(DEFINITIONS)}
    # The paper's own reading first: the scenario's start, Ts = 0.1 s, Eq. 19 and Σ e.
    pose0 = base["initial"]["pose"]
    study.enqueue_trial({"distance": math.hypot(pose0[0] - ref_start[0], pose0[1] - ref_start[1]),
                         "bearing": math.atan2(pose0[1] - ref_start[1], pose0[0] - ref_start[0]),
                         "heading": pose0[2] - ref_start[2], "ts": 0.1, "feedforward": "paper_eq19",
                         "definition": "total_error"})
    out: list[SetupTrial] = []
    while len(out) < evaluations:
        trials = [study.ask(dists) for _ in range(min(batch, evaluations - len(out)))]
        cases = []
        for t in trials:
            p = t.params
            pose = loc.place_start(list(pose0), ref_start, p["distance"], p["bearing"], p["heading"])
            data = dict(base, initial=dict(base["initial"], pose=pose), simulation=dict(base["simulation"], ts=p["ts"]))
            cases.append(Case(data, str(scenario), loaded.sha256, loaded.name, t.number, 0))
        f = evaluate("fuzzy", [fuzzy], cases, list(DEFINITIONS), pool)
        m = {ff: evaluate("mpc", [c], [cs for cs, t in zip(cases, trials) if t.params["feedforward"] == ff],
                          list(DEFINITIONS), pool) for ff, c in mpcs.items()}
        seen = {ff: 0 for ff in FEEDFORWARDS}
        for k, t in enumerate(trials):
            p = t.params
            d = DEFINITIONS.index(p["definition"])
            ff = p["feedforward"]
            fv = float(f.values[0, k, d])
            mv = float(m[ff].values[0, seen[ff], d])
            seen[ff] += 1
            value = miss(fv, mv)
            study.tell(t, value if math.isfinite(value) else 1e9)
            out.append(SetupTrial(t.number, p["distance"], p["bearing"], p["heading"], p["ts"], ff, p["definition"],
                                  cases[k].scenario["initial"]["pose"], fv, mv, value))
        if progress:
            progress(len(out), min(s.miss for s in out))
    return out


def table(trials: list[SetupTrial]) -> list[dict[str, Any]]:
    """CSV-ready rows."""
    return [{"trial": s.number, "x0": s.pose[0], "y0": s.pose[1], "theta0": s.pose[2], "start_distance": s.distance,
             "ts": s.ts, "feedforward": s.feedforward, "definition": s.definition, "fuzzy": s.fuzzy, "mpc": s.mpc,
             "miss": s.miss} for s in trials]


def verdict(trials: list[SetupTrial], tolerance: float = 0.10) -> str:
    """One paragraph from the numbers."""
    best = sorted(trials, key=lambda s: s.miss)
    hits = [s for s in best if s.miss <= tolerance]
    first = trials[0]
    head = (f"Searched {len(trials)} setups (start pose within 2 m of the reference start with any heading, Ts in "
            f"{', '.join(f'{t:g}' for t in TS_CHOICES)} s, feedforward klancar or Eq. 19, error as "
            f"{', '.join(DEFINITIONS)}). The paper's own reading (the scenario's start, Ts = 0.1 s, Eq. 19, Σ e) gives "
            f"fuzzy {first.fuzzy:.2f} and MPC {first.mpc:.2f} against 27.02 and 37.50 (miss {first.miss * 100:.0f} %). ")
    if hits:
        s = hits[0]
        return head + (f"{len(hits)} setup(s) give both numbers to within {tolerance * 100:.0f} %; the closest: start "
                       f"({s.pose[0]:.3f}, {s.pose[1]:.3f}, {s.pose[2]:.3f}), Ts = {s.ts:g} s, {s.feedforward}, "
                       f"{s.definition}: fuzzy {s.fuzzy:.2f}, MPC {s.mpc:.2f} (miss {s.miss * 100:.1f} %). Readings among the "
                       f"matches: Ts {sorted({f'{h.ts:g}' for h in hits})} s, feedforward "
                       f"{sorted({h.feedforward for h in hits})}, error {sorted({h.definition for h in hits})}. A match is "
                       "not evidence that the paper used that setup: the start pose alone has three free coordinates "
                       "against two target numbers, so matching setups are expected to exist, and many were tried.")
    s = best[0]
    return head + (f"No setup found gives both to within {tolerance * 100:.0f} %; the closest: start ({s.pose[0]:.3f}, "
                   f"{s.pose[1]:.3f}, {s.pose[2]:.3f}), Ts = {s.ts:g} s, {s.feedforward}, {s.definition}: fuzzy "
                   f"{s.fuzzy:.2f}, MPC {s.mpc:.2f} (miss {s.miss * 100:.1f} %).")


def best_rows(trials: list[SetupTrial], n: int = 10) -> list[SetupTrial]:
    """The ``n`` closest setups."""
    order = np.argsort([s.miss for s in trials], kind="stable")
    return [trials[int(i)] for i in order[:n]]
