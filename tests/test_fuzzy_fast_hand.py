"""The fast engine on small systems whose numbers are worked out by hand: the refinement a table is
planned with (the documented limits, at and one past their edges), the grid it is built on, the
points its error bound is measured at and the bound itself (recomputed with ``np.interp``, not the
engine's interpolation), both interpolations at the ends of the universes, and the engine's three
paths (the inlined single-input line, the general table path, exact inference) against the exact
evaluator, which replicates scikit-fuzzy (``tests/test_fuzzy_inference_hand.py``).

System ``ONE``: input x on [0, 1] sampled at 11 points, low (0, 0, 1) and high (0, 1, 1); output y
on [0, 10] at 101 points with small (0, 0, 10) and big (0, 10, 10); rules low → small, high → big.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.test_fuzzy_system_api import TINY
from workbench.fuzzy import fast
from workbench.fuzzy.fast import (BOUND_FACTOR, BOUND_SAMPLES, FastEngine, Table, build_table, interpolate, lookup,
                                  plan_refinement)
from workbench.fuzzy.inference import compile_systems, evaluate, evaluate_many
from workbench.fuzzy.io import loads

# test_fuzzy_system_api's two-triangle system, sampled coarser: 11 input points, 101 output points
ONE = (TINY.replace('name = "tiny"', 'name = "one"\n[inference]\nresolution = 11\nlookup_refinement = @R@')
       .replace("[outputs.y]\n", "[outputs.y]\nresolution = 101\n"))
# a second input z (11 samples) and a rule on it: y reads x and z; w reads x, z and q (3 inputs: no table)
TWO = '''
[inputs.z]
universe = [-1.0, 1.0]
terms.neg = { shape = "trimf", params = [-1.0, -1.0, 1.0] }
terms.pos = { shape = "trimf", params = [-1.0, 1.0, 1.0] }
[[rules]]
if = { z = "pos" }
then = { y = "big" }
'''
THREE = TWO + '''
[inputs.q]
universe = [0.0, 1.0]
terms.any = { shape = "trapmf", params = [0.0, 0.0, 1.0, 1.0] }
[outputs.w]
universe = [0.0, 1.0]
terms.on = { shape = "trimf", params = [0.0, 1.0, 1.0] }
[[rules]]
if = { x = "high", z = "pos", q = "any" }
then = { w = "on" }
'''


def systems(r: int = 4, extra: str = ""):
    rb = loads(ONE.replace("@R@", str(r)) + extra)
    return rb, compile_systems(rb)


def test_one_input_tables_are_refined_at_least_sixteen_times_two_inputs_as_asked_more_not_at_all():
    _, (one,) = systems(4)
    assert plan_refinement(one, 4) == 16 and plan_refinement(one, 20) == 20
    _, (two,) = systems(4, TWO)
    assert plan_refinement(two, 4) == 4 and plan_refinement(two, 1) == 1
    _, (two_, w) = systems(4, THREE)
    assert plan_refinement(w, 4) == 0 and build_table(w, 4) is None


def test_the_table_limits_hold_at_their_edges(monkeypatch):
    # one input, r = 16: 10·16 + 1 = 161 points; the bound adds 3·160 = 480 points; each costs the 101
    # output samples plus 2 crossings per used term (2 terms): (161 + 480)·105 = 67 305
    _, (one,) = systems(4)
    monkeypatch.setattr(fast, "MAX_TABLE_POINTS", 161)
    monkeypatch.setattr(fast, "MAX_TABLE_WORK", 67_305)
    assert plan_refinement(one, 16) == 16
    monkeypatch.setattr(fast, "MAX_TABLE_WORK", 67_304)     # r = 15: 151 points, (151 + 450)·105 = 63 105
    assert plan_refinement(one, 16) == 15
    monkeypatch.setattr(fast, "MAX_TABLE_WORK", 10**9)
    monkeypatch.setattr(fast, "MAX_TABLE_POINTS", 160)
    assert plan_refinement(one, 16) == 15
    # two inputs, r = 2: 21·21 = 441 points, the bound 5·3000 = 15 000 points: (441 + 15 000)·(101 + 2·2)
    _, (two,) = systems(4, TWO)
    monkeypatch.setattr(fast, "MAX_TABLE_POINTS", 441)
    assert plan_refinement(two, 2) == 2
    monkeypatch.setattr(fast, "MAX_TABLE_POINTS", 440)
    assert plan_refinement(two, 2) == 1
    monkeypatch.setattr(fast, "MAX_TABLE_POINTS", 10**9)
    monkeypatch.setattr(fast, "MAX_TABLE_WORK", (441 + 15_000) * 105)
    assert plan_refinement(two, 2) == 2
    monkeypatch.setattr(fast, "MAX_TABLE_WORK", (441 + 15_000) * 105 - 1)
    assert plan_refinement(two, 2) == 1
    monkeypatch.setattr(fast, "MAX_TABLE_WORK", (121 + 15_000) * 105 - 1)   # not even r = 1 fits
    assert plan_refinement(two, 2) == 0 and build_table(two, 2) is None


def test_a_sugeno_table_costs_two_values_per_point(monkeypatch):
    rb = loads('''
name = "s"
type = "sugeno"
[inputs.x]
universe = [0.0, 1.0]
resolution = 11
terms.low = { shape = "trimf", params = [0.0, 0.0, 1.0] }
[outputs.y]
universe = [0.0, 1.0]
terms.k = { shape = "constant", params = [1.0] }
[[rules]]
if = { x = "low" }
then = { y = "k" }
''')
    (s,) = compile_systems(rb)
    monkeypatch.setattr(fast, "MAX_TABLE_WORK", (161 + 480) * 2)
    assert plan_refinement(s, 16) == 16
    monkeypatch.setattr(fast, "MAX_TABLE_WORK", (161 + 480) * 2 - 1)
    assert plan_refinement(s, 16) == 15


def test_a_one_input_table_and_its_bound_by_hand():
    _, (s,) = systems(4)
    table = build_table(s, 4)
    assert table.lo == (0.0,) and table.size == (161,) and table.step == pytest.approx((1 / 160,), abs=1e-15)
    grid = np.linspace(0.0, 1.0, 161)
    np.testing.assert_allclose(table.values, evaluate_many(s, [grid]), rtol=0, atol=1e-12)
    # the bound: 4/3 of the largest |exact − linear interpolation| at 1/4, 1/2, 3/4 of every cell
    probe = np.concatenate([grid[:-1] + f * np.diff(grid) for f in (0.25, 0.5, 0.75)])
    measured = np.max(np.abs(evaluate_many(s, [probe]) - np.interp(probe, grid, table.values)))
    assert measured > 0 and table.error_bound == pytest.approx(BOUND_FACTOR * measured, rel=1e-9)


def test_the_bound_points_of_a_two_input_table_are_cell_centres_and_points_inside_the_cells():
    a, b = np.linspace(0.0, 1.0, 5), np.linspace(-1.0, 1.0, 3)
    pa, pb = fast.bound_points([a, b])
    k = min(BOUND_SAMPLES, 4 * 2)                     # 8 cells, fewer than BOUND_SAMPLES
    assert pa.shape == pb.shape == (5 * k,)
    np.testing.assert_allclose(((pa[:k] - 0.0) / 0.25) % 1.0, 0.5, atol=1e-12)    # centres
    np.testing.assert_allclose(((pb[:k] + 1.0) / 1.0) % 1.0, 0.5, atol=1e-12)
    assert (pa >= 0.0).all() and (pa <= 1.0).all() and (pb >= -1.0).all() and (pb <= 1.0).all()
    assert len(set(np.round(pa[k:], 12))) > k           # the random points are not the centres
    big = [np.linspace(0, 1, 101), np.linspace(0, 1, 101)]   # 10 000 cells: BOUND_SAMPLES of them
    assert fast.bound_points(big)[0].shape == (5 * BOUND_SAMPLES,)
    (p,) = fast.bound_points([a])                    # one input: 1/4, 1/2, 3/4 of each of the 4 cells
    np.testing.assert_allclose(np.sort(p), np.sort(np.concatenate([a[:-1] + f * 0.25 for f in (0.25, 0.5, 0.75)])))


def test_a_two_input_table_is_its_grid_of_exact_values():
    _, (s,) = systems(2, TWO)
    table = build_table(s, 2)
    assert table.lo == (0.0, -1.0) and table.size == (21, 21)
    assert table.step == pytest.approx((0.05, 0.1), abs=1e-15)
    gx, gz = np.meshgrid(np.linspace(0, 1, 21), np.linspace(-1, 1, 21), indexing="ij")
    np.testing.assert_allclose(table.values, evaluate_many(s, [gx.ravel(), gz.ravel()]), rtol=0, atol=1e-12)
    assert table.error_bound > 0


def test_both_interpolations_at_the_ends_and_inside_by_hand():
    one = Table((0.0,), (0.5,), (3,), [1.0, 3.0, 7.0], 0.0)
    for x, y in [(0.0, 1.0), (0.25, 2.0), (0.5, 3.0), (0.75, 5.0), (1.0, 7.0)]:
        assert lookup(one, [x]) == pytest.approx(y, abs=1e-15)
        assert interpolate(one, [np.array([x])])[0] == pytest.approx(y, abs=1e-15)
    # 2 × 3 grid on x ∈ {0, 1}, z ∈ {0, 1, 2}: v = 1 + 2x + 10z + xz is bilinear, so interpolation is exact
    v = [1 + 2 * x + 10 * z + x * z for x in (0.0, 1.0) for z in (0.0, 1.0, 2.0)]
    two = Table((0.0, 0.0), (1.0, 1.0), (2, 3), v, 0.0)
    for x, z in [(0.0, 0.0), (1.0, 2.0), (0.5, 1.5), (0.25, 0.75), (1.0, 0.5), (0.3, 2.0)]:
        want = 1 + 2 * x + 10 * z + x * z
        assert lookup(two, [x, z]) == pytest.approx(want, abs=1e-12)
        assert interpolate(two, [np.array([x]), np.array([z])])[0] == pytest.approx(want, abs=1e-12)
    nan = Table((0.0,), (1.0,), (2,), [1.0, math.nan], 0.0)
    assert math.isnan(lookup(nan, [0.5])) and math.isnan(interpolate(nan, [np.array([0.5])])[0])


def test_the_engines_three_paths_give_the_exact_values_within_the_bound():
    rb = loads(ONE.replace("@R@", "4") + THREE)
    engine = FastEngine(rb)
    y_sys, w_sys = engine.systems
    assert engine.tables[1] is None and engine.tables[0] is not None and not engine._all_lines
    bounds = engine.error_bounds
    assert bounds["w"] == 0.0 and bounds["y"] == engine.tables[0].error_bound > 0
    for x, z, q in [(0.3, 0.2, 0.5), (-4.0, 3.0, 2.0), (0.999, -1.0, 0.0)]:
        out = engine.evaluate({"x": x, "z": z, "q": q})
        cx, cz, cq = min(max(x, 0.0), 1.0), min(max(z, -1.0), 1.0), min(max(q, 0.0), 1.0)
        assert abs(out["y"] - evaluate(y_sys, [cx, cz])[0]) <= bounds["y"] + 1e-12
        w = evaluate(w_sys, [cx, cz, cq])[0]
        assert (math.isnan(w) and math.isnan(out["w"])) or out["w"] == pytest.approx(w, abs=1e-12)
    xs, zs, qs = np.array([0.3, 2.0]), np.array([0.2, -0.5]), np.array([0.5, 0.5])
    out = engine.evaluate({"x": xs, "z": zs, "q": qs})
    exact = evaluate_many(y_sys, [np.clip(xs, 0, 1), zs])
    assert out["y"].shape == (2,) and (np.abs(out["y"] - exact) <= bounds["y"] + 1e-12).all()
    np.testing.assert_allclose(out["w"], evaluate_many(w_sys, [np.clip(xs, 0, 1), zs, qs]), atol=1e-12)
    # no tables at all: every value exact
    plain = FastEngine(rb, tables=False)
    assert plain.tables == [None, None] and plain.error_bounds == {"y": 0.0, "w": 0.0}
    assert plain.evaluate({"x": 0.3, "z": 0.2, "q": 0.5})["y"] == pytest.approx(evaluate(y_sys, [0.3, 0.2])[0], abs=1e-12)


def test_the_single_input_line_clips_interpolates_and_falls_back_to_exact_where_no_rule_fired():
    # only "x high" → y: at x = 0 no rule fires (NaN); the cell [0, 1/160] has a NaN corner: exact there
    rb = loads(ONE.replace("@R@", "4").replace('[[rules]]\nif = { x = "low" }\nthen = { y = "small" }\n', ""))
    engine = FastEngine(rb)
    (s,) = engine.systems
    assert engine._all_lines and engine.tables[0].size == (161,)
    grid = np.linspace(0.0, 1.0, 161)
    for x in [0.0, 0.5 / 160, 0.3, 0.30001, 1.0, 7.0, -2.0]:
        got = engine.evaluate({"x": x})["y"]
        cx = min(max(x, 0.0), 1.0)
        want = evaluate(s, [cx])[0]
        if math.isnan(want):
            assert math.isnan(got)
        elif cx <= 1 / 160:
            assert got == pytest.approx(want, abs=1e-12)            # the NaN-cornered cell: exact
        else:
            assert got == pytest.approx(float(np.interp(cx, grid, engine.tables[0].values)), abs=1e-12)
    arr = engine.evaluate({"x": np.array([0.0, 0.5 / 160, 0.3, 1.0])})["y"]
    assert math.isnan(arr[0]) and arr[1] == pytest.approx(evaluate(s, [0.5 / 160])[0], abs=1e-12)
    assert arr[2] == pytest.approx(float(np.interp(0.3, grid, engine.tables[0].values)), abs=1e-12)
    # a table passed in is used as it is
    again = FastEngine(rb, tables=engine.tables)
    assert again.tables is engine.tables and again.evaluate({"x": 0.3}) == engine.evaluate({"x": 0.3})


def test_interpolation_off_zero_and_on_curved_data_by_hand():
    # 1-D table from x = 2 in steps of 0.5: values 1, 3, 7 (not a straight line)
    one = Table((2.0,), (0.5,), (3,), [1.0, 3.0, 7.0], 0.0)
    for x, y in [(2.0, 1.0), (2.25, 2.0), (2.75, 5.0), (3.0, 7.0)]:
        assert lookup(one, [x]) == pytest.approx(y, abs=1e-12)
        assert interpolate(one, [np.array([x])])[0] == pytest.approx(y, abs=1e-12)
    # 3 × 3 grid from (2, -1) in steps (1, 0.5) holding v[i][j] = (i + 1)·(j + 1)² (curved in both axes):
    # bilinear interpolation from the four corners of the point's cell, by hand
    v = [[(i + 1) * (j + 1) ** 2 for j in range(3)] for i in range(3)]
    two = Table((2.0, -1.0), (1.0, 0.5), (3, 3), [float(x) for row in v for x in row], 0.0)
    for x, z in [(2.25, -0.75), (2.5, -0.25), (3.75, -0.1), (3.2, 0.0), (2.0, -1.0), (4.0, 0.0), (2.9, -0.6)]:
        p, q = (x - 2.0) / 1.0, (z + 1.0) / 0.5
        i, j = min(int(p), 1), min(int(q), 1)
        f, g = p - i, q - j
        want = (v[i][j] * (1 - f) * (1 - g) + v[i][j + 1] * (1 - f) * g + v[i + 1][j] * f * (1 - g)
                + v[i + 1][j + 1] * f * g)
        assert lookup(two, [x, z]) == pytest.approx(want, abs=1e-12), (x, z)
        assert interpolate(two, [np.array([x]), np.array([z])])[0] == pytest.approx(want, abs=1e-12), (x, z)


def test_bound_points_cover_a_one_cell_axis_and_random_offsets_differ():
    a, b = np.array([0.0, 1.0]), np.linspace(0.0, 1.0, 5)       # one cell along a, four along b
    pa, pb = fast.bound_points([a, b])
    k = 4
    assert pa.shape == (5 * k,) and (pa[:k] == 0.5).all()
    offsets = pa[k:]                                           # lo = 0, width = 1: the offsets themselves
    assert (offsets >= 0).all() and (offsets <= 1).all() and len(set(np.round(offsets, 12))) == 4 * k
    # the same axes give the same points (a fixed seed: a table's bound is reproducible)
    again = fast.bound_points([a, b])
    assert all((x == y).all() for x, y in zip((pa, pb), again))


def test_a_table_with_no_rule_points_has_a_finite_bound_and_one_that_never_fires_a_zero_bound():
    rb = loads(ONE.replace("@R@", "4").replace('[[rules]]\nif = { x = "low" }\nthen = { y = "small" }\n', ""))
    engine = FastEngine(rb)                                    # x = 0: no rule fires (NaN points)
    assert np.isnan(engine.tables[0].values[0]) and 0 < engine.error_bounds["y"] < math.inf
    never = loads(ONE.replace("@R@", "4").replace('label = "up"', 'label = "up"\nweight = 0.0')
                  .replace('[[rules]]\nif = { x = "low" }\nthen = { y = "small" }\n', ""))
    engine = FastEngine(never)
    assert np.isnan(engine.tables[0].values).all() and engine.error_bounds == {"y": 0.0}


def test_the_general_path_returns_the_tables_value_and_explain_the_activations():
    rb = loads(ONE.replace("@R@", "4") + THREE)
    engine = FastEngine(rb)
    table = engine.tables[0]
    assert engine.evaluate({"x": 0.33, "z": 0.21, "q": 0.5})["y"] == lookup(table, [0.33, 0.21])
    xs, zs, qs = np.array([[0.33, -1.0], [0.5, 0.9]]), np.array([[0.21, 0.3], [-3.0, 0.0]]), np.full((2, 2), 0.5)
    out = engine.evaluate({"x": xs, "z": zs, "q": qs})
    assert out["y"].shape == (2, 2) and out["w"].shape == (2, 2)
    want = interpolate(table, [np.clip(xs, 0, 1).ravel(), np.clip(zs, -1, 1).ravel()]).reshape(2, 2)
    np.testing.assert_array_equal(out["y"], want)
    crisp, acts = engine.explain({"x": 0.3, "z": 0.2, "q": 0.5})["y"]
    assert acts == pytest.approx({"rule_1": 0.7, "up": 0.3, "rule_3": 0.6})
    assert crisp == pytest.approx(evaluate(engine.systems[0], [0.3, 0.2])[0], abs=1e-12)


def test_a_one_input_system_without_a_table_and_an_output_no_rule_names():
    rb = loads(ONE.replace("@R@", "4") + '''
[outputs.w]
universe = [0.0, 1.0]
terms.on = { shape = "trimf", params = [0.0, 1.0, 1.0] }
''')
    engine = FastEngine(rb, tables=False)
    out = engine.evaluate({"x": np.array([0.0, 0.3, 1.0])})
    np.testing.assert_allclose(out["y"], evaluate_many(engine.systems[0], [np.array([0.0, 0.3, 1.0])]), atol=1e-12)
    assert out["w"].shape == (3,) and np.isnan(out["w"]).all()
