"""Every problem the rule-file format reports, word for word with its location, on a small system
edited one key at a time; each message's numbers (parameter counts, sampled points, the rule a
contradiction is with) are worked out from the edit. All problems of a file come at once."""

from __future__ import annotations

import pytest

from workbench.errors import InputError
from workbench.fuzzy.definition import from_data, name_problem, to_data
from workbench.fuzzy.io import loads
from workbench.files import parse_toml

BASE = '''
name = "tiny"
[inputs.x]
universe = [0.0, 1.0]
terms.low = { shape = "trimf", params = [0.0, 0.0, 1.0] }
terms.high = { shape = "trimf", params = [0.0, 1.0, 1.0] }
[inputs.z]
universe = [0.0, 1.0]
terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }
[outputs.y]
universe = [0.0, 10.0]
terms.small = { shape = "trimf", params = [0.0, 0.0, 10.0] }
terms.big = { shape = "trimf", params = [0.0, 10.0, 10.0] }
[[rules]]
if = { x = "low" }
then = { y = "small" }
[[rules]]
if = { x = "high" }
then = { y = "big" }
'''


def said(text: str) -> list[str]:
    with pytest.raises(InputError) as info:
        loads(text, "f.toml")
    return [str(p) for p in info.value.problems]


def test_the_base_loads():
    assert loads(BASE).name == "tiny"


@pytest.mark.parametrize("old,new,expected", [
    ('if = { x = "low" }', 'if = { w = "low" }', ["f.toml: rules[0].if.w: unknown input 'w'; inputs: x, z"]),
    ('if = { x = "low" }', 'if = { xx = "low" }',
     ["f.toml: rules[0].if.xx: unknown input 'xx' (did you mean 'x'?); inputs: x, z"]),
    ('if = { x = "low" }', 'if = { y = "small" }',
     ["f.toml: rules[0].if.y: 'y' is an output; a rule's if clauses can only read inputs (x, z)"]),
    ('then = { y = "small" }', 'then = { x = "low" }',
     ["f.toml: rules[0].then.x: 'x' is an input; a rule can only conclude on outputs (y)"]),
    ('then = { y = "small" }', 'then = { q = "small" }', ["f.toml: rules[0].then.q: unknown output 'q'; outputs: y"]),
    ('if = { x = "low" }', 'if = { x = "lo" }',
     ["f.toml: rules[0].if.x: unknown term 'lo' of input 'x' (did you mean 'low'?); terms: low, high"]),
    ('if = { x = "low" }', 'if = { x = "very lo" }',
     ["f.toml: rules[0].if.x: unknown term 'lo' of input 'x' (did you mean 'low'?); terms: low, high "
      "(hedges: not, very, extremely, somewhat, more_or_less)"]),
    ('then = { y = "small" }', 'then = { y = "very small" }',
     ["f.toml: rules[0].then.y: a consequent takes no hedge ('very small'); write the term name alone"]),
    ('if = { x = "high" }\nthen = { y = "big" }', 'if = { x = "low" }\nthen = { y = "big" }',
     ["f.toml: rules[1]: contradicts rules[0]: same if clauses but y is big here and small there"]),
    ('[[rules]]\nif = { x = "high" }', '[[rules]]\nlabel = "rule_1"\nif = { x = "high" }',
     ["f.toml: rules[1].label: label 'rule_1' is already used by rules[0]"]),
    ('terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }',
     'terms.any = { shape = "trimf", params = [2.0, 3.0, 4.0] }',
     ["f.toml: inputs.z.terms.any: trimf [2.0, 3.0, 4.0] is empty (zero everywhere) on the sampled universe "
      "[0, 1] (201 points)"]),
    ('terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }',
     'terms.any = { shape = "constant", params = [1.0] }',
     ['f.toml: inputs.z.terms.any: constant is a Sugeno consequent; an input needs a membership shape']),
    ('terms.big = { shape = "trimf", params = [0.0, 10.0, 10.0] }', 'terms.big = { shape = "constant", params = [1.0] }',
     ['f.toml: outputs.y.terms.big: constant is a Sugeno consequent; set type = "sugeno" or give the output '
      'membership shapes']),
])
def test_cross_reference_problems_word_for_word(old, new, expected):
    assert old in BASE
    assert said(BASE.replace(old, new, 1)) == expected


def test_a_name_both_input_and_output():
    text = BASE + '[outputs.x]\nuniverse = [0.0, 1.0]\nterms.a = { shape = "trimf", params = [0.0, 0.0, 1.0] }\n'
    assert "f.toml: outputs.x: 'x' is both an input and an output" in said(text)


def test_a_coarser_universe_changes_the_points_named():
    text = BASE.replace('universe = [0.0, 1.0]\nterms.any', 'universe = [0.0, 1.0]\nresolution = 11\nterms.any').replace(
        'params = [0.0, 0.0, 1.0, 1.0]', 'params = [0.01, 0.02, 0.03, 0.04]')
    assert said(text) == ["f.toml: inputs.z.terms.any: trapmf [0.01, 0.02, 0.03, 0.04] is empty (zero everywhere) on "
                          "the sampled universe [0, 1] (11 points)"]
    text = BASE.replace('name = "tiny"', 'name = "tiny"\n[inference]\nresolution = 21').replace(
        'params = [0.0, 0.0, 1.0, 1.0]', 'params = [0.01, 0.02, 0.03, 0.04]')
    assert said(text)[0].endswith("(21 points)")


SUGENO = '''
name = "s"
type = "sugeno"
[inputs.x]
universe = [0.0, 1.0]
terms.low = { shape = "trimf", params = [0.0, 0.0, 1.0] }
[inputs.w]
universe = [0.0, 1.0]
terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }
[outputs.y]
universe = [0.0, 10.0]
terms.c = { shape = "constant", params = [2.0] }
terms.l = { shape = "linear", params = [1.0, 2.0, 3.0] }
[[rules]]
if = { x = "low" }
then = { y = "c" }
'''


def test_sugeno_consequents_and_methods():
    assert loads(SUGENO).defuzzification == "wtaver"
    assert said(SUGENO.replace("[1.0, 2.0, 3.0]", "[1.0, 2.0]")) == [
        "f.toml: outputs.y.terms.l.params: linear takes 3 parameters (one per input: x, w; then the constant), got 2"]
    assert said(SUGENO.replace('{ shape = "constant", params = [2.0] }', '{ shape = "trimf", params = [0.0, 5.0, 10.0] }')) == [
        "f.toml: outputs.y.terms.c: a Sugeno output takes constant [z] or linear [p1, ..., pn, c] terms, not trimf"]
    assert said(SUGENO.replace('type = "sugeno"', 'type = "sugeno"\n[inference]\ndefuzzification = "centroid"')) == [
        "f.toml: inference.defuzzification: 'centroid' is not a sugeno method; valid: wtaver, wtsum"]
    assert said(BASE.replace('name = "tiny"', 'name = "tiny"\n[inference]\ndefuzzification = "wtsum"')) == [
        "f.toml: inference.defuzzification: 'wtsum' is not a mamdani method; valid: centroid, bisector, mom, som, lom"]


def test_term_parameter_problems():
    got = said(SUGENO.replace("params = [2.0]", "params = [2.0, 3.0]"))
    assert len(got) == 1 and "constant takes 1 parameter [z], got 2" in got[0]
    got = said(SUGENO.replace("params = [1.0, 2.0, 3.0]", "params = []"))
    assert len(got) == 1 and "linear takes one coefficient per input and a constant [p1, ..., pn, c]" in got[0]
    got = said(BASE.replace("universe = [0.0, 10.0]", "universe = [10.0, 10.0]"))
    assert any("universe min must be < max, got [10, 10]" in g for g in got)


def test_schema_errors_and_cross_references_come_together():
    text = BASE.replace('universe = [0.0, 10.0]', 'universe = [0.0, 10.0]\ncolour = "red"').replace(
        'if = { x = "high" }', 'if = { x = "hgh" }')
    got = said(text)
    assert any("outputs.y" in g and "colour" in g for g in got)
    assert "f.toml: rules[1].if.x: unknown term 'hgh' of input 'x' (did you mean 'high'?); terms: low, high" in got


def test_broken_parts_are_left_out_of_the_cross_checks_not_reported_twice():
    text = BASE.replace('terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }',
                        'terms.any = { shape = "nope", params = [0.0] }') + '[[rules]]\nif = { z = "other" }\nthen = { y = "big" }\n'
    got = said(text)
    assert not any("rules[2].if.z" in g for g in got)             # z failed its own validation: no clause checks on it
    assert any("inputs.z" in g and "nope" in g for g in got)
    bad_rule = BASE + '[[rules]]\nif = { x = "low" }\nthen = { y = "big" }\nweight = 2.0\n'
    assert not any("contradicts" in g for g in said(bad_rule))    # the broken rule is not compared


def test_salvage_reads_the_system_type_and_the_inference():
    text = SUGENO.replace("[1.0, 2.0, 3.0]", "[1.0, 2.0]") + 'colour = "red"\n'
    got = said(text)
    assert "f.toml: outputs.y.terms.l.params: linear takes 3 parameters (one per input: x, w; then the constant), got 2" in got
    text = BASE.replace('name = "tiny"', 'name = "tiny"\ncolour = "red"\n[inference]\nresolution = 11').replace(
        'params = [0.0, 0.0, 1.0, 1.0]', 'params = [0.01, 0.02, 0.03, 0.04]')
    assert any(g.endswith("on the sampled universe [0, 1] (11 points)") for g in said(text))


def test_names_and_free_texts():
    assert name_problem("") == "must not be empty"
    assert name_problem("a" * 128) == "" and name_problem("a" * 129) == "must be at most 128 characters, got 129"
    assert name_problem("a\u200bb") == "must not contain control characters (found U+200B)"
    assert name_problem("a\u2028") == "must not contain control characters (found U+2028)"
    assert name_problem("x ") == "must not start or end with a space"
    data = parse_toml(BASE, "b")
    data["description"] = "a\x00b"      # files.validate refuses it first; the model itself refuses it too
    with pytest.raises(InputError) as info:
        from_data(data, "b")
    assert [p.location for p in info.value.problems] == ["description"]
    from pydantic import ValidationError

    from workbench.fuzzy.definition import RuleBase
    with pytest.raises(ValidationError, match="must not contain NUL characters"):
        RuleBase.model_validate(data)
    got = said(BASE.replace('name = "tiny"', 'name = " tiny"'))
    assert len(got) == 1 and "name ' tiny' must not start or end with a space" in got[0]


def test_from_data_round_trips_and_labels():
    rb = loads(BASE)
    assert to_data(from_data(to_data(rb), "x")) == to_data(rb)
    assert [rb.label(i) for i in range(2)] == ["rule_1", "rule_2"]
    assert rb.resolution("x") == 201 and rb.sampled("y")[[0, -1]].tolist() == [0.0, 10.0]
    assert rb.defuzzification == "centroid"
    data = parse_toml(BASE, "b")
    data["inputs"]["x"]["resolution"] = 11
    assert from_data(data, "b").sampled("x").tolist() == pytest.approx([i / 10 for i in range(11)])
