"""``.fis`` import and export, refusal by refusal: each located message word for word, the mapping of
MATLAB's methods, parameter orders and rule lines to ours, and what ``.fis`` cannot hold or drops.

The base file is MATLAB's tipper (``rulebases/examples/tipper.fis``); each case edits one line of
it, so the line number every message names is counted in the file by hand (``[System]`` is line
1, ``Type`` 3, ``NumInputs`` 5, ``AndMethod`` 8, ``[Input1]`` 14, its ``Name`` 15, ``Range`` 16,
``MF1`` 18, ``[Input2]`` 22, its ``MF1`` 26, ``[Output1] Name`` 30, ``[Rules]`` 37, the rules 38–40).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import ROOT
from workbench.errors import InputError
from workbench.fuzzy.fis import dumps_fis, fis_dropped, fis_problems, loads_fis
from workbench.fuzzy.io import loads

TIPPER = (ROOT / "rulebases" / "examples" / "tipper.fis").read_text()


def _messages(text: str, source: str = "t.fis") -> list[str]:
    with pytest.raises(InputError) as exc:
        loads_fis(text, source)
    return [str(p) for p in exc.value.problems]


def _edit(old: str, new: str) -> str:
    assert TIPPER.count(old) == 1, old
    return TIPPER.replace(old, new)


@pytest.mark.parametrize("old, new, expected", [
    ("[Input2]", "[Input1]", "t.fis: line 22: section [Input1] appears twice (also line 14)"),
    ("Version=2.0", "Version", "t.fis: line 4: expected KEY=VALUE in [System], got 'Version'"),
    ("Range=[0 30]", "Range=[0 X]", "t.fis: line 31: [Output1] Range: 'X' is not a finite number: a .fis number is "
                                    "ASCII digits with an optional sign, point and exponent, like 2, -0.5 or 1e-3 (in '[0 X]')"),
    ("NumInputs=2", "NumInputs=32", "t.fis: [Input3]: missing section (file truncated?)"),   # 32 is allowed
    ("NumInputs=2", "NumInputs=1.5", "t.fis: line 5: NumInputs must be a whole number, got '1.5'"),
    ("NumInputs=2", "NumInputs=-1", "t.fis: line 5: NumInputs must be a whole number, got '-1'"),
    ("NumInputs=2", "NumInputs=1 2", "t.fis: line 5: NumInputs must be a whole number, got '1 2'"),
    ("NumOutputs=1", "NumOutputs=33", "t.fis: line 6: NumOutputs=33 is more than the 32 a rule base may have "
                                      "(docs/rulebases.md, limits)"),
    ("Type='mamdani'\n", "", "t.fis: [System] Type: missing (file truncated?)"),
    ("Type='mamdani'", "Type='tsk'", "t.fis: line 3: Type 'tsk' is not supported; valid: mamdani, sugeno"),
    ("NumMFs=2\n", "", "t.fis: [Input2] NumMFs: missing (file truncated?)"),
    ("MF3='excellent':'gaussmf',[1.5 10]\n", "", "t.fis: [Input1] MF3: missing (file truncated?)"),
    ("MF1='poor':'gaussmf',[1.5 0]", "MF1=poor:gaussmf,[1.5 0]",
     "t.fis: line 18: expected 'NAME':'shape',[params], got 'poor:gaussmf,[1.5 0]'"),
    ("[Output1]", "[Output2]", "t.fis: [Output1]: missing section (file truncated?)"),
    ("1 1, 1 (1) : 2", "1 1 1 (1) : 2", "t.fis: line 38: expected 'i1 i2 ..., o1 ... (weight) : 1|2', got '1 1 1 (1) : 2'"),
])
def test_a_broken_line_is_refused_at_its_line(old: str, new: str, expected: str) -> None:
    assert expected in _messages(_edit(old, new))


def test_a_line_before_any_section_and_a_file_without_system_are_refused() -> None:
    assert _messages("Name='x'\n" + TIPPER) == ["t.fis: line 1: expected a [System] section first"]
    assert _messages(TIPPER.replace("[System]", "[Sys]")) == ["t.fis: no [System] section: not a .fis file"]
    assert _messages(TIPPER.split("[Rules]")[0]) == ["t.fis: [Rules]: missing section (file truncated?)"]


@pytest.mark.parametrize("old, new, expected", [
    ("AndMethod='min'", "AndMethod='mean'", "t.fis: line 8: unknown AndMethod 'mean'; valid: min, prod"),
    ("OrMethod='max'", "OrMethod='sum'", "t.fis: line 9: unknown OrMethod 'sum'; valid: max, probor"),
    ("ImpMethod='min'", "ImpMethod='max'", "t.fis: line 10: unknown ImpMethod 'max'; valid: min, prod"),
    ("AggMethod='max'", "AggMethod='min'", "t.fis: line 11: unknown AggMethod 'min'; valid: max, probor, sum"),
    ("DefuzzMethod='centroid'", "DefuzzMethod='median'",
     "t.fis: line 12: unknown DefuzzMethod 'median'; valid: bisector, centroid, lom, mom, som, wtaver, wtsum"),
    ("Name='service'", "Name='a\x01'", "t.fis: line 15: name 'a\\x01' must not contain control characters (found U+0001)"),
    ("MF1='rancid':'trapmf'", "MF1='rancid':'trap'",
     "t.fis: line 26: unknown membership shape 'trap' (did you mean 'trapmf'?); valid: "),
    ("Name='food'", "Name='service'", "t.fis: [Input2] Name: variable name 'service' is used twice"),
    ("Name='tip'", "Name='food'", "t.fis: [Output1] Name: variable name 'food' is used twice"),
    ("1 1, 1 (1) : 2", "1.5 1, 1 (1) : 2", "t.fis: line 38: term indices must be whole numbers"),
    ("1 1, 1 (1) : 2", "1, 1 (1) : 2", "t.fis: line 38: expected 2 input and 1 output indices, got 1 and 1"),
    ("1 1, 1 (1) : 2", "1 1, 1 1 (1) : 2", "t.fis: line 38: expected 2 input and 1 output indices, got 2 and 2"),
    ("1 1, 1 (1) : 2", "1 1, 1 (1) : 3", "t.fis: line 38: connective must be 1 (AND) or 2 (OR), got 3"),
    ("1 1, 1 (1) : 2", "4 1, 1 (1) : 2", "t.fis: line 38: input 1 ('service') term index 4 is out of range 1..3"),
    ("1 1, 1 (1) : 2", "1 -3, 1 (1) : 2", "t.fis: line 38: input 2 ('food') term index -3 is out of range 1..2"),
    ("1 1, 1 (1) : 2", "1 1, -1 (1) : 2", "t.fis: line 38: output 1: a negated consequent (-1) has no form here; "
                                          "write the rule with the complement term"),
    ("1 1, 1 (1) : 2", "0 0, 1 (1) : 2", "t.fis: line 38: a rule needs at least one input and one output index"),
    ("1 1, 1 (1) : 2", "1 1, 0 (1) : 2", "t.fis: line 38: a rule needs at least one input and one output index"),
    ("NumRules=3", "NumRules=4", "t.fis: [Rules]: NumRules=4 but 3 rule lines (file truncated?)"),
])
def test_every_problem_of_a_file_is_located_and_reported_together(old: str, new: str, expected: str) -> None:
    # each edit is paired with a second, independent one (a bad OrMethod): both are reported at once
    text = _edit(old, new)
    if old != "OrMethod='max'":
        text = text.replace("OrMethod='max'", "OrMethod='maxx'")
    msgs = _messages(text)
    assert any(m.startswith(expected) for m in msgs), msgs
    if old != "OrMethod='max'":
        assert "t.fis: line 9: unknown OrMethod 'maxx' (did you mean 'max'?); valid: max, probor" in msgs, msgs


def test_a_repeated_or_bad_term_name_is_left_out_and_the_rest_still_checked() -> None:
    text = _edit("MF2='good':'gaussmf'", "MF2='poor':'gaussmf'").replace("MF3='excellent'", "MF3='ex\x02'")
    msgs = _messages(text)
    assert msgs[:2] == ["t.fis: line 19: MF2 of Input1 'service' repeats the term name 'poor' of line 18; "
                        "term names must differ",
                        "t.fis: line 20: term name 'ex\\x02' must not contain control characters (found U+0002)"]


def test_a_problem_the_rule_base_model_finds_is_located_at_the_fis_line_it_came_from() -> None:
    # trimf needs a <= b <= c: the model locates it at inputs.food.terms.rancid, which is MF1 of [Input2], line 26
    msgs = _messages(_edit("MF1='rancid':'trapmf',[0 0 1 3]", "MF1='rancid':'trimf',[3 0 1]"))
    assert msgs == ["t.fis: line 26 (inputs.food.terms.rancid): trimf parameters [a, b, c] must be in non-decreasing "
                    "order, got [3.0, 0.0, 1.0]"]
    # the universe is located at its Range line ([Output1]'s Range is line 31)
    msgs = _messages(_edit("Range=[0 30]", "Range=[30 0]"))
    assert len(msgs) == 1 and msgs[0].startswith("t.fis: line 31 (outputs.tip.universe)"), msgs
    # a rule's weight past 1: rules[1] is the second rule line, 39 (not rules[10] or rules[1x])
    msgs = _messages(_edit("2 0, 2 (1) : 1", "2 0, 2 (2) : 1"))
    assert len(msgs) == 1 and msgs[0].startswith("t.fis: line 39 (rules[1].weight)"), msgs


def test_rule_lines_map_to_clauses_weights_and_joins() -> None:
    rb = loads_fis(_edit("3 2, 3 (1) : 2", "-3 0, 3 (0.25) : 1"), "dir/tipper.fis")
    assert rb.name == "tipper" and rb.type == "mamdani" and rb.description == "imported from tipper.fis"
    first, second, third = rb.rules
    assert (first.if_, first.then, first.join, first.weight) == ({"service": "poor", "food": "rancid"}, {"tip": "cheap"}, "or", 1.0)
    assert (second.if_, second.join) == ({"service": "good"}, "and")
    assert (third.if_, third.then, third.join, third.weight) == ({"service": "not excellent"}, {"tip": "generous"}, "and", 0.25)


def test_matlab_methods_map_to_ours_and_sugeno_ignores_implication_and_aggregation() -> None:
    text = (TIPPER.replace("AndMethod='min'", "AndMethod='prod'").replace("OrMethod='max'", "OrMethod='probor'")
            .replace("ImpMethod='min'", "ImpMethod='prod'").replace("AggMethod='max'", "AggMethod='sum'")
            .replace("DefuzzMethod='centroid'", "DefuzzMethod='mom'"))
    inf = loads_fis(text).inference
    assert (inf.and_, inf.or_, inf.implication, inf.aggregation) == ("product", "probabilistic_sum", "product", "sum")
    assert loads_fis(text).defuzzification == "mom"
    assert loads_fis(text.replace("AggMethod='sum'", "AggMethod='probor'")).inference.aggregation == "probabilistic_sum"
    # a Sugeno file: its ImpMethod/AggMethod are fixed by the type and skipped whatever they say
    sugeno = (ROOT / "rulebases" / "examples" / "tipper_sugeno.fis").read_text()
    rb = loads_fis(sugeno.replace("ImpMethod='prod'", "ImpMethod='nonsense'").replace("AggMethod='sum'", "AggMethod='x'"))
    assert rb.type == "sugeno"
    assert "implication" not in rb.inference.model_fields_set and "aggregation" not in rb.inference.model_fields_set


def test_type_is_read_in_any_case_and_quotes_and_comments_are_stripped() -> None:
    text = _edit("Type='mamdani'", "Type='Mamdani'  % the type").replace("Name='food'", "Name='fo%od' % comment")
    rb = loads_fis(text.replace("food=", "fo%od="))
    assert rb.type == "mamdani" and list(rb.inputs) == ["service", "fo%od"]
    # an unquoted value is taken as it stands; a lone quote is not stripped
    assert loads_fis(_edit("Name='tipper'", "Name=tipper")).name == "tipper"


def test_matlab_parameter_orders_become_ours_only_at_the_full_length() -> None:
    rb = loads_fis(TIPPER)
    assert [t.params for t in rb.inputs["service"].terms.values()] == [[0.0, 1.5], [5.0, 1.5], [10.0, 1.5]]
    assert rb.inputs["food"].terms["rancid"].params == [0.0, 0.0, 1.0, 3.0]    # trapmf keeps MATLAB's order
    # a gaussmf with three numbers is not permuted: the model refuses its parameter count, located at line 18
    msgs = _messages(_edit("MF1='poor':'gaussmf',[1.5 0]", "MF1='poor':'gaussmf',[1.5 0 2]"))
    assert msgs[0].startswith("t.fis: line 18 (inputs.service.terms.poor"), msgs


def test_what_fis_cannot_hold_is_listed_in_the_rule_base() -> None:
    rb = loads_fis(TIPPER)
    assert fis_problems(rb) == []
    bad = rb.model_copy(update={"name": "it's", "inference": rb.inference.model_copy(
        update={"and_": "bounded_difference", "or_": "bounded_sum"})})
    assert [str(p) for p in fis_problems(bad, "OUT")] == [
        "OUT: name: .fis cannot hold the name \"it's\": it contains ' or %; rename it first",
        "OUT: inference.and: .fis (MATLAB) has no 'bounded_difference'; valid there: min, product",
        "OUT: inference.or: .fis (MATLAB) has no 'bounded_sum'; valid there: max, probabilistic_sum"]
    assert [str(p) for p in fis_problems(bad.model_copy(update={"name": "50%"}))][0] == (
        "argument OUT: name: .fis cannot hold the name '50%': it contains ' or %; rename it first")
    with pytest.raises(InputError) as exc:
        dumps_fis(bad)
    assert str(exc.value.problems[0]).startswith("it's: name: ")


def test_what_a_conversion_drops_is_named() -> None:
    assert fis_dropped(loads_fis(TIPPER)) == []
    toml = (ROOT / "rulebases" / "examples" / "tipper.toml").read_text()
    rb = loads(toml)
    assert fis_dropped(rb) == ["resolutions", "lookup_refinement"]
    rb = loads(toml.replace('description = "MATLAB', 'author = "me"\nnotes = "n"\ndescription = "MATLAB')
               .replace("resolution = 201\n", "").replace("lookup_refinement = 4\n", "")
               .replace('universe = [0.0, 30.0]', 'universe = [0.0, 30.0]\nunit = "%"')
               .replace('if = {service = "good"}', 'label = "g"\nif = {service = "good"}'))
    assert fis_dropped(rb) == ["author", "notes", "units and descriptions", "rule labels"]
    res = loads(toml.replace("resolution = 201\n", "").replace("lookup_refinement = 4\n", "")
                .replace('universe = [0.0, 30.0]', 'universe = [0.0, 30.0]\nresolution = 101'))
    assert fis_dropped(res) == ["resolutions"]
    paper = loads((ROOT / "rulebases" / "paper.toml").read_text())
    assert "the [binding]" in fis_dropped(paper)


def test_dumps_fis_writes_matlab_order_not_weights_and_joins() -> None:
    rb = loads_fis(_edit("3 2, 3 (1) : 2", "-3 0, 3 (0.25) : 1").replace("Range=[0 30]", "Range=[0 30.5]"))
    text = dumps_fis(rb)
    lines = text.splitlines()
    assert lines[:12] == ["[System]", "Name='tipper'", "Type='mamdani'", "Version=2.0", "NumInputs=2", "NumOutputs=1",
                          "NumRules=3", "AndMethod='min'", "OrMethod='max'", "ImpMethod='min'", "AggMethod='max'",
                          "DefuzzMethod='centroid'"]
    assert "MF1='poor':'gaussmf',[1.5 0]" in lines and "MF1='rancid':'trapmf',[0 0 1 3]" in lines
    assert "Range=[0 30.5]" in lines
    assert lines[-4:] == ["[Rules]", "1 1, 1 (1) : 2", "2 0, 2 (1) : 1", "-3 0, 3 (0.25) : 1"]
    assert text.endswith("\n") and not text.endswith("\n\n")
    # MATLAB's names for ours, and a Sugeno system's fixed implication and aggregation
    prod = loads_fis(TIPPER.replace("AndMethod='min'", "AndMethod='prod'").replace("OrMethod='max'", "OrMethod='probor'")
                     .replace("ImpMethod='min'", "ImpMethod='prod'").replace("AggMethod='max'", "AggMethod='probor'"))
    assert ["AndMethod='prod'", "OrMethod='probor'", "ImpMethod='prod'", "AggMethod='probor'"] == dumps_fis(prod).splitlines()[7:11]
    sugeno = dumps_fis(loads_fis((ROOT / "rulebases" / "examples" / "tipper_sugeno.fis").read_text()))
    assert "Type='sugeno'" in sugeno and "ImpMethod='prod'" in sugeno and "AggMethod='sum'" in sugeno


def test_an_imported_tipper_evaluates_to_matlabs_value() -> None:
    # the shipped file's comment: MATLAB's tipper at service=2, food=1 gives 7.01689 at 201 output points
    rb = loads_fis(TIPPER)
    assert rb.evaluate(service=2.0, food=1.0)["tip"] == pytest.approx(7.01689, abs=5e-6)
    assert np.isfinite(rb.evaluate(service=np.array([0.0, 10.0]), food=np.array([10.0, 0.0]))["tip"]).all()


def test_a_byte_order_mark_commas_and_quoted_names_are_read():
    rb = loads_fis("\ufeff" + _edit("Range=[0 30]", "Range=[0, 30]").replace("Name='tipper'", "Name='t'"))
    assert rb.outputs["tip"].universe == [0.0, 30.0] and rb.name == "t"
    # '' is the empty name (the quotes are stripped), refused as such at its line
    assert _messages(_edit("Name='tipper'", "Name=''")) == ["t.fis: line 2: name '' must not be empty"]
