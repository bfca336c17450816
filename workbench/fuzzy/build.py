"""scikit-fuzzy ``ControlSystem``s from a rule base — built once per run, traps handled here.

One single-output system per output (a rule with several consequents acts on each output
independently in scikit-fuzzy, so splitting it changes nothing). scikit-fuzzy 0.5.0 traps and
what this module does about each, without patching the library:

- ``ControlSystem.addrule`` recomputes the whole rule order and recomposes the whole graph for
  every rule added (build cost super-linear in rules): :class:`OrderedControlSystem` composes all
  rule graphs in one pass and keeps the rules in definition order, which is the order the
  library's own ``RuleOrderGenerator`` yields for a Mamdani system without intermediaries (tested);
- ``compute()`` rebuilds that rule order with networkx on every call: the ``rules`` property
  returns the stored order instead;
- ``lenient=True`` silently drops an output when no rule fires: :meth:`SkfuzzyEngine.evaluate`
  reads every rule's firing and reports NaN, so the no-rule-fired policy applies;
- inputs outside the universe are clipped silently: the caller records it (see ``outside``);
- NumPy 2.4's DeprecationWarning inside ``compute()`` (``np.maximum`` with a positional ``out``)
  is suppressed locally around the call only; the values are unchanged by it;
- per-simulation state lives in class-level dictionaries and is flushed every 1000 runs (then
  the firing strengths read after ``compute()`` are gone): the engine resets its simulation after
  reading each result, so memory stays bounded and every read is complete;
- rule labels are deterministic (``rule_<n>`` or the user's), never ``id(rule)``.
"""

from __future__ import annotations

import warnings
from typing import Any, Iterator, Mapping

import numpy as np

from workbench.errors import InputError, Problem
from workbench.fuzzy.definition import RuleBase, parse_clause
from workbench.fuzzy.inference import ACCUMULATION, AND_OPS, OR_OPS
from workbench.fuzzy.membership import sample, universe


def _ctrl() -> Any:
    import skfuzzy.control as ctrl

    return ctrl


def skfuzzy_rules(rb: RuleBase, output: str) -> list[Any]:
    """scikit-fuzzy ``Rule`` objects of the rules concluding on ``output`` (fresh variables)."""
    ctrl = _ctrl()
    inf = rb.inference
    res = inf.resolution
    variables: dict[str, Any] = {}

    def var(name: str) -> Any:
        if name not in variables:
            is_out = name in rb.outputs
            d = rb.outputs[name] if is_out else rb.inputs[name]
            u = universe(d.universe[0], d.universe[1], res)
            v = ctrl.Consequent(u, name, defuzzify_method=inf.defuzzification) if is_out else ctrl.Antecedent(u, name)
            if is_out and inf.aggregation != "max":
                v.accumulation_method = ACCUMULATION[inf.aggregation]
            for tname, term in d.terms.items():
                v[tname] = sample(term.shape, term.params, u)
            variables[name] = v
        return variables[name]

    rules = []
    for i, r in enumerate(rb.rules):
        if output not in r.then:
            continue
        antecedent = None
        for name, text in r.if_.items():
            neg, term = parse_clause(text)
            t = var(name)[term]
            t = ~t if neg else t
            antecedent = t if antecedent is None else (antecedent & t if r.join == "and" else antecedent | t)
        consequent = var(output)[r.then[output]] % float(r.weight)
        rules.append(ctrl.Rule(antecedent, consequent, label=rb.label(i),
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


class SkfuzzyEngine:
    """The reference engine: scikit-fuzzy's ``ControlSystemSimulation``, one per output."""

    name = "skfuzzy"

    def __init__(self, rb: RuleBase, source: str = "rulebase"):
        if rb.inference.implication != "min":
            raise InputError(Problem(source, "inference.implication",
                                     "scikit-fuzzy 0.5.0 has only min implication; use --engine fast for "
                                     f"'{rb.inference.implication}'"))
        ctrl = _ctrl()
        self.rulebase = rb
        self._parts = []
        for output in rb.outputs:
            rules = skfuzzy_rules(rb, output)
            system = ordered_control_system(rules)
            # flush ourselves after every call (reset below) so state cannot pile up or vanish mid-read
            sim = ctrl.ControlSystemSimulation(system, flush_after_run=2**62)
            inputs = [a.label for a in system.antecedents]
            weights = [float(r.consequent[0].weight) for r in rules]
            self._parts.append((output, sim, inputs, rules, weights))

    def evaluate(self, values: Mapping[str, float]) -> dict[str, float]:
        """Crisp outputs for ``values`` (input name → value); NaN where no rule fired."""
        return {name: v for name, (v, _) in self.explain(values).items()}

    def explain(self, values: Mapping[str, float]) -> dict[str, tuple[float, dict[str, float]]]:
        """Per output: crisp value (NaN if no rule fired) and each rule's activation (label → value)."""
        out = {}
        for output, sim, inputs, rules, weights in self._parts:
            for name in inputs:
                sim.input[name] = float(values[name])
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="Passing more than 2 positional arguments to np.maximum",
                                        category=DeprecationWarning)
                sim.compute()
            acts = {r.label: float(np.asarray(r.aggregate_firing[sim])) * w for r, w in zip(rules, weights)}
            fired = any(a > 0 for a in acts.values())
            value = float(sim.output[output]) if fired and output in sim.output else float("nan")
            sim.reset()
            out[output] = (value, acts)
        return out


def library_control_system(rules: list[Any]) -> Any:
    """scikit-fuzzy's own ``ControlSystem(rules)`` (one ``addrule`` per rule): the reference for
    build-time comparisons."""
    return _ctrl().ControlSystem(rules)


def library_step(rb: RuleBase) -> Any:
    """A function ``step(values)`` running plain scikit-fuzzy as documented (``ControlSystem(rules)``
    + ``compute()`` per output, no workarounds besides silencing the NumPy 2.4 warning): the
    reference for speed comparisons."""
    ctrl = _ctrl()
    sims = [ctrl.ControlSystemSimulation(ctrl.ControlSystem(skfuzzy_rules(rb, o))) for o in rb.outputs]

    def step(values: Mapping[str, float]) -> dict[str, float]:
        out = {}
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", category=DeprecationWarning)
            for sim in sims:
                for a in sim.ctrl.antecedents:
                    sim.input[a.label] = values[a.label]
                sim.compute()
                out.update(sim.output)
        return out
    return step
