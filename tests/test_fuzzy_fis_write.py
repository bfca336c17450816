"""``.fis`` export and the names ``.fis`` can hold, against MATLAB's file layout.

A two-input, two-output Mamdani system is written out here by hand in the layout MATLAB's
``writeFIS`` uses (the layout of the shipped ``tipper.fis``, which MATLAB wrote): ``[System]`` with
its methods, numbered ``[Input<i>]``/``[Output<i>]`` sections separated by one blank line, MF lines
in MATLAB's parameter order, and rule lines ``i1 i2, o1 o2 (w) : c`` where 0 marks a variable the
rule does not use. Reading it and writing it back must give the same text byte for byte, and the
parameters read must be MATLAB's reordered as the module's table says.
"""

from __future__ import annotations

import pytest

from tests.conftest import ROOT
from workbench.errors import InputError
from workbench.fuzzy.fis import dumps_fis, fis_problems, loads_fis
from workbench.fuzzy.io import loads

TWO = """[System]
Name='two'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=2
NumRules=3
AndMethod='prod'
OrMethod='probor'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='bisector'

[Input1]
Name='flow rate'
Range=[0 1]
NumMFs=2
MF1='low':'trapmf',[0 0 0.25 0.75]
MF2='high':'gbellmf',[0.25 2 1]

[Input2]
Name='temp'
Range=[-10 40]
NumMFs=3
MF1='cold':'zmf',[-10 10]
MF2='ok':'gauss2mf',[3 15 4 22]
MF3='hot':'smf',[20 40]

[Output1]
Name='valve'
Range=[0 100]
NumMFs=2
MF1='shut':'sigmf',[-0.5 20]
MF2='open':'psigmf',[0.5 40 -0.5 90]

[Output2]
Name='heater'
Range=[0 1]
NumMFs=2
MF1='off':'dsigmf',[10 0.1 10 0.5]
MF2='on':'pimf',[0.2 0.5 0.8 1]

[Rules]
1 0, 1 2 (1) : 1
2 -3, 2 0 (0.5) : 2
0 3, 0 1 (1) : 1
"""
TIPPER = (ROOT / "rulebases" / "examples" / "tipper.fis").read_text()


def test_a_matlab_file_is_written_back_byte_for_byte() -> None:
    assert dumps_fis(loads_fis(TWO)) == TWO
    for name in ("tipper.fis", "tipper_sugeno.fis"):       # MATLAB's own files
        text = (ROOT / "rulebases" / "examples" / name).read_text()
        assert dumps_fis(loads_fis(text)) == text


def test_the_file_read_is_matlabs_system_in_our_parameter_order() -> None:
    rb = loads_fis(TWO)
    inf = rb.inference
    assert (inf.and_, inf.or_, inf.implication, inf.aggregation, rb.defuzzification) == (
        "product", "probabilistic_sum", "product", "sum", "bisector")
    params = {(v, t): term.params for group in (rb.inputs, rb.outputs) for v, var in group.items()
              for t, term in var.terms.items()}
    assert params == {
        ("flow rate", "low"): [0, 0, 0.25, 0.75], ("flow rate", "high"): [0.25, 2, 1],     # trapmf, gbellmf: as MATLAB
        ("temp", "cold"): [-10, 10], ("temp", "ok"): [15, 3, 22, 4], ("temp", "hot"): [20, 40],   # gauss2mf [c1 s1 c2 s2]
        ("valve", "shut"): [20, -0.5], ("valve", "open"): [40, 0.5, 90, -0.5],            # sigmf [c a], psigmf
        ("heater", "off"): [0.1, 10, 0.5, 10], ("heater", "on"): [0.2, 0.5, 0.8, 1]}      # dsigmf [c1 a1 c2 a2], pimf
    assert [(r.if_, r.join, r.then, r.weight) for r in rb.rules] == [
        ({"flow rate": "low"}, "and", {"valve": "shut", "heater": "on"}, 1.0),
        ({"flow rate": "high", "temp": "not hot"}, "or", {"valve": "open"}, 0.5),
        ({"temp": "hot"}, "and", {"heater": "off"}, 1.0)]


def test_a_name_holding_a_quote_is_refused_and_read_without_it() -> None:
    # the name is read as "oclock", so the second input named that is a repeat: both reported at once
    text = TIPPER.replace("Name='service'", "Name='o'clock'").replace("Name='food'", "Name='oclock'")
    with pytest.raises(InputError) as exc:
        loads_fis(text, "t.fis")
    assert [str(p) for p in exc.value.problems] == [
        "t.fis: line 15: [Input1] Name 'o'clock' is not one quoted name: a .fis name is the text between two ' and "
        "cannot hold a ' itself; rename it",
        "t.fis: [Input2] Name: variable name 'oclock' is used twice"]
    # a long one is quoted in the message to its first 80 characters
    long = "x" * 90
    with pytest.raises(InputError) as exc:
        loads_fis(TIPPER.replace("Name='tipper'", f"Name='{long}'y'"), "t.fis")
    assert [str(p) for p in exc.value.problems] == [
        f"t.fis: line 2: [System] Name '{long[:79]} is not one quoted name: a .fis name is the text between two ' and "
        "cannot hold a ' itself; rename it"]


@pytest.mark.parametrize("line, where", [("Name='service'\n", "[Input1] Name"), ("Range=[0 30]\n", "[Output1] Range")])
def test_a_missing_name_or_range_is_located_in_the_file(line: str, where: str) -> None:
    with pytest.raises(InputError) as exc:
        loads_fis(TIPPER.replace(line, ""), "t.fis")
    assert [str(p) for p in exc.value.problems] == [f"t.fis: {where}: missing (file truncated?)"]


def test_a_problem_with_no_line_of_its_own_keeps_its_location() -> None:
    # NumRules=0 and no rule lines: the model's "rules" has no .fis line (each rule line has its own)
    text = TIPPER.replace("NumRules=3", "NumRules=0").split("[Rules]")[0] + "[Rules]\n"
    with pytest.raises(InputError) as exc:
        loads_fis(text, "t.fis")
    assert [(str(p), p.severity) for p in exc.value.problems] == [("t.fis: rules: needs 1 item(s), got 0", "error")]
    with pytest.raises(InputError) as exc:
        loads_fis(TIPPER.replace("2 0, 2 (1) : 1", "2 0, 2 (2) : 1"), "t.fis")
    assert [p.severity for p in exc.value.problems] == ["error"]


TOML = (ROOT / "rulebases" / "examples" / "tipper.toml").read_text()


def test_printable_ascii_names_with_spaces_are_written_and_others_refused_where_they_are() -> None:
    rb = loads(TOML)
    spaced = rb.model_copy(update={"name": "tip ~ top"})
    assert fis_problems(spaced) == [] and "Name='tip ~ top'" in dumps_fis(spaced)   # space (32) and ~ (126) are printable
    text = """name = "x"
[inputs."fóod"]
universe = [0.0, 10.0]
terms."bäd" = {shape = "trimf", params = [0.0, 0.0, 10.0]}
[outputs."típ"]
universe = [0.0, 30.0]
terms."chéap" = {shape = "trimf", params = [0.0, 0.0, 30.0]}
[[rules]]
if = {"fóod" = "bäd"}
then = {"típ" = "chéap"}
"""
    bad = loads(text).model_copy(update={"name": "Trinkgeld–Rechner"})
    assert [str(p) for p in fis_problems(bad, "OUT")] == [
        "OUT: name: .fis cannot hold the name 'Trinkgeld–Rechner': it is not printable ASCII; rename it first",
        "OUT: inputs.fóod: .fis cannot hold the name 'fóod': it is not printable ASCII; rename it first",
        "OUT: outputs.típ: .fis cannot hold the name 'típ': it is not printable ASCII; rename it first",
        "OUT: inputs.fóod.terms.bäd: .fis cannot hold the name 'bäd': it is not printable ASCII; rename it first",
        "OUT: outputs.típ.terms.chéap: .fis cannot hold the name 'chéap': it is not printable ASCII; rename it first"]


def test_a_hedge_other_than_not_is_refused_at_its_clause() -> None:
    rb = loads(TOML.replace('if = {service = "good"}', 'if = {service = "very good"}'))
    assert [str(p) for p in fis_problems(rb, "OUT")] == ["OUT: rules[1].if.service: .fis holds no hedges but NOT: 'very good'"]
    assert fis_problems(loads(TOML.replace('if = {service = "good"}', 'if = {service = "not good"}'))) == []
