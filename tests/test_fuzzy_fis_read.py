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
