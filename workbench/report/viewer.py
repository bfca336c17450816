"""The rule viewer and surface viewer of a fuzzy system, for any page: one function,
:func:`rule_viewer`, renders it as a :class:`~workbench.report.widgets.Widget` (the report, the
grading feedback pages and ``workbench inspect --html`` all call it); ``static/viewer.js`` computes
everything in the page from the data embedded here.

What is embedded, and why the page agrees with ``workbench eval``:

- every input and output with its universe, and for Mamdani systems each term *sampled on its
  universe* (the samples the exact engine interpolates) with the full precision of a double;
  for Sugeno systems each input term's shape and parameters (evaluated at the value, as the
  engine does) and each output term's coefficients;
- every rule (clauses with hedges, join, consequents, weight) and the inference operators;
- per output, the fast engine's lookup table (axes, values, measured error bound) when it has
  one of at most :data:`MAX_TABLE_VALUES` values.

The crisp value shown is the fast engine's: the table interpolated as
:func:`workbench.fuzzy.fast.lookup` does, or exact inference in the page where there is no table
(more than two inputs, beyond the table limits, or not embedded) or the table cell has no rule
firing. So it equals ``workbench eval`` (exact for a point) within the table's bound, and the
page's exact inference equals it to rounding (the tests check both, at 1e-9 of the output range).
"""

from __future__ import annotations

import html
from typing import Any

from workbench.report.widgets import Widget, data_block

#: Largest lookup table embedded in a page (values); a larger one is left out and the page
#: computes that output exactly (a 2-D table of 250 000 points would weigh 4.5 MB).
MAX_TABLE_VALUES = 70_000


def _floats(values: Any) -> list[float]:
    return [float(v) for v in values]


def _cells(values: Any) -> list[float | None]:
    """A lookup table's values for JSON: a cell where no rule fires (NaN) as null."""
    import math

    return [float(v) if math.isfinite(v) else None for v in map(float, values)]


def _rule_text(rb: Any, i: int) -> str:
    r = rb.rules[i]
    join = f" {r.join} "
    head = join.join(f"{name} is {text}" for name, text in r.if_.items())
    tail = " and ".join(f"{name} is {term}" for name, term in r.then.items())
    return f"if {head} then {tail}" + (f" (weight {r.weight:g})" if r.weight != 1.0 else "")


def viewer_data(rb: Any) -> dict[str, Any]:
    """Everything the viewer of ``rb`` (a validated rule base) computes from (see the module docstring)."""
    from workbench.fuzzy.engines import make_engine
    from workbench.fuzzy.membership import sample

    from workbench.controllers.binding import angle_inputs

    names = list(rb.inputs)
    angles = set(angle_inputs(rb, "viewer"))
    mamdani = rb.type != "sugeno"
    inputs = []
    for name, v in rb.inputs.items():
        lo, hi = float(v.universe[0]), float(v.universe[1])
        entry: dict[str, Any] = {"name": name, "unit": v.unit, "lo": lo, "hi": hi, "start": 0.5 * (lo + hi),
                                 "angle": name in angles}
        terms = []
        if mamdani:
            u = rb.sampled(name)
            entry["universe"] = _floats(u)
            terms = [{"name": t, "shape": term.shape, "params": _floats(term.params), "mu": _floats(sample(term.shape, term.params, u))}
                     for t, term in v.terms.items()]
        else:
            terms = [{"name": t, "shape": term.shape, "params": _floats(term.params)} for t, term in v.terms.items()]
        entry["terms"] = terms
        inputs.append(entry)
    outputs = []
    for name, o in rb.outputs.items():
        lo, hi = float(o.universe[0]), float(o.universe[1])
        entry = {"name": name, "unit": o.unit, "lo": lo, "hi": hi}
        if mamdani:
            u = rb.sampled(name)
            entry["universe"] = _floats(u)
            entry["terms"] = [{"name": t, "shape": term.shape, "params": _floats(term.params),
                               "mu": _floats(sample(term.shape, term.params, u))} for t, term in o.terms.items()]
        else:
            coef = []
            for term in o.terms.values():
                row = [0.0] * (len(names) + 1)
                row[-1] = float(term.params[-1])
                if term.shape == "linear":
                    row[:-1] = _floats(term.params[:-1])
                coef.append(row)
            entry["terms"] = [{"name": t} for t in o.terms]
            entry["coef"] = coef
        outputs.append(entry)
    out_names = list(rb.outputs)
    rules = []
    for i, r in enumerate(rb.rules):
        clauses = []
        for name, text in r.if_.items():
            c = rb.clause(name, text)
            clauses.append([names.index(name), list(rb.inputs[name].terms).index(c.term), list(c.hedges)])
        then = [[out_names.index(o), list(rb.outputs[o].terms).index(t)] for o, t in r.then.items()]
        rules.append({"label": rb.label(i), "text": _rule_text(rb, i), "clauses": clauses, "join": r.join,
                      "then": then, "weight": float(r.weight)})
    engine = make_engine(rb, "fast", "viewer")
    systems = []
    for s, t in zip(engine.systems, engine.tables):
        entry = {"output": s.output, "inputs": [names.index(n) for n in s.inputs], "bound": 0.0, "table": None, "why": ""}
        if t is None:
            entry["why"] = "more than two inputs" if len(s.inputs) > 2 else ("no inputs" if not s.inputs else "beyond the table limits")
        elif len(t.values) > MAX_TABLE_VALUES:
            entry["why"] = f"its table of {len(t.values)} values is not embedded, to keep the page light"
        else:
            entry["bound"] = float(t.error_bound) if t.error_bound == t.error_bound else None
            entry["table"] = {"lo": list(t.lo), "step": list(t.step), "size": list(t.size), "values": _cells(t.values)}
        systems.append(entry)
    inf = rb.inference
    ops = (f"and = {inf.and_}, or = {inf.or_}, " +
           (f"implication = {inf.implication}, aggregation = {inf.aggregation}, " if mamdani else "") +
           f"{'defuzzification' if mamdani else 'output'} = {rb.defuzzification}")
    summary = (f"{'Mamdani' if mamdani else 'Sugeno'} system '{rb.name}', {len(rb.rules)} rules; {ops}. Move a slider: "
               "each term's membership, each rule's activation, the aggregated output set and the crisp value are "
               "computed in this page. Crisp values come from the fast engine's lookup table where it has one (within "
               "the bound shown) and from exact inference elsewhere; `workbench eval` gives the same.")
    return {"name": rb.name, "type": rb.type, "summary": summary,
            "inference": {"and": inf.and_, "or": inf.or_, "aggregation": inf.aggregation, "implication": inf.implication,
                          "defuzzification": rb.defuzzification},
            "inputs": inputs, "outputs": outputs, "rules": rules, "systems": systems}


def rule_viewer(rb: Any, widget_id: str = "viewer-0") -> Widget:
    """The rule and surface viewer of the rule base ``rb`` as a widget (the one function every page
    that shows a rule base calls)."""
    block = data_block(viewer_data(rb))
    element = (f'<div class="wb-viewer" id="{html.escape(widget_id)}" data-rulebase="{html.escape(rb.name)}" role="group" '
               f'aria-label="rule and surface viewer of {html.escape(rb.name)}">{block}</div>')
    text = (f"The HTML page has the rule and surface viewer of `{rb.name}`: a slider for every input, each term's "
            "membership, each rule's firing strength, the aggregated output set, the crisp output and the control surface.")
    return Widget(widget_id, element, ("viewer.js",), text)


def viewer_page(rb: Any, source: str) -> str:
    """A whole self-contained HTML page with the viewer of ``rb`` (``workbench inspect --html``)."""
    from pathlib import Path

    from workbench.report.page import html_report

    w = rule_viewer(rb, "viewer-0")
    md = "\n\n".join([f"# {rb.name}", rb.description.strip() or "", f"Rule base: `{source}`.", w.marker, ""])
    return html_report(md, Path("."), f"{rb.name}: rule and surface viewer", [w])


def write_viewer_page(rb: Any, source: Any, path: Any) -> None:
    """Write :func:`viewer_page` to ``path`` atomically (a folder, or a file in a folder that cannot
    be written, is refused with a located error and nothing written)."""
    from pathlib import Path

    from workbench.errors import InputError, Problem
    from workbench.files import check_writable_dir, write_text_atomic

    path = Path(path)
    if path.is_dir():
        raise InputError(Problem("argument --html", "", f"'{path}' is a folder; name the .html file to write"))
    check_writable_dir(path.parent, "argument --html")
    write_text_atomic(path, viewer_page(rb, str(source)))


def viewer_section(rb: Any, title: str = "The rule base, interactive") -> tuple[str, list[Widget]]:
    """(Markdown, widgets) to append to a page's Markdown for the viewer of ``rb`` (nothing for
    None): a heading and the widget's marker. :func:`workbench.report.widgets.plain` turns the
    Markdown into the ``.md`` text; ``html_report(md, ..., widgets)`` embeds the viewer."""
    if rb is None:
        return "", []
    w = rule_viewer(rb, "viewer-0")
    return f"\n\n## {title}\n\n{w.marker}\n", [w]
