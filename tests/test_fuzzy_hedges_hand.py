"""Hedges and clause parsing (``workbench.fuzzy.hedges``) by hand: Zadeh's complement 1 − μ,
concentration μ², μ³, dilation √μ, applied innermost first (so "not very" is 1 − μ² and "very
not" is (1 − μ)²), on exact binary fractions; clauses parsed against the variable's term names as
the module docstring states (a term's own name wins, hedge words are taken off one at a time, an
unknown rest is returned for the caller to report)."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.fuzzy.hedges import HEDGES, Clause, apply, parse_clause


@pytest.mark.parametrize(("hedges", "mu", "expected"), [
    ((), 0.25, 0.25),
    (("not",), 0.25, 0.75),
    (("very",), 0.5, 0.25),
    (("extremely",), 0.5, 0.125),
    (("somewhat",), 0.25, 0.5),
    (("more_or_less",), 0.0625, 0.25),
    (("not", "very"), 0.5, 0.75),                 # 1 − 0.5²
    (("very", "not"), 0.25, 0.5625),              # (1 − 0.25)²
    (("not", "somewhat", "very"), 0.25, 0.75),    # 1 − √(0.25²)
])
def test_hedges_apply_innermost_first(hedges, mu, expected):
    assert float(apply(hedges, np.float64(mu))) == expected
    assert apply(hedges, np.array([mu, 1.0])).tolist()[0] == expected


def test_every_hedge_of_the_table_is_there():
    assert sorted(HEDGES) == ["extremely", "more_or_less", "not", "somewhat", "very"]
    assert HEDGES["not"](1.0) == 0.0 and HEDGES["very"](1.0) == 1.0


TERMS = ["poor", "good", "very good", "so so"]


@pytest.mark.parametrize(("text", "hedges", "term"), [
    ("good", (), "good"),
    ("very good", (), "very good"),               # a term's own name wins over the hedge
    ("not very good", ("not",), "very good"),     # the shortest run of hedges whose rest is a term
    ("extremely  not   poor", ("extremely", "not"), "poor"),
    ("so so", (), "so so"),
    ("not so so", ("not",), "so so"),
    ("very goood", ("very",), "goood"),           # unknown rest: every hedge taken off, the rest kept
    ("not very", ("not",), "very"),               # a last word is never taken as a hedge
    ("not", (), "not"),
    ("", (), ""),
    ("fairly good", (), "fairly good"),           # not a hedge word: the whole text is the (unknown) term
])
def test_clauses_are_parsed_against_the_term_names(text, hedges, term):
    assert parse_clause(text, TERMS) == Clause(hedges, term)


def test_a_clause_writes_its_normal_form_and_says_whether_matlab_can_hold_it():
    assert Clause(("not", "very"), "very good").text() == "not very very good"
    assert Clause((), "good").text() == "good"
    assert [Clause(h, "good").negated_only for h in [(), ("not",), ("very",), ("not", "not"), ("very", "not")]] == [
        True, True, False, False, False]
