"""Benchmark: the fuzzy control step, arrays of points, ``workbench eval``'s start, and the build
of a 125-rule rule base.

- fuzzy step: both outputs of ``rulebases/paper.toml`` (v and omega), plain scikit-fuzzy
  (``ControlSystem(rules)`` + ``compute()``, the library as documented), our scikit-fuzzy path
  (same library, traps handled) and the fast engine, medians measured in the same run;
- arrays: 100 000 points of ``paper.toml`` and of the tipping tutorial through ``evaluate`` (fast
  and exact engines, one array call) against the same points through scikit-fuzzy's
  ``ControlSystemSimulation`` loop, as ratios in the same run (target >= 1000x), the fast
  engine's error bound beside them. The library loop runs on a 1 000-point subset (per point
  it does the same work whatever the point), scaled to 100 000;
- ``workbench eval`` of one point against the interpreter's own start with numpy and pandas
  imported (target <= 1.5x), medians of fresh processes;
- build: a generated 125-rule system (three inputs × five terms) with scikit-fuzzy's own
  ``ControlSystem(rules)`` (one ``addrule`` per rule) versus our one-pass build.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

from workbench.defaults import shipped
from workbench.bench import Figure, median_time

RULEBASE = shipped("rulebases/paper.toml")
TIPPING = RULEBASE.parent / "examples" / "tipping.toml"
POINTS = 100_000


def generated_rulebase(terms: int = 5, inputs: int = 3) -> Any:
    """A rule base with ``terms ** inputs`` rules: every combination of input terms."""
    from workbench.fuzzy.definition import RuleBase

    names = [f"T{k}" for k in range(terms)]
    centres = [-1.0 + 2.0 * k / (terms - 1) for k in range(terms)]
    width = 2.0 / (terms - 1)
    shape = {n: {"shape": "trimf", "params": [c - width, c, c + width]} for n, c in zip(names, centres)}
    signals = ["e1", "e2", "e3", "range_error", "heading_error"][:inputs]
    data = {"name": "generated", "inputs": {s: {"universe": [-1.0, 1.0], "terms": shape} for s in signals},
            "outputs": {"omega": {"universe": [-1.0, 1.0], "terms": shape}},
            "rules": [{"if": dict(zip(signals, combo)), "then": {"omega": names[sum(names.index(c) for c in combo) % terms]}}
                      for combo in itertools.product(names, repeat=inputs)]}
    return RuleBase.model_validate(data)


def array_figures(path: Path, quick: bool) -> list[Figure]:
    """100 000 points through ``evaluate`` (fast, exact) against scikit-fuzzy's simulation loop."""
    import numpy as np

    from workbench.fuzzy.engines import make_engine
    from workbench.fuzzy.io import load
    from workbench.fuzzy.skfuzzy import library_step

    rb = load(path)
    rng = np.random.default_rng(0)
    points = {n: rng.uniform(v.universe[0], v.universe[1], POINTS) for n, v in rb.inputs.items()}
    fast, exact, plain = make_engine(rb, "fast"), make_engine(rb, "exact"), library_step(rb)
    subset = 200 if quick else 1000
    t_lib = median_time(lambda: [plain({n: float(v[k]) for n, v in points.items()}) for k in range(subset)],
                        1, warmup=0) * POINTS / subset
    t_fast = median_time(lambda: fast.evaluate(points), 3 if quick else 5, warmup=1)
    t_exact = median_time(lambda: exact.evaluate(points), 1 if quick else 3, warmup=0)
    bound = ", ".join(f"{o} {b:.3g}" for o, b in fast.error_bounds.items())
    stem = path.stem
    return [
        Figure(f"fuzzy_array_{stem}_fast", t_fast, "s", "", None, f"{POINTS} points, fast engine, one evaluate() call"),
        Figure(f"fuzzy_array_{stem}_exact", t_exact, "s", "", None, f"{POINTS} points, exact engine, one evaluate() call"),
        Figure(f"fuzzy_array_{stem}_skfuzzy_loop", t_lib, "s", "", None,
               f"ControlSystemSimulation compute() per point, {subset} points timed and scaled to {POINTS}"),
        Figure(f"fuzzy_array_{stem}_speedup_fast", t_lib / t_fast, "x", ">= 1000x", t_lib / t_fast >= 1000,
               f"scikit-fuzzy loop / fast evaluate, same run; table error bound {bound}"),
        Figure(f"fuzzy_array_{stem}_speedup_exact", t_lib / t_exact, "x", ">= 1000x", t_lib / t_exact >= 1000,
               "scikit-fuzzy loop / exact evaluate (no table, equal to scikit-fuzzy to 1e-12), same run"),
    ]


def eval_start_figures(quick: bool) -> list[Figure]:
    """``workbench eval`` of one point against ``python -c 'import numpy, pandas'``, fresh processes."""
    import subprocess
    import sys

    def run(args: list[str]) -> None:
        subprocess.run([sys.executable, *args], check=True, capture_output=True)

    reps = 3 if quick else 7
    base = median_time(lambda: run(["-c", "import numpy, pandas"]), reps, warmup=1)
    one = median_time(lambda: run(["-m", "workbench", "eval", str(RULEBASE), "range_error=0.05", "heading_error=-0.3"]),
                      reps, warmup=1)
    return [Figure("fuzzy_eval_one_point", one, "s", "", None, "workbench eval rulebases/paper.toml, one point, fresh process"),
            Figure("fuzzy_eval_one_point_vs_start", one / base, "x", "<= 1.5x", one / base <= 1.5,
                   f"against python -c 'import numpy, pandas' ({base:.2f} s), same run")]


def suite(quick: bool) -> list[Figure]:
    from workbench.fuzzy.fast import FastEngine
    from workbench.fuzzy.io import load
    from workbench.fuzzy.skfuzzy import (SkfuzzyEngine, library_control_system, library_step, ordered_control_system,
                                         skfuzzy_rules)

    rb = load(RULEBASE)
    fast, ours, plain = FastEngine(rb), SkfuzzyEngine(rb), library_step(rb)
    counter = itertools.count()

    def values() -> dict[str, float]:  # a new point each call, so no cache can answer
        k = next(counter)
        return {"range_error": 0.001 + (k % 997) * 1e-3, "heading_error": -3.0 + (k % 991) * 6e-3}

    reps = 15 if quick else 101
    t_plain = median_time(lambda: plain(values()), reps, warmup=2)
    t_ours = median_time(lambda: ours.evaluate(values()), reps, warmup=2)
    point = values()

    def fast_batch() -> None:
        for _ in range(1000):
            fast.evaluate(point)
    t_fast = median_time(fast_batch, 11 if quick else 51, warmup=2) / 1000.0
    figs = [
        Figure("fuzzy_step_fast_paper", t_fast * 1e6, "µs", "<= 10 µs", t_fast <= 10e-6,
               "fast engine, both outputs of rulebases/paper.toml, median of batches of 1000"),
        Figure("fuzzy_step_skfuzzy_plain_paper", t_plain * 1e3, "ms", "", None,
               "ControlSystem(rules) + compute() for v and omega, as the library is documented"),
        Figure("fuzzy_step_skfuzzy_ours_paper", t_ours * 1e3, "ms", "", None,
               "our scikit-fuzzy path (rule order stored, state reset per call)"),
        Figure("fuzzy_step_speedup_vs_plain", t_plain / t_fast, "x", ">= 500x", t_plain / t_fast >= 500,
               "plain scikit-fuzzy / fast engine, same run"),
        Figure("fuzzy_step_speedup_vs_ours", t_ours / t_fast, "x", ">= 500x", t_ours / t_fast >= 500,
               "our scikit-fuzzy path / fast engine, same run"),
    ]
    from workbench.controllers import ControllerContext, build
    from workbench.scenario import load_scenario
    from workbench.simulate import simulate

    loaded = load_scenario(shipped("scenarios/paper.toml"))
    sc = loaded.scenario
    ref = sc.reference()
    ctl = build("fuzzy", ControllerContext(sc.robot, sc.simulation.ts, ref, {"rulebase": str(RULEBASE)}))
    step = float(simulate(loaded, ctl, ref).metrics["compute_time_median_s"])
    figs.append(Figure("fuzzy_controller_step_paper", step * 1e6, "µs", "<= 10 µs", step <= 10e-6,
                       "whole controller step in the 301-step paper run (errors, engine, policy), median"))
    from workbench.fuzzy.verify import compare

    for path in sorted(RULEBASE.parent.rglob("*.toml")):
        if "sugeno" in path.name:
            continue
        for out, r in compare(load(path), n_random=300 if quick else 2000, seed=0).items():
            figs.append(Figure(f"fuzzy_agreement_{path.stem}_{out}", r["relative"], "of range", "", None,
                               f"max |fast - skfuzzy| = {r['max_abs']:.3g} over {r['points']} random+edge inputs; "
                               f"table bound {r['table_bound']:.3g}; no-rule-fired mismatches {r['fired_mismatch']}"))
    figs += array_figures(RULEBASE, quick) + array_figures(TIPPING, quick) + eval_start_figures(quick)
    big = generated_rulebase()
    rules = skfuzzy_rules(big, "omega")
    n = len(rules)
    t_lib = median_time(lambda: library_control_system(skfuzzy_rules(big, "omega")), 1 if quick else 3, warmup=0)
    t_one = median_time(lambda: ordered_control_system(skfuzzy_rules(big, "omega")), 3 if quick else 7, warmup=1)
    figs += [
        Figure(f"fuzzy_build_{n}_rules_addrule", t_lib, "s", "", None, "scikit-fuzzy ControlSystem(rules): addrule per rule"),
        Figure(f"fuzzy_build_{n}_rules_ours", t_one, "s", "", None, "one-pass graph composition, stored rule order"),
        Figure(f"fuzzy_build_{n}_rules_speedup", t_lib / t_one, "x", "", None, "same run; includes making the Rule objects"),
    ]
    return figs
