"""The closed-form optimum equals independent solutions of the same finite-horizon problem."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.mpc.closed_form import decay_powers, hessian_and_gradient, horizon_gain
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


def psd_sqrt(m: np.ndarray) -> np.ndarray:
    """Symmetric square root of a PSD matrix (eigen-decomposition; singular allowed)."""
    lam, vec = np.linalg.eigh(m)
    return vec @ np.diag(np.sqrt(np.clip(lam, 0.0, None))) @ vec.T


def lstsq_solution(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, a_r: np.ndarray, e: np.ndarray) -> np.ndarray:
    """U* by a generic least-squares solve, the prediction stacked by simulating unit responses.

    Independent of :mod:`workbench.mpc.closed_form`: the columns of F and G are trajectories of
    the time-varying model from unit initial errors and unit input pulses.
    """
    h = a.shape[0]

    def simulate(e0: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, out = e0.copy(), []
        for i in range(h):
            x = a[i] @ x + b[i] @ u[i]
            out.append(x)
        return np.concatenate(out)

    zero_u = np.zeros((h, 2))
    f = np.column_stack([simulate(np.eye(3)[j], zero_u) for j in range(3)])
    g = np.column_stack([simulate(np.zeros(3), np.eye(2 * h)[j].reshape(h, 2)) for j in range(2 * h)])
    e_r = np.concatenate([np.linalg.matrix_power(a_r, i) @ e for i in range(1, h + 1)])
    qs, rs = psd_sqrt(q), psd_sqrt(r)
    qbar, rbar = np.kron(np.eye(h), qs), np.kron(np.eye(h), rs)
    lhs = np.vstack((qbar @ g, rbar))
    rhs = np.concatenate((qbar @ (e_r - f @ e), np.zeros(2 * h)))
    return np.linalg.lstsq(lhs, rhs, rcond=None)[0]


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
    assert np.abs(u - ref).max() <= 1e-4 * max(1.0, np.abs(ref).max())


def test_hessian_and_gradient_give_the_closed_form() -> None:
    """H⁻¹c (the QP's unconstrained optimum) is the closed form's U*."""
    rng = np.random.default_rng(3)
    v, w = segment(rng, 6)
    a, b = discretise(v, w, 0.1, "zoh")
    e = rng.normal(size=3)
    hess, grad = hessian_and_gradient(a, b, Q, R, decay_powers(A_R, 6), e)
    assert np.allclose(np.linalg.solve(hess, grad), horizon_gain(a, b, Q, R, decay_powers(A_R, 6)) @ e, atol=1e-12)


def test_a_r_is_used() -> None:
    """The desired decay enters the law (a public port that drops F_r behaves as A_r = 0)."""
    a, b = discretise(np.full(4, 0.3), np.full(4, 0.5), 0.1)
    l_065 = horizon_gain(a, b, Q, R, decay_powers(A_R, 4))
    l_0 = horizon_gain(a, b, Q, R, decay_powers(0.0 * A_R, 4))
    assert np.abs(l_065 - l_0).max() > 1.0
