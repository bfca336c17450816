"""``.fis`` reading, line by line: quoted and bare values, counts at zero, and a bad MF line that
leaves every other line of its section still read (so all of a file's problems come at once and
the rules' term indices stay right). Line numbers are counted by hand in MATLAB's tipper
(``rulebases/examples/tipper.fis``): ``Type`` is line 3, ``[Input1]``'s MF1–MF3 lines 18–20,
``[Output1]``'s MF1–MF3 lines 33–35, the rules 38–40.
"""

from __future__ import annotations

import pytest

from tests.conftest import ROOT
from workbench.errors import InputError
from workbench.fuzzy.fis import loads_fis

TIPPER = (ROOT / "rulebases" / "examples" / "tipper.fis").read_text()
QUOTE = "holds a ': a .fis name is the text between two ' and cannot hold a ' itself; rename it"


def _messages(text: str) -> list[str]:
    with pytest.raises(InputError) as exc:
        loads_fis(text, "t.fis")
    return [str(p) for p in exc.value.problems]


def test_values_may_be_bare_and_an_empty_quoted_one_is_empty() -> None:
    # MATLAB quotes its strings; a bare Type or method is read as it stands
    rb = loads_fis(TIPPER.replace("Type='mamdani'", "Type=mamdani").replace("DefuzzMethod='centroid'", "DefuzzMethod=mom"))
    assert (rb.type, rb.defuzzification) == ("mamdani", "mom")
    assert _messages(TIPPER.replace("Type='mamdani'", "Type=''")) == [
        "t.fis: line 3: Type '' is not supported; valid: mamdani, sugeno"]
    assert _messages(TIPPER.replace("Type='mamdani'", "Type='")) == [
        "t.fis: line 3: Type \"'\" is not supported; valid: mamdani, sugeno"]      # one quote is no quoted value


def test_a_count_of_zero_is_a_count_the_model_then_refuses() -> None:
    text = TIPPER.replace("NumRules=3", "NumRules=0").split("[Rules]")[0] + "[Rules]\n"
    assert _messages(text) == ["t.fis: rules: needs 1 item(s), got 0"]


def test_a_term_name_holding_a_quote_is_refused_and_the_next_terms_still_read() -> None:
    # MF1 of [Output1] holds a quote; MF2 and MF3 are read, so the rules naming terms 2 and 3 are fine
    assert _messages(TIPPER.replace("MF1='cheap'", "MF1='it's cheap'")) == [
        f"t.fis: line 33: MF1 of [Output1]: the term name 'it's cheap' {QUOTE}"]
    long = "c" * 85 + "'s"
    assert _messages(TIPPER.replace("MF1='cheap'", f"MF1='{long}'")) == [
        f"t.fis: line 33: MF1 of [Output1]: the term name '{long[:80]}' {QUOTE}"]


def test_an_mf_line_that_is_not_an_mf_is_quoted_to_80_characters() -> None:
    bad = "poor:gaussmf,[" + " ".join(["1.5"] * 30) + "]"
    assert _messages(TIPPER.replace("MF1='poor':'gaussmf',[1.5 0]", f"MF1={bad}")) == [
        f"t.fis: line 18: expected 'NAME':'shape',[params], got {bad[:80]!r}"]


def test_every_bad_mf_line_of_a_section_is_reported_and_indices_stay_right() -> None:
    # MF1 unknown shape, MF2 a bad name, MF3 unknown shape again: all three, and rule 3 (service
    # term 3) finds its index though the terms before it were refused
    text = (TIPPER.replace("MF1='poor':'gaussmf'", "MF1='poor':'gauss'").replace("MF2='good'", "MF2='go\x01od'")
            .replace("MF3='excellent':'gaussmf'", "MF3='excellent':'bell'"))
    msgs = _messages(text)
    assert [m.split(":")[1].strip() for m in msgs] == ["line 18", "line 19", "line 20"], msgs
    assert msgs[1] == "t.fis: line 19: term name 'go\\x01od' must not contain control characters (found U+0001)"
    assert msgs[0].startswith("t.fis: line 18: unknown membership shape 'gauss'")
    assert msgs[2].startswith("t.fis: line 20: unknown membership shape 'bell'")
    # a malformed MF1 and a repeated name in MF3: both, and nothing about the rules' indices
    text = TIPPER.replace("MF1='poor':'gaussmf',[1.5 0]", "MF1=poor").replace("MF3='excellent'", "MF3='good'")
    assert _messages(text) == ["t.fis: line 18: expected 'NAME':'shape',[params], got 'poor'",
                               "t.fis: line 20: MF3 of Input1 'service' repeats the term name 'good' of line 19; "
                               "term names must differ"]


def test_a_variable_without_terms_is_located_at_its_section() -> None:
    # [Input2] (line 22) declares NumMFs=0; the rules no longer name food
    text = (TIPPER.replace("NumMFs=2\nMF1='rancid':'trapmf',[0 0 1 3]\nMF2='delicious':'trapmf',[7 9 10 10]", "NumMFs=0")
            .replace("1 1, 1 (1) : 2", "1 0, 1 (1) : 2").replace("3 2, 3 (1) : 2", "3 0, 3 (1) : 2"))
    assert _messages(text) == ["t.fis: line 22 (inputs.food.terms): needs 1 item(s), got 0"]


def test_every_bad_rule_line_is_reported_each_with_all_its_problems() -> None:
    rules = "1 1, 1 (1)\n1.5 0, 2 (1) : 1\n3 2 1, 3 (1) : 2\n1 1, 1 (e) : 1\n4 5, 1 (1) : 1\n1 1, 1 (1) : 1\n"
    text = TIPPER.replace("NumRules=3", "NumRules=6").split("[Rules]")[0] + "[Rules]\n" + rules
    assert _messages(text) == [
        "t.fis: line 38: expected 'i1 i2 ..., o1 ... (weight) : 1|2', got '1 1, 1 (1)'",
        "t.fis: line 39: term indices must be whole numbers",
        "t.fis: line 40: expected 2 input and 1 output indices, got 3 and 1",
        "t.fis: line 41: rule weight: 'e' is not a finite number: a .fis number is ASCII digits with an optional sign, "
        "point and exponent, like 2, -0.5 or 1e-3",
        "t.fis: line 42: input 1 ('service') term index 4 is out of range 1..3",
        "t.fis: line 42: input 2 ('food') term index 5 is out of range 1..2",
        "t.fis: line 42: a rule needs at least one input and one output index"]      # both its inputs were refused
    long = "1 1, 1 (1) " + "x" * 90
    assert _messages(TIPPER.replace("1 1, 1 (1) : 2", long)) == [
        f"t.fis: line 38: expected 'i1 i2 ..., o1 ... (weight) : 1|2', got {long[:80]!r}"]


def test_a_value_may_hold_an_equals_sign_and_a_long_bad_line_is_quoted_to_80() -> None:
    assert loads_fis(TIPPER.replace("Name='tipper'", "Name='tip=top'")).name == "tip=top"   # the first = splits
    long = "Version" + "2" * 90
    assert _messages(TIPPER.replace("Version=2.0", long)) == [
        f"t.fis: line 4: expected KEY=VALUE in [System], got {long[:80]!r}"]


def test_the_default_source_and_the_system_keys_located() -> None:
    with pytest.raises(InputError) as exc:
        loads_fis(TIPPER.replace("NumRules=3", "NumRules=x"))
    assert [str(p) for p in exc.value.problems] == [
        "fis: line 7: [System] NumRules: 'x' is not a finite number: a .fis number is ASCII digits with an optional "
        "sign, point and exponent, like 2, -0.5 or 1e-3 (in 'x')"]
    assert _messages(TIPPER.replace("Name='tipper'\n", "")) == ["t.fis: [System] Name: missing (file truncated?)"]
    # a method the model refuses is located at its own line (DefuzzMethod is line 12)
    assert _messages(TIPPER.replace("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'")) == [
        "t.fis: line 12 (inference.defuzzification): 'wtaver' is not a mamdani method; valid: centroid, bisector, mom, "
        "som, lom"]


def test_a_sugeno_file_keeps_the_methods_after_its_fixed_ones() -> None:
    # ImpMethod and AggMethod are skipped in a Sugeno file; DefuzzMethod after them is still read
    sugeno = (ROOT / "rulebases" / "examples" / "tipper_sugeno.fis").read_text()
    assert loads_fis(sugeno.replace("DefuzzMethod='wtaver'", "DefuzzMethod='wtsum'")).defuzzification == "wtsum"


def test_a_rule_line_after_a_refused_one_and_an_index_after_a_refused_one_are_still_checked() -> None:
    from tests.test_fuzzy_fis_write import TWO

    text = TIPPER.replace("1 1, 1 (1) : 2", "0 0, 1 (1) : 2").replace("2 0, 2 (1) : 1", "4 1, 1 (1) : 1")
    assert _messages(text) == ["t.fis: line 38: a rule needs at least one input and one output index",
                               "t.fis: line 39: input 1 ('service') term index 4 is out of range 1..3"]
    # a negated first consequent (TWO's first rule, line 44) is refused; the second (heater = on) is still
    # read, so the rule is not also reported empty
    with pytest.raises(InputError) as exc:
        loads_fis(TWO.replace("1 0, 1 2 (1) : 1", "1 0, -1 2 (1) : 1"), "two.fis")
    assert [str(p) for p in exc.value.problems] == [
        "two.fis: line 44: output 1: a negated consequent (-1) has no form here; write the rule with the complement term"]
