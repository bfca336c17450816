"""Semantic checks of a validated rule base: errors stop a run, warnings are reported.

Errors: unknown input/output/term in a rule (with did-you-mean), an output used as an input (or
an input as an output), a term empty on the sampled universe, contradictory rules (same IF,
different THEN term for one output). Warnings: a term extending outside its universe, an output
term no rule uses, duplicate rules, and coverage holes — input values inside the universe where
no rule of an output fires — reported with the interval.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from workbench.errors import Problem, did_you_mean
from workbench.fuzzy.definition import RuleBase, Variable, parse_clause
from workbench.fuzzy.membership import sample, universe

#: at most this many grid points per output when scanning multi-input systems for holes.
HOLE_SCAN_POINTS = 40_000


def semantic_problems(rb: RuleBase, source: str) -> list[Problem]:
    """Every semantic problem of ``rb`` (errors and warnings), located in ``source``."""
    problems = list(_variable_problems(rb, source))
    rule_problems = list(_rule_problems(rb, source))
    problems += rule_problems
    if not any(p.severity == "error" for p in problems):
        problems += _coverage_holes(rb, source)
    return problems


def _variable_problems(rb: RuleBase, source: str) -> Iterable[Problem]:
    res = rb.inference.resolution
    for kind, group in (("inputs", rb.inputs), ("outputs", rb.outputs)):
        for name, var in group.items():
            yield from _terms_of(var, f"{kind}.{name}", res, source)
    for name in sorted(set(rb.inputs) & set(rb.outputs)):
        yield Problem(source, f"outputs.{name}", f"'{name}' is both an input and an output")
    bound: dict[str, str] = {}
    for name, out in rb.outputs.items():
        if out.command in bound:
            yield Problem(source, f"outputs.{name}.command", f"command '{out.command}' is already driven by output "
                                                             f"'{bound[out.command]}'")
        bound.setdefault(out.command, name)
        if rb.inference.no_rule_fired == "default" and out.default is None:
            yield Problem(source, f"outputs.{name}.default", "required when inference.no_rule_fired = 'default'")
        if out.default is not None and not out.universe[0] <= out.default <= out.universe[1]:
            yield Problem(source, f"outputs.{name}.default", f"{out.default:g} is outside the universe "
                                                             f"[{out.universe[0]:g}, {out.universe[1]:g}]", "warning")


def _terms_of(var: Variable, where: str, res: int, source: str) -> Iterable[Problem]:
    lo, hi = var.universe
    u = universe(lo, hi, res)
    for tname, term in var.terms.items():
        mf = sample(term.shape, term.params, u)
        loc = f"{where}.terms.{tname}"
        if not np.any(mf > 0):
            yield Problem(source, loc, f"{term.shape} {term.params} is empty (zero everywhere) on the sampled "
                                       f"universe [{lo:g}, {hi:g}] ({res} points)")
            continue
        if term.shape in ("trimf", "trapmf", "pimf") and (term.params[0] < lo or term.params[-1] > hi):
            yield Problem(source, loc, f"{term.shape} {term.params} extends outside the universe [{lo:g}, {hi:g}]; "
                                       "it is cut at the universe edge", "warning")


def _rule_problems(rb: RuleBase, source: str) -> Iterable[Problem]:
    seen: dict[tuple[object, ...], int] = {}
    used = {o: set() for o in rb.outputs}  # type: dict[str, set[str]]
    for i, rule in enumerate(rb.rules):
        loc = f"rules[{i}]"
        for name, text in rule.if_.items():
            if name in rb.outputs:
                yield Problem(source, f"{loc}.if.{name}", f"'{name}' is an output; a rule's if clauses can only read inputs "
                                                          f"({', '.join(rb.inputs)})")
                continue
            if name not in rb.inputs:
                yield Problem(source, f"{loc}.if.{name}", f"unknown input '{name}'{did_you_mean(name, rb.inputs)}; "
                                                          f"inputs: {', '.join(rb.inputs)}")
                continue
            _, term = parse_clause(text)
            terms = rb.inputs[name].terms
            if term not in terms:
                yield Problem(source, f"{loc}.if.{name}", f"unknown term '{term}' of input '{name}'{did_you_mean(term, terms)}; "
                                                          f"terms: {', '.join(terms)}")
        for name, term in rule.then.items():
            if name in rb.inputs:
                yield Problem(source, f"{loc}.then.{name}", f"'{name}' is an input; a rule can only conclude on outputs "
                                                            f"({', '.join(rb.outputs)})")
                continue
            if name not in rb.outputs:
                yield Problem(source, f"{loc}.then.{name}", f"unknown output '{name}'{did_you_mean(name, rb.outputs)}; "
                                                            f"outputs: {', '.join(rb.outputs)}")
                continue
            terms = rb.outputs[name].terms
            if term not in terms:
                yield Problem(source, f"{loc}.then.{name}", f"unknown term '{term}' of output '{name}'{did_you_mean(term, terms)}; "
                                                            f"terms: {', '.join(terms)}")
                continue
            used[name].add(term)
            key = (tuple(sorted((k, " ".join(v.split())) for k, v in rule.if_.items())), rule.join if len(rule.if_) > 1 else "", name)
            if key in seen:
                j = seen[key]
                other = rb.rules[j].then[name]
                if other == term:
                    yield Problem(source, loc, f"duplicate of rules[{j}] (same if clauses, {name} is {term})", "warning")
                else:
                    yield Problem(source, loc, f"contradicts rules[{j}]: same if clauses but {name} is {term} here "
                                               f"and {other} there")
            else:
                seen[key] = i
    labels = [rb.label(i) for i in range(len(rb.rules))]
    for i, lab in enumerate(labels):
        if labels.index(lab) != i:
            yield Problem(source, f"rules[{i}].label", f"label '{lab}' is already used by rules[{labels.index(lab)}]")
    for name, out in rb.outputs.items():
        for term in out.terms:
            if term not in used[name]:
                yield Problem(source, f"outputs.{name}.terms.{term}", f"no rule concludes '{name} is {term}'", "warning")


def _intervals(x: np.ndarray, hole: np.ndarray) -> list[tuple[float, float]]:
    """Maximal runs of ``hole`` as (first, last) sample values.

    Examples
    --------
    >>> _intervals(np.arange(6.0), np.array([1, 1, 0, 0, 1, 0], bool))
    [(0.0, 1.0), (4.0, 4.0)]
    """
    out, start = [], None
    for k, h in enumerate(hole):
        if h and start is None:
            start = k
        if not h and start is not None:
            out.append((float(x[start]), float(x[k - 1])))
            start = None
    if start is not None:
        out.append((float(x[start]), float(x[-1])))
    return out


def _coverage_holes(rb: RuleBase, source: str) -> list[Problem]:
    from workbench.fuzzy.inference import activations, compile_systems, fuzzify

    problems = []
    for system in compile_systems(rb):
        dims = len(system.inputs)
        if dims == 0:
            continue
        step = max(1, int(np.ceil((len(system.in_universe[0]) ** dims / HOLE_SCAN_POINTS) ** (1.0 / dims))))
        axes = [u[::step] if u[::step][-1] == u[-1] else np.append(u[::step], u[-1]) for u in system.in_universe]
        mesh = np.meshgrid(*axes, indexing="ij")
        acts = activations(system, fuzzify(system, [m.ravel() for m in mesh]))
        hole = ~np.any(acts > 0, axis=0)
        if not hole.any():
            continue
        loc = f"outputs.{system.output}"
        if dims == 1:
            spans = ", ".join(f"[{a:g}, {b:g}]" for a, b in _intervals(axes[0], hole))
            problems.append(Problem(source, loc, f"coverage hole: no rule fires for {system.inputs[0]} in {spans}", "warning"))
        else:
            pts = np.array([m.ravel()[hole] for m in mesh])
            box = ", ".join(f"{n} in [{pts[k].min():g}, {pts[k].max():g}]" for k, n in enumerate(system.inputs))
            problems.append(Problem(source, loc, f"coverage hole: no rule fires at {int(hole.sum())} of {hole.size} "
                                                 f"grid points, within {box}", "warning"))
    return problems


