"""``workbench diff A B``: what changed from rule base A to rule base B.

Plain data first (:func:`diff_rulebases`): changed inference settings, variables and terms
(added, removed, changed shape or parameters), rules matched by their if clauses (added,
removed, changed conclusion or weight), and both control curves/surfaces on one grid with
their difference. Then a Markdown summary (:func:`diff_markdown`) and, with an output
folder, the figures and an HTML page (:func:`write_diff`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from workbench.files import FileNames, write_atomic, write_text_atomic
from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.membership import sample, universe


@dataclass
class VariableDiff:
    """One variable: ``status`` is added, removed, changed or same; ``changes`` in words."""

    kind: str
    name: str
    status: str
    changes: list[str] = field(default_factory=list)
    changed_terms: set[str] = field(default_factory=set)


@dataclass
class RuleDiff:
    """One rule (per output), matched across A and B by its if clauses."""

    status: str      # added, removed, changed
    text_a: str
    text_b: str


@dataclass
class Diff:
    """Everything that differs between two rule bases (see the module docstring)."""

    a: RuleBase
    b: RuleBase
    labels: tuple[str, str]
    settings: list[tuple[str, Any, Any]] = field(default_factory=list)
    variables: list[VariableDiff] = field(default_factory=list)
    rules: list[RuleDiff] = field(default_factory=list)
    surfaces: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def same(self) -> bool:
        return not (self.settings or self.rules or any(v.status != "same" for v in self.variables)
                    or any(s["max_abs"] > 0 for s in self.surfaces))


def term_text(shape: str, params: list[float]) -> str:
    """``trimf [0, 0.5, 1]``.

    Examples
    --------
    >>> term_text("trimf", [0.0, 0.5, 1.0])
    'trimf [0, 0.5, 1]'
    """
    return f"{shape} [{', '.join(f'{p:g}' for p in params)}]"


def variable_diff(kind: str, name: str, va: Any, vb: Any) -> VariableDiff:
    """What changed in one variable from ``va`` to ``vb`` (either may be None: added or removed)."""
    if va is None or vb is None:
        return VariableDiff(kind, name, "added" if va is None else "removed")
    d = VariableDiff(kind, name, "same")
    if list(va.universe) != list(vb.universe):
        d.changes.append(f"universe [{va.universe[0]:g}, {va.universe[1]:g}] → [{vb.universe[0]:g}, {vb.universe[1]:g}]")
    for attr in ("signal", "command", "mode"):
        if getattr(va, attr, None) != getattr(vb, attr, None):
            d.changes.append(f"{attr} {getattr(va, attr)} → {getattr(vb, attr)}")
    for t in dict.fromkeys([*va.terms, *vb.terms]):
        ta, tb = va.terms.get(t), vb.terms.get(t)
        if ta is None:
            d.changes.append(f"term {t} added: {term_text(tb.shape, tb.params)}")
        elif tb is None:
            d.changes.append(f"term {t} removed (was {term_text(ta.shape, ta.params)})")
        elif (ta.shape, list(ta.params)) != (tb.shape, list(tb.params)):
            d.changes.append(f"term {t}: {term_text(ta.shape, ta.params)} → {term_text(tb.shape, tb.params)}")
        else:
            continue
        d.changed_terms.add(t)
    if d.changes:
        d.status = "changed"
    return d


def _rules(rb: RuleBase) -> dict[tuple[Any, ...], tuple[str, str, float]]:
    out = {}
    for r in rb.rules:
        cond = f" {r.join} ".join(f"{k} is {v}" for k, v in sorted(r.if_.items()))
        for o, term in r.then.items():
            key = (tuple(sorted((k, " ".join(v.split())) for k, v in r.if_.items())), r.join if len(r.if_) > 1 else "", o)
            out[key] = (cond, f"{o} is {term}", r.weight)
    return out


def _rule_text(entry: tuple[str, str, float]) -> str:
    cond, then, weight = entry
    return f"if {cond} then {then}" + ("" if weight == 1.0 else f" (weight {weight:g})")


def _surfaces(d: Diff, points_1d: int = 201, points_2d: int = 61) -> None:
    from workbench.fuzzy.inference import compile_systems, evaluate_many

    sys_a = {s.output: s for s in compile_systems(d.a)}
    sys_b = {s.output: s for s in compile_systems(d.b)}
    for out in [o for o in sys_a if o in sys_b]:
        sa, sb = sys_a[out], sys_b[out]
        bounds: dict[str, tuple[float, float]] = {}
        for system in (sb, sa):
            for name, (lo, hi) in zip(system.inputs, system.bounds):
                old = bounds.get(name, (lo, hi))
                bounds[name] = (max(lo, old[0]), min(hi, old[1]))
        names = list(bounds)
        if len(names) > 2:
            d.notes.append(f"{out}: {len(names)} inputs in all; only curves and surfaces of one or two inputs are compared")
            continue
        n = points_1d if len(names) == 1 else points_2d
        axes = [np.linspace(bounds[k][0], bounds[k][1], n) for k in names]
        mesh = np.meshgrid(*axes, indexing="ij")
        grid = {k: m.ravel() for k, m in zip(names, mesh)}
        za = evaluate_many(sa, [grid[k] for k in sa.inputs]).reshape(mesh[0].shape)
        zb = evaluate_many(sb, [grid[k] for k in sb.inputs]).reshape(mesh[0].shape)
        delta = zb - za
        finite = np.isfinite(delta)
        k = int(np.nanargmax(np.where(finite, np.abs(delta), -1.0)))
        where = {name: float(m.ravel()[k]) for name, m in zip(names, mesh)}
        if tuple(sa.inputs) != tuple(sb.inputs):
            d.notes.append(f"{out} reads {', '.join(sa.inputs)} in {d.labels[0]} and {', '.join(sb.inputs)} in {d.labels[1]}; "
                           "both are drawn over all of them")
        d.surfaces.append({"output": out, "inputs": tuple(names), "axes": axes, "a": za, "b": zb,
                           "max_abs": float(np.abs(delta[finite]).max()) if finite.any() else 0.0, "at": where,
                           "unit": d.b.outputs[out].unit})


def diff_rulebases(a: RuleBase, b: RuleBase, labels: tuple[str, str] = ("A", "B")) -> Diff:
    """Compare rule base ``a`` with ``b`` (see the module docstring)."""
    d = Diff(a, b, labels)
    ia, ib = a.inference.model_dump(by_alias=True), b.inference.model_dump(by_alias=True)
    d.settings = [(k, ia[k], ib[k]) for k in ia if ia[k] != ib[k]]
    for kind, ga, gb in (("input", a.inputs, b.inputs), ("output", a.outputs, b.outputs)):
        for name in dict.fromkeys([*ga, *gb]):
            d.variables.append(variable_diff(kind, name, ga.get(name), gb.get(name)))
    ra, rb_ = _rules(a), _rules(b)
    for key in dict.fromkeys([*ra, *rb_]):
        ea, eb = ra.get(key), rb_.get(key)
        if ea is None:
            d.rules.append(RuleDiff("added", "", _rule_text(eb)))  # type: ignore[arg-type]
        elif eb is None:
            d.rules.append(RuleDiff("removed", _rule_text(ea), ""))
        elif ea != eb:
            d.rules.append(RuleDiff("changed", _rule_text(ea), _rule_text(eb)))
    _surfaces(d)
    return d


def diff_markdown(d: Diff, figures: list[str] | None = None) -> str:
    """The diff as Markdown (also readable at the terminal)."""
    la, lb = d.labels
    lines = [f"# {la} → {lb}", ""]
    if d.same:
        lines += ["The two rule bases define the same controller.", ""]
    if d.settings:
        lines += ["## Inference settings", ""] + [f"- {k}: {va} → {vb}" for k, va, vb in d.settings] + [""]
    changed = [v for v in d.variables if v.status != "same"]
    if changed:
        lines += ["## Variables and terms", ""]
        for v in changed:
            lines.append(f"- {v.kind} **{v.name}** {v.status}")
            lines += [f"    - {c}" for c in v.changes]
        lines.append("")
    if d.rules:
        lines += ["## Rules", ""]
        for r in d.rules:
            text = {"added": f"added: {r.text_b}", "removed": f"removed: {r.text_a}",
                    "changed": f"changed: {r.text_a} → now {r.text_b.split(' then ')[-1]}"}
            lines.append(f"- {text[r.status]}")
        lines.append("")
    if d.surfaces or d.notes:
        lines += ["## Control curves and surfaces", ""]
        for s in d.surfaces:
            at = ", ".join(f"{k} = {v:.3g}" for k, v in s["at"].items())
            lines.append(f"- {s['output']} (from {', '.join(s['inputs'])}): largest |{lb} − {la}| = {s['max_abs']:.4g} "
                         f"{s['unit']}".rstrip() + (f" at {at}" if s["max_abs"] > 0 else ""))
        lines += [f"- {n}" for n in d.notes] + [""]
    if figures:
        lines += ["## Figures", ""] + [f"![{Path(f).stem}]({f})" for f in figures] + [""]
    return "\n".join(lines)


def _write_png(path: Path, data: bytes) -> None:
    write_atomic(path, lambda fh: fh.write(data), mode="wb")


def write_diff(d: Diff, out: Path) -> tuple[str, list[Path]]:
    """Write the membership overlays, the curve/surface differences, ``diff.md`` and ``diff.html``
    into ``out``; returns the Markdown and the paths."""
    from workbench.report.document import html_report
    from workbench.report.grade_plots import figure_curve_difference, figure_overlay, png_bytes

    out.mkdir(parents=True, exist_ok=True)
    names: list[str] = []
    stems = FileNames()    # variable names become file names: safe and distinct
    for v in d.variables:
        if v.status != "changed":   # only what changed: the teacher sees it at a glance
            continue
        group_a = d.a.inputs if v.kind == "input" else d.a.outputs
        group_b = d.b.inputs if v.kind == "input" else d.b.outputs
        va, vb = group_a[v.name], group_b[v.name]
        xa = universe(va.universe[0], va.universe[1], d.a.inference.resolution)
        xb = universe(vb.universe[0], vb.universe[1], d.b.inference.resolution)
        fig = figure_overlay(v.name, vb.unit, xa, {t: sample(s.shape, s.params, xa) for t, s in va.terms.items()},
                             xb, {t: sample(s.shape, s.params, xb) for t, s in vb.terms.items()}, v.changed_terms, d.labels)
        names.append(f"{stems(f'mf_{v.kind}', v.name)}.png")
        _write_png(out / names[-1], png_bytes(fig))
    for s in [s for s in d.surfaces if s["max_abs"] > 0]:
        fig = figure_curve_difference(s["output"], s["inputs"], s["axes"], s["a"], s["b"], d.labels, s["unit"])
        names.append(f"{stems('surface', s['output'])}.png")
        _write_png(out / names[-1], png_bytes(fig))
    md = diff_markdown(d, names)
    write_text_atomic(out / "diff.md", md)
    write_text_atomic(out / "diff.html", html_report(md, out, f"{d.labels[0]} → {d.labels[1]}"))
    return md, [out / n for n in names] + [out / "diff.md", out / "diff.html"]
