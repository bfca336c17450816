"""The fast discretisation equals python-control's ``sample_system`` of the error model."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.mpc.discrete import DISCRETISATIONS, discretise
from workbench.mpc.model import SAMPLE_METHODS, continuous_model, python_control_matrices, sampled_model
from workbench.mpc.settings import MPCSettings


def operating_points(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Random (v_r, ω_r) with the special cases v_r = 0, ω_r = 0, both 0 and tiny values."""
    rng = np.random.default_rng(seed)
    v = rng.uniform(-0.6, 0.6, 40)
    w = rng.uniform(-14.0, 14.0, 40)
    v[:4], w[:4] = [0.0, 0.3, 0.0, -0.2], [1.5, 0.0, 0.0, -0.0]
    v[4:8], w[4:8] = [1e-9, 0.2, 7e-5, -1e-12], [2.0, 1e-9, 0.0, 1e-7]
    w[8:12] = [1e-3, -0.05, 0.099 / 0.1, 0.101 / 0.1]       # around the series/closed-form switch at ω·Ts = 0.1
    return v, w


@pytest.mark.parametrize("method", sorted(DISCRETISATIONS))
@pytest.mark.parametrize("ts", [0.1, 0.033, 0.5])
@pytest.mark.parametrize("seed", [0, 1])
def test_fast_path_equals_python_control(method: str, ts: float, seed: int) -> None:
    """A and B of the fast path match control.sample_system to 1e-12 at random operating points."""
    v, w = operating_points(seed)
    a_fast, b_fast = discretise(v, w, ts, method)
    a_pc, b_pc = python_control_matrices(v, w, ts, method)
    assert np.abs(a_fast - a_pc).max() <= 1e-12
    assert np.abs(b_fast - b_pc).max() <= 1e-12


def test_registries_agree() -> None:
    """Every fast method has a python-control method and is a valid setting."""
    assert set(DISCRETISATIONS) == set(SAMPLE_METHODS)
    for m in DISCRETISATIONS:
        assert MPCSettings(discretisation=m).discretisation == m


def test_continuous_model_is_the_reference_linearisation() -> None:
    """A_c and B_c are REFERENCE.md's matrices (B with +1 entries: v = v_ff − u1)."""
    sys = continuous_model(0.3, -2.0)
    assert sys.A.tolist() == [[0.0, -2.0, 0.0], [2.0, 0.0, 0.3], [0.0, 0.0, 0.0]]
    assert sys.B.tolist() == [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]


def test_euler_is_eq25() -> None:
    """Forward Euler gives A = I + A_c·Ts, B = B_c·Ts (paper Eq. 25)."""
    d = sampled_model(0.3, -2.0, 0.1, "euler")
    c = continuous_model(0.3, -2.0)
    assert np.allclose(d.A, np.eye(3) + 0.1 * c.A, atol=1e-15)
    assert np.allclose(d.B, 0.1 * c.B, atol=1e-15)


def test_systems_name_their_signals() -> None:
    """The python-control systems a user gets out carry the signal names of the error model."""
    for sys in (continuous_model(0.2, 1.0), sampled_model(0.2, 1.0, 0.1, "zoh")):
        assert sys.input_labels == ["u1", "u2"]
        assert sys.state_labels == ["e1", "e2", "e3"] and sys.output_labels == ["e1", "e2", "e3"]


def test_python_control_matrices_default_to_euler() -> None:
    """Without a method: Eq. 25 (A = I + A_c·Ts) at each operating point."""
    a, b = python_control_matrices(np.array([0.3, 0.0]), np.array([-2.0, 1.0]), 0.1)
    assert np.allclose(a[0], np.eye(3) + 0.1 * continuous_model(0.3, -2.0).A, rtol=0, atol=1e-15)
    assert a[1][0, 1] == pytest.approx(0.1) and b[0].tolist() == [[0.1, 0.0], [0.0, 0.0], [0.0, 0.1]]


def _x_minus_sin_over_x2_exact(x: float) -> float:
    """(x − sin x)/x² = Σ_k (−1)^k x^(2k+1)/(2k+3)! in exact rational arithmetic (30 terms)."""
    from fractions import Fraction
    from math import factorial

    q = Fraction(x)
    return float(sum(Fraction((-1) ** k, factorial(2 * k + 3)) * q ** (2 * k + 1) for k in range(30)))


@pytest.mark.parametrize("x", [1e-8, -3e-4, 0.02, -0.05, 0.0999, 0.09999999])
def test_zoh_series_term_is_exact_to_rounding(x: float) -> None:
    """Below |ωTs| = 0.1 the ZOH model uses a series for (x − sin x)/x²: it must be as good as double
    precision allows (the next, dropped term is < 1e-19 relative there): 4 ulps."""
    from workbench.mpc.discrete import _x_minus_sin_over_x2

    exact = _x_minus_sin_over_x2_exact(x)
    assert float(_x_minus_sin_over_x2(np.array([x]))[0]) == pytest.approx(exact, rel=4.5e-16, abs=0)


def test_discretise_takes_scalars_and_lists() -> None:
    """One operating point as plain numbers, or lists, gives arrays of one or more (3, 3), (3, 2) models."""
    a, b = discretise(0.3, -2.0, 0.1, "zoh")
    assert a.shape == (1, 3, 3) and b.shape == (1, 3, 2)
    a2, b2 = discretise([0.3, 0.3], [-2.0, -2.0], 0.1, "zoh")
    assert a2.shape == (2, 3, 3) and np.array_equal(a2[1], a[0]) and np.array_equal(b2[0], b[0])
