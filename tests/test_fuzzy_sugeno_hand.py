"""Sugeno outputs (``workbench.fuzzy.sugeno``) by hand: consequents z = p1·x1 + … + pn·xn + c for
every term at every point, and the weighted average Σ wz / Σ w or weighted sum Σ wz of the rule
activations given here, NaN where no rule fired (the module docstring's formulas, MATLAB's
convention), with exact binary fractions so every value is compared with ==."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tests.test_fuzzy_inference_hand import SUGENO
from workbench.fuzzy.inference import compile_systems
from workbench.fuzzy.io import loads
from workbench.fuzzy.sugeno import consequents, sugeno_values


def system(method: str = "wtaver"):
    (s,) = compile_systems(loads(SUGENO.format(method=method)))
    # three inputs a, b, c; terms k (constant 4) and lin (z = 2b + 1), then coefficients chosen here
    coef = np.array([[0.0, 0.0, 0.0, 4.0], [0.0, 2.0, 0.0, 1.0], [0.5, -1.0, 0.25, -2.0]])
    return dataclasses.replace(s, out_mf=coef, out_terms=("k", "lin", "mix"))


XS = [np.array([0.0, 2.0, 4.0]), np.array([1.0, 0.5, 3.0]), np.array([4.0, 8.0, 0.0])]


def test_consequents_are_the_linear_formulas_at_every_point():
    s = system()
    z = consequents(s, XS)
    assert z.tolist() == [[4.0, 4.0, 4.0],
                          [3.0, 2.0, 7.0],                           # 2b + 1
                          [-2.0, 0.5, -3.0]]                         # 0.5a − b + 0.25c − 2
    assert z.shape == (3, 3)
    assert consequents(dataclasses.replace(s, out_mf=s.out_mf[:, -1:]), []).tolist() == [[4.0], [1.0], [-2.0]]
    one = dataclasses.replace(s, out_mf=s.out_mf[:, [0, 3]])          # one input a: z = p·a + c
    assert consequents(one, XS[:1]).tolist() == [[4.0, 4.0, 4.0], [1.0, 1.0, 1.0], [-2.0, -1.0, 0.0]]


@pytest.mark.parametrize("method", ["wtaver", "wtsum"])
def test_outputs_are_the_weighted_average_or_sum_of_the_rules_consequents(method):
    s = system(method)
    rules = (s.rules[0], dataclasses.replace(s.rules[1], term=2))    # rule 1 concludes k, rule 2 mix
    s = dataclasses.replace(s, rules=rules)
    acts = np.array([[0.5, 0.0, 0.0], [0.25, 0.75, 0.0]])
    got = sugeno_values(s, acts, XS)
    # point 0: z = (4, −2), w = (0.5, 0.25); point 1: only rule 2 (z = 0.5, w = 0.75); point 2: none
    if method == "wtaver":
        expected = [(0.5 * 4.0 + 0.25 * -2.0) / 0.75, 0.5]
    else:
        expected = [0.5 * 4.0 + 0.25 * -2.0, 0.75 * 0.5]
    assert got[:2].tolist() == pytest.approx(expected, rel=1e-15) and math.isnan(got[2])
    assert got.shape == (3,)
