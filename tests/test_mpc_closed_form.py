"""The closed-form optimum equals independent solutions of the same finite-horizon problem."""

from __future__ import annotations

import numpy as np
import pytest

from tests.mpc_reference import cost, lstsq_gain, lstsq_solution, prediction_by_simulation
from workbench.mpc.closed_form import decay_powers, hessian_and_gradient, horizon_gain, stacked_prediction
from workbench.mpc.discrete import discretise
from workbench.mpc.model import python_control_matrices
from workbench.mpc.optimal import solve_optimal

Q = np.diag([1.0, 40.0, 0.1])
R = np.diag([1e-3, 1e-3])
A_R = 0.65 * np.eye(3)


def segment(rng: np.random.Generator, h: int) -> tuple[np.ndarray, np.ndarray]:
    """Random future reference speeds, sometimes through a stop (v_r = ω_r = 0)."""
    v = rng.uniform(-0.5, 0.5, h)
    w = rng.uniform(-4.0, 4.0, h)
    if rng.random() < 0.3:
        v[h // 2], w[h // 2] = 0.0, 0.0
    return v, w


@pytest.mark.parametrize("h", [1, 2, 4, 8, 16])
@pytest.mark.parametrize("method", ["euler", "zoh", "tustin"])
@pytest.mark.parametrize("seed", range(4))
def test_closed_form_equals_least_squares(h: int, method: str, seed: int) -> None:
    """U* = L e(k) matches a generic least-squares solve of the stacked problem (python-control matrices)."""
    rng = np.random.default_rng(100 * h + seed)
    v, w = segment(rng, h)
    a, b = python_control_matrices(v, w, 0.1, method)
    e = rng.normal(scale=[0.3, 0.3, 1.0])
    a_fast, b_fast = discretise(v, w, 0.1, method)
    u = horizon_gain(a_fast, b_fast, Q, R, decay_powers(A_R, h)) @ e
    ref = lstsq_solution(a, b, Q, R, A_R, e)
    # two double-precision solves of one problem whose Hessian has a condition number of at most
    # 7.6e3 on these cases (h up to 16, R = 1e-3·I): ~1e-12 relative expected (measured 1.1e-13);
    # 1e-9 leaves a margin of 1000 for other BLAS builds
    assert np.abs(u - ref).max() <= 1e-9 * max(1.0, np.abs(ref).max())


@pytest.mark.parametrize("seed", range(3))
def test_closed_form_equals_least_squares_general_weights(seed: int) -> None:
    """Also with full (non-diagonal) Q, R, A_r and a singular PSD Q."""
    rng = np.random.default_rng(seed)
    h = 5
    m = rng.normal(size=(3, 3))
    q = m @ np.diag([1.0, 1.0, 0.0]) @ m.T               # PSD, rank 2
    n = rng.normal(size=(2, 2))
    r = n @ n.T + 0.1 * np.eye(2)
    a_r = 0.3 * rng.normal(size=(3, 3))
    v, w = segment(rng, h)
    a, b = discretise(v, w, 0.1, "euler")
    e = rng.normal(size=3)
    u = horizon_gain(a, b, q, r, decay_powers(a_r, h)) @ e
    # as above (condition number ≤ 7 here, measured agreement 1e-15); 1e-8 is the same margin as np.allclose's default
    assert np.allclose(u, lstsq_solution(a, b, q, r, a_r, e), rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("h", [2, 4])
@pytest.mark.parametrize("seed", range(2))
def test_closed_form_equals_control_optimal(h: int, seed: int) -> None:
    """control.optimal.solve_ocp on the same time-varying problem finds the same U*."""
    rng = np.random.default_rng(7 + seed)
    v, w = segment(rng, h)
    a, b = discretise(v, w, 0.1, "euler")
    e = rng.normal(scale=[0.1, 0.1, 0.3])
    u = horizon_gain(a, b, Q, R, decay_powers(A_R, h)) @ e
    ref = solve_optimal(a, b, Q, R, A_R, e, 0.1).ravel()
    # SLSQP stops at ftol = 1e-14 on the cost; a cost error δJ moves U by ~√(δJ/λ_min(H)) with
    # λ_min ~ 1e-3 (R), i.e. ~3e-6 (measured 5e-7): 1e-4 is the solver's accuracy with a margin, not ours
    assert np.abs(u - ref).max() <= 1e-4 * max(1.0, np.abs(ref).max())


def test_stacked_prediction_is_the_models_unit_responses() -> None:
    """F and G equal the responses of the time-varying model to unit errors and unit moves, built
    by running the model forward (tests/mpc_reference.py); the arithmetic is the same products in
    another order, so they agree to rounding (1e-14 on entries of order 1)."""
    rng = np.random.default_rng(11)
    for h in (1, 3, 6):
        v, w = segment(rng, h)
        a, b = python_control_matrices(v, w, 0.1, "zoh")
        f, g = stacked_prediction(a, b)
        f_ref, g_ref = prediction_by_simulation(a, b)
        assert np.abs(f - f_ref).max() < 1e-14 and np.abs(g - g_ref).max() < 1e-14


def test_hessian_and_gradient_are_the_derivatives_of_the_cost() -> None:
    """The QP's cost is J(U) = Uᵀ H U − 2 cᵀ U + const. H and c are compared with central differences
    of J computed by running the model forward (tests/mpc_reference.cost), which share nothing
    with closed_form.py: for a quadratic, c = −(J(δeᵢ) − J(−δeᵢ))/(4δ) and
    H_ij = (J(δeᵢ+δeⱼ) − J(δeᵢ−δeⱼ) − J(−δeᵢ+δeⱼ) + J(−δeᵢ−δeⱼ))/(8δ²) hold exactly, so the only
    error is rounding of J (|J| ≲ 10 at δ = 1: ~1e-15, bound 1e-11)."""
    rng = np.random.default_rng(3)
    h = 6
    v, w = segment(rng, h)
    a, b = python_control_matrices(v, w, 0.1, "zoh")
    e = rng.normal(size=3)
    hess, grad = hessian_and_gradient(a, b, Q, R, decay_powers(A_R, h), e)

    def j(u: np.ndarray) -> float:
        return cost(a, b, Q, R, A_R, e, u)

    unit = np.eye(2 * h)
    c = np.array([-(j(unit[i]) - j(-unit[i])) / 4.0 for i in range(2 * h)])
    hh = np.array([[(j(unit[i] + unit[k]) - j(unit[i] - unit[k]) - j(-unit[i] + unit[k]) + j(-unit[i] - unit[k])) / 8.0
                    for k in range(2 * h)] for i in range(2 * h)])
    assert np.abs(hess - hh).max() < 1e-11 and np.abs(grad - c).max() < 1e-11
    # and its minimiser H⁻¹c is the least-squares optimum of the same problem
    assert np.allclose(np.linalg.solve(hess, grad), lstsq_solution(a, b, Q, R, A_R, e), rtol=1e-9, atol=1e-12)


def test_a_r_is_used() -> None:
    """The desired decay enters the law (a public port that drops F_r behaves as A_r = 0): with
    A_r = 0.65·I and with A_r = 0 the gain is the independent least-squares one of that A_r, and
    the two differ by a sizeable part of the gain (measured 30 % of its largest entry; 10 % asked)."""
    a, b = discretise(np.full(4, 0.3), np.full(4, 0.5), 0.1)
    l_065 = horizon_gain(a, b, Q, R, decay_powers(A_R, 4))
    l_0 = horizon_gain(a, b, Q, R, decay_powers(0.0 * A_R, 4))
    assert np.allclose(l_065, lstsq_gain(a, b, Q, R, A_R), rtol=1e-9, atol=1e-9)
    assert np.allclose(l_0, lstsq_gain(a, b, Q, R, 0.0 * A_R), rtol=1e-9, atol=1e-9)
    assert np.abs(l_065 - l_0).max() > 0.1 * np.abs(l_0).max()
