"""What ``workbench inspect``, ``eval`` and ``convert`` compute: tables, curves, firing views.

Everything here returns plain data (strings, NumPy arrays); the figures are drawn by
:mod:`workbench.report.fuzzy_plots` and printing is left to the CLI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from workbench.errors import InputError, Problem, did_you_mean
from workbench.fuzzy.definition import RuleBase, dumps, load
from workbench.fuzzy.inference import aggregate, compile_systems, cuts, evaluate, evaluate_many
from workbench.fuzzy.membership import sample, universe


def variable_rows(rb: RuleBase) -> list[tuple[str, str, str, str, str, str]]:
    """(kind, name, binding, universe, term, shape+params) per term, for the terminal table."""
    rows = []
    for kind, group in (("input", rb.inputs), ("output", rb.outputs)):
        for name, var in group.items():
            bind = var.signal if kind == "input" else f"{var.command} ({var.mode})"  # type: ignore[union-attr]
            span = f"[{var.universe[0]:g}, {var.universe[1]:g}] {var.unit}".strip()
            for tname, t in var.terms.items():
                rows.append((kind, name, bind, span, tname, f"{t.shape} {[float(p) for p in t.params]}"))
    return rows


def rule_rows(rb: RuleBase) -> list[tuple[str, str, str, str]]:
    """(label, IF text, THEN text, weight) per rule."""
    out = []
    for i, r in enumerate(rb.rules):
        cond = f" {r.join} ".join(f"{k} is {v}" for k, v in r.if_.items())
        out.append((rb.label(i), cond, ", ".join(f"{k} is {v}" for k, v in r.then.items()), f"{r.weight:g}"))
    return out


def parse_assignments(items: Sequence[str], rb: RuleBase, source: str = "arguments") -> dict[str, float]:
    """``["range_error=0.2", ...]`` → values of every input (all problems reported at once)."""
    values: dict[str, float] = {}
    problems = []
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            problems.append(Problem(source, item, "expected NAME=VALUE, e.g. range_error=0.2"))
            continue
        if name not in rb.inputs:
            problems.append(Problem(source, item, f"unknown input '{name}'{did_you_mean(name, rb.inputs)}; "
                                                  f"inputs: {', '.join(rb.inputs)}"))
            continue
        try:
            value = float(text)
        except ValueError:
            problems.append(Problem(source, item, f"value {text!r} is not a number"))
            continue
        if not math.isfinite(value):
            problems.append(Problem(source, item, "value must be finite"))
            continue
        values[name] = value
    missing = [n for n in rb.inputs if n not in values]
    if missing and not problems:
        problems.append(Problem(source, "", f"missing input value(s): {', '.join(n + '=VALUE' for n in missing)}"))
    if problems:
        raise InputError(problems)
    return values


def evaluate_inputs(rb: RuleBase, values: Mapping[str, float], engine: str = "fast") -> dict[str, Any]:
    """Crisp outputs (None where no rule fired), activations per rule, and clipped inputs."""
    from workbench.controllers.fuzzy import make_engine

    eng = make_engine(rb, engine, "argument --engine")
    explained = eng.explain(values)
    fast = eng.evaluate(values)
    clipped = [n for n, v in values.items() if not rb.inputs[n].universe[0] <= v <= rb.inputs[n].universe[1]]
    return {
        "engine": engine,
        "inputs": dict(values),
        "outputs": {o: (None if math.isnan(v) else v) for o, v in fast.items()},
        "activations": {o: acts for o, (_, acts) in explained.items()},
        "clipped": clipped,
    }


def convert(src: Path, dst: Path, force: bool = False) -> RuleBase:
    """Convert between ``.toml`` and ``.fis`` by extension; validates fully before writing.

    OUT may not be IN (converting drops the file's comments), and an existing OUT is only
    replaced with ``force``."""
    from workbench.files import check_writable_dir, write_text_atomic
    from workbench.fuzzy.fis import dumps_fis

    kinds = {".toml", ".fis"}
    for p, arg in ((src, "IN"), (dst, "OUT")):
        if p.suffix.lower() not in kinds:
            raise InputError(Problem(f"argument {arg}", "", f"'{p}': expected a .toml or .fis file"))
    if dst.resolve() == src.resolve():
        raise InputError(Problem("argument OUT", "", f"'{dst}' is the input file; write the converted rule base elsewhere"))
    if dst.exists() and not force:
        raise InputError(Problem("argument OUT", "", f"'{dst}' exists; pass --force to replace it"))
    check_writable_dir(dst.parent, "argument OUT")
    rb = load(src)
    write_text_atomic(dst, dumps_fis(rb) if dst.suffix.lower() == ".fis" else dumps(rb))
    return rb


@dataclass
class FigureData:
    """Arrays for the inspect figures of one rule base (drawn by :mod:`workbench.report.fuzzy_plots`)."""

    name: str
    variables: list[dict[str, Any]] = field(default_factory=list)   # name, kind, unit, x, terms {name: mf}
    curves: list[dict[str, Any]] = field(default_factory=list)      # output, inputs, axes, values
    matrices: list[dict[str, Any]] = field(default_factory=list)    # output, rows, cols, row/col terms, cells
    firing: list[dict[str, Any]] = field(default_factory=list)      # output, at, rules, grid, set, value


def figure_data(rb: RuleBase, at: Mapping[str, float] | None = None, points: int = 201) -> FigureData:
    """Memberships, control curves/surfaces, rule matrices and the firing view at ``at``
    (default: the middle of every input universe)."""
    data = FigureData(rb.name)
    res = rb.inference.resolution
    for kind, group in (("input", rb.inputs), ("output", rb.outputs)):
        for name, var in group.items():
            x = universe(var.universe[0], var.universe[1], res)
            data.variables.append({"name": name, "kind": kind, "unit": var.unit, "x": x,
                                   "terms": {t: sample(d.shape, d.params, x) for t, d in var.terms.items()}})
    at = dict(at or {n: 0.5 * (v.universe[0] + v.universe[1]) for n, v in rb.inputs.items()})
    for system in compile_systems(rb):
        n = len(system.inputs)
        if n >= 1:
            # one input: a curve; two: a surface; more: a surface over the first two, the others at ``at``
            shown = system.inputs[:2]
            axes = [np.linspace(u[0], u[-1], points if n == 1 else 61) for u in system.in_universe[:2]]
            mesh = np.meshgrid(*axes, indexing="ij")
            fixed = [np.full(mesh[0].size, min(max(at[name], lo), hi))
                     for name, (lo, hi) in zip(system.inputs[2:], system.bounds[2:])]
            vals = evaluate_many(system, [m.ravel() for m in mesh] + fixed).reshape(mesh[0].shape)
            data.curves.append({"output": system.output, "inputs": shown, "axes": axes, "values": vals,
                                "unit": rb.outputs[system.output].unit,
                                "fixed": {k: at[k] for k in system.inputs[2:]}})
        if n == 2:
            cells: dict[tuple[int, int], str] = {}
            for rule in system.rules:
                pos = {p: (row, neg) for p, row, neg in rule.clauses}
                if len(pos) == 2 and not any(neg for _, neg in pos.values()) and rule.join == "and":
                    cells[(pos[0][0], pos[1][0])] = system.out_terms[rule.term]
            data.matrices.append({"output": system.output, "rows": system.inputs[0], "cols": system.inputs[1],
                                  "row_terms": system.in_terms[0], "col_terms": system.in_terms[1], "cells": cells})
        xs = [min(max(at[name], lo), hi) for name, (lo, hi) in zip(system.inputs, system.bounds)]
        value, acts = evaluate(system, xs)
        grid, agg = aggregate(system, cuts(system, acts)) if np.any(acts > 0) else (system.out_universe, np.zeros_like(system.out_universe))
        data.firing.append({"output": system.output, "at": dict(zip(system.inputs, xs)),
                            "rules": [(r.label, float(a)) for r, a in zip(system.rules, acts)],
                            "x": system.out_universe, "terms": {system.out_terms[t]: system.out_mf[t] for t in system.used},
                            "grid": grid, "set": agg, "value": value, "unit": rb.outputs[system.output].unit})
    return data
