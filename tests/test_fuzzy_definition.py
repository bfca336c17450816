"""Rule files: every bad-input class gives a located message, all problems of a file at once;
shipped files check clean, round-trip and match the committed JSON Schema; any names load."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import tomllib

from workbench.controllers.binding import SCHEMA_PATH, check_file, json_schema_text
from workbench.errors import InputError
from workbench.fuzzy.io import dump, dumps, load, loads

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "rulebases").rglob("*.toml"))
PAPER = (ROOT / "rulebases" / "paper.toml").read_text()
NAME_LINE = PAPER.splitlines().index('name = "paper"') + 1


def broken(tmp_path: Path, old: str, new: str, name: str = "bad.toml", text: str = PAPER) -> Path:
    assert old in text, old
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


def messages(path: Path) -> list[str]:
    with pytest.raises(InputError) as exc:
        check_file(path)
    return [str(p) for p in exc.value.problems]


# (case, text in paper.toml, replacement, expected fragment of one located message)
BAD = [
    ("toml syntax", 'name = "paper"', 'name = "paper', f"line {NAME_LINE}, column 14: TOML syntax error"),
    ("unknown top key", 'author = "WMR', 'autor = "WMR', "autor: unknown key 'autor' (did you mean 'author'?)"),
    ("unknown nested key", 'unit = "m"', 'unti = "m"', "inputs.range_error.unti: unknown key 'unti' (did you mean 'unit'?)"),
    ("wrong type", "resolution = 201", 'resolution = "201"', "inference.resolution: must be an integer, got '201'"),
    ("nan parameter", "params = [0.0, 0.0, 0.01]", "params = [0.0, nan, 0.01]", "inputs.range_error.terms.Z.params[1]"),
    ("infinite parameter", "params = [0.0, 0.0, 0.01]", "params = [0.0, 0.0, inf]", "inputs.range_error.terms.Z.params[2]"),
    ("unknown shape", 'shape = "trimf", params = [0.0, 0.0, 0.01]', 'shape = "trimff", params = [0.0, 0.0, 0.01]',
     "inputs.range_error.terms.Z.shape: unknown membership shape 'trimff' (did you mean 'trimf'?)"),
    ("parameter count", "params = [0.0, 0.0, 0.01]", "params = [0.0, 0.01]",
     "inputs.range_error.terms.Z: trimf takes 3 parameters [a, b, c], got 2"),
    ("parameter order", "params = [0.0, 0.01, 0.02]", "params = [0.0, 0.02, 0.01]",
     "inputs.range_error.terms.VN: trimf parameters [a, b, c] must be in non-decreasing order"),
    ("universe min >= max", "universe = [0.0, 1.0]", "universe = [1.0, 1.0]",
     "inputs.range_error.universe: universe min must be < max, got [1, 1]"),
    ("empty on sampled universe", "params = [0.0, 0.0, 0.01]", "params = [2.0, 3.0, 4.0]",
     "inputs.range_error.terms.Z: trimf [2.0, 3.0, 4.0] is empty (zero everywhere) on the sampled universe"),
    ("unknown input", 'if = { range_error = "Z" }', 'if = { range_eror = "Z" }',
     "rules[0].if.range_eror: unknown input 'range_eror' (did you mean 'range_error'?)"),
    ("unknown term", 'if = { range_error = "VN" }', 'if = { range_error = "VM" }',
     "rules[1].if.range_error: unknown term 'VM' of input 'range_error'"),
    ("unknown hedge or term", 'if = { range_error = "VN" }', 'if = { range_error = "rather VN" }',
     "rules[1].if.range_error: unknown term 'rather VN' of input 'range_error'"),
    ("hedge on a consequent", 'then = { v = "VS" }', 'then = { v = "very VS" }', "rules[1].then.v: a consequent takes no hedge"),
    ("unknown output term", 'then = { v = "VS" }', 'then = { v = "VSS" }',
     "rules[1].then.v: unknown term 'VSS' of output 'v' (did you mean 'VS'?)"),
    ("output used as input", 'if = { range_error = "Z" }', 'if = { v = "VVS" }',
     "rules[0].if.v: 'v' is an output; a rule's if clauses can only read inputs"),
    ("contradictory rules", 'if = { range_error = "VN" }\nthen = { v = "VS" }', 'if = { range_error = "Z" }\nthen = { v = "VS" }',
     "rules[1]: contradicts rules[0]: same if clauses but v is VS here and VVS there"),
    ("missing rule list", "[[rules]]", "[[rulez]]", "rulez: unknown key 'rulez' (did you mean 'rules'?)"),
    ("NUL in a name (TOML escape)", 'name = "paper"', 'name = "pa\\u0000per"', "name: contains the control character U+0000 at position 2"),
    ("control character in a term name", "terms.VN =", 'terms."V\\u0007N" =', "key contains the control character U+0007"),
    ("binding: unknown signal", 'range_error = "range_error", heading', 'range_error = "range_eror", heading',
     "binding.inputs.range_error: must be one of"),
    ("binding: unbound output", 'omega = {command = "omega", mode = "command", default = 0.0}', '',
     "binding.outputs.omega: output 'omega' is not bound"),
    ("binding: command driven twice", '{command = "omega", mode', '{command = "v", mode',
     "binding.outputs.omega.command: command 'v' is already driven by output 'v'"),
]


@pytest.mark.parametrize("case, old, new, expected", BAD, ids=[b[0] for b in BAD])
def test_bad_rulebase_gives_located_message(tmp_path: Path, case: str, old: str, new: str, expected: str) -> None:
    msgs = messages(broken(tmp_path, old, new))
    assert any(expected in m for m in msgs), msgs
    assert all(m.startswith(str(tmp_path / "bad.toml")) for m in msgs)


def test_schema_errors_do_not_hide_semantic_ones(tmp_path: Path) -> None:
    """Issue 10: an unknown key in [inference] and an unknown rule term come in one round."""
    text = PAPER.replace("lookup_refinement = 32", "lookup_refinement = 32\nfoo = 1").replace(
        'if = { range_error = "VN" }', 'if = { range_error = "VM" }').replace("binding.outputs]", "binding.outputz]")
    path = tmp_path / "two.toml"
    path.write_text(text)
    msgs = messages(path)
    assert any("inference.foo: unknown key 'foo'" in m for m in msgs), msgs
    assert any("rules[1].if.range_error: unknown term 'VM'" in m for m in msgs), msgs
    assert any("binding.outputz: unknown key" in m or "binding.outputs" in m for m in msgs), msgs


def test_empty_rule_list_is_an_error(tmp_path: Path) -> None:
    text = PAPER[: PAPER.index("# Table 3, rules for S.")].replace("[inference]", "rules = []\n\n[inference]")
    path = tmp_path / "empty.toml"
    path.write_text(text)
    assert any("rules: needs 1 item(s), got 0" in m for m in messages(path))


@pytest.mark.parametrize("old, new, expected", [
    ('if = { range_error = "VBF" }\nthen = { v = "VVF" }', 'if = { range_error = "VF" }\nthen = { v = "VF" }',
     "duplicate of rules[5]"),
    ('if = { range_error = "VBF" }\nthen = { v = "VVF" }', 'if = { range_error = "VF" }\nthen = { v = "VF" }',
     "outputs.v.terms.VVF: warning: no rule concludes 'v is VVF'"),
    ('if = { range_error = "VBF" }\nthen = { v = "VVF" }', 'if = { range_error = "VF" }\nthen = { v = "VF" }',
     "outputs.v: warning: coverage hole: no rule fires for range_error in [0.2, 1]"),
    ("params = [0.0, 0.0, 0.01]", "params = [-0.01, 0.0, 0.01]",
     "inputs.range_error.terms.Z: warning: trimf [-0.01, 0.0, 0.01] extends outside the universe"),
    ('default = 0.0}\nomega', 'default = 0.7}\nomega', "binding.outputs.v.default: warning: 0.7 is outside the universe"),
])
def test_warnings_are_located_and_do_not_stop(tmp_path: Path, old: str, new: str, expected: str) -> None:
    warnings = [str(w) for w in check_file(broken(tmp_path, old, new))]
    assert any(expected in w for w in warnings), warnings


def test_repeated_warnings_are_summarised(tmp_path: Path) -> None:
    """Issue 10: 300 duplicate rules give five lines and one summary, not 300 lines."""
    path = tmp_path / "dups.toml"
    path.write_text(PAPER + '\n[[rules]]\nif = { range_error = "Z" }\nthen = { v = "VVS" }\n' * 300)
    dups = [str(w) for w in check_file(path) if "duplicate" in w.message]
    assert len(dups) == 6 and "… and 295 more duplicate rules" in dups[-1], dups


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_rulebase_checks_clean_and_round_trips(path: Path, tmp_path: Path) -> None:
    assert check_file(path) == []
    rb = load(path)
    assert loads(dumps(rb)) == rb
    dump(rb, tmp_path / "copy.toml")
    assert load(tmp_path / "copy.toml") == rb


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_shipped_rulebase_validates_against_schema(path: Path) -> None:
    jsonschema.validate(tomllib.loads(path.read_text()), json.loads(SCHEMA_PATH.read_text()))


def test_committed_schema_equals_generated() -> None:
    assert SCHEMA_PATH.read_text() == json_schema_text()


def test_paper_rulebase_is_the_papers_structure() -> None:
    rb = load(ROOT / "rulebases" / "paper.toml")
    assert list(rb.inputs["range_error"].terms) == ["Z", "VN", "N", "M", "F", "VF", "VBF"]
    assert list(rb.outputs["v"].terms) == ["VVS", "VS", "S", "M", "F", "VF", "VVF"]
    order = ["VSN", "SN", "N", "Z", "P", "BP", "VBP"]
    assert list(rb.inputs["heading_error"].terms) == order and list(rb.outputs["omega"].terms) == order
    assert len(rb.rules) == 14 and all(len(r.if_) == 1 and len(r.then) == 1 for r in rb.rules)
    assert rb.outputs["v"].universe == [0.0, 0.5] and rb.outputs["omega"].universe == [-13.0, 13.0]
    inf = rb.inference
    assert (inf.and_, inf.or_, inf.implication, inf.aggregation, rb.defuzzification) == ("min", "max", "min", "max", "centroid")
    assert rb.binding["inputs"] == {"range_error": "range_error", "heading_error": "heading_error"}


def test_any_names_and_units_load(tmp_path: Path) -> None:
    text = '''name = "Gewürz system ☃"
[inputs."range error ☃"]
unit = "Grad Celsius"
universe = [-1.0, 1.0]
terms."too cold" = { shape = "zmf", params = [-1.0, 0.0] }
terms."very good" = { shape = "smf", params = [-1.0, 1.0] }
terms.good = { shape = "smf", params = [0.0, 1.0] }
[outputs."Leistung (kW)"]
universe = [0.0, 5.0]
terms.low = { shape = "trimf", params = [0.0, 0.0, 5.0] }
terms.high = { shape = "trimf", params = [0.0, 5.0, 5.0] }
[[rules]]
if = { "range error ☃" = "too cold" }
then = { "Leistung (kW)" = "high" }
[[rules]]
if = { "range error ☃" = "very good" }
then = { "Leistung (kW)" = "low" }
[[rules]]
if = { "range error ☃" = "not very good" }
then = { "Leistung (kW)" = "high" }
'''
    rb = loads(text, "names.toml")
    assert rb.clause("range error ☃", "very good").hedges == ()           # a term's own name wins
    assert rb.clause("range error ☃", "not very good").hedges == ("not",)
    assert loads(dumps(rb)) == rb
    assert set(rb.evaluate({"range error ☃": 0.2})) == {"Leistung (kW)"}


def test_documented_example_is_a_valid_rulebase(tmp_path: Path) -> None:
    text = (ROOT / "docs" / "rulebases.md").read_text()
    block = text.split("### A complete example\n\n```toml\n")[1].split("```")[0]
    path = tmp_path / "tiny.toml"
    path.write_text(block)
    assert check_file(path) == []
    jsonschema.validate(tomllib.loads(block), json.loads(SCHEMA_PATH.read_text()))
