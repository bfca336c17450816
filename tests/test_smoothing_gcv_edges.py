"""GCV's parabola refinement at the edges of its trial grid, on grids chosen here: the best λ at the
second trial λ or the second last one is still refined (it has two neighbours), and so is a best λ
whose neighbours are usable while the λ two steps away is not (dof < 1), on a rising and on a
falling grid.

Independent truth: log GCV from the dense hat matrix S = B (BᵀB + λΩ)⁻¹ Bᵀ of
tests/test_smoothing_exact.py (SciPy's design matrix, Ω by Gauss–Legendre: nothing shared with the
banded code), and the documented refinement, the vertex of the parabola through the best grid point
and its two neighbours (equal steps in log10 λ). The tolerance, 1e-6 decades, allows for rounding
(the two GCVs agree to ~1e-12); the refinement moves λ by 0.05 decades or more in every case here,
so an unrefined grid point is far outside it."""

from __future__ import annotations

import numpy as np
import pytest

from tests.test_smoothing_exact import _dense_gcv_log, _lambda0, _noisy, _system
from workbench import smoothing as S


@pytest.mark.parametrize(("steps", "best", "unusable"), [
    ([2.0, 3.0, 4.0, 5.0, 6.0], 1, None),       # best at the second trial λ
    ([0.0, 1.0, 2.0, 3.0, 4.0], 3, None),       # best at the second last
    ([-3.5, 0.0, 3.5, 7.0], 2, 0),              # the λ two below the best leaves dof < 1
    ([7.0, 3.5, 0.0, -3.5], 1, 3),              # the same on a falling grid: two above the best
], ids=["second", "second-last", "two-below-unusable", "two-above-unusable"])
def test_the_best_trial_lambda_is_refined_whenever_it_and_its_two_neighbours_are_usable(steps, best, unusable):
    t, y = _noisy(80, 0.05, 0)                     # GCV's minimum near λ₀·10^3.5 for these points
    grid = np.log10(_lambda0(t)) + np.array(steps)
    score = _dense_gcv_log(t, y)
    values = np.array([score(10.0 ** x) for x in grid])
    assert int(np.argmin(values)) == best
    assert np.isfinite(values[best - 1:best + 2]).all()
    if unusable is not None:
        assert not np.isfinite(values[unusable])    # n − tr S < 1 there
    s0, s1, s2 = values[best - 1:best + 2]
    vertex = grid[best] + 0.5 * (grid[best + 1] - grid[best]) * (s0 - s2) / (s0 - 2.0 * s1 + s2)
    assert abs(vertex - grid[best]) > 0.05         # refined and unrefined are told apart

    basis, gram, omega = _system(t)
    cols = y[:, None]
    lam = S._gcv_lambda(basis, cols, gram, omega, np.asarray(basis.T @ cols), 10.0 ** grid)
    assert np.log10(lam[0]) == pytest.approx(vertex, abs=1e-6)
