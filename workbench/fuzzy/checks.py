"""Warnings about a valid fuzzy system: what may surprise but does not stop a run.

A term extending outside its universe (cut at the edge), an output term no rule uses, an input
no rule reads, duplicate rules, a rule of weight 0, Sugeno settings that do not apply, and
coverage holes — input values inside the universe where no rule of an output fires, reported
with the interval (one input) or the bounding box of the hole grid points (several inputs).
The errors of a rule base are found where it is validated (:mod:`~workbench.fuzzy.definition`).

Warnings of one kind beyond :data:`SHOWN` are summarised in one line ("… and 99 990 more
duplicate rules"), so a file with 100 000 similar slips prints a dozen lines, not 100 000. The
coverage scan evaluates at most :data:`SCAN_WORK` clause values; a system too big for it is
scanned on a coarser grid, and says so.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from workbench.errors import Problem
from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.inference import activations, compile_systems, fuzzify

#: grid points per output when scanning for coverage holes.
HOLE_SCAN_POINTS = 40_000
#: most (grid points × clauses) one coverage scan evaluates.
SCAN_WORK = 20_000_000
#: warnings of one kind shown before the rest are summarised.
SHOWN = 5


def warnings_of(rb: RuleBase, source: str) -> list[Problem]:
    """Every warning of ``rb``, located in ``source``, repeated kinds summarised."""
    groups: dict[str, list[Problem]] = {}
    for kind, p in (*_variable_warnings(rb, source), *_rule_warnings(rb, source), *_coverage_holes(rb, source)):
        groups.setdefault(kind, []).append(p)
    out: list[Problem] = []
    for kind, found in groups.items():
        out += found[:SHOWN]
        if len(found) > SHOWN:
            out.append(Problem(source, "", f"… and {len(found) - SHOWN} more {kind} (fix the ones above first)", "warning"))
    return out


def _variable_warnings(rb: RuleBase, source: str) -> Iterable[tuple[str, Problem]]:
    for kind, group in (("inputs", rb.inputs), ("outputs", rb.outputs)):
        for name, var in group.items():
            lo, hi = var.universe
            for tname, term in var.terms.items():
                if term.shape in ("trimf", "trapmf", "pimf") and (term.params[0] < lo or term.params[-1] > hi):
                    yield "terms outside their universe", Problem(
                        source, f"{kind}.{name}.terms.{tname}", f"{term.shape} {term.params} extends outside the universe "
                                                                f"[{lo:g}, {hi:g}]; it is cut at the universe edge", "warning")
    if rb.type == "sugeno":
        for key in ("implication", "aggregation"):
            if key in rb.inference.model_fields_set:
                yield "settings", Problem(source, f"inference.{key}", "does not apply to a Sugeno system (each rule's "
                                                                      "consequent is weighted by its activation)", "warning")


def _rule_warnings(rb: RuleBase, source: str) -> Iterable[tuple[str, Problem]]:
    seen: dict[tuple[object, ...], int] = {}
    used = {o: set() for o in rb.outputs}  # type: dict[str, set[str]]
    read: set[str] = set()
    for i, rule in enumerate(rb.rules):
        read |= set(rule.if_)
        cond = tuple(sorted((k, rb.clause(k, v).text()) for k, v in rule.if_.items()))
        if rule.weight == 0:
            yield "rules of weight 0", Problem(source, f"rules[{i}].weight", "is 0: the rule never fires", "warning")
        for name, term in rule.then.items():
            used[name].add(term)
            key = (cond, rule.join if len(rule.if_) > 1 else "", name)
            j = seen.setdefault(key, i)
            if j != i and rb.rules[j].then[name] == term:
                yield "duplicate rules", Problem(source, f"rules[{i}]", f"duplicate of rules[{j}] (same if clauses, "
                                                                        f"{name} is {term})", "warning")
    for name, out in rb.outputs.items():
        for term in out.terms:
            if term not in used[name]:
                yield "unused output terms", Problem(source, f"outputs.{name}.terms.{term}",
                                                     f"no rule concludes '{name} is {term}'", "warning")
    for name in rb.inputs:
        if name not in read and not (rb.type == "sugeno" and any(
                t.shape == "linear" for o in rb.outputs.values() for t in o.terms.values())):
            yield "unread inputs", Problem(source, f"inputs.{name}", "no rule reads this input", "warning")


def _intervals(x: np.ndarray, hole: np.ndarray) -> list[tuple[float, float]]:
    """Maximal runs of ``hole`` as (first, last) sample values.

    Examples
    --------
    >>> _intervals(np.arange(6.0), np.array([1, 1, 0, 0, 1, 0], bool))
    [(0.0, 1.0), (4.0, 4.0)]
    """
    edges = np.diff(np.concatenate([[0], hole.astype(int), [0]]))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
    return [(float(x[a]), float(x[b])) for a, b in zip(starts, ends)]


def _coverage_holes(rb: RuleBase, source: str) -> Iterable[tuple[str, Problem]]:
    for system in compile_systems(rb):
        dims = len(system.inputs)
        if dims == 0 or not system.rules:
            continue
        clauses = sum(len(r.clauses) for r in system.rules)
        budget = max(2 ** dims, min(HOLE_SCAN_POINTS, SCAN_WORK // max(clauses, 1)))
        n = max(len(u) for u in system.in_universe)
        step = max(1, int(np.ceil((n ** dims / budget) ** (1.0 / dims))))
        axes = [u[::step] if u[::step][-1] == u[-1] else np.append(u[::step], u[-1]) for u in system.in_universe]
        mesh = np.meshgrid(*axes, indexing="ij")
        acts = activations(system, fuzzify(system, [m.ravel() for m in mesh]))
        hole = ~np.any(acts > 0, axis=0)
        coarse = (f" (a coarse scan, every {step}th sample: {len(system.rules)} rules are more than a fine scan "
                  "evaluates in seconds)" if budget < HOLE_SCAN_POINTS and step > 1 else "")
        if not hole.any():
            continue
        loc = f"outputs.{system.output}"
        if dims == 1:
            spans = ", ".join(f"[{a:g}, {b:g}]" for a, b in _intervals(axes[0], hole))
            yield "coverage holes", Problem(source, loc, f"coverage hole: no rule fires for {system.inputs[0]} in {spans}",
                                            "warning")
        else:
            pts = np.array([m.ravel()[hole] for m in mesh])
            box = ", ".join(f"{name} in [{pts[k].min():g}, {pts[k].max():g}]" for k, name in enumerate(system.inputs))
            yield "coverage holes", Problem(source, loc, f"coverage hole: no rule fires at {int(hole.sum())} of {hole.size} "
                                                         f"grid points, within {box}{coarse}", "warning")


__all__ = ["HOLE_SCAN_POINTS", "warnings_of"]
