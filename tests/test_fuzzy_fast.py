"""The fast engine's tables against independent truth (issue 12 item 5): table points are the
exact values; both interpolations (the one-point hot path and the array path) equal SciPy's
RegularGridInterpolator on the same table; the published bound is recomputed here without the
engine's interpolation; and the build stays within its documented limits."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from workbench.fuzzy.exact import ExactEngine
from workbench.fuzzy.fast import (BOUND_FACTOR, MAX_TABLE_POINTS, MAX_TABLE_WORK, FastEngine, interpolate, lookup,
                                  plan_refinement)
from workbench.fuzzy.inference import compile_systems, values_and_activations
from workbench.fuzzy.io import load, loads

ROOT = Path(__file__).resolve().parents[1]
CASES = [("paper.toml", "v"), ("paper.toml", "omega"), ("coupled.toml", "v"), ("examples/tipper.toml", "tip")]


def table_of(name: str, output: str):
    engine = FastEngine(load(ROOT / "rulebases" / name))
    k = [s.output for s in engine.systems].index(output)
    return engine, engine.systems[k], engine.tables[k]


def axes_of(table, system) -> list[np.ndarray]:
    """The points the table was evaluated at: ``size`` points from each universe's start to its end."""
    return [np.linspace(u[0], u[-1], n) for u, n in zip(system.in_universe, table.size)]


def model_axes(table) -> list[np.ndarray]:
    """The uniform grid the table's own parameters (lo, step) describe, which interpolation uses
    (within 1e-12 of the points above)."""
    return [lo + st * np.arange(n) for lo, st, n in zip(table.lo, table.step, table.size)]


@pytest.mark.parametrize("name, output", CASES)
def test_table_points_are_the_exact_values(name: str, output: str) -> None:
    _, system, table = table_of(name, output)
    axes = axes_of(table, system)
    mesh = np.meshgrid(*axes, indexing="ij")
    exact = values_and_activations(system, [m.ravel() for m in mesh])[0]
    np.testing.assert_array_equal(np.isnan(exact), np.isnan(table.values))
    ok = ~np.isnan(exact)
    np.testing.assert_allclose(np.asarray(table.values)[ok], exact[ok], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name, output", CASES)
def test_both_interpolations_equal_scipy_on_the_same_table(name: str, output: str) -> None:
    _, system, table = table_of(name, output)
    axes = model_axes(table)
    grid = np.asarray(table.values).reshape(table.size)
    reference = RegularGridInterpolator(axes, grid, method="linear")
    rng = np.random.default_rng(11)
    pts = np.column_stack([rng.uniform(a[0], a[-1], 3000) for a in axes])
    pts = np.vstack([pts, np.column_stack([a[rng.integers(0, len(a), 50)] for a in axes])])   # nodes too
    expected = reference(pts)
    ok = np.isfinite(expected)
    vector = interpolate(table, list(pts.T))
    scalar = np.array([lookup(table, list(p)) for p in pts])
    np.testing.assert_allclose(vector[ok], expected[ok], rtol=0, atol=1e-12)
    np.testing.assert_allclose(scalar[ok], expected[ok], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name, output", CASES)
def test_published_bound_recomputed_without_the_engine(name: str, output: str) -> None:
    """The bound is BOUND_FACTOR x max |exact - interpolated| at 1/4, 1/2, 3/4 of every cell (one
    input); recomputed here with NumPy's interp / SciPy, not the engine's interpolation. For two
    inputs (cells sampled at random) fresh points are checked against it instead."""
    engine, system, table = table_of(name, output)
    axes = axes_of(table, system)
    if len(axes) == 1:
        a = axes[0]
        pts = np.concatenate([a[:-1] + f * np.diff(a) for f in (0.25, 0.5, 0.75)])
        exact = values_and_activations(system, [pts])[0]
        approx = np.interp(pts, model_axes(table)[0], np.asarray(table.values))
        ok = np.isfinite(exact) & np.isfinite(approx)
        # differences of values near 10: NumPy's interp rounds differently by ~1e-15
        assert math.isclose(table.error_bound, BOUND_FACTOR * np.max(np.abs(exact[ok] - approx[ok])), rel_tol=0, abs_tol=1e-12)
    rng = np.random.default_rng(12)
    fresh = {n: rng.uniform(lo, hi, 4000) for n, (lo, hi) in zip(system.inputs, system.bounds)}
    full = {n: fresh.get(n, np.zeros(4000)) for n in engine.rulebase.inputs}
    a, b = engine.evaluate(full)[output], ExactEngine(engine.rulebase).evaluate(full)[output]
    assert np.max(np.abs(a - b)) <= table.error_bound + 1e-12


def test_a_cell_with_a_no_rule_corner_is_evaluated_exactly() -> None:
    text = (ROOT / "rulebases" / "paper.toml").read_text().replace(
        'terms.VBF = { shape = "trapmf", params = [0.1, 0.2, 1.0, 1.0] }', 'terms.VBF = { shape = "trapmf", params = [0.9, 0.95, 1.0, 1.0] }')
    rb = loads(text, "holey.toml")
    fast, exact = FastEngine(rb), ExactEngine(rb)
    x = np.linspace(0.19, 0.91, 500)
    got, want = fast.evaluate({"range_error": x, "heading_error": 0 * x})["v"], exact.evaluate({"range_error": x, "heading_error": 0 * x})["v"]
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    one = [fast.evaluate({"range_error": float(v), "heading_error": 0.0})["v"] for v in x]
    np.testing.assert_array_equal(np.isnan(one), np.isnan(want))


def test_large_resolution_and_refinement_stay_within_the_build_limits() -> None:
    """Issue 10: resolution 20001 with lookup_refinement 64 no longer builds a runaway table: the
    plan keeps every table under MAX_TABLE_POINTS and MAX_TABLE_WORK (or builds none)."""
    text = (ROOT / "rulebases" / "coupled.toml").read_text().replace("resolution = 101", "resolution = 20001").replace(
        "lookup_refinement = 2", "lookup_refinement = 64")
    rb = loads(text, "big.toml")
    for system in compile_systems(rb):
        r = plan_refinement(system, 64)
        if r:
            points = math.prod((len(u) - 1) * r + 1 for u in system.in_universe)
            assert points <= MAX_TABLE_POINTS
            assert points * (len(system.out_universe) + 2 * len(system.used)) <= MAX_TABLE_WORK
    assert [plan_refinement(s, 64) for s in compile_systems(rb)] == [0, 0]
    y = ExactEngine(rb).evaluate({"range_error": 0.3, "heading_error": 0.2})
    assert all(math.isfinite(v) for v in y.values())
