"""The fast engine's one-point paths at the edges the hand tests did not reach (survivors of the
fuzzy_fast mutation run of 15 Dec 2026): the first cell of a two-input table, against SciPy's
bilinear RegularGridInterpolator, and a one-input table whose universe does not start at 0,
against the exact engine within the table's bound."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from workbench.fuzzy.exact import ExactEngine
from workbench.fuzzy.fast import FastEngine, Table, lookup
from workbench.fuzzy.io import load
from tests.conftest import ROOT


def test_two_input_lookup_in_the_first_and_last_cells_is_scipys_bilinear_value():
    rng = np.random.default_rng(3)
    a0, a1 = np.linspace(-1.0, 2.0, 5), np.linspace(0.5, 1.5, 4)
    values = rng.normal(size=(5, 4))                      # no cell is linear: extrapolating from a neighbour shows
    table = Table((-1.0, 0.5), (0.75, 1.0 / 3.0), (5, 4), values.ravel().tolist(), 0.0)
    ref = RegularGridInterpolator((a0, a1), values, method="linear")
    for x in [(-1.0, 0.5), (-0.9, 0.6), (-0.3, 1.4), (1.9, 0.55), (2.0, 1.5), (0.1, 0.9)]:
        assert lookup(table, x) == pytest.approx(float(np.ravel(ref(np.array(x)))[0]), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("heading", [-3.0, -1.2, -0.05, 0.0, 0.4, 2.9])
def test_a_universe_starting_below_zero_is_looked_up_from_its_own_start(heading: float):
    # paper.toml's ω reads heading_error on [-π, π]: its table's first point is -π, not 0
    rb = load(ROOT / "rulebases" / "paper.toml")
    fast, exact = FastEngine(rb), ExactEngine(rb)
    values = {"range_error": 0.3, "heading_error": heading}
    got, want = fast.evaluate(values)["omega"], exact.evaluate(values)["omega"]
    assert abs(got - want) <= fast.error_bounds["omega"] + 1e-12
