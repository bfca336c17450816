"""Exact Mamdani inference in NumPy, step for step as scikit-fuzzy 0.5.0 computes it.

A rule base is compiled into one :class:`System` per output (the rules with a consequent on that
output and the inputs they read). scikit-fuzzy's arithmetic, replicated here:

1. fuzzify: clip the input to its universe, then interpolate each term's membership function
   *sampled on the universe* (``np.interp``, zero outside);
2. fire: fold the clauses of a rule left to right with AND (min or product) / OR (max or
   probabilistic sum), ``not`` = 1 − μ; activation = firing × weight;
3. accumulate the activations of one output term in rule order (max, sum or probabilistic sum);
   terms no rule names take no part;
4. upsample the output universe with the points where each used term crosses its cut, clip each
   term at its cut (``min``; ``product`` implication scales instead — our extension, scikit-fuzzy
   has none), combine the terms with max;
5. defuzzify on that upsampled universe (centroid and bisector assume straight lines between points).

"No rule fired" (every activation of the output is 0, or the aggregated set is empty) gives NaN,
where scikit-fuzzy silently drops the output.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from workbench.fuzzy.definition import RuleBase, parse_clause
from workbench.fuzzy.membership import sample, universe

Op = Callable[[Any, Any], Any]


def probabilistic_sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a + b − a·b (the probabilistic OR).

    Examples
    --------
    >>> float(probabilistic_sum(np.float64(0.5), np.float64(0.5)))
    0.75
    """
    return a + b - a * b


def bounded_sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a + b, as scikit-fuzzy accumulates with ``sum`` (not clipped to 1).

    Examples
    --------
    >>> float(bounded_sum(np.float64(0.5), np.float64(0.75)))
    1.25
    """
    return a + b


#: operator registries (name → function), shared with the scikit-fuzzy builder.
AND_OPS: dict[str, Op] = {"min": np.fmin, "product": np.multiply}
OR_OPS: dict[str, Op] = {"max": np.fmax, "probabilistic_sum": probabilistic_sum}
ACCUMULATION: dict[str, Op] = {"max": np.fmax, "sum": bounded_sum, "probabilistic_sum": probabilistic_sum}


@dataclass(frozen=True)
class CompiledRule:
    """One rule as it acts on one output: clauses (input position, term row, negated)."""

    index: int
    label: str
    clauses: tuple[tuple[int, int, bool], ...]
    join: str
    term: int
    weight: float


@dataclass(frozen=True)
class System:
    """The single-output Mamdani system of one output (sampled arrays, no scikit-fuzzy objects)."""

    output: str
    inputs: tuple[str, ...]
    in_universe: tuple[np.ndarray, ...]
    in_mf: tuple[np.ndarray, ...]          # per input: (terms, resolution)
    in_terms: tuple[tuple[str, ...], ...]
    out_universe: np.ndarray
    out_mf: np.ndarray                     # (terms, resolution)
    out_terms: tuple[str, ...]
    used: tuple[int, ...]                  # output term rows some rule names, in term order
    rules: tuple[CompiledRule, ...]
    and_op: Op
    or_op: Op
    accumulate: Op
    implication: str
    defuzzification: str

    @property
    def bounds(self) -> tuple[tuple[float, float], ...]:
        """(min, max) of every input universe."""
        return tuple((float(u[0]), float(u[-1])) for u in self.in_universe)


def compile_systems(rb: RuleBase) -> list[System]:
    """One :class:`System` per output of ``rb``, in output order."""
    inf = rb.inference
    res = inf.resolution
    systems = []
    for out_name, out in rb.outputs.items():
        rules_idx = [i for i, r in enumerate(rb.rules) if out_name in r.then]
        names: list[str] = []
        for i in rules_idx:
            for name in rb.rules[i].if_:
                if name not in names:
                    names.append(name)
        names = [n for n in rb.inputs if n in names]
        in_u, in_mf, in_terms = [], [], []
        for n in names:
            var = rb.inputs[n]
            u = universe(var.universe[0], var.universe[1], res)
            in_u.append(u)
            in_mf.append(np.array([sample(t.shape, t.params, u) for t in var.terms.values()]))
            in_terms.append(tuple(var.terms))
        out_u = universe(out.universe[0], out.universe[1], res)
        out_terms = tuple(out.terms)
        compiled = []
        for i in rules_idx:
            r = rb.rules[i]
            clauses = []
            for name, text in r.if_.items():
                neg, term = parse_clause(text)
                pos = names.index(name)
                clauses.append((pos, in_terms[pos].index(term), neg))
            compiled.append(CompiledRule(i, rb.label(i), tuple(clauses), r.join, out_terms.index(r.then[out_name]), r.weight))
        used = tuple(sorted({c.term for c in compiled}))
        systems.append(System(out_name, tuple(names), tuple(in_u), tuple(in_mf), tuple(in_terms), out_u,
                              np.array([sample(t.shape, t.params, out_u) for t in out.terms.values()]),
                              out_terms, used, tuple(compiled), AND_OPS[inf.and_], OR_OPS[inf.or_],
                              ACCUMULATION[inf.aggregation], inf.implication, inf.defuzzification))
    return systems


def fuzzify(system: System, values: Sequence[Any]) -> list[np.ndarray]:
    """Memberships of every input term, (terms, points), for inputs ``values`` (clipped to the universes)."""
    out = []
    for u, mf, x in zip(system.in_universe, system.in_mf, values):
        xx = np.clip(np.asarray(x, dtype=float), u[0], u[-1])
        out.append(np.array([np.interp(xx, u, row, left=0.0, right=0.0) for row in mf]))
    return out


def activations(system: System, mu: list[np.ndarray]) -> np.ndarray:
    """Rule activations (firing × weight), shape (rules, points), from :func:`fuzzify`'s memberships."""
    acts = []
    for rule in system.rules:
        value = None
        for pos, row, neg in rule.clauses:
            m = mu[pos][row]
            m = 1.0 - m if neg else m
            value = m if value is None else (system.and_op if rule.join == "and" else system.or_op)(value, m)
        acts.append(np.asarray(value) * rule.weight)
    return np.array(acts)


def cuts(system: System, acts: np.ndarray) -> dict[int, float]:
    """Accumulated activation of every used output term (rule order, scikit-fuzzy's accumulation)."""
    out: dict[int, float] = {}
    for rule, a in zip(system.rules, acts):
        out[rule.term] = float(a) if rule.term not in out else float(system.accumulate(np.float64(a), np.float64(out[rule.term])))
    return out


def _crossings(x: np.ndarray, mf: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Universe points where each sampled term ``mf[k]`` crosses its level ``y[k]`` (scikit-fuzzy's
    method: ``>`` for a zero level, ``>=`` otherwise), all terms at once."""
    above = np.where(y[:, None] == 0.0, mf > 0.0, mf >= y[:, None])
    rows, idx = np.nonzero(np.diff(above, axis=1))
    m0, m1 = mf[rows, idx], mf[rows, idx + 1]
    return x[idx] + (y[rows] - m0) * (x[idx + 1] - x[idx]) / (m1 - m0)


def aggregate(system: System, term_cuts: dict[int, float]) -> tuple[np.ndarray, np.ndarray]:
    """The upsampled output universe and the aggregated output set on it."""
    x = system.out_universe
    rows = sorted(term_cuts)
    if not rows:
        return x, np.zeros_like(x)
    mfs = system.out_mf[rows]
    c = np.array([term_cuts[t] for t in rows])
    grid = np.union1d(x, _crossings(x, mfs, c))
    # np.interp of every term at once: same segments, same weights
    j = np.clip(np.searchsorted(x, grid, side="right") - 1, 0, len(x) - 2)
    w = (grid - x[j]) / (x[j + 1] - x[j])
    up = mfs[:, j] + (mfs[:, j + 1] - mfs[:, j]) * w
    sets = c[:, None] * up if system.implication == "product" else np.minimum(c[:, None], up)
    return grid, sets.max(axis=0) if len(rows) > 1 else np.maximum(sets[0], 0.0)


def centroid(x: np.ndarray, mf: np.ndarray) -> float:
    """Centroid of a piecewise-linear set (scikit-fuzzy's formula, vectorised).

    Examples
    --------
    >>> round(centroid(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0])), 12)
    1.0
    """
    dx = np.diff(x)
    y1, y2 = mf[:-1], mf[1:]
    s = y1 + y2
    area = 0.5 * dx * s
    ok = (s > 0) & (dx > 0)
    moment = np.where(ok, x[:-1] + dx * (2.0 * y2 + y1) / (3.0 * np.where(ok, s, 1.0)), 0.0)
    return float(np.sum(moment * area) / max(float(np.sum(area)), float(np.finfo(float).eps)))


def _bisector(x: np.ndarray, mf: np.ndarray) -> float:
    import skfuzzy

    return float(skfuzzy.defuzz(x, mf, "bisector"))


def _of_maximum(pick: Callable[[np.ndarray], float]) -> Callable[[np.ndarray, np.ndarray], float]:
    return lambda x, mf: float(pick(x[mf == mf.max()]))


#: defuzzifier registry (name → function of (universe, set)).
DEFUZZIFIERS: dict[str, Callable[[np.ndarray, np.ndarray], float]] = {
    "centroid": centroid,
    "bisector": _bisector,
    "mom": _of_maximum(np.mean),
    "som": _of_maximum(np.min),
    "lom": _of_maximum(np.max),
}


def evaluate(system: System, values: Sequence[float]) -> tuple[float, np.ndarray]:
    """Crisp output (NaN when no rule fired) and the rule activations for one input point."""
    acts = activations(system, fuzzify(system, [float(v) for v in values]))
    if not np.any(acts > 0):
        return float("nan"), acts
    grid, agg = aggregate(system, cuts(system, acts))
    if not np.any(agg > 0):
        return float("nan"), acts
    return DEFUZZIFIERS[system.defuzzification](grid, agg), acts


def evaluate_many(system: System, points: Sequence[np.ndarray], chunk: int = 1024) -> np.ndarray:
    """Crisp outputs at many points (NaN where no rule fired), vectorised for centroid.

    Same arithmetic as :func:`evaluate`: the upsampled universe is built per point as the sorted
    union of the universe and the cut crossings, padded with repeats of the first universe point
    (a repeated point is a zero-width segment, which adds nothing to a centroid). Other
    defuzzifiers fall back to :func:`evaluate` point by point.
    """
    pts = [np.asarray(p, dtype=float).ravel() for p in points]
    m = pts[0].size
    if system.defuzzification != "centroid":
        return np.array([evaluate(system, [p[k] for p in pts])[0] for k in range(m)])
    out = np.empty(m)
    for s in range(0, m, chunk):
        out[s:s + chunk] = _centroid_chunk(system, [p[s:s + chunk] for p in pts])
    return out


def _centroid_chunk(system: System, pts: list[np.ndarray]) -> np.ndarray:
    acts = activations(system, fuzzify(system, pts))          # (rules, P)
    x, n = system.out_universe, len(system.out_universe)
    rows = sorted({r.term for r in system.rules})
    cut: dict[int, np.ndarray] = {}
    for rule, a in zip(system.rules, acts):
        cut[rule.term] = a if rule.term not in cut else system.accumulate(a, cut[rule.term])
    P = acts.shape[1]
    cand = [np.broadcast_to(x, (P, n))]
    many = np.zeros(P, dtype=bool)
    for t in rows:
        mf, c = system.out_mf[t], cut[t][:, None]
        above = np.where(c == 0.0, mf[None, :] > 0.0, mf[None, :] >= c)
        d = np.diff(above, axis=1)
        many |= d.sum(axis=1) > 2          # every shape is unimodal: at most two crossings
        has = d.any(axis=1)
        for i in (d.argmax(axis=1), n - 2 - d[:, ::-1].argmax(axis=1)):
            den = mf[i + 1] - mf[i]
            xc = x[i] + (cut[t] - mf[i]) * (x[i + 1] - x[i]) / np.where(den != 0.0, den, 1.0)
            cand.append(np.where(has, xc, x[0])[:, None])
    grid = np.sort(np.concatenate(cand, axis=1), axis=1)       # (P, G)
    j = np.clip(np.searchsorted(x, grid.ravel(), side="right") - 1, 0, n - 2).reshape(grid.shape)
    w = (grid - x[j]) / (x[j + 1] - x[j])
    agg = np.zeros_like(grid)
    for t in rows:
        mf, c = system.out_mf[t], cut[t][:, None]
        up = mf[j] + (mf[j + 1] - mf[j]) * w
        agg = np.maximum(agg, c * up if system.implication == "product" else np.minimum(c, up))
    dx = np.diff(grid, axis=1)
    y1, y2 = agg[:, :-1], agg[:, 1:]
    ssum = y1 + y2
    area = 0.5 * dx * ssum
    ok = (ssum > 0) & (dx > 0)
    moment = np.where(ok, grid[:, :-1] + dx * (2.0 * y2 + y1) / (3.0 * np.where(ok, ssum, 1.0)), 0.0)
    total = area.sum(axis=1)
    value = (moment * area).sum(axis=1) / np.maximum(total, np.finfo(float).eps)
    fired = np.any(acts > 0, axis=0) & np.any(agg > 0, axis=1)
    value = np.where(fired, value, np.nan)
    for k in np.nonzero(many)[0]:
        value[k] = evaluate(system, [p[k] for p in pts])[0]
    return value
