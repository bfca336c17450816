"""Numbers in a ``.fis`` file are read as MATLAB reads them, and nothing else is a number.

MATLAB writes a ``.fis`` number as ASCII digits with an optional sign, decimal point and exponent
(``writeFIS``: ``Range=[0 30]``, ``MF1='poor':'gaussmf',[1.5 0]``, rule weights ``(1)``); its reader
takes exactly those. Python's ``float`` reads more: ``1_0`` (a digit separator), digits of other
scripts (``３`` FULLWIDTH DIGIT THREE, ``٣`` ARABIC-INDIC DIGIT THREE), ``inf``, ``nan`` and
``infinity``. Each such cell is refused at its line, naming the section and key, every one of a
file at once. The line numbers are counted by hand in MATLAB's tipper
(``rulebases/examples/tipper.fis``): ``NumInputs`` is line 5, ``[Input1] Range`` 16, its ``MF1``
18, ``[Input2] MF1`` 26, ``[Output1] Range`` 31, the rules 38–40.
"""

from __future__ import annotations

import pytest

from tests.conftest import ROOT
from workbench.errors import InputError
from workbench.fuzzy.fis import loads_fis

TIPPER = (ROOT / "rulebases" / "examples" / "tipper.fis").read_text()
FORM = "a .fis number is ASCII digits with an optional sign, point and exponent, like 2, -0.5 or 1e-3"


def _edit(old: str, new: str) -> str:
    assert TIPPER.count(old) == 1, old
    return TIPPER.replace(old, new)


def _messages(text: str) -> list[str]:
    with pytest.raises(InputError) as exc:
        loads_fis(text, "t.fis")
    return [str(p) for p in exc.value.problems]


@pytest.mark.parametrize("cell", ["3_0", "３0", "٣0", "inf", "-inf", "nan", "NaN", "Inf", "infinity", "0x1e",
                                  "30e", "3..0", "--3", "+", "1e5.0", "30_", "_30"])
def test_a_cell_python_reads_and_matlab_does_not_is_refused_at_its_line(cell: str) -> None:
    assert _messages(_edit("Range=[0 30]", f"Range=[0 {cell}]")) == [
        f"t.fis: line 31: [Output1] Range: {cell!r} is not a finite number: {FORM} (in '[0 {cell}]')"]


@pytest.mark.parametrize("cell, value", [("30", 30.0), ("30.", 30.0), ("30.0", 30.0), ("+30", 30.0), ("3e1", 30.0),
                                         ("3E+1", 30.0), ("300e-1", 30.0), (".3e2", 30.0), ("30.00000", 30.0)])
def test_matlab_number_forms_are_read_at_their_value(cell: str, value: float) -> None:
    # each spelling of thirty, worked out by hand; the comma separator MATLAB also accepts
    assert loads_fis(_edit("Range=[0 30]", f"Range=[0 {cell}]")).outputs["tip"].universe == [0.0, value]
    assert loads_fis(_edit("Range=[0 30]", f"Range=[0,{cell}]")).outputs["tip"].universe == [0.0, value]
    assert loads_fis(_edit("Range=[0 30]", f"Range=[-{cell.removeprefix('+')} 0]").replace("[20 25 30]", "[-30 -25 -20]")
                     .replace("[10 15 20]", "[-20 -15 -10]").replace("[0 5 10]", "[-10 -5 0]")).outputs["tip"].universe == [-value, 0.0]


def test_a_number_past_the_largest_double_is_refused() -> None:
    # 1e309 > DBL_MAX = 1.7976931348623157e308: MATLAB reads it as Inf, which no universe can hold
    assert _messages(_edit("Range=[0 30]", "Range=[0 1e309]")) == [
        "t.fis: line 31: [Output1] Range: 1e309 is beyond the largest double (about 1.8e308) (in '[0 1e309]')"]
    # 1e308 is a number: read, it leaves the tipper's terms (0 … 30) empty on the 201 points of [0, 1e308]
    msgs = _messages(_edit("Range=[0 30]", "Range=[0 1e308]"))
    assert msgs and all("on the sampled universe [0, 1e+308] (201 points)" in m for m in msgs), msgs


def test_every_bad_number_of_a_file_is_reported_together() -> None:
    text = (_edit("Range=[0 10]\nNumMFs=3", "Range=[0 1_0]\nNumMFs=3")
            .replace("MF1='rancid':'trapmf',[0 0 1 3]", "MF1='rancid':'trapmf',[0 0 １ 3]")
            .replace("3 2, 3 (1) : 2", "3 2, 3 (1.0.0) : 2"))
    assert _messages(text) == [
        f"t.fis: line 16: [Input1] Range: '1_0' is not a finite number: {FORM} (in '[0 1_0]')",
        f"t.fis: line 26: [Input2] MF1: '１' is not a finite number: {FORM} (in '0 0 １ 3')",
        f"t.fis: line 40: rule weight: '1.0.0' is not a finite number: {FORM}"]


def test_a_term_with_bad_numbers_keeps_its_index_for_the_rules() -> None:
    # rancid (MF1 of food) is refused for its numbers; rule 1 names food's term 1 and rule 3 its term 2:
    # neither gets an index error, so the numbers are the only problem
    assert _messages(_edit("[0 0 1 3]", "[0 0 1 nan]")) == [
        f"t.fis: line 26: [Input2] MF1: 'nan' is not a finite number: {FORM} (in '0 0 1 nan')"]


@pytest.mark.parametrize("old, new, expected", [
    ("NumInputs=2", "NumInputs=0_2", f"t.fis: line 5: [System] NumInputs: '0_2' is not a finite number: {FORM} (in '0_2')"),
    ("NumInputs=2", "NumInputs=２", f"t.fis: line 5: [System] NumInputs: '２' is not a finite number: {FORM} (in '２')"),
    ("NumInputs=2", "NumInputs=inf", f"t.fis: line 5: [System] NumInputs: 'inf' is not a finite number: {FORM} (in 'inf')"),
    ("NumInputs=2", "NumInputs=nan", f"t.fis: line 5: [System] NumInputs: 'nan' is not a finite number: {FORM} (in 'nan')"),
    ("NumMFs=2", "NumMFs=1e309", "t.fis: line 25: [Input2] NumMFs: 1e309 is beyond the largest double (about 1.8e308) "
                                 "(in '1e309')"),
])
def test_a_count_that_is_not_a_matlab_number_is_refused_at_its_line(old: str, new: str, expected: str) -> None:
    # a count is needed to read the rest of the file, so it stops the reading (and used to raise
    # OverflowError or ValueError from int() on inf and nan)
    assert _messages(_edit(old, new)) == [expected]


@pytest.mark.parametrize("weight", ["e", "1.0.0", "-", "+", ".", "1e", "1e+", "--1"])
def test_a_rule_weight_that_is_not_a_number_is_refused_at_its_line(weight: str) -> None:
    # these match the rule line's character class, and float() raised ValueError on them (a traceback)
    assert _messages(_edit("2 0, 2 (1) : 1", f"2 0, 2 ({weight}) : 1")) == [
        f"t.fis: line 39: rule weight: {weight!r} is not a finite number: {FORM}"]


@pytest.mark.parametrize("weight, value", [("0.5", 0.5), (".5", 0.5), ("5e-1", 0.5), ("0.50", 0.5), (" 1 ", 1.0), ("0", 0.0)])
def test_a_rule_weight_is_read_at_its_value(weight: str, value: float) -> None:
    assert loads_fis(_edit("2 0, 2 (1) : 1", f"2 0, 2 ({weight}) : 1")).rules[1].weight == value


@pytest.mark.parametrize("old, new", [("2 0, 2 (1) : 1", "٢ 0, 2 (1) : 1"), ("2 0, 2 (1) : 1", "2 0, ２ (1) : 1"),
                                      ("2 0, 2 (1) : 1", "2 0, 2 (١) : 1"), ("2 0, 2 (1) : 1", "2 0, 2 (1) : ١")])
def test_digits_of_other_scripts_are_no_rule_indices(old: str, new: str) -> None:
    # Python's \\d and int() read ٢ (ARABIC-INDIC TWO) as 2; a .fis rule line is ASCII
    assert _messages(_edit(old, new)) == [f"t.fis: line 39: expected 'i1 i2 ..., o1 ... (weight) : 1|2', got '{new}'"]


def test_a_section_header_is_ascii() -> None:
    # [Input١] is no [Input1]: it is a line of [System] that is not KEY=VALUE
    assert _messages(_edit("[Input1]", "[Input١]")) == ["t.fis: line 14: expected KEY=VALUE in [System], got '[Input١]'"]


def test_long_cells_and_values_are_quoted_to_40_and_80_characters() -> None:
    cell = "1" * 49 + "_"                  # 50 characters: the message quotes its first 40
    value = "[0 " + "5 " * 40 + cell + "]"  # longer than 80: quoted to its first 80
    assert _messages(_edit("Range=[0 30]", f"Range={value}")) == [
        f"t.fis: line 31: [Output1] Range: {cell[:40]!r} is not a finite number: {FORM} (in {value[:80]!r})"]
    big = "9" * 320                         # 9.99…e319: past the largest double
    assert _messages(_edit("Range=[0 30]", f"Range=[0 {big}]")) == [
        f"t.fis: line 31: [Output1] Range: {big[:40]} is beyond the largest double (about 1.8e308) (in {f'[0 {big}]'[:80]!r})"]
