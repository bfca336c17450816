"""A rule base from a user's scikit-fuzzy ``ControlSystem``, so skfuzzy code can be saved as TOML.

scikit-fuzzy keeps each term as membership values sampled on the variable's universe, not as a
shape. :func:`recognise` finds the shape: for each of our shapes (simplest first) it derives
parameters from the samples (feet, shoulders, peak, half-height points), refines them by least
squares, and accepts the first shape whose own samples reproduce the term's to 1e-9. A term no
shape reproduces, an uneven universe, an operator that is none of ours, a rule whose antecedent
mixes AND and OR, or a variable that is both an input and an output is refused with the place
it is found. Operators are recognised by their values (a lambda computing ``a * b`` is
``product``), not by their names.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from workbench.errors import InputError, Problem
from workbench.fuzzy.membership import SHAPES, param_problem, sample
from workbench.fuzzy.operators import AGGREGATIONS, AND_OPS, MAMDANI_DEFUZZIFIERS, OR_OPS

#: largest difference between a recognised shape's samples and the term's.
TOLERANCE = 1e-9
ORDER = ("trimf", "trapmf", "gaussmf", "gbellmf", "sigmf", "smf", "zmf", "pimf", "gauss2mf", "psigmf", "dsigmf")


def _guesses(x: np.ndarray, m: np.ndarray) -> dict[str, list[list[float]]]:
    """Starting parameters per shape, read off the samples."""
    step = x[1] - x[0]
    pos = np.nonzero(m > 1e-12)[0]
    top = np.nonzero(m >= m.max() - 1e-12)[0]
    lo_i, hi_i = pos[0], pos[-1]
    a = x[lo_i - 1] if lo_i > 0 else x[0] - (step if m[0] < 1 - 1e-12 else 0.0)
    d = x[hi_i + 1] if hi_i < len(x) - 1 else x[-1] + (step if m[-1] < 1 - 1e-12 else 0.0)
    b, c = x[top[0]], x[top[-1]]
    peak = float(x[int(np.argmax(m))])
    half = x[m >= 0.5 * m.max()]
    width = max(float(half[-1] - half[0]), step)
    mid_up = float(x[np.argmin(np.abs(m - 0.5))])
    rising = m[-1] >= m[0]
    slope = (4.0 if rising else -4.0) / max(width, step)
    return {
        "trimf": [[a, peak, d], [a, b, d]], "trapmf": [[a, b, c, d]], "pimf": [[a, b, c, d]],
        "gaussmf": [[peak, width / 2.3548]], "gbellmf": [[width / 2.0, 2.0, peak]],
        "sigmf": [[mid_up, slope]], "smf": [[a, b]], "zmf": [[c, d]],
        "gauss2mf": [[b, max((b - a) / 3.0, step), c, max((d - c) / 3.0, step)]],
        "psigmf": [[(a + b) / 2, 8.0 / max(b - a, step), (c + d) / 2, -8.0 / max(d - c, step)]],
        "dsigmf": [[(a + b) / 2, 8.0 / max(b - a, step), (c + d) / 2, 8.0 / max(d - c, step)]],
    }


def _fits(shape: str, params: list[float], x: np.ndarray, m: np.ndarray) -> bool:
    if param_problem(shape, params):
        return False
    with np.errstate(all="ignore"):
        return bool(np.max(np.abs(sample(shape, params, x) - m)) <= TOLERANCE)


def recognise(x: np.ndarray, m: np.ndarray) -> tuple[str, list[float]] | None:
    """(shape, params) of a shape whose samples on ``x`` equal ``m`` to :data:`TOLERANCE`, or None.

    Examples
    --------
    >>> x = np.arange(0.0, 11.0)
    >>> import skfuzzy
    >>> recognise(x, skfuzzy.trimf(x, [0, 5, 10]))
    ('trimf', [0.0, 5.0, 10.0])
    """
    from scipy.optimize import least_squares

    x, m = np.asarray(x, dtype=float), np.asarray(m, dtype=float)
    if not np.any(m > 0):
        return None
    for shape, starts in ((s, _guesses(x, m)[s]) for s in ORDER):
        for p0 in starts:
            p0 = [float(v) for v in p0]
            if _fits(shape, p0, x, m):
                return shape, p0

            def residual(p: np.ndarray, shape: str = shape) -> np.ndarray:
                with np.errstate(all="ignore"):
                    r = sample(shape, list(p), x) - m
                return np.nan_to_num(r, nan=1.0, posinf=1.0, neginf=-1.0)
            try:
                fit = least_squares(residual, np.array(p0), xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=400)
            except ValueError:
                continue
            p = [float(v) for v in fit.x]
            if _fits(shape, p, x, m):
                return shape, p
    return None


def _op_name(func: Callable[[Any, Any], Any], registry: dict[str, Callable[[Any, Any], Any]]) -> str | None:
    """The registry name whose values ``func`` gives on a grid of [0, 1]², or None."""
    g = np.linspace(0.0, 1.0, 11)
    a, b = np.meshgrid(g, g)
    try:
        got = np.asarray(func(a, b), dtype=float)
    except (TypeError, ValueError):
        return None
    for name, op in registry.items():
        if got.shape == a.shape and np.allclose(got, op(a, b), rtol=0, atol=1e-15):
            return name
    return None


def _flatten(node: Any, where: str, problems: list[Problem]) -> tuple[list[tuple[Any, bool]], str]:
    """The clauses (term, negated) of an antecedent tree and its one join, or a problem."""
    from skfuzzy.control.term import Term, TermAggregate

    if isinstance(node, Term):
        return [(node, False)], "and"
    if isinstance(node, TermAggregate) and node.kind == "not":
        if isinstance(node.term1, Term):
            return [(node.term1, True)], "and"
        problems.append(Problem("ControlSystem", where, "NOT of a combination (~(a & b)) has no rule-file form; "
                                                        "negate single terms"))
        return [], "and"
    clauses, joins = [], {node.kind}
    for child in (node.term1, node.term2):
        sub, join = _flatten(child, where, problems)
        clauses += sub
        if isinstance(child, TermAggregate) and child.kind in ("and", "or"):
            joins.add(join)
    if len(joins) > 1:
        problems.append(Problem("ControlSystem", where, "mixes AND and OR; a rule file joins all its clauses one "
                                                        "way: split the rule"))
    return clauses, node.kind


def from_skfuzzy(system: Any, name: str = "from_skfuzzy", source: str = "ControlSystem") -> dict[str, Any]:
    """Rule-base data (today's form, ready for :func:`workbench.fuzzy.io.from_data`) equal to a
    scikit-fuzzy ``ControlSystem``; every problem found is raised at once, located."""
    import skfuzzy.control as ctrl

    problems: list[Problem] = []
    data: dict[str, Any] = {"name": name, "description": "read from a scikit-fuzzy ControlSystem", "inference": {},
                            "inputs": {}, "outputs": {}, "rules": []}
    variables = list(system.fuzzy_variables)
    for v in variables:
        kind = "outputs" if isinstance(v, ctrl.Consequent) else "inputs"
        where = f"{v.label}"
        if not isinstance(v, (ctrl.Antecedent, ctrl.Consequent)):
            problems.append(Problem(source, where, "intermediate variables have no rule-file form"))
            continue
        u = np.asarray(v.universe, dtype=float)
        steps = np.diff(u)
        if len(u) < 3 or not np.allclose(steps, (u[-1] - u[0]) / (len(u) - 1), rtol=1e-9, atol=0):
            problems.append(Problem(source, f"{where}.universe", "needs at least 3 evenly spaced points (np.linspace "
                                                                 "or np.arange), as a rule file samples it"))
            continue
        var: dict[str, Any] = {"universe": [float(u[0]), float(u[-1])], "resolution": len(u), "terms": {}}
        for tname, term in v.terms.items():
            found = recognise(u, np.asarray(term.mf, dtype=float))
            if found is None:
                problems.append(Problem(source, f"{where}[{tname!r}]", "its membership samples match none of the shapes "
                                        f"{', '.join(SHAPES)} to {TOLERANCE:g}; build it with one of skfuzzy's shape functions"))
                continue
            var["terms"][tname] = {"shape": found[0], "params": found[1]}
        if kind == "outputs":
            method = str(v.defuzzify_method)
            if method not in MAMDANI_DEFUZZIFIERS:
                problems.append(Problem(source, f"{where}.defuzzify_method", f"'{method}' is none of "
                                                                             f"{', '.join(MAMDANI_DEFUZZIFIERS)}"))
            acc = _op_name(v.accumulation_method, AGGREGATIONS)
            if acc is None:
                problems.append(Problem(source, f"{where}.accumulation_method", "is none of max, sum, probabilistic_sum"))
            for key, value in (("defuzzification", method), ("aggregation", acc)):
                if data["inference"].setdefault(key, value) != value:
                    problems.append(Problem(source, where, f"its {key} differs from another output's; a rule file has one"))
        data[kind][v.label] = var
    for i, rule in enumerate(system.rules):
        where = f"rule {rule.label!r}" if isinstance(rule.label, str) else f"rules[{i}]"
        clauses, join = _flatten(rule.antecedent, where, problems)
        names = [t.parent.label for t, _ in clauses]
        if len(set(names)) != len(names):
            problems.append(Problem(source, where, "reads one input twice; a rule file has one clause per input"))
            continue
        for key, func, registry in (("and", rule.and_func, AND_OPS), ("or", rule.or_func, OR_OPS)):
            op = _op_name(func, registry)
            if op is None:
                problems.append(Problem(source, f"{where}.{key}_func", f"is none of {', '.join(registry)}"))
            elif data["inference"].setdefault(key, op) != op:
                problems.append(Problem(source, f"{where}.{key}_func", "differs from another rule's; a rule file has one"))
        weights = sorted({float(c.weight) for c in rule.consequent})
        for w in weights:
            entry: dict[str, Any] = {"if": {t.parent.label: ("not " if neg else "") + t.label for t, neg in clauses},
                                     "join": join,
                                     "then": {c.term.parent.label: c.term.label for c in rule.consequent if float(c.weight) == w},
                                     "weight": w}
            if isinstance(rule.label, str) and len(weights) == 1:
                entry["label"] = rule.label
            data["rules"].append(entry)
    if problems:
        raise InputError(problems)
    return data
