"""Membership shapes against scikit-fuzzy 0.5.0 itself and against hand values.

:func:`workbench.fuzzy.membership.sample` writes scikit-fuzzy's formulas again (so that sampling a
rule base needs no scikit-fuzzy import). Here each shape is held equal, bit for bit, to the
library's own function called directly (``skfuzzy.trimf(x, [a, b, c])``, ``skfuzzy.gaussmf(x, m, s)``)
on universes that contain every break point and midpoint of the parameters, for ordinary and
degenerate parameters (equal feet, shoulders or means). Hand values pin the formulas
independently: a Gaussian is e^(−1/2) one σ from its mean, a generalised bell is 1/2 at c ± a,
a sigmoid 1/2 at its centre, the S and Z curves 1/8 a quarter of the way and 1/2 half way.
The parameter rules and their messages are the module docstring's table, written out by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import skfuzzy

from workbench.fuzzy.membership import SHAPES, library_sample, param_problem, sample, universe

PACKED = {"trimf", "trapmf"}   # scikit-fuzzy takes these parameters as one list

CASES = [
    ("trimf", [1.0, 4.0, 7.5]), ("trimf", [2.0, 2.0, 6.0]), ("trimf", [2.0, 6.0, 6.0]), ("trimf", [3.0, 3.0, 3.0]),
    ("trimf", [-1.0, 0.0, 0.5]),
    ("trapmf", [-2.0, 1.0, 3.0, 8.0]), ("trapmf", [0.0, 0.0, 1.0, 3.0]), ("trapmf", [7.0, 9.0, 10.0, 10.0]),
    ("trapmf", [2.0, 4.0, 4.0, 6.0]), ("trapmf", [1.0, 1.0, 1.0, 1.0]),
    ("gaussmf", [3.3, 1.7]), ("gaussmf", [0.0, 0.25]),
    ("gauss2mf", [3.0, 1.0, 6.0, 2.0]), ("gauss2mf", [4.0, 0.5, 4.0, 1.5]), ("gauss2mf", [1.0, 2.0, 8.0, 0.5]),
    ("gbellmf", [2.0, 3.0, 4.5]), ("gbellmf", [0.5, 1.0, -1.0]),
    ("sigmf", [5.0, -1.5]), ("sigmf", [2.0, 4.0]),
    ("smf", [1.0, 6.0]), ("smf", [-2.0, 0.0]),
    ("zmf", [2.0, 7.0]), ("zmf", [0.0, 1.0]), ("zmf", [-2.5, -1.0]),            # a midpoint below 0 too
    ("pimf", [0.0, 2.0, 5.0, 9.0]), ("pimf", [1.0, 3.0, 3.0, 6.0]), ("pimf", [-1.0, 1.0, 7.0, 8.0]), ("pimf", [-2.9, -2.5, -1.5, -0.5]),
    ("dsigmf", [2.0, 3.0, 7.0, 3.0]), ("dsigmf", [1.0, 1.0, 5.0, 2.0]),
    ("psigmf", [2.0, 3.0, 7.0, -3.0]), ("psigmf", [0.0, 2.0, 6.0, -1.0]),
]


def _points(params: list[float]) -> np.ndarray:
    """A universe from −3 to 12 holding every parameter and every midpoint of two of them."""
    mids = [(a + b) / 2.0 for a in params for b in params]
    return np.unique(np.concatenate([np.linspace(-3.0, 12.0, 1501), params, mids]))


def _library(shape: str, x: np.ndarray, params: list[float]) -> np.ndarray:
    func = getattr(skfuzzy, shape)
    return np.asarray(func(x, list(params)) if shape in PACKED else func(x, *params), dtype=float)


@pytest.mark.parametrize("shape, params", CASES, ids=[f"{s}{p}" for s, p in CASES])
def test_every_shape_equals_scikit_fuzzys_own_function(shape: str, params: list[float]) -> None:
    assert param_problem(shape, params) == ""
    x = _points(params)
    np.testing.assert_array_equal(sample(shape, params, x), _library(shape, x, params))
    np.testing.assert_array_equal(library_sample(shape, params, x), _library(shape, x, params))


def test_every_shape_of_the_library_is_registered() -> None:
    # scikit-fuzzy 0.5.0's skfuzzy.membership: these eleven (the module docstring)
    assert sorted(SHAPES) == sorted(["trimf", "trapmf", "gaussmf", "gauss2mf", "gbellmf", "sigmf", "smf", "zmf",
                                     "pimf", "dsigmf", "psigmf"])
    assert {s.name for s in SHAPES.values() if s.packed} == PACKED
    assert {n: s.params for n, s in SHAPES.items()} == {
        "trimf": ("a", "b", "c"), "trapmf": ("a", "b", "c", "d"), "gaussmf": ("mean", "sigma"),
        "gauss2mf": ("mean1", "sigma1", "mean2", "sigma2"), "gbellmf": ("a", "b", "c"), "sigmf": ("b", "c"),
        "smf": ("a", "b"), "zmf": ("a", "b"), "pimf": ("a", "b", "c", "d"), "dsigmf": ("b1", "c1", "b2", "c2"),
        "psigmf": ("b1", "c1", "b2", "c2")}


E = math.exp(-0.5)


@pytest.mark.parametrize("shape, params, x, expected", [
    ("trimf", [0.0, 1.0, 2.0], [-1, 0, 0.25, 0.5, 1, 1.5, 2, 3], [0, 0, 0.25, 0.5, 1, 0.5, 0, 0]),
    ("trimf", [0.0, 0.0, 2.0], [-1, 0, 1, 2], [0, 1, 0.5, 0]),                      # left shoulder
    ("trimf", [0.0, 2.0, 2.0], [0, 1, 2, 3], [0, 0.5, 1, 0]),                       # right shoulder
    ("trapmf", [0.0, 1.0, 3.0, 4.0], [-1, 0, 0.5, 1, 2, 3, 3.5, 4, 5], [0, 0, 0.5, 1, 1, 1, 0.5, 0, 0]),
    ("trapmf", [0.0, 0.0, 1.0, 3.0], [0, 1, 2, 3, 4], [1, 1, 0.5, 0, 0]),
    ("gaussmf", [2.0, 0.5], [2.0, 1.5, 2.5, 1.0], [1.0, E, E, math.exp(-2.0)]),
    ("gauss2mf", [1.0, 0.5, 3.0, 2.0], [0.5, 1.0, 2.0, 3.0, 5.0], [E, 1, 1, 1, E]),
    ("gbellmf", [2.0, 3.0, 5.0], [5.0, 3.0, 7.0, 1.0], [1.0, 0.5, 0.5, 1 / (1 + 2.0 ** 6)]),
    ("sigmf", [4.0, 2.0], [4.0, 4.5], [0.5, 1 / (1 + math.exp(-1.0))]),
    ("sigmf", [4.0, -2.0], [4.0, 4.5], [0.5, 1 / (1 + math.exp(1.0))]),
    ("smf", [0.0, 4.0], [-1, 0, 1, 2, 3, 4, 5], [0, 0, 0.125, 0.5, 0.875, 1, 1]),
    ("zmf", [0.0, 4.0], [-1, 0, 1, 2, 3, 4, 5], [1, 1, 0.875, 0.5, 0.125, 0, 0]),
    ("pimf", [0.0, 4.0, 6.0, 10.0], [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11],
     [0, 0.125, 0.5, 0.875, 1, 1, 1, 0.875, 0.5, 0.125, 0, 0]),
    ("dsigmf", [1.0, 3.0, 5.0, 3.0], [1.0, 5.0], [0.5 - 1 / (1 + math.exp(12.0)), 1 / (1 + math.exp(-12.0)) - 0.5]),
    ("psigmf", [1.0, 3.0, 5.0, -3.0], [1.0, 5.0], [0.5 / (1 + math.exp(-12.0)), 0.5 / (1 + math.exp(-12.0))]),
])
def test_hand_values(shape: str, params: list[float], x: list[float], expected: list[float]) -> None:
    np.testing.assert_allclose(sample(shape, params, np.array(x, dtype=float)), expected, rtol=0, atol=1e-15)


def test_sample_takes_any_numbers_and_overflows_to_infinity_not_an_error() -> None:
    # integer parameters and universe: the same values as floats (5 // 2 would be integer division)
    np.testing.assert_array_equal(sample("trimf", [0, 5, 10], np.arange(11)), sample("trimf", [0.0, 5.0, 10.0], np.arange(11.0)))
    # 2(x/5)², 1 − 2((x − 5)/5)² by hand (to a rounding of the last bit)
    np.testing.assert_allclose(sample("smf", [0, 5], [0, 1, 2, 3, 4, 5]), [0, 0.08, 0.32, 0.68, 0.92, 1], rtol=0, atol=2e-16)
    # exp(800) overflows a double: the sigmoid is 1/(1 + inf) = 0, with no OverflowError or warning
    with np.errstate(all="raise"):
        np.testing.assert_array_equal(sample("sigmf", [0.0, -1.0], np.array([800.0, 0.0])), [0.0, 0.5])
    assert sample("trimf", [0.0, 0.5, 1.0], np.linspace(0, 1, 5)).dtype == np.float64


@pytest.mark.parametrize("shape, params, expected", [
    ("trimf", [0, 1], "trimf takes 3 parameters [a, b, c], got 2"),
    ("trapmf", [0, 1, 2, 3, 4], "trapmf takes 4 parameters [a, b, c, d], got 5"),
    ("gaussmf", [1], "gaussmf takes 2 parameters [mean, sigma], got 1"),
    ("psigmf", [], "psigmf takes 4 parameters [b1, c1, b2, c2], got 0"),
    ("trimf", [2, 1, 3], "trimf parameters [a, b, c] must be in non-decreasing order, got [2, 1, 3]"),
    ("trimf", [1, 3, 2], "trimf parameters [a, b, c] must be in non-decreasing order, got [1, 3, 2]"),
    ("trapmf", [0, 1, 3, 2], "trapmf parameters [a, b, c, d] must be in non-decreasing order, got [0, 1, 3, 2]"),
    ("pimf", [1, 0, 2, 3], "pimf parameters [a, b, c, d] must be in non-decreasing order, got [1, 0, 2, 3]"),
    ("gaussmf", [0, 0], "gaussmf parameters [mean, sigma] parameter 2 must be > 0, got [0, 0]"),
    ("gaussmf", [0, -1e-300], "gaussmf parameters [mean, sigma] parameter 2 must be > 0, got [0, -1e-300]"),
    ("gbellmf", [0, 1, 2], "gbellmf parameters [a, b, c] parameter 1 must be > 0, got [0, 1, 2]"),
    ("gbellmf", [1, 0, 2], "gbellmf parameters [a, b, c] parameter 2 must be > 0, got [1, 0, 2]"),
    ("gbellmf", [0, 0, 2], "gbellmf parameters [a, b, c] parameter 1 must be > 0, got [0, 0, 2]"),   # the first one named
    ("gauss2mf", [0, 0, 1, 1], "gauss2mf parameters [mean1, sigma1, mean2, sigma2] parameter 2 must be > 0, got [0, 0, 1, 1]"),
    ("gauss2mf", [0, 1, 1, 0], "gauss2mf parameters [mean1, sigma1, mean2, sigma2] parameter 4 must be > 0, got [0, 1, 1, 0]"),
    ("gauss2mf", [2, 1, 1, 1], "gauss2mf parameters [mean1, sigma1, mean2, sigma2] mean1 must be <= mean2, got [2, 1, 1, 1]"),
    ("gauss2mf", [2, 0, 1, 1], "gauss2mf parameters [mean1, sigma1, mean2, sigma2] parameter 2 must be > 0, got [2, 0, 1, 1]"),
    ("sigmf", [1, 0], "sigmf parameters [b, c] slope c must not be 0, got [1, 0]"),
    ("smf", [1, 1], "smf parameters [a, b] must satisfy a < b, got [1, 1]"),
    ("zmf", [2, 1], "zmf parameters [a, b] must satisfy a < b, got [2, 1]"),
    ("dsigmf", [0, 0, 1, 1], "dsigmf parameters [b1, c1, b2, c2] slopes c1 and c2 must not be 0, got [0, 0, 1, 1]"),
    ("dsigmf", [0, 1, 1, 0], "dsigmf parameters [b1, c1, b2, c2] slopes c1 and c2 must not be 0, got [0, 1, 1, 0]"),
    ("psigmf", [0, 1, 1, 0], "psigmf parameters [b1, c1, b2, c2] slopes c1 and c2 must not be 0, got [0, 1, 1, 0]"),
])
def test_parameter_rules_refuse_with_the_documented_message(shape: str, params: list[float], expected: str) -> None:
    assert param_problem(shape, params) == expected


@pytest.mark.parametrize("shape, params", [
    ("trimf", [1, 1, 1]), ("trapmf", [0, 0, 0, 0]), ("pimf", [1, 1, 2, 2]), ("gaussmf", [0, 1e-300]),
    ("gbellmf", [1e-9, 1e-9, -5]), ("gauss2mf", [1, 1, 1, 1]), ("gauss2mf", [-1, 2, 3, 4]), ("sigmf", [0, -1e-9]),
    ("smf", [0, 1e-9]), ("zmf", [-1, 0]), ("dsigmf", [0, -1, 0, 1]), ("psigmf", [5, 2, 5, -2]),
])
def test_the_edges_the_rules_allow(shape: str, params: list[float]) -> None:
    # equal neighbours are "non-decreasing"; any positive width; mean1 == mean2; any non-zero slope
    assert param_problem(shape, params) == ""


def test_universe_is_evenly_spaced_from_lo_to_hi() -> None:
    assert universe(0.0, 1.0, 5).tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    u = universe(-3, 7, 11)                      # integers in: floats out, both ends included
    assert u.dtype == np.float64 and u.tolist() == [float(v) for v in range(-3, 8)]
    assert universe(0, 1, 201.0).shape == (201,)  # a resolution read as a float still counts points


def test_single_precision_universes_are_sampled_in_double_precision() -> None:
    # the universe's float32 values, each exactly a double, give the double-precision shape
    u32 = np.linspace(-3.0, 12.0, 301, dtype=np.float32)
    for shape, params in CASES:
        np.testing.assert_array_equal(sample(shape, params, u32), sample(shape, params, u32.astype(np.float64)))
        np.testing.assert_array_equal(library_sample(shape, params, u32), _library(shape, u32.astype(np.float64), params))
    assert sample("gaussmf", [0.0, 1.0], u32).dtype == np.float64


def test_the_library_reference_overflows_quietly_too() -> None:
    # scikit-fuzzy's sigmf at exp(800): 1/(1 + inf) = 0 with no FloatingPointError, as sample() does
    with np.errstate(all="raise"):
        np.testing.assert_array_equal(library_sample("sigmf", [0.0, -1.0], np.array([800.0, 0.0])), [0.0, 0.5])
