"""Compare an engine with scikit-fuzzy on random and edge inputs (tests and ``workbench bench``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from workbench.fuzzy.definition import RuleBase


def sample_inputs(rb: RuleBase, n_random: int, seed: int = 0) -> list[dict[str, float]]:
    """Random points (10 % beyond each universe, to exercise clipping) plus edge points: universe
    ends, every term parameter, and just inside/outside them."""
    rng = np.random.default_rng(seed)
    names = list(rb.inputs)
    points = []
    for _ in range(n_random):
        p = {}
        for n in names:
            lo, hi = rb.inputs[n].universe
            pad = 0.1 * (hi - lo)
            p[n] = float(rng.uniform(lo - pad, hi + pad))
        points.append(p)
    for n in names:
        lo, hi = rb.inputs[n].universe
        edges = {lo, hi, lo - 1.0, hi + 1.0, 0.5 * (lo + hi)}
        for t in rb.inputs[n].terms.values():
            for q in t.params:
                edges.update({q, q + 1e-9 * (hi - lo), q - 1e-9 * (hi - lo)})
        for e in sorted(edges):
            p = {m: float(rng.uniform(rb.inputs[m].universe[0], rb.inputs[m].universe[1])) for m in names}
            p[n] = float(e)
            points.append(p)
    return points


def compare(rb: RuleBase, n_random: int = 2000, seed: int = 0, engine: str = "fast") -> dict[str, dict[str, Any]]:
    """Per output: max |engine − skfuzzy| over random and edge points (the engine evaluating all of
    them as one array), that relative to the output range, points compared, disagreements on
    whether a rule fired, and the engine's table bound."""
    from workbench.fuzzy.engines import make_engine
    from workbench.fuzzy.skfuzzy import SkfuzzyEngine

    sk, other = SkfuzzyEngine(rb), make_engine(rb, engine, "compare")
    points = sample_inputs(rb, n_random, seed)
    arrays = {n: np.array([p[n] for p in points]) for n in rb.inputs}
    got = other.evaluate(arrays)
    worst = {o: 0.0 for o in rb.outputs}
    fired_mismatch = {o: 0 for o in rb.outputs}
    for k, p in enumerate(points):
        a = sk.evaluate(p)
        for o in rb.outputs:
            b = float(got[o][k])
            if math.isnan(a[o]) or math.isnan(b):
                fired_mismatch[o] += math.isnan(a[o]) != math.isnan(b)
            else:
                worst[o] = max(worst[o], abs(a[o] - b))
    out = {}
    for o, var in rb.outputs.items():
        span = var.universe[1] - var.universe[0]
        out[o] = {"max_abs": worst[o], "relative": worst[o] / span, "points": len(points),
                  "fired_mismatch": fired_mismatch[o], "table_bound": other.error_bounds[o]}
    return out
