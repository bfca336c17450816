"""The exact engine (``workbench.fuzzy.exact``) on a system worked out by hand: two triangles on
[0, 1] read as memberships 1 − x and x, rule 1 "low → small" and rule "up" "high → big", so the
activations at x are (1 − x, x) exactly, and the crisp value at x is the centroid of the clipped
union, computed here from the triangles written out on the 201 output samples (not by the engine;
10/3 at x = 0 and 20/3 at x = 1, the triangles' own centroids).
Scalars give floats, arrays of any broadcast shape give arrays of that shape."""

from __future__ import annotations

import numpy as np
import pytest

from tests.test_fuzzy_system_api import TINY
from workbench.fuzzy.exact import ExactEngine, explain_exact
from workbench.fuzzy.io import loads

Y = np.linspace(0.0, 10.0, 201)
SMALL, BIG = 1.0 - Y / 10.0, Y / 10.0          # triangles (0, 0, 10) and (0, 10, 10)


def centroid(x: float) -> float:
    """∫ y·μ / ∫ μ of the clipped union, μ linear between the samples (scikit-fuzzy's centroid):
    per segment of width h the area h(m₀ + m₁)/2 and the moment h(y₀(2m₀ + m₁) + y₁(m₀ + 2m₁))/6."""
    mu = np.maximum(np.minimum(1.0 - x, SMALL), np.minimum(x, BIG))
    h, m0, m1, y0, y1 = np.diff(Y), mu[:-1], mu[1:], Y[:-1], Y[1:]
    return float((h * (y0 * (2 * m0 + m1) + y1 * (m0 + 2 * m1)) / 6).sum() / (h * (m0 + m1) / 2).sum())


def test_scalars_give_floats_with_the_activations_by_hand():
    assert centroid(0.0) == pytest.approx(10 / 3, rel=1e-12) and centroid(1.0) == pytest.approx(20 / 3, rel=1e-12)
    engine = ExactEngine(loads(TINY))
    assert engine.name == "exact" and engine.error_bounds == {"y": 0.0}
    crisp, acts = engine.explain({"x": 0.25})["y"]
    assert type(crisp) is float and crisp == pytest.approx(centroid(0.25), rel=1e-12)
    assert acts == {"rule_1": 0.75, "up": 0.25} and all(type(a) is float for a in acts.values())
    assert engine.evaluate({"x": np.float64(0.75)}) == {"y": pytest.approx(centroid(0.75), rel=1e-12)}
    assert type(engine.evaluate({"x": np.array(0.5)})["y"]) is float      # a 0-d array is a scalar


def test_arrays_keep_their_shape_and_every_point_is_its_own_inference():
    engine = ExactEngine(loads(TINY))
    x = np.array([[0.0, 0.25], [0.5, 1.0]])
    crisp, acts = engine.explain({"x": x})["y"]
    assert crisp.shape == (2, 2) and acts["rule_1"].shape == (2, 2)
    assert acts["rule_1"].tolist() == (1.0 - x).tolist() and acts["up"].tolist() == x.tolist()
    expected = [[centroid(v) for v in row] for row in x.tolist()]
    np.testing.assert_allclose(crisp, expected, rtol=1e-12)
    np.testing.assert_allclose(engine.evaluate({"x": [0.25, 0.5]})["y"], [centroid(0.25), centroid(0.5)], rtol=1e-12)


def test_inputs_of_different_shapes_broadcast_together():
    two_inputs = TINY.replace('[outputs.y]', '[inputs.z]\nuniverse = [0.0, 1.0]\n'
                              'terms.on = { shape = "trimf", params = [0.0, 1.0, 1.0] }\n[outputs.y]') \
                     .replace('if = { x = "high" }', 'if = { x = "high", z = "on" }')
    engine = ExactEngine(loads(two_inputs))
    x, z = np.array([[0.25], [1.0]]), np.array([0.5, 1.0, 0.0])
    _, acts = explain_exact(engine.systems, {"x": x, "z": z})["y"]
    assert acts["up"].shape == (2, 3)
    assert acts["up"].tolist() == np.minimum(x, z).tolist()             # AND = min of x and z
    assert acts["rule_1"].tolist() == np.broadcast_to(1.0 - x, (2, 3)).tolist()


def test_an_output_no_rule_names_is_nan_at_every_point_in_the_inputs_shape():
    """Before the fix, array inputs crashed here ("cannot reshape array of size 1 into shape
    (1, 2)"): that output's system reads no input, and inference gives it one NaN."""
    text = TINY + '[outputs.w]\nuniverse = [0.0, 1.0]\nterms.on = { shape = "trimf", params = [0.0, 1.0, 1.0] }\n'
    engine = ExactEngine(loads(text))
    crisp, acts = engine.explain({"x": np.array([[0.5, 1.0]])})["w"]
    assert crisp.shape == (1, 2) and np.isnan(crisp).all() and acts == {}
    value, acts = engine.explain({"x": 0.5})["w"]
    assert type(value) is float and np.isnan(value) and acts == {}
    assert engine.evaluate({"x": np.array([[0.5, 1.0]])})["y"].tolist() == [[5.0, pytest.approx(centroid(1.0))]]


def test_one_point_and_no_points_keep_their_shapes():
    text = TINY + '[outputs.w]\nuniverse = [0.0, 1.0]\nterms.on = { shape = "trimf", params = [0.0, 1.0, 1.0] }\n'
    rb = loads(text)
    engine = ExactEngine(rb)
    assert engine.rulebase is rb and [s.output for s in engine.systems] == ["y", "w"]
    one = engine.explain({"x": np.array([0.5])})
    assert one["y"][0].tolist() == [5.0] and one["y"][1] == {"rule_1": [0.5], "up": [0.5]}
    assert one["w"][0].shape == (1,) and np.isnan(one["w"][0]).all()
    none = engine.evaluate({"x": np.array([])})
    assert none["y"].shape == (0,) and none["w"].shape == (0,)
