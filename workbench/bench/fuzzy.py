"""Benchmark: the fuzzy control step and the build of a 125-rule rule base.

- fuzzy step: both outputs of ``rulebases/paper.toml`` (v and omega), plain scikit-fuzzy
  (``ControlSystem(rules)`` + ``compute()``, the library as documented), our scikit-fuzzy path
  (same library, traps handled) and the fast engine, medians measured in the same run;
- build: a generated 125-rule system (three inputs × five terms) with scikit-fuzzy's own
  ``ControlSystem(rules)`` (one ``addrule`` per rule) versus our one-pass build.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

from workbench.bench import Figure, median_time

RULEBASE = Path(__file__).resolve().parents[2] / "rulebases" / "paper.toml"


def generated_rulebase(terms: int = 5, inputs: int = 3) -> Any:
    """A rule base with ``terms ** inputs`` rules: every combination of input terms."""
    from workbench.fuzzy.definition import RuleBase

    names = [f"T{k}" for k in range(terms)]
    centres = [-1.0 + 2.0 * k / (terms - 1) for k in range(terms)]
    width = 2.0 / (terms - 1)
    shape = {n: {"shape": "trimf", "params": [c - width, c, c + width]} for n, c in zip(names, centres)}
    signals = ["e1", "e2", "e3", "range_error", "heading_error"][:inputs]
    data = {"name": "generated", "inputs": {s: {"signal": s, "universe": [-1.0, 1.0], "terms": shape} for s in signals},
            "outputs": {"omega": {"command": "omega", "universe": [-1.0, 1.0], "terms": shape}},
            "rules": [{"if": dict(zip(signals, combo)), "then": {"omega": names[sum(names.index(c) for c in combo) % terms]}}
                      for combo in itertools.product(names, repeat=inputs)]}
    return RuleBase.model_validate(data)


def suite(quick: bool) -> list[Figure]:
    from workbench.fuzzy.build import (SkfuzzyEngine, library_control_system, library_step,
                                       ordered_control_system, skfuzzy_rules)
    from workbench.fuzzy.definition import load
    from workbench.fuzzy.fast import FastEngine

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

    loaded = load_scenario(RULEBASE.parents[1] / "scenarios" / "paper.toml")
    sc = loaded.scenario
    ref = sc.reference()
    ctl = build("fuzzy", ControllerContext(sc.robot, sc.simulation.ts, ref, {"rulebase": str(RULEBASE)}))
    step = float(simulate(loaded, ctl, ref).metrics["compute_time_median_s"])
    figs.append(Figure("fuzzy_controller_step_paper", step * 1e6, "µs", "<= 10 µs", step <= 10e-6,
                       "whole controller step in the 301-step paper run (errors, engine, policy), median"))
    from workbench.fuzzy.verify import compare

    for path in sorted(RULEBASE.parent.glob("*.toml")):
        for out, r in compare(load(path), n_random=300 if quick else 2000, seed=0).items():
            figs.append(Figure(f"fuzzy_agreement_{path.stem}_{out}", r["relative"], "of range", "", None,
                               f"max |fast - skfuzzy| = {r['max_abs']:.3g} over {r['points']} random+edge inputs; "
                               f"table bound {r['table_bound']:.3g}; no-rule-fired mismatches {r['fired_mismatch']}"))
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
