"""The linear-time smoothing spline of CSV trajectories against SciPy's make_smoothing_spline
(same criterion), dense linear algebra (its banded pieces) and closed forms (a circle)."""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import BSpline, make_smoothing_spline
from scipy.linalg import cholesky_banded

from workbench import smoothing as S


def _noisy(n, sigma, seed=0):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 10.0, n))
    t = t + np.arange(n) * 1e-9                       # strictly increasing
    return t, np.sin(t) + sigma * rng.standard_normal(n)


def _dense(ab):
    m = ab.shape[1]
    a = np.zeros((m, m))
    for d in range(S._BAND + 1):
        for j in range(d, m):
            a[j - d, j] = a[j, j - d] = ab[S._BAND - d, j]
    return a


@pytest.mark.parametrize("lam", [1e-6, 1e-3, 1e-1, 10.0])
def test_fixed_penalty_is_scipys_smoothing_spline(lam):
    """Knots at every point: the same minimiser of Σ(y − f)² + λ∫f''², so the same spline."""
    t, y = _noisy(200, 0.05)
    ours, lams = S.smoothing_spline(t, y, lam)
    ref = make_smoothing_spline(t, y, lam=lam)
    assert lams.tolist() == [lam]
    assert ours(t) == pytest.approx(ref(t), abs=1e-7)
    assert ours.derivative(2)(t) == pytest.approx(ref.derivative(2)(t), abs=1e-5)


@pytest.mark.parametrize("seed, sigma", [(0, 0.05), (1, 0.01), (2, 0.2)])
def test_gcv_choice_fits_like_scipys(seed, sigma):
    """Both minimise GCV (SciPy continuously, ours on a grid refined by a parabola): the fitted
    curves differ by a small fraction of the noise."""
    t, y = _noisy(300, sigma, seed)
    ours, _ = S.smoothing_spline(t, y)
    ref = make_smoothing_spline(t, y)
    assert np.max(np.abs(ours(t) - ref(t))) < 0.3 * sigma


def test_penalty_is_the_integral_of_second_derivative_products():
    t = np.array([0.0, 0.3, 1.0, 1.2, 2.0, 3.5])
    knots = S._knots(t)
    m = len(knots) - 4
    omega = _dense(S._penalty(knots, m))
    basis = [BSpline(knots, np.eye(m)[i], 3).derivative(2) for i in range(m)]
    for i in range(m):
        for j in range(m):
            exact = sum(quad(lambda x: basis[i](x) * basis[j](x), a, b)[0] for a, b in zip(t[:-1], t[1:]))
            assert omega[i, j] == pytest.approx(exact, abs=1e-9)


def test_trace_is_that_of_the_dense_inverse():
    t, y = _noisy(40, 0.1)
    knots = S._knots(t)
    m = len(knots) - 4
    basis = BSpline.design_matrix(t, knots, 3)
    gram, omega = S._banded(basis.T @ basis, m), S._penalty(knots, m)
    lams = np.array([1e-4, 1e-2, 1.0])
    factors = np.stack([cholesky_banded(gram + lam * omega) for lam in lams])
    dense = [np.trace(np.linalg.solve(_dense(gram) + lam * _dense(omega), _dense(gram))) for lam in lams]
    assert S._trace(factors, gram) == pytest.approx(dense, rel=1e-9)


def test_lines_are_never_smoothed_and_many_points_share_knots():
    t = np.linspace(0.0, 100.0, 3 * S.MAX_KNOTS)
    y = np.c_[2.0 * t - 1.0, -0.5 * t]
    spline, _ = S.smoothing_spline(t, y)
    assert len(spline.t) - 4 == S.MAX_KNOTS + 2            # cubic basis on MAX_KNOTS breakpoints
    assert spline(t) == pytest.approx(y, abs=1e-6)


def test_a_densely_sampled_noisy_circle_gives_its_speed_and_turn_rate():
    """x = cos(ωt), y = sin(ωt) with 1 mm noise, 50 000 samples: S = ω, Ω = ω (closed form)."""
    w = 0.4
    t = np.linspace(0.0, 20.0, 50_000)
    rng = np.random.default_rng(3)
    xy = np.c_[np.cos(w * t), np.sin(w * t)] + 1e-3 * rng.standard_normal((len(t), 2))
    spline, _ = S.smoothing_spline(t, xy)
    inner = slice(5000, 45000)
    d1, d2 = spline.derivative(1)(t[inner]), spline.derivative(2)(t[inner])
    speed = np.hypot(d1[:, 0], d1[:, 1])
    turn = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed ** 2
    assert np.median(np.abs(speed - w)) < 2e-3 and np.median(np.abs(turn - w)) < 2e-2
