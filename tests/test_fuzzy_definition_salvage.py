"""When a rule file does not validate, the cross-checks of its valid parts still run
(``definition._salvage``): on the system type the file names (Mamdani when it names none that
exists), never on the parts that failed, and never crashing on a table of the wrong kind. Each
message is worked out by hand from one edit of the small system of ``test_fuzzy_definition_messages``."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from tests.test_fuzzy_definition_messages import BASE, said
from workbench.fuzzy.definition import RuleBase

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
