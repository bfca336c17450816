"""The fuzzy operators of ``workbench.fuzzy.operators`` by hand, on exact binary fractions (so every
result is exact in floating point and compared with ==): probabilistic sum a + b − a·b, bounded
sum min(1, a + b), bounded difference max(0, a + b − 1), plain sum a + b, element-wise on arrays,
and the registries naming them (NaN ignored by min/max as scikit-fuzzy's fmin/fmax do)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.fuzzy import operators as ops

A = np.array([0.0, 0.25, 0.75, 1.0, 0.5])
B = np.array([0.5, 0.5, 0.5, 0.25, 1.0])


@pytest.mark.parametrize(("name", "expected"), [
    ("probabilistic_sum", [0.5, 0.625, 0.875, 1.0, 1.0]),        # a + b − ab
    ("bounded_sum", [0.5, 0.75, 1.0, 1.0, 1.0]),                  # min(1, a + b)
    ("bounded_difference", [0.0, 0.0, 0.25, 0.25, 0.5]),          # max(0, a + b − 1)
    ("plain_sum", [0.5, 0.75, 1.25, 1.25, 1.5]),                  # a + b, not clipped
])
def test_each_operator_on_arrays_and_scalars_by_hand(name, expected):
    fn = getattr(ops, name)
    assert fn(A, B).tolist() == expected
    assert fn(B, A).tolist() == expected                          # all four are symmetric
    for a, b, e in zip(A, B, expected):
        assert float(fn(np.float64(a), np.float64(b))) == e


def test_the_registries_name_the_operators_a_rule_file_uses():
    a, b = np.array([0.25, math.nan]), np.array([0.5, 0.75])
    assert ops.AND_OPS["min"](a, b).tolist() == [0.25, 0.75]     # fmin: NaN ignored
    assert ops.AND_OPS["product"](a, b).tolist()[0] == 0.125
    assert ops.AND_OPS["bounded_difference"] is ops.bounded_difference
    assert ops.OR_OPS["max"](a, b).tolist() == [0.5, 0.75]
    assert ops.OR_OPS["probabilistic_sum"] is ops.probabilistic_sum and ops.OR_OPS["bounded_sum"] is ops.bounded_sum
    assert ops.AGGREGATIONS["sum"] is ops.plain_sum and ops.AGGREGATIONS["probabilistic_sum"] is ops.probabilistic_sum
    assert ops.IMPLICATIONS["min"](0.25, 0.5) == 0.25 and ops.IMPLICATIONS["product"](0.25, 0.5) == 0.125
    assert ops.MAMDANI_DEFUZZIFIERS == ("centroid", "bisector", "mom", "som", "lom")
    assert ops.SUGENO_METHODS == ("wtaver", "wtsum")
