"""Semantic checks of a validated rule base: errors stop a run, warnings are reported.

Errors: unknown input/output/term in a rule (with did-you-mean), an output used as an input (or
an input as an output), a term empty on the sampled universe, contradictory rules (same IF,
different THEN term for one output). Warnings: a term extending outside its universe, an output
term no rule uses, duplicate rules, and coverage holes — input values inside the universe where
no rule of an output fires — reported with the interval.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping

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


def _clause_problem(name: str, term: str, own: Mapping[str, Any], other: Mapping[str, Any], kind: str, rule: str) -> str:
    """What is wrong with one clause ``name is term`` whose variable should be one of ``own``
    (inputs for an if clause, outputs for a then clause); ``""`` when nothing is."""
    if name in other:
        return f"'{name}' is an {'output' if kind == 'input' else 'input'}; {rule} ({', '.join(own)})"
    if name not in own:
        return f"unknown {kind} '{name}'{did_you_mean(name, own)}; {kind}s: {', '.join(own)}"
    terms = own[name].terms
    if term not in terms:
        return f"unknown term '{term}' of {kind} '{name}'{did_you_mean(term, terms)}; terms: {', '.join(terms)}"
    return ""


def _rule_problems(rb: RuleBase, source: str) -> Iterable[Problem]:
    seen: dict[tuple[object, ...], int] = {}
    used = {o: set() for o in rb.outputs}  # type: dict[str, set[str]]
    for i, rule in enumerate(rb.rules):
        loc = f"rules[{i}]"
        for name, text in rule.if_.items():
            message = _clause_problem(name, parse_clause(text)[1], rb.inputs, rb.outputs, "input", "a rule's if clauses can only read inputs")
            if message:
                yield Problem(source, f"{loc}.if.{name}", message)
        for name, term in rule.then.items():
            message = _clause_problem(name, term, rb.outputs, rb.inputs, "output", "a rule can only conclude on outputs")
            if message:
                yield Problem(source, f"{loc}.then.{name}", message)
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


