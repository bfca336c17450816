"""MATLAB Fuzzy Logic Toolbox ``.fis`` interchange: Mamdani and Sugeno, every shape, any names.

Import reads ``[System]``, ``[Input<i>]``, ``[Output<i>]`` and ``[Rules]`` (CRLF or LF line
ends, a UTF-8 BOM, quoted names with spaces, ``%`` comments outside quotes, keys this module does
not use are skipped). A name is the text between the two ``'`` of its value: MATLAB's ``Name``
is any text (``fisvar``: "string or character vector"; its own examples use names such as
``'flow rate'``), so spaces are kept, but a ``'`` inside a name is refused, located, as the
writer refuses it: the format has no escape for it (the quote ends the name) and maps MATLAB's parameter order to ours (scikit-fuzzy's):

============ ======================= ==========================
shape        MATLAB                  ours
============ ======================= ==========================
gaussmf      [sigma c]               [c sigma]
gauss2mf     [s1 c1 s2 c2]           [c1 s1 c2 s2]
sigmf        [a c] (slope, centre)   [c a]
dsigmf       [a1 c1 a2 c2]           [c1 a1 c2 a2]
psigmf       [a1 c1 a2 c2]           [c1 a1 c2 a2]
others       as MATLAB               (trimf, trapmf, gbellmf, pimf, smf, zmf)
============ ======================= ==========================

Sugeno outputs hold ``'constant',[z]`` and ``'linear',[p1 ... pn c]`` terms. A rule line
``i1 i2 ..., o1 ... (w) : c`` gives 1-based term indices (0 = not used, negative = NOT), the
weight and the connective (1 = AND, 2 = OR). A ``.fis`` system is free-standing: it has no
``[binding]`` (the robot controller binds variables named like its signals by name).

What ``.fis`` cannot hold is refused before anything is written (:func:`fis_problems`): names
that are not printable ASCII or contain ``'`` or ``%``, hedges other than NOT, and operators
MATLAB does not have (``bounded_difference``, ``bounded_sum``). Annotations it has no place for
(units, descriptions, author, notes, resolutions, lookup refinement, rule labels, the binding)
are dropped and listed by :func:`fis_dropped`. MATLAB's ``sum`` and ``probor`` aggregations add
the rules' implied sets point by point; scikit-fuzzy (and so every engine here) accumulates the
activations of each output term and then takes the max over terms: for ``max`` both agree.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

from workbench.errors import InputError, Problem, unknown_name
from workbench.fuzzy.definition import MAX_INPUTS, MAX_RULES, MAX_TERMS, RuleBase, from_data, name_problem
from workbench.fuzzy.membership import SHAPES

#: MATLAB parameter order → ours, as index permutations (shapes not listed keep their order).
TO_OURS: dict[str, tuple[int, ...]] = {"gaussmf": (1, 0), "gauss2mf": (1, 0, 3, 2), "sigmf": (1, 0),
                                       "dsigmf": (1, 0, 3, 2), "psigmf": (1, 0, 3, 2)}
#: (fis key, our key, fis name → our name)
METHODS = {
    "AndMethod": ("and", {"min": "min", "prod": "product"}),
    "OrMethod": ("or", {"max": "max", "probor": "probabilistic_sum"}),
    "ImpMethod": ("implication", {"min": "min", "prod": "product"}),
    "AggMethod": ("aggregation", {"max": "max", "sum": "sum", "probor": "probabilistic_sum"}),
    "DefuzzMethod": ("defuzzification", {m: m for m in ("centroid", "bisector", "mom", "som", "lom", "wtaver", "wtsum")}),
}
_SECTION = re.compile(r"^\[(\w+)\]$", re.ASCII)
_MF = re.compile(r"^'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]$")
_MF_QUOTE = re.compile(r"^'(.*'.*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]$")   # a term name with a ' inside
_RULE = re.compile(r"^([-\d.\s]+),([-\d.\s]+)\(([-\d.eE+\s]+)\)\s*:\s*(\d+)$", re.ASCII)
#: A number as MATLAB writes and reads it in a ``.fis`` file: ASCII digits with an optional sign, point
#: and exponent (``2``, ``-0.5``, ``.5``, ``3.``, ``1e-3``). Python's ``float`` also reads ``1_0`` (a digit
#: separator), other scripts' digits (``３``, ``٣``), ``inf``, ``nan`` and ``infinity``; MATLAB's reader
#: takes none of them as a number, so neither do we.
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)
_NUMBER_FORM = "a .fis number is ASCII digits with an optional sign, point and exponent, like 2, -0.5 or 1e-3"
_OUTPUT_KINDS = (*SHAPES, "constant", "linear")


def _strip_comment(line: str) -> str:
    """``line`` without a ``%`` comment outside quotes."""
    quoted = False
    for i, ch in enumerate(line):
        if ch == "'":
            quoted = not quoted
        elif ch == "%" and not quoted:
            return line[:i]
    return line


def _sections(text: str, source: str) -> dict[str, tuple[int, dict[str, tuple[int, str]], list[tuple[int, str]]]]:
    """section → (line, key → (line, value), raw lines)."""
    out: dict[str, tuple[int, dict[str, tuple[int, str]], list[tuple[int, str]]]] = {}
    current = None
    for no, raw in enumerate(text.removeprefix("\ufeff").splitlines(), 1):
        line = _strip_comment(raw).strip()
        if not line:
            continue
        m = _SECTION.match(line)
        if m:
            current = m.group(1)
            if current in out:
                raise InputError(Problem(source, f"line {no}", f"section [{current}] appears twice (also line {out[current][0]})"))
            out[current] = (no, {}, [])
            continue
        if current is None:
            raise InputError(Problem(source, f"line {no}", "expected a [System] section first"))
        out[current][2].append((no, line))
        if current != "Rules":
            key, sep, value = line.partition("=")
            if not sep:
                raise InputError(Problem(source, f"line {no}", f"expected KEY=VALUE in [{current}], got {line[:80]!r}"))
            out[current][1][key.strip()] = (no, value.strip())
    return out


def _str(v: str) -> str:
    v = v.strip()
    return v[1:-1] if len(v) >= 2 and v[0] == v[-1] == "'" else v


def _name(raw: str, source: str, line: int, what: str, problems: list[Problem]) -> str:
    """The name of a ``Name=`` value: one quoted text (or a bare one without quotes); a ``'``
    inside it is refused, located (MATLAB's .fis has no escape for it: the quote ends the name,
    and its rule text cannot name it), and the name is read without its quotes so that the
    other problems of the file are still found."""
    v = raw.strip()
    inner = v[1:-1] if len(v) >= 2 and v[0] == v[-1] == "'" else v
    if "'" in inner:
        problems.append(Problem(source, f"line {line}", f"{what} {v[:80]} is not one quoted name: a .fis name is the "
                                                        "text between two ' and cannot hold a ' itself; rename it"))
        return inner.replace("'", "")
    return inner


def _number_problem(cell: str) -> str:
    """Why ``cell`` is not a finite ``.fis`` number ("" when it is)."""
    if not _NUMBER.fullmatch(cell):
        return f"{cell[:40]!r} is not a finite number: {_NUMBER_FORM}"
    return "" if math.isfinite(float(cell)) else f"{cell[:40]} is beyond the largest double (about 1.8e308)"


def _nums(v: str, source: str, line: int, key: str, problems: list[Problem] | None = None) -> list[float]:
    """The numbers of the value ``v`` of ``key`` at ``line`` (``[0 10]``, ``[1.5,0]``, ``3``). A cell
    that is not a number is refused, located: appended to ``problems`` (and ``[]`` returned, so the
    file's other problems are still found) or, without ``problems``, raised."""
    cells = v.strip().strip("[]").replace(",", " ").split()
    found = [Problem(source, f"line {line}", f"{key}: {why} (in {v[:80]!r})") for why in map(_number_problem, cells) if why]
    if found:
        if problems is None:
            raise InputError(found)
        problems += found
        return []
    return [float(x) for x in cells]


def _count(secs: dict[str, Any], sec: str, key: str, source: str, most: int) -> int:
    line, value = _get(secs, sec, key, source)
    nums = _nums(value, source, line, f"[{sec}] {key}")
    if len(nums) != 1 or nums[0] != int(nums[0]) or not 0 <= nums[0]:
        raise InputError(Problem(source, f"line {line}", f"{key} must be a whole number, got {value!r}"))
    if nums[0] > most:
        raise InputError(Problem(source, f"line {line}", f"{key}={int(nums[0])} is more than the {most} a rule base "
                                                         "may have (docs/rulebases.md, limits)"))
    return int(nums[0])


def _get(secs: dict[str, Any], sec: str, key: str, source: str) -> tuple[int, str]:
    if key not in secs[sec][1]:
        raise InputError(Problem(source, f"[{sec}] {key}", "missing (file truncated?)"))
    return secs[sec][1][key]  # type: ignore[no-any-return]


def _variable(secs: dict[str, Any], sec: str, source: str, kinds: tuple[str, ...], problems: list[Problem],
              where: dict[str, int]) -> tuple[str, dict[str, Any], list[str]]:
    """(name, variable data, term names by index — duplicates kept, so indices stay right)."""
    if sec not in secs:
        raise InputError(Problem(source, f"[{sec}]", "missing section (file truncated?)"))
    line, raw = _get(secs, sec, "Name", source)
    name = _name(raw, source, line, f"[{sec}] Name", problems)
    msg = name_problem(name)
    if msg:
        problems.append(Problem(source, f"line {line}", f"name {name!r} {msg}"))
    rng_line, rng = _get(secs, sec, "Range", source)
    universe = _nums(rng, source, rng_line, f"[{sec}] Range", problems)
    terms: dict[str, Any] = {}
    names: list[str] = []
    seen: dict[str, int] = {}
    group = "inputs" if sec.startswith("Input") else "outputs"
    where[f"{group}.{name}"] = secs[sec][0]
    where[f"{group}.{name}.universe"] = rng_line
    for m in range(1, _count(secs, sec, "NumMFs", source, MAX_TERMS) + 1):
        mline, value = _get(secs, sec, f"MF{m}", source)
        mm = _MF.match(value)
        if not mm:   # recorded, and its index kept, so that the file's other problems are found too
            quoted = _MF_QUOTE.match(value)
            problems.append(Problem(source, f"line {mline}", f"MF{m} of [{sec}]: the term name '{quoted.group(1)[:80]}' "
                                    "holds a ': a .fis name is the text between two ' and cannot hold a ' itself; rename it"
                                    if quoted else f"expected 'NAME':'shape',[params], got {value[:80]!r}"))
            names.append("")
            continue
        tname, shape, params = mm.group(1), mm.group(2), _nums(mm.group(3), source, mline, f"[{sec}] MF{m}", problems)
        names.append(tname)
        if not params and mm.group(3).strip():
            continue     # its numbers are refused above; the name still counts for the rules' indices
        if tname in seen:
            problems.append(Problem(source, f"line {mline}", f"MF{m} of {sec} '{name}' repeats the term name '{tname}' "
                                                             f"of line {seen[tname]}; term names must differ"))
            continue
        seen[tname] = mline
        msg = name_problem(tname)
        if msg:
            problems.append(Problem(source, f"line {mline}", f"term name {tname!r} {msg}"))
            continue
        if shape not in kinds:
            problems.append(Problem(source, f"line {mline}", unknown_name("membership shape", shape, kinds)))
            continue
        perm = TO_OURS.get(shape)
        if perm and len(params) == len(perm):
            params = [params[i] for i in perm]
        terms[tname] = {"shape": shape, "params": params}
        where[f"{group}.{name}.terms.{tname}"] = mline
    return name, {"universe": universe, "terms": terms}, names


def loads_fis(text: str, source: str = "fis") -> Any:
    """Parse ``.fis`` text into a validated :class:`~workbench.fuzzy.system.FuzzySystem` (every
    located problem raised at once)."""
    from workbench.fuzzy.system import FuzzySystem

    secs = _sections(text, source)
    if "System" not in secs:
        raise InputError(Problem(source, "", "no [System] section: not a .fis file"))
    system = secs["System"][1]
    line, typ = _get(secs, "System", "Type", source)
    kind = _str(typ).lower()
    if kind not in ("mamdani", "sugeno"):
        raise InputError(Problem(source, f"line {line}", f"Type {_str(typ)!r} is not supported; valid: mamdani, sugeno"))
    n_in = _count(secs, "System", "NumInputs", source, MAX_INPUTS)
    n_out = _count(secs, "System", "NumOutputs", source, MAX_INPUTS)
    n_rules = _count(secs, "System", "NumRules", source, MAX_RULES)
    line, raw_name = _get(secs, "System", "Name", source)
    problems: list[Problem] = []
    data: dict[str, Any] = {"name": _name(raw_name, source, line, "[System] Name", problems), "type": kind, "inference": {},
                            "description": f"imported from {Path(source).name}", "inputs": {}, "outputs": {}, "rules": []}
    where: dict[str, int] = {"name": line}
    msg = name_problem(data["name"])
    if msg:
        problems.append(Problem(source, f"line {line}", f"name {data['name']!r} {msg}"))
    for key, (ours, table) in METHODS.items():
        if key in system:
            mline, value = system[key]
            if kind == "sugeno" and key in ("ImpMethod", "AggMethod"):
                continue                       # fixed (prod, sum) in a Sugeno system
            if _str(value) not in table:
                problems.append(Problem(source, f"line {mline}", unknown_name(key, _str(value), table)))
                continue
            data["inference"][ours] = table[_str(value)]
            where[f"inference.{ours}"] = mline
    names: dict[str, list[str]] = {"Input": [], "Output": []}
    variables: dict[str, list[str]] = {"Input": [], "Output": []}
    for sec_kind, count in (("Input", n_in), ("Output", n_out)):
        kinds = tuple(SHAPES) if sec_kind == "Input" or kind == "mamdani" else ("constant", "linear")
        for k in range(1, count + 1):
            name, var, term_names = _variable(secs, f"{sec_kind}{k}", source, kinds, problems, where)
            group = data["inputs" if sec_kind == "Input" else "outputs"]
            if name in group or (sec_kind == "Output" and name in data["inputs"]):
                problems.append(Problem(source, f"[{sec_kind}{k}] Name", f"variable name '{name}' is used twice"))
            group[name] = var
            variables[sec_kind].append(name)
            names[sec_kind].append(term_names)  # type: ignore[arg-type]
    if "Rules" not in secs:
        raise InputError(Problem(source, "[Rules]", "missing section (file truncated?)"))
    rule_lines = secs["Rules"][2]
    if len(rule_lines) != n_rules:
        problems.append(Problem(source, "[Rules]", f"NumRules={n_rules} but {len(rule_lines)} rule lines (file truncated?)"))
    for line, text_ in rule_lines[:MAX_RULES]:
        rm = _RULE.match(text_)
        if not rm:
            problems.append(Problem(source, f"line {line}", f"expected 'i1 i2 ..., o1 ... (weight) : 1|2', got {text_[:80]!r}"))
            continue
        try:
            ins = [int(x) for x in rm.group(1).split()]
            outs = [int(x) for x in rm.group(2).split()]
        except ValueError:
            problems.append(Problem(source, f"line {line}", "term indices must be whole numbers"))
            continue
        if len(ins) != n_in or len(outs) != n_out:
            problems.append(Problem(source, f"line {line}", f"expected {n_in} input and {n_out} output indices, got "
                                                            f"{len(ins)} and {len(outs)}"))
            continue
        weight = rm.group(3).strip()
        why = _number_problem(weight)
        if why:
            problems.append(Problem(source, f"line {line}", f"rule weight: {why}"))
            continue
        rule: dict[str, Any] = {"if": {}, "then": {}, "weight": float(weight), "join": "and" if rm.group(4) == "1" else "or"}
        if rm.group(4) not in ("1", "2"):
            problems.append(Problem(source, f"line {line}", f"connective must be 1 (AND) or 2 (OR), got {rm.group(4)}"))
        for sec_kind, idx, target in (("Input", ins, "if"), ("Output", outs, "then")):
            for k, i in enumerate(idx):
                if i == 0:
                    continue
                tnames: list[str] = names[sec_kind][k]  # type: ignore[assignment]
                if abs(i) > len(tnames):
                    problems.append(Problem(source, f"line {line}", f"{sec_kind.lower()} {k + 1} ('{variables[sec_kind][k]}') "
                                                                    f"term index {i} is out of range 1..{len(tnames)}"))
                    continue
                if i < 0 and sec_kind == "Output":
                    problems.append(Problem(source, f"line {line}", f"output {k + 1}: a negated consequent ({i}) has no "
                                                                    "form here; write the rule with the complement term"))
                    continue
                rule[target][variables[sec_kind][k]] = ("not " if i < 0 else "") + tnames[abs(i) - 1]
        if not rule["if"] or not rule["then"]:
            problems.append(Problem(source, f"line {line}", "a rule needs at least one input and one output index"))
            continue
        where[f"rules[{len(data['rules'])}]"] = line
        data["rules"].append(rule)
    if problems:
        raise InputError(problems)
    try:
        return from_data(data, source, FuzzySystem)
    except InputError as exc:
        raise InputError([_at_line(p, where) for p in exc.problems]) from None


def _at_line(p: Problem, where: dict[str, int]) -> Problem:
    """``p`` located at the ``.fis`` line its data location came from."""
    best = max((k for k in where if p.location == k or p.location.startswith(k + ".") or p.location.startswith(k + "[")),
               key=len, default=None)
    return Problem(p.source, f"line {where[best]} ({p.location})" if best else p.location, p.message, p.severity)


def _fmt(x: float) -> str:
    return repr(float(x)) if x != int(x) else str(int(x))


def _fis_name(text: str) -> str:
    """Why ``text`` cannot be a ``.fis`` name ("" when it can)."""
    if not all(32 <= ord(c) < 127 for c in text):
        return "is not printable ASCII"
    if "'" in text or "%" in text:
        return "contains ' or %"
    return ""


def fis_problems(rb: RuleBase, source: str = "argument OUT") -> list[Problem]:
    """What of ``rb`` a ``.fis`` file cannot hold, each located in the rule base: refused before writing."""
    out = []
    named = [("name", rb.name)] + [(f"{g}.{n}", n) for g, group in (("inputs", rb.inputs), ("outputs", rb.outputs))
                                   for n in group]
    named += [(f"{g}.{n}.terms.{t}", t) for g, group in (("inputs", rb.inputs), ("outputs", rb.outputs))
              for n, v in group.items() for t in v.terms]
    for where, text in named:
        msg = _fis_name(text)
        if msg:
            out.append(Problem(source, where, f".fis cannot hold the name {text!r}: it {msg}; rename it first"))
    inf = rb.inference
    for key, value in (("and", inf.and_), ("or", inf.or_)):
        table = METHODS["AndMethod" if key == "and" else "OrMethod"][1]
        if value not in table.values():
            out.append(Problem(source, f"inference.{key}", f".fis (MATLAB) has no '{value}'; valid there: "
                                                           f"{', '.join(table.values())}"))
    for i, r in enumerate(rb.rules):
        for name, text in r.if_.items():
            if not rb.clause(name, text).negated_only:
                out.append(Problem(source, f"rules[{i}].if.{name}", f".fis holds no hedges but NOT: '{text}'"))
    return out


def fis_dropped(rb: RuleBase) -> list[str]:
    """What ``.fis`` has no place for and a conversion drops (annotations, sampling, the binding)."""
    out = [k for k in ("author", "notes") if getattr(rb, k)]
    variables = {**rb.inputs, **rb.outputs}
    if any(v.unit or v.description for v in variables.values()):
        out.append("units and descriptions")
    if any(v.resolution for v in variables.values()) or "resolution" in rb.inference.model_fields_set:
        out.append("resolutions")
    if "lookup_refinement" in rb.inference.model_fields_set:
        out.append("lookup_refinement")
    if any(r.label for r in rb.rules):
        out.append("rule labels")
    if rb.binding is not None:
        out.append("the [binding]")
    return out


def dumps_fis(rb: RuleBase) -> str:
    """The rule base as ``.fis`` text (refused, located, when :func:`fis_problems` finds anything)."""
    problems = fis_problems(rb, rb.name)
    if problems:
        raise InputError(problems)
    inf = rb.inference
    rev = {key: {v: k for k, v in table.items()} for key, (_, table) in METHODS.items()}
    sugeno = rb.type == "sugeno"
    ours = {"AndMethod": inf.and_, "OrMethod": inf.or_, "ImpMethod": "product" if sugeno else inf.implication,
            "AggMethod": "sum" if sugeno else inf.aggregation, "DefuzzMethod": rb.defuzzification}
    lines = ["[System]", f"Name='{rb.name}'", f"Type='{rb.type}'", "Version=2.0", f"NumInputs={len(rb.inputs)}",
             f"NumOutputs={len(rb.outputs)}", f"NumRules={len(rb.rules)}"]
    lines += [f"{k}='{rev[k][v]}'" for k, v in ours.items()]
    for kind, group in (("Input", rb.inputs), ("Output", rb.outputs)):
        for k, (name, var) in enumerate(group.items(), 1):
            lines += ["", f"[{kind}{k}]", f"Name='{name}'", f"Range=[{_fmt(var.universe[0])} {_fmt(var.universe[1])}]",
                      f"NumMFs={len(var.terms)}"]
            for m, (tname, t) in enumerate(var.terms.items(), 1):
                perm = TO_OURS.get(t.shape)
                params = [t.params[perm.index(i)] for i in range(len(perm))] if perm else list(t.params)
                lines.append(f"MF{m}='{tname}':'{t.shape}',[{' '.join(_fmt(p) for p in params)}]")
    lines += ["", "[Rules]"]
    for r in rb.rules:
        ins = []
        for name, var in rb.inputs.items():
            if name in r.if_:
                c = rb.clause(name, r.if_[name])
                ins.append(("-" if c.hedges else "") + str(list(var.terms).index(c.term) + 1))
            else:
                ins.append("0")
        outs = [str(list(var.terms).index(r.then[n]) + 1) if n in r.then else "0" for n, var in rb.outputs.items()]
        lines.append(f"{' '.join(ins)}, {' '.join(outs)} ({_fmt(r.weight)}) : {1 if r.join == 'and' else 2}")
    return "\n".join(lines) + "\n"


__all__ = ["dumps_fis", "fis_dropped", "fis_problems", "loads_fis"]
