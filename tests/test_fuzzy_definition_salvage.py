"""When a rule file does not validate, the cross-checks of its valid parts still run
(``definition._salvage``): on the system type the file names (Mamdani when it names none that
exists), never on the parts that failed, and never crashing on a table of the wrong kind. Each
message is worked out by hand from one edit of the small system of ``test_fuzzy_definition_messages``."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from tests.test_fuzzy_definition_messages import BASE, said
from workbench.fuzzy.definition import RuleBase
from workbench.fuzzy.io import loads

def test_tables_of_the_wrong_kind_are_reported_not_crashed_on() -> None:
    text = BASE.replace('name = "tiny"', 'name = "tiny"\ninputs = 5\nrules = 3').split("[inputs.x]")[0]
    assert said(text) == ["f.toml: inputs: must be a table, got 5", "f.toml: outputs: required key is missing",
                          "f.toml: rules: must be an array, got 3"]


def test_a_type_that_does_not_exist_is_checked_as_mamdani() -> None:
    # the type is refused; the rest is still checked as the default (Mamdani) system: a constant
    # consequent does not fit it, and wtaver is no Mamdani method
    text = (BASE.replace('name = "tiny"', 'name = "tiny"\ntype = "tsk"\n[inference]\ndefuzzification = "wtaver"')
            .replace('terms.big = { shape = "trimf", params = [0.0, 10.0, 10.0] }', 'terms.big = { shape = "constant", params = [3.0] }'))
    assert said(text) == [
        "f.toml: type: must be one of 'mamdani' or 'sugeno', got 'tsk'",
        'f.toml: outputs.y.terms.big: constant is a Sugeno consequent; set type = "sugeno" or give the output membership shapes',
        "f.toml: inference.defuzzification: 'wtaver' is not a mamdani method; valid: centroid, bisector, mom, som, lom"]


def test_a_variable_with_a_bad_name_is_left_out_of_the_rule_checks() -> None:
    # " x" is refused for its name; the first rule's unknown term 'lo' on it is not reported as
    # well, and the second rule's x is unknown among the inputs left (z)
    text = BASE.replace("[inputs.x]", '[inputs." x"]').replace('if = { x = "low" }', 'if = { " x" = "lo" }')
    assert said(text) == ["f.toml: inputs. x: name ' x' must not start or end with a space",
                          "f.toml: rules[1].if.x: unknown input 'x'; inputs: z"]


def test_nul_in_free_text_is_refused_by_the_model_in_these_words() -> None:
    # files.validate refuses control characters before the model; the model's own check says this
    with pytest.raises(ValidationError) as info:
        RuleBase.model_validate({"name": "t", "description": "a\x00b", "inputs": {}, "outputs": {}, "rules": []})
    assert [e["msg"] for e in info.value.errors() if e["loc"] == ("description",)] == [
        "Value error, must not contain NUL characters"]


def test_every_misplaced_term_of_a_variable_is_reported() -> None:
    # a Sugeno system: both constant inputs and both membership-shaped outputs are named
    text = (BASE.replace('name = "tiny"', 'name = "tiny"\ntype = "sugeno"')
            .replace('terms.low = { shape = "trimf", params = [0.0, 0.0, 1.0] }', 'terms.low = { shape = "constant", params = [0.0] }')
            .replace('terms.high = { shape = "trimf", params = [0.0, 1.0, 1.0] }', 'terms.high = { shape = "constant", params = [1.0] }'))
    sugeno_out = "a Sugeno output takes constant [z] or linear [p1, ..., pn, c] terms, not trimf"
    assert said(text) == ["f.toml: inputs.x.terms.low: constant is a Sugeno consequent; an input needs a membership shape",
                          "f.toml: inputs.x.terms.high: constant is a Sugeno consequent; an input needs a membership shape",
                          f"f.toml: outputs.y.terms.small: {sugeno_out}", f"f.toml: outputs.y.terms.big: {sugeno_out}"]


def test_a_difference_of_sigmoids_below_zero_leaves_the_unit_interval() -> None:
    # dsigmf(x; 0.3, 20, 0.7, 5) = 1/(1 + e^(−20(x − 0.3))) − 1/(1 + e^(−5(x − 0.7))): below 0 near x = 0,
    # below 1 everywhere; its min and max on the 201 points of [0, 1], from the formula
    x = np.linspace(0.0, 1.0, 201)
    mf = 1 / (1 + np.exp(-20 * (x - 0.3))) - 1 / (1 + np.exp(-5 * (x - 0.7)))
    assert mf.min() < -0.02 and 0 < mf.max() < 1
    text = BASE.replace('terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }',
                        'terms.any = { shape = "dsigmf", params = [0.3, 20.0, 0.7, 5.0] }')
    assert said(text) == [f"f.toml: inputs.z.terms.any: dsigmf [0.3, 20.0, 0.7, 5.0] leaves [0, 1] on the universe "
                          f"(min {mf.min():.3g}, max {mf.max():.3g})"]


def test_paragraph_separators_and_lone_surrogates_are_no_name() -> None:
    from workbench.fuzzy.definition import name_problem

    # Unicode categories Zp (U+2029) and Cs (a lone surrogate, reachable only from Python) break a name
    assert name_problem("a\u2029b") == "must not contain control characters (found U+2029)"
    assert name_problem("a\ud800b") == "must not contain control characters (found U+D800)"


def test_the_join_of_a_one_clause_rule_does_not_make_it_another_rule() -> None:
    # one clause: "and" and "or" are the same rule, so a different conclusion contradicts it
    text = BASE.replace('if = { x = "high" }\nthen = { y = "big" }', 'if = { x = "low" }\njoin = "or"\nthen = { y = "big" }')
    assert said(text) == ["f.toml: rules[1]: contradicts rules[0]: same if clauses but y is big here and small there"]
    # two clauses joined differently are different rules: no contradiction
    two = BASE.replace('if = { x = "low" }', 'if = { x = "low", z = "any" }').replace(
        'if = { x = "high" }\nthen = { y = "big" }', 'if = { x = "low", z = "any" }\njoin = "or"\nthen = { y = "big" }')
    assert loads(two).rules[1].join == "or"
