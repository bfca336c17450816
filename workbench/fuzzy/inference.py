"""Exact fuzzy inference on arrays: Mamdani step for step as scikit-fuzzy 0.5.0 computes it, and Sugeno.

A rule base is compiled into one :class:`System` per output (the rules with a consequent on that
output and the inputs they read). Every function takes arrays of points and works on all of them
at once. The Mamdani arithmetic is scikit-fuzzy's, replicated:

1. fuzzify: clip each input to its universe, then interpolate each term's membership function
   *sampled on the variable's own universe* (``np.interp``, zero outside);
2. fire: each clause's membership goes through its hedges (``not``, ``very`` … of
   :mod:`~workbench.fuzzy.hedges`); the clauses of a rule are folded left to right with AND
   (a t-norm) or OR (an s-norm); activation = firing × weight;
3. accumulate the activations of one output term in rule order (``aggregation``); terms no rule
   names take no part;
4. upsample the output universe with the points where each used term crosses its cut, shape each
   term by its cut (``min`` clips; ``product`` scales — our extension, scikit-fuzzy has only
   ``min``), combine the terms with max;
5. defuzzify on that upsampled universe (:mod:`~workbench.fuzzy.defuzzify`: for centroid, mom, som
   and lom without building it, from the set on the universe samples corrected at the crossings).

Sugeno systems (:mod:`~workbench.fuzzy.sugeno`) share steps 1–2. "No rule fired" (every
activation of the output is 0, or the aggregated set is empty) gives NaN, where scikit-fuzzy
silently drops the output.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from workbench.fuzzy.compiled import CompiledRule, System
from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.defuzzify import DEFUZZIFIERS, GENERAL, aggregate_sets, crossings
from workbench.fuzzy.hedges import apply
from workbench.fuzzy.membership import sample
from workbench.fuzzy.operators import AGGREGATIONS, AND_OPS, OR_OPS
from workbench.fuzzy.sugeno import sugeno_values

#: largest number of (point × output-grid) values computed at once (bounds memory to ~100 MB).
CHUNK_VALUES = 2_000_000


def _reads(rb: RuleBase, out_name: str, rules: list[int]) -> list[str]:
    """Inputs the system of ``out_name`` reads, in input order: its rules' if clauses and, for
    Sugeno, every input with a non-zero coefficient in a linear consequent its rules name."""
    names = {n for i in rules for n in rb.rules[i].if_}
    if rb.type == "sugeno":
        terms = rb.outputs[out_name].terms
        for i in rules:
            t = terms[rb.rules[i].then[out_name]]
            if t.shape == "linear":
                names |= {n for n, p in zip(rb.inputs, t.params[:-1]) if p != 0.0}
    return [n for n in rb.inputs if n in names]


def compile_systems(rb: RuleBase) -> list[System]:
    """One :class:`System` per output of ``rb``, in output order."""
    inf = rb.inference
    systems = []
    for out_name, out in rb.outputs.items():
        rules_idx = [i for i, r in enumerate(rb.rules) if out_name in r.then]
        names = _reads(rb, out_name, rules_idx)
        in_u = [rb.sampled(n) for n in names]
        in_mf = [np.array([sample(t.shape, t.params, u) for t in rb.inputs[n].terms.values()]) for n, u in zip(names, in_u)]
        in_terms = [tuple(rb.inputs[n].terms) for n in names]
        out_terms = tuple(out.terms)
        if rb.type == "sugeno":
            out_u = np.array([out.universe[0], out.universe[1]], dtype=float)
            pos = {n: k for k, n in enumerate(names)}
            coef = np.zeros((len(out_terms), len(names) + 1))
            for row, t in enumerate(out.terms.values()):
                coef[row, -1] = t.params[-1]
                if t.shape == "linear":
                    for n, p in zip(rb.inputs, t.params[:-1]):
                        if n in pos:
                            coef[row, pos[n]] = p
            out_mf = coef
        else:
            out_u = rb.sampled(out_name)
            out_mf = np.array([sample(t.shape, t.params, out_u) for t in out.terms.values()])
        compiled = []
        for i in rules_idx:
            r = rb.rules[i]
            clauses = []
            for name, text in r.if_.items():
                c = rb.clause(name, text)
                p = names.index(name)
                clauses.append((p, in_terms[p].index(c.term), c.hedges))
            compiled.append(CompiledRule(i, rb.label(i), tuple(clauses), r.join, out_terms.index(r.then[out_name]), r.weight))
        used = tuple(sorted({c.term for c in compiled}))
        shapes = tuple(tuple((t.shape, tuple(t.params)) for t in rb.inputs[n].terms.values()) for n in names)
        systems.append(System(out_name, rb.type, tuple(names), tuple(in_u), tuple(in_mf), tuple(in_terms), out_u, out_mf,
                              out_terms, used, tuple(compiled), AND_OPS[inf.and_], OR_OPS[inf.or_],
                              AGGREGATIONS[inf.aggregation], inf.implication, rb.defuzzification, shapes))
    return systems


def clipped(system: System, values: Sequence[Any]) -> list[np.ndarray]:
    """The input values as flat float arrays, clipped to their universes (scikit-fuzzy's rule)."""
    return [np.clip(np.asarray(x, dtype=float).ravel(), u[0], u[-1]) for u, x in zip(system.in_universe, values)]


def fuzzify(system: System, values: Sequence[Any]) -> list[np.ndarray]:
    """Memberships of every input term, (terms, points), for ``values`` (clipped to the universes):
    Mamdani interpolates each term sampled on its universe (scikit-fuzzy's way); Sugeno evaluates
    each term's formula at the value itself (MATLAB's way: a Sugeno system samples nothing)."""
    xs = clipped(system, values)
    if system.kind == "sugeno":
        return [np.array([sample(shape, params, x) for shape, params in terms]).reshape(len(terms), -1)
                for terms, x in zip(system.in_shapes, xs)]
    return [np.array([np.interp(x, u, row, left=0.0, right=0.0) for row in mf]).reshape(len(mf), -1)
            for u, mf, x in zip(system.in_universe, system.in_mf, xs)]


def activations(system: System, mu: list[np.ndarray]) -> np.ndarray:
    """Rule activations (firing × weight), shape (rules, points), from :func:`fuzzify`'s memberships.

    Each distinct hedged literal is computed once; rules with the same number of clauses and the
    same join are folded together, clause by clause from the left (the order scikit-fuzzy folds)."""
    points = mu[0].shape[1] if mu else 1
    literal: dict[tuple[int, int, tuple[str, ...]], int] = {}
    rows: list[np.ndarray] = []
    for rule in system.rules:
        for lit in rule.clauses:
            if lit not in literal:
                literal[lit] = len(rows)
                rows.append(apply(lit[2], mu[lit[0]][lit[1]]))
    table = np.array(rows).reshape(len(rows), points)
    out = np.empty((len(system.rules), points))
    groups: dict[tuple[int, str], list[int]] = {}
    for k, rule in enumerate(system.rules):
        groups.setdefault((len(rule.clauses), rule.join if len(rule.clauses) > 1 else "and"), []).append(k)
    for (n, join), members in groups.items():
        idx = np.array([[literal[c] for c in system.rules[k].clauses] for k in members])
        op = system.and_op if join == "and" else system.or_op
        value = table[idx[:, 0]]
        for j in range(1, n):
            value = op(value, table[idx[:, j]])
        out[members] = value * np.array([system.rules[k].weight for k in members])[:, None]
    return out


def term_cuts(system: System, acts: np.ndarray) -> dict[int, np.ndarray]:
    """Accumulated activation of every used output term, (points,), in rule order."""
    cut: dict[int, np.ndarray] = {}
    for rule, a in zip(system.rules, acts):
        cut[rule.term] = a if rule.term not in cut else system.accumulate(a, cut[rule.term])
    return cut


def cuts(system: System, acts: np.ndarray) -> dict[int, float]:
    """:func:`term_cuts` at one point, as floats (for the firing view)."""
    return {t: float(np.asarray(c).ravel()[0]) for t, c in term_cuts(system, acts.reshape(len(system.rules), -1)).items()}


def aggregate(system: System, term_cut: dict[int, float]) -> tuple[np.ndarray, np.ndarray]:
    """The upsampled output universe and the aggregated output set at one point (Mamdani)."""
    x = system.out_universe
    rows = sorted(term_cut)
    if not rows:
        return x, np.zeros_like(x)
    c = np.array([term_cut[t] for t in rows])
    grid = np.union1d(x, crossings(x, system.out_mf[rows], c))
    return grid, aggregate_sets(x, system.out_mf[rows], c[None, :], grid[None, :], system.implication)[0]


def _mamdani(system: System, acts: np.ndarray, general: bool = False) -> np.ndarray:
    """Crisp Mamdani outputs at every point of ``acts`` (rules, points); NaN where nothing fired.
    ``general``: the upsampled grid built per point (the reference of the fast path)."""
    points = acts.shape[1]
    if not system.rules:
        return np.full(points, np.nan)
    width = len(system.out_universe) + 2 * len(system.used)
    chunk = max(1, CHUNK_VALUES // width)
    cut = term_cuts(system, acts)
    rows = sorted(cut)
    out = np.empty(points)
    mf = system.out_mf[rows]
    for s in range(0, points, chunk):
        c = np.stack([cut[t][s:s + chunk] for t in rows], axis=1)            # (P, terms)
        out[s:s + chunk] = (GENERAL if general else DEFUZZIFIERS)[system.defuzzification](
            system.out_universe, mf, c, system.implication)
    out[~np.any(acts > 0, axis=0)] = np.nan
    return out


def values_and_activations(system: System, values: Sequence[Any], general: bool = False
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Crisp outputs (NaN where no rule fired), shape (points,), and the rule activations
    (rules, points) at the points ``values`` (one array per input of the system); ``general``:
    Mamdani defuzzification on the upsampled grid built per point instead of the fast path
    (:mod:`~workbench.fuzzy.defuzzify`; equal to it, the reference it is tested against)."""
    xs = clipped(system, values)
    points = max((x.size for x in xs), default=1)
    xs = [np.broadcast_to(x, (points,)) for x in xs]
    acts = activations(system, fuzzify(system, xs)) if system.rules else np.zeros((0, points))
    if system.kind == "sugeno":
        return sugeno_values(system, acts, xs), acts
    return _mamdani(system, acts, general), acts


def evaluate_many(system: System, points: Sequence[Any]) -> np.ndarray:
    """Crisp outputs at many points (NaN where no rule fired), vectorised."""
    return values_and_activations(system, points)[0]


def evaluate(system: System, values: Sequence[float]) -> tuple[float, np.ndarray]:
    """Crisp output (NaN when no rule fired) and the rule activations, (rules,), at one point."""
    y, acts = values_and_activations(system, [np.array([float(v)]) for v in values])
    return float(y[0]), acts[:, 0]


__all__ = ["CompiledRule", "System", "activations", "aggregate", "compile_systems", "cuts", "evaluate",
           "evaluate_many", "fuzzify", "term_cuts", "values_and_activations"]
