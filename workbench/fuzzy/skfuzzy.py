"""scikit-fuzzy from and to rule bases: one ``ControlSystem`` for every output, the reference
engine, and rule bases read back from a user's ``ControlSystem``.

:func:`to_skfuzzy` builds ONE ``skfuzzy.control.ControlSystem`` holding every output's rules
(variables shared, a rule with several consequents kept as one rule). scikit-fuzzy 0.5.0 traps,
and what this module does about each without patching the library:

- ``ControlSystem.addrule`` recomputes the rule order and recomposes the whole graph for every
  rule added (build cost super-linear in rules): :class:`OrderedControlSystem` composes all rule
  graphs in one pass and keeps the rules in definition order, the order the library's own
  ``RuleOrderGenerator`` yields for a system without intermediaries (tested);
- ``compute()`` rebuilds that rule order with networkx on every call: the ``rules`` property
  returns the stored order instead;
- ``lenient=True`` silently drops an output when no rule fires: :class:`SkfuzzyEngine` reads every
  rule's firing and reports NaN (your own ``ControlSystemSimulation`` keeps the library's rule:
  check ``sim.output`` for the key, or pass ``lenient=False``);
- inputs outside the universe are clipped silently: the callers record it;
- NumPy 2.4's DeprecationWarning inside ``compute()`` (``np.maximum`` with a positional ``out``)
  is suppressed around the engine's own calls only; the values are unchanged by it;
- per-simulation state lives in class-level dictionaries flushed every 1000 runs (then the
  firing strengths read after ``compute()`` are gone): the engine resets its simulation after
  reading each result, so memory stays bounded and every read is complete;
- rule labels are deterministic (``rule_<n>`` or the user's), never ``id(rule)``.

What scikit-fuzzy cannot express is refused with a located message naming the engine that can:
Sugeno systems, ``product`` implication, hedges other than ``not``.
"""

from __future__ import annotations

import warnings
from typing import Any, Iterator, Mapping

import numpy as np

from workbench.errors import InputError, Problem
from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.membership import sample
from workbench.fuzzy.operators import AGGREGATIONS, AND_OPS, OR_OPS

OTHER_ENGINES = "the exact and fast engines (--engine exact | fast)"


def _ctrl() -> Any:
    import skfuzzy.control as ctrl

    return ctrl


def unsupported(rb: RuleBase, source: str = "rulebase") -> list[Problem]:
    """What of ``rb`` scikit-fuzzy 0.5.0 cannot express, each located, naming the engines that can."""
    out = []
    if rb.type == "sugeno":
        out.append(Problem(source, "type", f"scikit-fuzzy has no Sugeno systems; {OTHER_ENGINES} evaluate them"))
        return out
    if rb.inference.implication != "min":
        out.append(Problem(source, "inference.implication", "scikit-fuzzy 0.5.0 has only min implication; "
                                                            f"{OTHER_ENGINES} evaluate '{rb.inference.implication}'"))
    for i, r in enumerate(rb.rules):
        for name, text in r.if_.items():
            c = rb.clause(name, text)
            if not c.negated_only:
                out.append(Problem(source, f"rules[{i}].if.{name}", f"scikit-fuzzy has no hedges (only not, as ~): "
                                                                    f"'{text}'; {OTHER_ENGINES} evaluate hedges"))
    return out


def skfuzzy_rules(rb: RuleBase, output: str | None = None, source: str = "rulebase") -> list[Any]:
    """scikit-fuzzy ``Rule`` objects over fresh, shared variables: every rule (``output=None``) or
    only those concluding on ``output`` (with only that consequent)."""
    problems = unsupported(rb, source)
    if problems:
        raise InputError(problems)
    ctrl = _ctrl()
    inf = rb.inference
    variables: dict[str, Any] = {}

    def var(name: str) -> Any:
        if name not in variables:
            is_out = name in rb.outputs
            d = rb.outputs[name] if is_out else rb.inputs[name]
            u = rb.sampled(name)
            v = ctrl.Consequent(u, name, defuzzify_method=rb.defuzzification) if is_out else ctrl.Antecedent(u, name)
            if is_out and inf.aggregation != "max":
                v.accumulation_method = AGGREGATIONS[inf.aggregation]
            for tname, term in d.terms.items():
                v[tname] = sample(term.shape, term.params, u)
            variables[name] = v
        return variables[name]

    rules = []
    for i, r in enumerate(rb.rules):
        outs = [o for o in r.then if output is None or o == output]
        if not outs:
            continue
        antecedent = None
        for name, text in r.if_.items():
            c = rb.clause(name, text)
            t = var(name)[c.term]
            t = ~t if c.hedges else t
            antecedent = t if antecedent is None else (antecedent & t if r.join == "and" else antecedent | t)
        consequent = [var(o)[r.then[o]] % float(r.weight) for o in outs]
        rules.append(ctrl.Rule(antecedent, consequent[0] if len(consequent) == 1 else consequent, label=rb.label(i),
                               and_func=AND_OPS[inf.and_], or_func=OR_OPS[inf.or_]))
    return rules


def ordered_control_system(rules: list[Any]) -> Any:
    """A ``ControlSystem`` built in one pass whose rule order is computed once (see module docstring)."""
    import networkx as nx

    ctrl = _ctrl()

    class OrderedControlSystem(ctrl.ControlSystem):  # type: ignore[misc,name-defined]
        """``ControlSystem`` with its graph composed once and a stored rule order."""

        def __init__(self, rules: list[Any]):
            super().__init__()
            labels = [r.label for r in rules]
            if len(set(labels)) != len(labels):
                raise ValueError("rule labels must be unique")
            self.graph = nx.compose_all([nx.DiGraph()] + [r.graph for r in rules])
            self._order = tuple(rules)

        @property
        def rules(self) -> Iterator[Any]:
            return iter(self._order)

    return OrderedControlSystem(rules)


def to_skfuzzy(rb: RuleBase, source: str = "rulebase") -> Any:
    """ONE ``skfuzzy.control.ControlSystem`` computing every output of ``rb`` as the skfuzzy
    engine does (refused, located, when scikit-fuzzy cannot express ``rb``)."""
    return ordered_control_system(skfuzzy_rules(rb, None, source))


def _silenced_compute(sim: Any) -> None:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Passing more than 2 positional arguments to np.maximum",
                                category=DeprecationWarning)
        sim.compute()


class SkfuzzyEngine:
    """The reference engine: scikit-fuzzy's ``ControlSystemSimulation`` on :func:`to_skfuzzy`'s system."""

    name = "skfuzzy"

    def __init__(self, rb: RuleBase, source: str = "rulebase"):
        ctrl = _ctrl()
        self.rulebase = rb
        self.rules = skfuzzy_rules(rb, None, source)
        self.system = ordered_control_system(self.rules)
        # flush ourselves after every call (reset below) so state cannot pile up or vanish mid-read
        self.sim = ctrl.ControlSystemSimulation(self.system, flush_after_run=2**62)
        self.inputs = [a.label for a in self.system.antecedents]
        self.error_bounds = {o: 0.0 for o in rb.outputs}

    def _point(self, values: Mapping[str, float]) -> dict[str, tuple[float, dict[str, float]]]:
        sim = self.sim
        for name in self.inputs:
            sim.input[name] = float(values[name])
        _silenced_compute(sim)
        out: dict[str, tuple[float, dict[str, float]]] = {o: (float("nan"), {}) for o in self.rulebase.outputs}
        for rule in self.rules:
            firing = float(np.asarray(rule.aggregate_firing[sim]))
            for c in rule.consequent:
                out[c.term.parent.label][1][rule.label] = firing * float(c.weight)
        for o, (_, acts) in out.items():
            fired = any(a > 0 for a in acts.values())
            out[o] = (float(sim.output[o]) if fired and o in sim.output else float("nan"), acts)
        sim.reset()
        return out

    def explain(self, values: Mapping[str, Any]) -> dict[str, tuple[Any, dict[str, Any]]]:
        """Per output: crisp values (NaN where no rule fired) and each rule's activation (label →
        value), for scalars or arrays of points (one ``compute()`` per point, as the library does)."""
        arrays = {n: np.asarray(values[n], dtype=float) for n in self.inputs}
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values())) if arrays else ()
        if shape == ():
            return self._point({n: float(a) for n, a in arrays.items()})
        flat = {n: np.broadcast_to(a, shape).ravel() for n, a in arrays.items()}
        size = int(np.prod(shape))
        ys = {o: np.empty(size) for o in self.rulebase.outputs}
        acts: dict[str, dict[str, np.ndarray]] = {o: {} for o in self.rulebase.outputs}
        for k in range(size):
            for o, (y, a) in self._point({n: float(v[k]) for n, v in flat.items()}).items():
                ys[o][k] = y
                for label, value in a.items():
                    acts[o].setdefault(label, np.empty(size))[k] = value
        return {o: (ys[o].reshape(shape), {k: v.reshape(shape) for k, v in acts[o].items()}) for o in ys}

    def evaluate(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Crisp outputs for ``values`` (input name → value or array); NaN where no rule fired."""
        return {name: v for name, (v, _) in self.explain(values).items()}


def library_step(rb: RuleBase) -> Any:
    """A function ``step(values)`` running plain scikit-fuzzy as documented (``ControlSystem(rules)``
    with ``addrule`` and a default ``ControlSystemSimulation``, no workarounds besides silencing
    the NumPy 2.4 warning): the reference for speed comparisons."""
    ctrl = _ctrl()
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(skfuzzy_rules(rb)))
    names = [a.label for a in sim.ctrl.antecedents]

    def step(values: Mapping[str, float]) -> dict[str, float]:
        for n in names:
            sim.input[n] = values[n]
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", category=DeprecationWarning)
            sim.compute()
        return dict(sim.output)
    return step


def library_control_system(rules: list[Any]) -> Any:
    """scikit-fuzzy's own ``ControlSystem(rules)`` (one ``addrule`` per rule): the reference for
    build-time comparisons."""
    return _ctrl().ControlSystem(rules)
