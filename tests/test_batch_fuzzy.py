"""The fuzzy evaluations the batch uses give, at each of B points, bit for bit what the one-point
path gives (independent truth: the engines' own one-point code, itself tested against
scikit-fuzzy in tests/test_fuzzy_*.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT
from workbench.batch.fuzzy_table import TableEvaluator
from workbench.fuzzy.defuzzify import DEFUZZIFIERS
from workbench.fuzzy.engines import make_engine
from workbench.fuzzy.inference import compile_systems, values_and_activations
from workbench.fuzzy.io import load

RULEBASES = sorted(p for p in (ROOT / "rulebases").rglob("*.toml"))


def _points(rb, n, seed=0):
    """Points inside and outside the universes (clipping), and on the universe edges."""
    rng = np.random.default_rng(seed)
    out = {}
    for name, var in rb.inputs.items():
        lo, hi = var.universe
        x = rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), n)
        x[:4] = (lo, hi, lo - 1.0, hi + 1.0)
        out[name] = x
    return out


@pytest.mark.parametrize("path", RULEBASES, ids=lambda p: str(Path(p).relative_to(ROOT)))
def test_exact_inference_at_b_points_equals_one_point_bit_for_bit(path):
    rb = load(path)
    pts = _points(rb, 40)
    for s in compile_systems(rb):
        xs = [pts[n] for n in s.inputs]
        many = values_and_activations(s, xs)[0]
        one = np.array([values_and_activations(s, [np.array([x[i]]) for x in xs])[0][0] for i in range(40)])
        np.testing.assert_array_equal(many, one, err_msg=f"{path.name}: {s.output}")


@pytest.mark.parametrize("name", sorted(DEFUZZIFIERS))
def test_every_defuzzifier_at_b_points_equals_one_point(name):
    rng = np.random.default_rng(3)
    x = np.linspace(-1.0, 1.0, 101)
    mf = np.array([np.clip(1.0 - np.abs(x - c) / 0.6, 0.0, 1.0) for c in (-0.6, 0.0, 0.6)])
    c = rng.random((30, 3)) * (rng.random((30, 3)) > 0.3)
    many = DEFUZZIFIERS[name](x, mf, c, "min")
    one = np.array([DEFUZZIFIERS[name](x, mf, c[i:i + 1], "min")[0] for i in range(30)])
    np.testing.assert_array_equal(many, one)


@pytest.mark.parametrize("path", [ROOT / "rulebases" / "paper.toml", ROOT / "rulebases" / "coupled.toml",
                                  ROOT / "rulebases" / "examples" / "tipping.toml"])
def test_table_evaluator_equals_the_fast_engines_one_point_path(path):
    """One- and two-input tables, inside and outside the universes, NaN cells evaluated exactly."""
    rb = load(path)
    engine = make_engine(rb, "fast", str(path))
    pts = _points(rb, 200, seed=1)
    many = TableEvaluator(engine).evaluate(pts)
    for i in range(200):
        one = engine.evaluate({n: float(v[i]) for n, v in pts.items()})
        for out, y in one.items():
            assert (many[out][i] == y) or (np.isnan(y) and np.isnan(many[out][i])), (out, i)
