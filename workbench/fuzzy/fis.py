"""MATLAB Fuzzy Logic Toolbox ``.fis`` interchange (Mamdani, the shapes of :mod:`~workbench.fuzzy.membership`).

Import maps MATLAB's parameter order to ours (gaussmf [sigma c] → [c sigma], gauss2mf
[s1 c1 s2 c2] → [c1 s1 c2 s2], sigmf [a c] → [c a]) and binds variables by name: an input
named like a controller signal (range_error, heading_error, e1, e2, e3, v_ref, omega_ref) reads
it; an output named ``v`` or ``omega`` drives that command, ``dv`` or ``domega`` corrects it. What ``.fis`` cannot hold (units,
descriptions, correction mode, defaults, resolution, no-rule-fired policy) takes our defaults on
import and is dropped on export.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from workbench.errors import InputError, Problem, unknown_name

from workbench.fuzzy.definition import SIGNALS, RuleBase, _validated, parse_clause
from workbench.fuzzy.membership import SHAPES

#: MATLAB parameter order → ours, as index permutations (shapes not listed keep their order).
TO_OURS: dict[str, tuple[int, ...]] = {"gaussmf": (1, 0), "gauss2mf": (1, 0, 3, 2), "sigmf": (1, 0)}
METHODS = {  # (fis key, our key, fis name → our name)
    "AndMethod": ("and", {"min": "min", "prod": "product"}),
    "OrMethod": ("or", {"max": "max", "probor": "probabilistic_sum"}),
    "ImpMethod": ("implication", {"min": "min", "prod": "product"}),
    "AggMethod": ("aggregation", {"max": "max", "sum": "sum", "probor": "probabilistic_sum"}),
    "DefuzzMethod": ("defuzzification", {m: m for m in ("centroid", "bisector", "mom", "som", "lom")}),
}
#: output name → (command, mode) on import.
OUTPUT_NAMES = {"v": ("v", "command"), "omega": ("omega", "command"), "dv": ("v", "correction"),
                "domega": ("omega", "correction")}
_SECTION = re.compile(r"^\[(\w+)\]\s*$")
_MF = re.compile(r"^'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]\s*$")
_RULE = re.compile(r"^([-\d.\s]+),([-\d.\s]+)\(([-\d.eE+\s]+)\)\s*:\s*(\d+)\s*$")


def _sections(text: str, source: str) -> dict[str, tuple[int, dict[str, tuple[int, str]], list[tuple[int, str]]]]:
    """section → (line, key → (line, value), raw lines)."""
    out: dict[str, tuple[int, dict[str, tuple[int, str]], list[tuple[int, str]]]] = {}
    current = None
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.split("%")[0].strip() if not raw.strip().startswith("'") else raw.strip()
        if not line:
            continue
        m = _SECTION.match(line)
        if m:
            current = m.group(1)
            out[current] = (no, {}, [])
            continue
        if current is None:
            raise InputError(Problem(source, f"line {no}", "expected a [System] section first"))
        out[current][2].append((no, line))
        if current != "Rules":
            key, sep, value = line.partition("=")
            if not sep:
                raise InputError(Problem(source, f"line {no}", f"expected KEY=VALUE in [{current}], got {line!r}"))
            out[current][1][key.strip()] = (no, value.strip())
    return out


def _str(v: str) -> str:
    return v.strip().strip("'")


def _nums(v: str, source: str, where: str) -> list[float]:
    try:
        return [float(x) for x in v.strip().strip("[]").replace(",", " ").split()]
    except ValueError:
        raise InputError(Problem(source, where, f"expected numbers, got {v!r}")) from None


def loads_fis(text: str, source: str = "fis") -> RuleBase:
    """Parse ``.fis`` text into a validated rule base (every located problem raised)."""
    secs = _sections(text, source)
    if "System" not in secs:
        raise InputError(Problem(source, "", "no [System] section: not a .fis file"))
    _, system, _ = secs["System"]

    def get(sec: str, key: str) -> tuple[int, str]:
        if key not in secs[sec][1]:
            raise InputError(Problem(source, f"[{sec}] {key}", "missing (file truncated?)"))
        return secs[sec][1][key]

    line, typ = get("System", "Type")
    if _str(typ).lower() != "mamdani":
        raise InputError(Problem(source, f"line {line}", f"Type {_str(typ)!r} is not supported; only Mamdani systems "
                                                          "can be imported (Sugeno outputs are not fuzzy sets)"))
    n_in, n_out, n_rules = (int(_nums(get("System", k)[1], source, f"[System] {k}")[0])
                            for k in ("NumInputs", "NumOutputs", "NumRules"))
    data: dict[str, Any] = {"name": _str(get("System", "Name")[1]), "inference": {},
                            "description": f"imported from {Path(source).name}", "inputs": {}, "outputs": {}, "rules": []}
    for key, (ours, table) in METHODS.items():
        if key in system:
            line, value = system[key]
            if _str(value) not in table:
                raise InputError(Problem(source, f"line {line}", unknown_name(key, _str(value), table)))
            data["inference"][ours] = table[_str(value)]
    problems: list[Problem] = []
    names: dict[str, list[str]] = {"Input": [], "Output": []}
    for kind, count in (("Input", n_in), ("Output", n_out)):
        for k in range(1, count + 1):
            sec = f"{kind}{k}"
            if sec not in secs:
                raise InputError(Problem(source, f"[{sec}]", "missing section (file truncated?)"))
            name = _str(get(sec, "Name")[1])
            rng = _nums(get(sec, "Range")[1], source, f"[{sec}] Range")
            terms = {}
            for m in range(1, int(_nums(get(sec, "NumMFs")[1], source, f"[{sec}] NumMFs")[0]) + 1):
                line, value = get(sec, f"MF{m}")
                mm = _MF.match(value)
                if not mm:
                    raise InputError(Problem(source, f"line {line}", f"expected 'NAME':'shape',[params], got {value!r}"))
                tname, shape, params = mm.group(1), mm.group(2), _nums(mm.group(3), source, f"line {line}")
                if shape not in SHAPES:
                    problems.append(Problem(source, f"line {line}", unknown_name("membership shape", shape, SHAPES)))
                    continue
                perm = TO_OURS.get(shape)
                if perm and len(params) == len(perm):
                    params = [params[i] for i in perm]
                terms[tname] = {"shape": shape, "params": params}
            var: dict[str, Any] = {"universe": rng, "terms": terms}
            if kind == "Input":
                if name not in SIGNALS:
                    problems.append(Problem(source, f"[{sec}] Name", f"input '{name}' does not name a controller signal; "
                                                                     f"rename it to one of {', '.join(SIGNALS)}"))
                var["signal"] = name
                data["inputs"][name] = var
            else:
                if name not in OUTPUT_NAMES:
                    problems.append(Problem(source, f"[{sec}] Name", f"output '{name}' must be named v, omega (the "
                                                                     "command) or dv, domega (a correction of it)"))
                var["command"], var["mode"] = OUTPUT_NAMES.get(name, ("v", "command"))
                data["outputs"][name] = var
            names[kind].append(name)
    if "Rules" not in secs:
        raise InputError(Problem(source, "[Rules]", "missing section (file truncated?)"))
    rule_lines = secs["Rules"][2]
    if len(rule_lines) != n_rules:
        problems.append(Problem(source, "[Rules]", f"NumRules={n_rules} but {len(rule_lines)} rule lines (file truncated?)"))
    for line, text in rule_lines:
        rm = _RULE.match(text)
        if not rm:
            problems.append(Problem(source, f"line {line}", f"expected 'i1 i2 ..., o1 ... (weight) : 1|2', got {text!r}"))
            continue
        ins, outs = [int(float(x)) for x in rm.group(1).split()], [int(float(x)) for x in rm.group(2).split()]
        if len(ins) != n_in or len(outs) != n_out:
            problems.append(Problem(source, f"line {line}", f"expected {n_in} input and {n_out} output indices"))
            continue
        rule: dict[str, Any] = {"if": {}, "then": {}, "weight": float(rm.group(3)), "join": "and" if rm.group(4) == "1" else "or"}
        for kind, idx, target in (("Input", ins, "if"), ("Output", outs, "then")):
            for k, i in enumerate(idx):
                if i == 0:
                    continue
                var = data["inputs" if kind == "Input" else "outputs"].get(names[kind][k])
                tnames = list(var["terms"]) if var else []
                if abs(i) > len(tnames):
                    problems.append(Problem(source, f"line {line}", f"{kind.lower()} {k + 1} term index {i} is out of range "
                                                                    f"1..{len(tnames)}"))
                    continue
                rule[target][names[kind][k]] = ("not " if i < 0 else "") + tnames[abs(i) - 1]
        rule["label"] = f"rule_{len(data['rules']) + 1}"
        data["rules"].append(rule)
    if problems:
        raise InputError(problems)
    for r in data["rules"]:
        del r["label"]
    return _validated(data, source)


def load_fis(path: str | Path) -> RuleBase:
    """Read a ``.fis`` file (see :func:`loads_fis`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(Problem(str(path), "", "file not found")) from None
    except UnicodeDecodeError:
        raise InputError(Problem(str(path), "", "is not UTF-8 text")) from None
    return loads_fis(text, str(path))


def _fmt(x: float) -> str:
    return repr(float(x)) if x != int(x) else str(int(x))


def dumps_fis(rb: RuleBase) -> str:
    """The rule base as ``.fis`` text (Mamdani)."""
    inf = rb.inference
    rev = {key: {v: k for k, v in table.items()} for key, (_, table) in METHODS.items()}
    ours = {"AndMethod": inf.and_, "OrMethod": inf.or_, "ImpMethod": inf.implication,
            "AggMethod": inf.aggregation, "DefuzzMethod": inf.defuzzification}
    lines = ["[System]", f"Name='{rb.name}'", "Type='mamdani'", "Version=2.0", f"NumInputs={len(rb.inputs)}",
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
                neg, term = parse_clause(r.if_[name])
                ins.append(("-" if neg else "") + str(list(var.terms).index(term) + 1))
            else:
                ins.append("0")
        outs = [str(list(var.terms).index(r.then[n]) + 1) if n in r.then else "0" for n, var in rb.outputs.items()]
        lines.append(f"{' '.join(ins)}, {' '.join(outs)} ({_fmt(r.weight)}) : {1 if r.join == 'and' else 2}")
    return "\n".join(lines) + "\n"


__all__ = ["dumps_fis", "load_fis", "loads_fis"]
