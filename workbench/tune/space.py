"""The search space of a tuning spec: named parameters, their distributions, and the decoding of
a point into controller options and rule-base edits.

Membership parameters are not searched directly. Each tuned parameter p gets a unit coordinate
u_p ∈ [0, 1] and its value is decoded in a fixed order (terms in file order, each term's
parameters in the shape's order)::

    lower_p = max(L_p, value of every predecessor of p)
    value_p = lower_p + u_p · (U_p − lower_p)

The predecessors of p are the parameter before it in an ordered shape (a ≤ b ≤ c of trimf,
a ≤ b ≤ c ≤ d of trapmf and pimf, mean1 ≤ mean2 of gauss2mf) and, for a term's centre (the peak
b of trimf, the shoulder b of trapmf, the mean of gaussmf …), the centre of the term before it
in the variable. L_p and U_p are the static bounds: L_p the largest lower bound along the chains
into p, U_p the smallest upper bound along the chains out of p (an untuned parameter is a
bound low = high = its value). Because every predecessor's value is ≤ its own U, which is ≤ U_p,
lower_p ≤ U_p always: **every point of the unit cube decodes to parameters in order, inside
their bounds** — a reparametrisation, not a penalty. Bounds for which some L_p > U_p are refused
when the spec is read, naming the parameter and the two bounds that conflict.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field
from typing import Any

from workbench.errors import InputError, Problem, did_you_mean, unknown_name
from workbench.tune.spec import Gain, Membership, TuneSpec

#: shape → pairs (i, j) of its parameters with p_i ≤ p_j.
ORDER: dict[str, tuple[tuple[int, int], ...]] = {
    "trimf": ((0, 1), (1, 2)), "trapmf": ((0, 1), (1, 2), (2, 3)), "pimf": ((0, 1), (1, 2), (2, 3)),
    "gauss2mf": ((0, 2),), "gaussmf": (), "gbellmf": (), "sigmf": (),
}
#: shape → the index of its centre (the terms of a variable keep their centres in order).
CENTRE: dict[str, int] = {"trimf": 1, "trapmf": 1, "pimf": 1, "gaussmf": 0, "gauss2mf": 0, "gbellmf": 2, "sigmf": 0}
#: shape → parameters that must stay > 0 (widths and slopes; a sigmf slope keeps its sign).
POSITIVE: dict[str, tuple[int, ...]] = {"gaussmf": (1,), "gauss2mf": (1, 3), "gbellmf": (0, 1), "sigmf": (1,)}

_OPTION = re.compile(r"^([A-Za-z_][A-Za-z0-9_.]*)((?:\[\d+\])*)$")


@dataclass(frozen=True)
class Dimension:
    """One searched coordinate: its Optuna name and distribution."""

    name: str
    low: float
    high: float
    log: bool = False
    integer: bool = False


@dataclass
class _Node:
    term: str
    index: int
    low: float
    high: float
    tuned: bool
    preds: list[int] = field(default_factory=list)
    lower: float = -math.inf   # L (static)
    upper: float = math.inf    # U (static)


@dataclass
class VariableSpace:
    """The tuned membership parameters of one variable (see the module docstring)."""

    group: str
    variable: str
    nodes: list[_Node]

    def names(self) -> list[str]:
        return [f"{self.group}.{self.variable}.{n.term}[{n.index}]" for n in self.nodes if n.tuned]

    def decode(self, u: dict[str, float]) -> dict[tuple[str, int], float]:
        """Values of every node from unit coordinates ``u`` (by name)."""
        values: list[float] = []
        for n in self.nodes:
            lower = max([n.lower, *(values[p] for p in n.preds)])
            if not n.tuned:
                values.append(n.low)
                continue
            x = min(max(float(u[f"{self.group}.{self.variable}.{n.term}[{n.index}]"]), 0.0), 1.0)
            values.append(lower + x * (n.upper - lower))
        return {(n.term, n.index): v for n, v in zip(self.nodes, values)}

    def encode(self, params: dict[tuple[str, int], float]) -> dict[str, float]:
        """The unit coordinates that decode to ``params`` (the original shapes, for the first trial)."""
        values: list[float] = []
        out: dict[str, float] = {}
        for n in self.nodes:
            v = params[(n.term, n.index)]
            lower = max([n.lower, *(values[p] for p in n.preds)])
            if n.tuned:
                span = n.upper - lower
                out[f"{self.group}.{self.variable}.{n.term}[{n.index}]"] = \
                    min(max((v - lower) / span, 0.0), 1.0) if span > 0 else 0.5
            values.append(v)
        return out


def _variable_space(i: int, m: Membership, data: dict[str, Any], source: str) -> tuple[VariableSpace | None, list[Problem]]:
    where = f"membership[{i}]"
    parts = m.variable.split(".")
    if len(parts) != 2 or parts[0] not in ("inputs", "outputs"):
        return None, [Problem(source, f"{where}.variable", f"'{m.variable}' is not 'inputs.<name>' or 'outputs.<name>'")]
    group, name = parts
    variables = data.get(group, {})
    if name not in variables:
        return None, [Problem(source, f"{where}.variable", unknown_name(f"{group[:-1]} variable", name, variables))]
    var = variables[name]
    terms: dict[str, Any] = var["terms"]
    problems: list[Problem] = []
    for j, t in enumerate(m.terms):
        if t not in terms:
            problems.append(Problem(source, f"{where}.terms[{j}]", f"variable {m.variable} has no term '{t}'"
                                    f"{did_you_mean(t, terms)}; its terms: {', '.join(terms)}"))
    for t in m.bounds:
        if t not in terms:
            problems.append(Problem(source, f"{where}.bounds.{t}", f"variable {m.variable} has no term '{t}'"
                                    f"{did_you_mean(t, terms)}; its terms: {', '.join(terms)}"))
        elif m.terms and t not in m.terms:
            problems.append(Problem(source, f"{where}.bounds.{t}", f"term '{t}' is not in {where}.terms"))
    if problems:
        return None, problems
    chosen = set(m.terms or terms)
    lo_u, hi_u = float(var["universe"][0]), float(var["universe"][1])
    width = hi_u - lo_u
    nodes: list[_Node] = []
    last_centre: int | None = None
    for t, term in terms.items():
        shape, params = term["shape"], [float(p) for p in term["params"]]
        tuned = t in chosen
        if tuned and shape not in ORDER:
            problems.append(Problem(source, f"{where}.terms", f"term '{t}' has shape {shape}, which cannot be tuned "
                                    f"(tunable shapes: {', '.join(ORDER)})"))
            continue
        explicit = m.bounds.get(t)
        if explicit is not None and len(explicit) != len(params):
            problems.append(Problem(source, f"{where}.bounds.{t}", f"{shape} has {len(params)} parameters, "
                                    f"got {len(explicit)} [low, high] pairs"))
            continue
        first = len(nodes)
        for k, p in enumerate(params):
            if not tuned:
                low = high = p
            elif explicit is not None:
                pair = explicit[k]
                if len(pair) != 2 or not pair[0] <= pair[1]:
                    problems.append(Problem(source, f"{where}.bounds.{t}[{k}]", f"need [low, high] with low <= high, got {pair}"))
                    low = high = p
                else:
                    low, high = float(pair[0]), float(pair[1])
            elif k in POSITIVE.get(shape, ()):
                low, high = (max(abs(p) - m.spread * width, abs(p) * 0.1), abs(p) + m.spread * width)
                low, high = (low, high) if p > 0 else (-high, -low)
            else:
                low, high = max(lo_u, p - m.spread * width), min(hi_u, p + m.spread * width)
            if tuned and k in POSITIVE.get(shape, ()) and not (low > 0 or high < 0):
                problems.append(Problem(source, f"{where}.bounds.{t}[{k}]",
                                        f"{shape} parameter {k + 1} must keep its sign (> 0), got bounds [{low}, {high}]"))
            nodes.append(_Node(t, k, low, high, tuned and high > low))
        for a, b in ORDER.get(shape, ()):
            nodes[first + b].preds.append(first + a)
        centre = first + CENTRE[shape] if shape in CENTRE else None
        if centre is not None and last_centre is not None:
            nodes[centre].preds.append(last_centre)
        last_centre = centre if centre is not None else last_centre
    if problems:
        return None, problems
    for n in nodes:   # forward: L_p = max(low_p, L of predecessors)
        n.lower = max([n.low, *(nodes[p].lower for p in n.preds)])
    succ: dict[int, list[int]] = {}
    for j, n in enumerate(nodes):
        for p in n.preds:
            succ.setdefault(p, []).append(j)
    for j in reversed(range(len(nodes))):   # backward: U_p = min(high_p, U of successors)
        nodes[j].upper = min([nodes[j].high, *(nodes[s].upper for s in succ.get(j, []))])
    for n in nodes:
        if n.lower > n.upper:
            problems.append(Problem(source, f"{where}.bounds.{n.term}[{n.index}]",
                                    f"bounds break the order of {m.variable}: parameter {n.index + 1} of term '{n.term}' must "
                                    f"be >= {n.lower:g} (its own lower bound or a parameter or term before it) and "
                                    f"<= {n.upper:g} (its own upper bound or a parameter or term after it)"))
    if problems:
        return None, problems
    return VariableSpace(group, name, nodes), []


def _option_path(text: str) -> tuple[str, list[int]] | None:
    m = _OPTION.match(text)
    if not m:
        return None
    return m.group(1), [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]


@dataclass
class Space:
    """Everything a spec tunes, and how a point becomes options and rule-base edits."""

    dimensions: list[Dimension]
    variables: list[VariableSpace]
    weights: list[int]
    gains: list[tuple[str, Gain]]
    base_options: dict[str, Any]
    rulebase: dict[str, Any] | None

    def decode(self, point: dict[str, Any]) -> tuple[dict[str, Any], list[tuple[list[str | int], Any]]]:
        """Controller options and rule-base edits (location path, value) of ``point``."""
        options = copy.deepcopy(self.base_options)
        for name, g in self.gains:
            key, index = _option_path(g.option)  # type: ignore[misc]
            value = int(point[name]) if g.integer else float(point[name])
            if index:
                node = options[key]
                for i in index[:-1]:
                    node = node[i]
                node[index[-1]] = value
            else:
                options[key] = value
        edits: list[tuple[list[str | int], Any]] = []
        for vs in self.variables:
            for (term, i), v in vs.decode(point).items():
                edits.append(([vs.group, vs.variable, "terms", term, "params", i], v))
        for r in self.weights:
            edits.append((["rules", r, "weight"], float(point[f"rules[{r}].weight"])))
        return options, edits

    def original(self) -> dict[str, float] | None:
        """The point of the untuned controller, if it lies inside the space (else None)."""
        out: dict[str, float] = {}
        for vs in self.variables:
            terms = self.rulebase[vs.group][vs.variable]["terms"]  # type: ignore[index]
            out.update(vs.encode({(n.term, n.index): float(terms[n.term]["params"][n.index]) for n in vs.nodes}))
        for r in self.weights:
            out[f"rules[{r}].weight"] = float(self.rulebase["rules"][r].get("weight", 1.0))  # type: ignore[index]
        for name, g in self.gains:
            key, index = _option_path(g.option)  # type: ignore[misc]
            if key not in self.base_options:
                return None
            value = self.base_options[key]
            for i in index:
                value = value[i]
            out[name] = value
        for d in self.dimensions:
            if not d.low <= out[d.name] <= d.high:
                return None
        return out


def make_space(spec: TuneSpec, rulebase: dict[str, Any] | None, source: str) -> Space:
    """The space of ``spec`` over the rule base ``rulebase`` (parsed TOML data; None for
    controllers without one). Raises :class:`InputError` with every problem located in ``source``."""
    problems: list[Problem] = []
    dims: list[Dimension] = []
    variables: list[VariableSpace] = []
    if (spec.membership or spec.weights) and rulebase is None:
        problems.append(Problem(source, "membership" if spec.membership else "weights",
                                f"controller {spec.controller} has no rule base to tune"))
    elif rulebase is not None:
        for i, m in enumerate(spec.membership):
            vs, found = _variable_space(i, m, rulebase, source)
            problems += found
            if vs is not None:
                variables.append(vs)
                dims += [Dimension(n, 0.0, 1.0) for n in vs.names()]
    weights: list[int] = []
    n_rules = len(rulebase.get("rules", [])) if rulebase is not None else 0
    for i, w in enumerate(spec.weights if rulebase is not None else []):
        for j, r in enumerate(w.rules or range(n_rules)):
            if not 0 <= r < n_rules:
                problems.append(Problem(source, f"weights[{i}].rules[{j}]", f"no rule {r}: the rule base has {n_rules} "
                                        f"rules (0 … {n_rules - 1})"))
            elif r in weights:
                problems.append(Problem(source, f"weights[{i}].rules[{j}]", f"rule {r} is already tuned"))
            else:
                weights.append(r)
                dims.append(Dimension(f"rules[{r}].weight", w.low, w.high))
    gains: list[tuple[str, Gain]] = []
    for i, g in enumerate(spec.gains):
        parsed = _option_path(g.option)
        if parsed is None:
            problems.append(Problem(source, f"gains[{i}].option", f"'{g.option}' is not an option name like kx or q[1]"))
            continue
        key, index = parsed
        if index:
            node = spec.options.get(key)
            if not isinstance(node, list):
                problems.append(Problem(source, f"gains[{i}].option", f"set the whole option '{key}' in [options] to tune "
                                        f"one of its items"))
                continue
            for depth, k in enumerate(index):
                if not isinstance(node, list) or k >= len(node):
                    problems.append(Problem(source, f"gains[{i}].option", f"options.{key} has no item "
                                            f"{''.join(f'[{x}]' for x in index[:depth + 1])}"))
                    break
                node = node[k]
        if g.option in [name for name, _ in gains]:
            problems.append(Problem(source, f"gains[{i}].option", f"'{g.option}' is already tuned"))
        gains.append((g.option, g))
        dims.append(Dimension(g.option, g.low, g.high, g.log, g.integer))
    if problems:
        raise InputError(problems)
    return Space(dims, variables, weights, gains, dict(spec.options), rulebase)
